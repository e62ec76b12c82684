"""The run's USD stage as Blender imports it (`make validate`).

Blender's own USD importer (Blender 4.2 LTS as the ``bpy`` module, where
Debian's Blender has no USD) reads each frame of two runs: every solid's and
the liquid's mesh with the vertex and face counts of that frame's ``.ply``
(melting and burning change them from frame to frame), a burning sheet's
per-vertex state, the points of released liquid, the fire's or the liquid's
volume from that frame's ``.vdb`` with its grids, the camera, and the run's
frame rate and range. ``make blender`` makes the interpreter it needs
(``.venv-blender``); ``MELTBURN_BLENDER_PYTHON`` names another.
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from conftest import meltburn_command
from meltburn.output import read_points

pytestmark = pytest.mark.validate
pxr = pytest.importorskip("pxr")
from pxr import Tf, Usd, UsdVol  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
REPORT = Path(__file__).with_name("blender_stage_report.py")


def _blender_python() -> str:
    """The interpreter with Blender's ``bpy`` and its USD, or skip."""
    python = os.environ.get("MELTBURN_BLENDER_PYTHON", str(ROOT / ".venv-blender/bin/python"))
    probe = "import bpy, sys; sys.exit(0 if bpy.app.build_options.usd else 3)"
    try:
        found = subprocess.run([python, "-c", probe], capture_output=True, timeout=120)
    except (OSError, subprocess.TimeoutExpired):
        pytest.skip(f"no Python with Blender's bpy at {python}: run `make blender`")
    if found.returncode != 0:
        pytest.skip(f"{python} has no bpy built with USD: run `make blender`")
    return python


def _import(python: str, stage: Path, frames: list[int]) -> dict:
    done = subprocess.run(
        [python, str(REPORT), str(stage), ",".join(map(str, frames))],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


def _ply(path: Path) -> tuple[int, int, dict[str, np.ndarray]]:
    import trimesh

    mesh = trimesh.load(path, force="mesh", process=False)
    raw = mesh.metadata.get("_ply_raw", {}).get("vertex", {}).get("data")
    names = [] if raw is None or raw.dtype.names is None else raw.dtype.names
    attributes = {n: np.asarray(raw[n], np.float32) for n in names if n not in ("x", "y", "z")}
    return len(mesh.vertices), len(mesh.faces), attributes


def _run(tmp_path: Path, scene: str, frames: int, *settings: str) -> Path:
    out = tmp_path / Path(scene).stem
    sets = [a for s in settings for a in ("--set", s)]
    done = meltburn_command(
        "run", str(ROOT / scene), "--frames", str(frames), "--out", str(out), "--quiet", *sets
    )
    assert done.returncode == 0, done.stderr
    return out


def _matches_the_frames(run: Path, report: dict, frames: int) -> int:
    """Checks every frame's meshes, points and volume in Blender against
    the run's files; the number of meshes whose topology changed."""
    assert report["import"] == ["FINISHED"]
    recorded = json.loads((run / "scene.json").read_text())
    assert report["fps"] == pytest.approx(recorded.get("fps", 24.0))
    assert report["frame_range"] == [1, frames]
    stage = Usd.Stage.Open(str(run / "run.usdc"))
    changed: dict[str, set[int]] = {}
    for frame in range(1, frames + 1):
        seen = report["frames"][str(frame)]
        for path in sorted(run.glob(f"frame_{frame:04d}_*.ply")):
            part = path.stem[len("frame_0000_") :]
            if part.startswith("solid_"):
                name = Tf.MakeValidIdentifier(part[len("solid_") :])
            elif part == "liquid":
                name = "Liquid"
            else:
                name = {"droplets": "Droplets", "melt": "ReleasedLiquid"}[part]
                count = len(read_points(path)[0])
                assert seen[name] == {"kind": "points", "count": count}, (frame, name)
                continue
            vertices, faces, attributes = _ply(path)
            mesh = seen[name]
            assert (mesh["vertices"], mesh["faces"], mesh["triangles"]) == (vertices, faces, True)
            changed.setdefault(name, set()).add(vertices)
            for attribute, values in attributes.items():
                low, high = mesh["attributes"][attribute]
                assert low == pytest.approx(values.min(), rel=1e-6, abs=1e-6), attribute
                assert high == pytest.approx(values.max(), rel=1e-6, abs=1e-6), attribute
        vdb = run / f"frame_{frame:04d}.vdb"
        volumes = [v for v in seen.values() if v["kind"] == "volume"]
        if vdb.is_file():
            (volume,) = volumes
            assert Path(volume["file"]) == vdb and volume["loaded"], volume
            prim = next(p for p in stage.Traverse() if p.IsA(UsdVol.Volume))
            assert volume["grids"] == sorted(UsdVol.Volume(prim).GetFieldPaths())
    camera = recorded.get("camera")
    if isinstance(camera, dict):
        # Blender turns a y-up stage to its z up: (x, y, z) -> (x, -z, y).
        x, y, z = camera["eye"]
        at = report["frames"]["1"]["Camera"]["at"]
        assert at == pytest.approx([x, -z, y], abs=1e-5)
    return sum(len(counts) > 1 for counts in changed.values())


def test_blender_imports_melting_ice_in_water_frame_by_frame(tmp_path):
    python = _blender_python()
    frames = 8
    run = _run(tmp_path, "examples/paper/figure13_ice_cubes.py", frames, "scale=0.2")
    report = _import(python, run / "run.usdc", list(range(1, frames + 1)))
    assert _matches_the_frames(run, report, frames) >= 2  # the liquid and a melting cube
    assert {"Liquid", "ReleasedLiquid", "rigid0"} <= set(report["frames"]["1"])


def test_blender_imports_a_burning_sheet_and_its_fire(tmp_path):
    python = _blender_python()
    frames = 12
    run = _run(tmp_path, "examples/burning_sheet.py", frames)
    report = _import(python, run / "run.usdc", list(range(1, frames + 1)))
    _matches_the_frames(run, report, frames)
    last = report["frames"][str(frames)]["paper"]["attributes"]
    assert {"temperature", "reaction", "burnt", "ignition_time"} <= set(last)
    assert last["temperature"][1] > 500.0
