"""OpenVDB volumes, written by the OpenVDB library itself.

Blender and Houdini read smoke as OpenVDB. meltburn writes it through OpenVDB's
own Python module (``pyopenvdb``): in this interpreter if it imports here, else
in a system Python that has it (Debian and Ubuntu ship it as ``python3-openvdb``;
the variable ``MELTBURN_OPENVDB_PYTHON`` names another interpreter). The module
is often built against an older numpy than the one meltburn runs with, so it
runs in a worker process that lives for the whole run and is handed one frame
at a time.

Each cell of the grid becomes one voxel, its centre at the cell centre: voxel
``(i, j, k)`` is at ``lower + (i + 1/2, j + 1/2, k + 1/2) dx``. Density is a fog
volume with background 0; temperature (K) has the ambient temperature as its
background, so only voxels that differ from it are stored. ``velocity`` (m/s,
at the cell centres) is a vector grid, for renderers' motion blur, stored where
there is smoke, flame or liquid to see move.
"""

from __future__ import annotations

import atexit
import json
import os
import shutil
import subprocess
import sys
import tempfile
from functools import cache
from pathlib import Path

import numpy as np

from .output import atomic_path

# The worker: reads one JSON request a line, answers "ok" or "error: ...".
_WORKER = r"""
import json, sys
import numpy as np
import pyopenvdb as vdb
for line in sys.stdin:
    request = json.loads(line)
    try:
        dx = request["dx"]
        shift = [c + 0.5 * dx for c in request["lower"]]
        matrix = [[dx, 0, 0, 0], [0, dx, 0, 0], [0, 0, dx, 0], shift + [1]]
        grids = []
        with np.load(request["arrays"]) as data:
            classes = {"fog volume": vdb.GridClass.FOG_VOLUME, "level set": vdb.GridClass.LEVEL_SET}
            for name, background, kind in request["grids"]:
                values = np.ascontiguousarray(data[name], np.float32)
                if values.ndim == 4:
                    grid = vdb.Vec3SGrid(tuple(float(b) for b in background))
                    exact = (0.0, 0.0, 0.0)
                else:
                    grid = vdb.FloatGrid(float(background))
                    exact = 0.0
                grid.copyFromArray(values, ijk=(0, 0, 0), tolerance=exact)
                grid.name = name
                grid.transform = vdb.createLinearTransform(matrix)
                if kind in classes:
                    grid.gridClass = classes[kind]
                grids.append(grid)
        vdb.write(request["out"], grids=grids)
        print("ok", flush=True)
    except Exception as error:
        print("error: " + repr(error).replace("\n", " "), flush=True)
"""


@cache
def openvdb_python() -> str | None:
    """An interpreter that can import ``pyopenvdb`` with a working numpy, or None."""
    candidates = [os.environ.get("MELTBURN_OPENVDB_PYTHON"), sys.executable, "/usr/bin/python3"]
    probe = (
        "import numpy, pyopenvdb; "
        "pyopenvdb.FloatGrid().copyFromArray(numpy.zeros((1, 1, 1), numpy.float32))"
    )
    for python in candidates:
        if not python or not (os.path.isfile(python) or shutil.which(python)):
            continue
        try:
            subprocess.run([python, "-c", probe], check=True, capture_output=True, timeout=60)
        except (OSError, subprocess.SubprocessError):
            continue
        return python
    return None


SCRATCH_PREFIX = "meltburn-vdb-"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_abandoned_scratch() -> None:
    """Removes the scratch folders of VDB writers whose process is gone (a
    run killed while writing a frame), named ``meltburn-vdb-PID-*``."""
    for entry in Path(tempfile.gettempdir()).glob(f"{SCRATCH_PREFIX}*"):
        pid = entry.name[len(SCRATCH_PREFIX) :].split("-", 1)[0]
        # Folders of older versions carry no process id: nobody owns them.
        if entry.is_dir() and (not pid.isdigit() or not _alive(int(pid))):
            shutil.rmtree(entry, ignore_errors=True)


class VdbWriter:
    """Writes frames as ``.vdb`` files through a worker that holds pyopenvdb."""

    def __init__(self, python: str) -> None:
        self._process = subprocess.Popen(
            [python, "-c", _WORKER],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        remove_abandoned_scratch()
        self._scratch = Path(tempfile.mkdtemp(prefix=f"{SCRATCH_PREFIX}{os.getpid()}-"))
        # Whatever way the interpreter ends short of a kill, the scratch goes.
        atexit.register(shutil.rmtree, self._scratch, ignore_errors=True)

    def write(
        self,
        path: Path,
        grids: dict[str, tuple[np.ndarray, float | tuple[float, float, float], str]],
        lower: tuple[float, ...],
        dx: float,
    ) -> None:
        """Writes ``{name: (cells [i, j, k], background, class)}`` to ``path``
        atomically; the class is ``"fog volume"``, ``"level set"`` or anything else
        (unknown). Cells of shape ``(nx, ny, nz, 3)`` make a vector grid, its
        background a triple."""
        arrays = self._scratch / "frame.npz"
        np.savez(arrays, **{name: values for name, (values, _, _) in grids.items()})
        with atomic_path(path, suffix=".vdb") as temporary:
            request = {
                "arrays": str(arrays),
                "out": str(temporary),
                "lower": list(lower),
                "dx": dx,
                "grids": [
                    [name, background, kind] for name, (_, background, kind) in grids.items()
                ],
            }
            answer = self._ask(json.dumps(request))
            if answer != "ok":
                raise OSError(f"OpenVDB could not write {path}: {answer}")

    def _ask(self, request: str) -> str:
        if self._process.stdin is None or self._process.stdout is None:
            raise OSError("the OpenVDB worker is not running")
        try:
            self._process.stdin.write(request + "\n")
            self._process.stdin.flush()
            return self._process.stdout.readline().strip() or self._failure()
        except BrokenPipeError:
            return self._failure()

    def _failure(self) -> str:
        stderr = self._process.stderr.read() if self._process.stderr else ""
        return f"the OpenVDB worker stopped ({stderr.strip()[-500:]})"

    def close(self) -> None:
        """Stops the worker and removes its scratch files."""
        if self._process.stdin:
            self._process.stdin.close()
        try:
            self._process.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self._process.kill()
        for stream in (self._process.stdout, self._process.stderr):
            if stream:
                stream.close()
        shutil.rmtree(self._scratch, ignore_errors=True)

    def __enter__(self) -> VdbWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
