"""One variant of a wedge is one ordinary ``meltburn run`` in its own
process: resumable from its checkpoints, its threads limited so that the
variants running beside it do not oversubscribe the cores, and killed with
the process that started it (so that a variant retried elsewhere never
writes beside a copy of itself)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from ..lifeline import PARENT_VARIABLE
from .folder import frames_done
from .plan import Plan, Variant

Status = Literal["pending", "done", "failed", "interrupted"]

# Environment variables that size the thread pools of the core (rayon) and
# of numerical libraries a scene file may call.
THREAD_VARIABLES = (
    "RAYON_NUM_THREADS",
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "NUMEXPR_NUM_THREADS",
)
# Exit statuses of a run that stopped between steps on Ctrl-C or SIGTERM
# (meltburn.cli).
STOPPED = (130, 143)


@dataclass(frozen=True)
class Outcome:
    """How one attempt at a variant ended: its ``status``, its wall
    ``seconds``, the ``frames`` it had checkpointed and its ``error``."""

    status: Status
    seconds: float
    frames: int
    error: str = ""


def run_arguments(plan: Plan, variant: Variant, folder: Path, vdb: bool | None) -> list[str]:
    """``meltburn``'s arguments that run ``variant`` into ``folder``: always
    with ``--resume``, which starts a folder that holds nothing and continues
    one that holds some frames."""
    arguments = [
        "run",
        str(plan.scene),
        "--frames",
        str(plan.frames),
        "--fps",
        repr(plan.fps),
        "--out",
        str(folder),
        "--resume",
        "--quiet",
    ]
    for name, value in {**plan.fixed, **variant.values}.items():
        arguments += ["--set", f"{name}={value}"]
    if vdb is not None:
        arguments.append("--vdb" if vdb else "--no-vdb")
    return arguments


def environment(threads: int) -> dict[str, str]:
    """This process's environment with every thread pool at ``threads``."""
    env = dict(os.environ)
    for name in THREAD_VARIABLES:
        env[name] = str(threads)
    env["PYTHONUNBUFFERED"] = "1"
    return env


@dataclass
class Attempt:
    """A variant's run in progress: its process, when it started, and where
    its output begins in the variant's log (earlier attempts precede it)."""

    process: subprocess.Popen
    started: float
    log: Path
    log_start: int

    def outcome(self, code: int, frames: int, last_frame: int, stopped: bool) -> Outcome:
        """The attempt's outcome from its exit status ``code``, the ``frames``
        now checkpointed, and whether the wedge itself ``stopped`` it."""
        seconds = time.perf_counter() - self.started
        if code == 0 and frames >= last_frame:
            return Outcome("done", seconds, frames)
        if stopped and (code in STOPPED or code < 0):
            return Outcome("interrupted", seconds, frames, "stopped before its last frame")
        return Outcome("failed", seconds, frames, error_of(self.log, self.log_start, code))


def start(arguments: list[str], threads: int, log: Path) -> Attempt:
    """Starts ``meltburn ARGUMENTS`` with its output appended to ``log``."""
    log.parent.mkdir(parents=True, exist_ok=True)
    with log.open("ab") as stream:
        log_start = stream.tell()
        process = subprocess.Popen(
            [sys.executable, "-m", "meltburn", *arguments],
            stdin=subprocess.DEVNULL,
            stdout=stream,
            stderr=subprocess.STDOUT,
            env={**environment(threads), PARENT_VARIABLE: str(os.getpid())},
            # Its own session: Ctrl-C reaches the wedge, which stops each
            # variant once, instead of every process at once.
            start_new_session=True,
        )
    return Attempt(process, time.perf_counter(), log, log_start)


def error_of(log: Path, start: int, code: int) -> str:
    """What a failed attempt said (its output in ``log`` from byte ``start``):
    its last ``meltburn:`` error line, else how it ended."""
    try:
        with log.open("rb") as stream:
            stream.seek(start)
            lines = stream.read().decode("utf-8", errors="replace").splitlines()
    except OSError:
        lines = []
    for line in reversed(lines):
        if line.startswith("meltburn: error: "):
            return line.removeprefix("meltburn: error: ")
        if line.startswith("meltburn: solver failed: "):
            return line.removeprefix("meltburn: ")
    if code < 0:
        name = signal.Signals(-code).name if -code in signal.valid_signals() else str(-code)
        hint = " (out of memory?)" if -code == signal.SIGKILL else ""
        return f"killed by {name}{hint}"
    tail = [line for line in lines if line.strip()]
    return tail[-1] if tail else f"exited with status {code} and no output"


def run_to_end(arguments: list[str], threads: int, log: str, last_frame: int) -> Outcome:
    """Runs a variant to its end (a Ray task's body, on whichever node runs
    it): its outcome, the frames as this node sees them."""
    attempt = start(arguments, threads, Path(log))
    try:
        code = attempt.process.wait()
    except BaseException:
        attempt.process.kill()
        attempt.process.wait()
        raise
    folder = Path(arguments[arguments.index("--out") + 1])
    return attempt.outcome(code, frames_done(folder), last_frame, stopped=False)
