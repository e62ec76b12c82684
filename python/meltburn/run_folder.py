"""The output folder of a run: what is in it, and what may be written there."""

from __future__ import annotations

import json
import os
import re
import shutil
import tempfile
from pathlib import Path

from .errors import SceneError

FRAME_FILE = re.compile(r"^frame_(\d{4,})(_[A-Za-z0-9_-]+)?\.(vti|vdb|ply|obj|png|vtu)$")
# The ParaView index of the frames' volumes (it was smoke.pvd whatever the
# fluid; folders written so are still recognised).
INDEX = "fields.pvd"
# The static obstacles' surface, written once per run.
OBSTACLES = "obstacles.ply"
# The melting bookkeeping, a row per frame.
MELT_REPORT = "melt.csv"
# The burning bookkeeping, a row per frame.
BURN_REPORT = "burn.csv"
# A row per frame: steps taken and the fastest fluid and solid.
STATS = "stats.csv"
MADE_HERE = (
    "scene.json",
    INDEX,
    "smoke.pvd",
    OBSTACLES,
    MELT_REPORT,
    BURN_REPORT,
    STATS,
    "run.usdc",
    "preview.mp4",
    "preview.png",
)
# What output.atomic_path and checkpoint.save stage under before renaming.
TEMPORARY = re.compile(
    r"^\.(frame_\d{4,}|scene\.json|fields\.pvd|smoke\.pvd|obstacles\.ply|preview"
    r"|melt\.csv|burn\.csv|stats\.csv|run\.usdc)[^/]*\.[A-Za-z0-9_]+$"
)


def remove_temporaries(root: Path) -> None:
    """Deletes files a killed run left half written (they never got their names)."""
    for folder in (root, root / "preview"):
        if folder.is_dir():
            for path in folder.iterdir():
                if path.is_file() and TEMPORARY.match(path.name):
                    path.unlink(missing_ok=True)
    staging = root / "checkpoint"
    if staging.is_dir():
        for path in staging.iterdir():
            if path.is_dir() and path.name.startswith(".frame_"):
                shutil.rmtree(path, ignore_errors=True)


def frame_files(root: Path) -> list[Path]:
    """The frame files a run wrote in ``root``."""
    if not root.is_dir():
        return []
    return sorted(p for p in root.iterdir() if FRAME_FILE.match(p.name))


def holds_a_run(root: Path) -> bool:
    """Whether ``root`` holds output of an earlier run."""
    return (
        bool(frame_files(root))
        or any((root / name).exists() for name in MADE_HERE)
        or (root / "checkpoint").is_dir()
    )


def prepare(root: Path, resume: bool, overwrite: bool) -> None:
    """Makes ``root`` ready for a run, refusing to mix with another run's output."""
    if resume and overwrite:
        raise ValueError("choose resume or overwrite, not both")
    if root.exists() and not root.is_dir():
        raise SceneError(f"output path {root} exists and is not a folder")
    try:
        root.mkdir(parents=True, exist_ok=True)
        handle, probe = tempfile.mkstemp(prefix=".meltburn-write-test-", dir=root)
        os.close(handle)
        os.unlink(probe)
    except OSError as error:
        raise SceneError(
            f"cannot write to output folder {root}: {error.strerror or error}"
        ) from None
    remove_temporaries(root)
    if holds_a_run(root) and not (resume or overwrite):
        raise SceneError(
            f"output folder {root} already holds frames of another run; pass --resume "
            f"(resume=True) to continue it or --overwrite (overwrite=True) to replace it"
        )
    if overwrite:
        for path in frame_files(root):
            path.unlink()
        for name in MADE_HERE:
            (root / name).unlink(missing_ok=True)
        shutil.rmtree(root / "checkpoint", ignore_errors=True)
        shutil.rmtree(root / "preview", ignore_errors=True)


def recorded_run(root: Path) -> dict:
    """What the run in ``root`` recorded in its ``scene.json`` (empty where it
    holds none that reads)."""
    try:
        recorded = json.loads((root / "scene.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return recorded if isinstance(recorded, dict) else {}


def recorded_fingerprint(root: Path) -> str | None:
    """The scene fingerprint recorded by the run in ``root``, if any."""
    return recorded_run(root).get("fingerprint")
