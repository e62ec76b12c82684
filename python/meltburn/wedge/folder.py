"""A wedge's output folder: ``wedge.json`` (the plan), one run folder per
variant, ``status.json`` (how each variant stands), ``logs/`` (each
variant's command output) and ``summary.csv``."""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import shutil
from collections.abc import Iterator
from pathlib import Path

from .. import checkpoint, run_folder
from ..errors import SceneError
from ..output import write_json
from .plan import Plan

WEDGE_FILE = "wedge.json"
STATUS_FILE = "status.json"
SUMMARY_FILE = "summary.csv"
CONTACT_SHEET = "contact_sheet.png"
LOGS = "logs"
# Held while a wedge runs in the folder.
LOCK_FILE = ".wedge.lock"
MADE_HERE = (WEDGE_FILE, STATUS_FILE, SUMMARY_FILE, CONTACT_SHEET)


def is_wedge(root: Path) -> bool:
    """Whether ``root`` holds a wedge."""
    return (root / WEDGE_FILE).is_file()


def recorded_plan(root: Path) -> dict:
    """The ``wedge.json`` of the wedge in ``root``."""
    try:
        recorded = json.loads((root / WEDGE_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError) as error:
        raise SceneError(f"{root / WEDGE_FILE} cannot be read: {error}") from None
    if not isinstance(recorded, dict) or not isinstance(recorded.get("variants"), list):
        raise SceneError(f"{root / WEDGE_FILE} is not a meltburn wedge's plan")
    return recorded


def _describe(recorded: dict) -> str:
    ranges = " ".join(f"--vary {n}={','.join(v)}" for n, v in recorded.get("vary", []))
    return f"{recorded.get('scene')} {ranges}".strip()


def check(root: Path, plan: Plan, resume: bool, overwrite: bool) -> None:
    """Refuses an output folder the wedge may not write to; writes nothing."""
    if resume and overwrite:
        raise ValueError("choose resume or overwrite, not both")
    if root.exists() and not root.is_dir():
        raise SceneError(f"output path {root} exists and is not a folder")
    if not root.exists():
        # Resuming a wedge that never started starts it.
        return
    if is_wedge(root):
        recorded = recorded_plan(root)
        same = plan.same_wedge(recorded)
        if resume and not same:
            raise SceneError(
                f"cannot resume in {root}: it holds another wedge ({_describe(recorded)}); "
                "give the same scene, --vary, --zip and --set, or use --overwrite to replace it"
            )
        if resume and recorded.get("fps") != plan.fps:
            raise SceneError(
                f"cannot resume in {root}: its wedge runs at {recorded.get('fps')} frames per "
                f"second, not {plan.fps}"
            )
        if not (resume or overwrite):
            what = "this wedge" if same else f"another wedge ({_describe(recorded)})"
            raise SceneError(
                f"output folder {root} already holds {what}; pass --resume to continue it, "
                "--overwrite to replace it, or choose another folder"
            )
        if resume:
            _same_scenes(root, plan)
        return
    if run_folder.holds_a_run(root):
        raise SceneError(
            f"output folder {root} holds a run, not a wedge; choose another folder for the wedge"
        )


def _same_scenes(root: Path, plan: Plan) -> None:
    """Refuses to resume variants whose runs were made by another scene (the
    scene file, or a file it reads, changed since)."""
    for variant in plan.variants:
        recorded = run_folder.recorded_fingerprint(root / variant.name)
        if recorded is not None and recorded != variant.fingerprint:
            raise SceneError(
                f"cannot resume in {root}: variant {variant.name} was run from a different "
                "scene (the scene file or what it reads changed since); use --overwrite to "
                "run the wedge again"
            )


@contextlib.contextmanager
def lock(root: Path) -> Iterator[None]:
    """Holds the folder for one wedge at a time (creating it)."""
    try:
        root.mkdir(parents=True, exist_ok=True)
        handle = os.open(root / LOCK_FILE, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as error:
        raise SceneError(
            f"cannot write to output folder {root}: {error.strerror or error}"
        ) from None
    try:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise SceneError(
                f"another wedge is running in {root}; wait for it, or stop it first"
            ) from None
        yield
    finally:
        os.close(handle)


def start(root: Path, plan: Plan, overwrite: bool) -> None:
    """Makes ``root`` ready for the wedge (after ``check``): with
    ``overwrite``, the earlier wedge there goes; then the plan is recorded."""
    if overwrite and is_wedge(root):
        for variant in recorded_plan(root).get("variants", []):
            name = variant.get("name") if isinstance(variant, dict) else None
            if isinstance(name, str) and name and "/" not in name and name not in ("..", "."):
                shutil.rmtree(root / name, ignore_errors=True)
        for name in MADE_HERE:
            (root / name).unlink(missing_ok=True)
        shutil.rmtree(root / LOGS, ignore_errors=True)
    try:
        (root / LOGS).mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise SceneError(
            f"cannot write to output folder {root}: {error.strerror or error}"
        ) from None
    write_json(root / WEDGE_FILE, plan.record())


def read_status(root: Path) -> dict[str, dict]:
    """Each variant's ``status``, ``seconds`` of wall time and ``error``, as
    last recorded (an unreadable record starts again: the run folders hold
    what was done)."""
    try:
        status = json.loads((root / STATUS_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return status if isinstance(status, dict) else {}


def write_status(root: Path, status: dict[str, dict]) -> None:
    """Records each variant's status, atomically."""
    write_json(root / STATUS_FILE, status)


def frames_done(folder: Path) -> int:
    """The last frame the run in ``folder`` has checkpointed (0: none)."""
    if not folder.is_dir():
        return 0
    frames = checkpoint.complete(folder)
    return frames[-1] if frames else 0
