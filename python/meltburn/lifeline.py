"""A run started by a wedge does not outlive the process that started it:
were it left running after its wedge (or its Ray worker) died, a retried
copy of the variant would write into the same folder beside it."""

from __future__ import annotations

import ctypes
import os
import signal
import sys

# Names the process a run must not outlive.
PARENT_VARIABLE = "MELTBURN_PARENT_PID"
# Linux's prctl option that signals a process when its parent exits.
PR_SET_PDEATHSIG = 1


def bind_to_parent() -> None:
    """In a run a wedge started (``PARENT_VARIABLE`` set in its environment): be
    killed when the process that started it exits, and exit at once if it
    already has. Done by the child itself, not between fork and exec, which
    is unsafe in a threaded parent such as a Ray worker."""
    expected = os.environ.pop(PARENT_VARIABLE, None)
    if expected is None or not sys.platform.startswith("linux"):
        return
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):
        return
    if str(os.getppid()) != expected:
        os._exit(143)
