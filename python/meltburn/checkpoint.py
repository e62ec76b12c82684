"""Checkpoints: the complete state of a run after a frame, to resume from.

A checkpoint is a folder ``checkpoint/frame_NNNN/`` holding ``state.npz`` (plain
numpy arrays, read with pickling disabled) and ``manifest.json``, which names the
format, the meltburn version, a fingerprint of the scene, the frame rate, and the
shape, type and SHA-256 of every array, and ends with the SHA-256 of all the
rest of itself, so that its numbers (the frame, the time, the counters) are
covered too. Loading checks all of it, so a corrupt or edited checkpoint or one
from another scene is refused with a message, never half used.
The folder is assembled under a temporary name and renamed into place: a run
killed while writing leaves the previous checkpoint intact.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import tempfile
from pathlib import Path

import numpy as np

from . import _core
from .errors import SceneError
from .output import honour_umask

FORMAT = "meltburn-checkpoint"
VERSION = 4
KEEP = 2


def _digest(array: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(array).tobytes()).hexdigest()


def _manifest_digest(manifest: dict) -> str:
    """The SHA-256 of ``manifest`` without its own checksum, key order aside."""
    rest = {k: v for k, v in manifest.items() if k != "manifest_sha256"}
    return hashlib.sha256(json.dumps(rest, sort_keys=True).encode("utf-8")).hexdigest()


def folder(root: Path, frame: int) -> Path:
    """The checkpoint folder of ``frame``."""
    return root / "checkpoint" / f"frame_{frame:04d}"


def save(root: Path, frame: int, state: dict, fingerprint: str, fps: float) -> Path:
    """Writes the checkpoint of ``frame`` and keeps only the newest ``KEEP``."""
    arrays = {k: v for k, v in state.items() if isinstance(v, np.ndarray)}
    scalars = {k: v for k, v in state.items() if not isinstance(v, np.ndarray)}
    manifest = {
        "format": FORMAT,
        "version": VERSION,
        "meltburn_version": _core.__version__,
        "scene": fingerprint,
        "fps": fps,
        "frame": frame,
        "time": float(state["time"]),
        "steps": int(state["steps"]),
        "scalars": scalars,
        "arrays": {
            name: {"shape": list(a.shape), "dtype": str(a.dtype), "sha256": _digest(a)}
            for name, a in arrays.items()
        },
    }
    manifest["manifest_sha256"] = _manifest_digest(manifest)
    target = folder(root, frame)
    target.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=target.parent))
    try:
        honour_umask(staging, directory=True)
        np.savez(staging / "state.npz", **arrays)
        (staging / "manifest.json").write_text(json.dumps(manifest, indent=2), encoding="utf-8")
        if target.exists():
            shutil.rmtree(target)
        staging.rename(target)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    for old in sorted(complete(root))[:-KEEP]:
        shutil.rmtree(folder(root, old), ignore_errors=True)
    return target


def complete(root: Path) -> list[int]:
    """Frames with a checkpoint folder (temporary ones excluded), in order."""
    base = root / "checkpoint"
    if not base.is_dir():
        return []
    frames = []
    for entry in base.iterdir():
        name = entry.name
        if entry.is_dir() and name.startswith("frame_") and name[6:].isdigit():
            frames.append(int(name[6:]))
    return sorted(frames)


def load(path: Path, fingerprint: str, fps: float) -> tuple[int, dict]:
    """The frame and state stored in checkpoint folder ``path``, after checking
    that it is whole and belongs to this scene at this frame rate."""

    def refuse(reason: str) -> SceneError:
        return SceneError(
            f"checkpoint {path} cannot be used: {reason}. Delete it to resume from an "
            f"earlier checkpoint, or run with --overwrite to start again"
        )

    try:
        manifest = json.loads((path / "manifest.json").read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise refuse("its manifest.json is missing") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise refuse(f"its manifest.json is unreadable ({error})") from None
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT:
        raise refuse("it is not a meltburn checkpoint")
    if manifest.get("version") != VERSION:
        raise refuse(
            f"it has format version {manifest.get('version')}, this meltburn reads {VERSION}"
        )
    if manifest.get("manifest_sha256") != _manifest_digest(manifest):
        raise refuse("its manifest.json does not match its checksum (it was edited or damaged)")
    if manifest.get("scene") != fingerprint:
        raise refuse("it was written by a different scene (the scene or its meshes changed)")
    if manifest.get("fps") != fps:
        raise refuse(
            f"it was written at {manifest.get('fps')} frames per second, this run uses {fps}"
        )
    try:
        frame = int(manifest["frame"])
        if path.name != f"frame_{frame:04d}":
            raise refuse(f"its manifest is of frame {frame}, the folder is {path.name}")
        state: dict = dict(manifest.get("scalars", {}))
        state["time"] = float(manifest["time"])
        state["steps"] = int(manifest["steps"])
        expected = manifest["arrays"]
        with np.load(path / "state.npz", allow_pickle=False) as data:
            if set(data.files) != set(expected):
                raise refuse(
                    f"it holds arrays {sorted(data.files)}, the manifest lists {sorted(expected)}"
                )
            for name, meta in expected.items():
                array = data[name]
                if list(array.shape) != meta["shape"] or str(array.dtype) != meta["dtype"]:
                    raise refuse(f"array {name} has shape {array.shape} and type {array.dtype}")
                if _digest(array) != meta["sha256"]:
                    raise refuse(f"array {name} does not match its checksum (the file is corrupt)")
                state[name] = array
    except SceneError:
        raise
    except Exception as error:
        # numpy's reader of a damaged array header raises whatever its parser
        # meets (SyntaxError, tokenize.TokenError, ...): all mean the same.
        raise refuse(f"its data is unreadable ({type(error).__name__}: {error})") from None
    return frame, state
