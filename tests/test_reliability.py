"""Reliability: resume after kill -9 at random moments is exact for every kind
of scene, damaged checkpoints are refused, a failed step can be retried, steps
that would never end fail by name, and output files are what others can read."""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
import trimesh

import meltburn as mb
from meltburn import checkpoint, shapes
from meltburn.output import read_vti
from meltburn.simulation import fingerprint
from meltburn.vdb import SCRATCH_PREFIX, remove_abandoned_scratch

SCENES = Path(__file__).parent / "scenes"


def meltburn(*arguments: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "meltburn", *arguments], capture_output=True, text=True, timeout=600
    )


def run_arguments(scene: Path, frames: int, out: Path) -> list[str]:
    command = [sys.executable, "-m", "meltburn", "run", str(scene)]
    return [*command, "--frames", str(frames), "--out", str(out), "--quiet", "--no-vdb"]


def frame_files(root: Path) -> dict[str, object]:
    """Every frame file's content: the arrays of a volume, the bytes of the rest."""
    contents: dict[str, object] = {}
    for path in sorted(root.glob("frame_*")):
        contents[path.name] = read_vti(path)[0] if path.suffix == ".vti" else path.read_bytes()
    return contents


@pytest.mark.parametrize(
    ("scene", "frames", "seed"),
    [
        ("tumbling_solids.py", 24, 1),
        ("box_in_water.py", 16, 2),
        ("small_burner.py", 16, 3),
        ("small_plume.py", 24, 4),
        ("dam_break_2d.py", 16, 5),
    ],
)
def test_kill_9_at_random_moments_then_resume_gives_every_frame_of_an_uninterrupted_run(
    tmp_path, scene, frames, seed
):
    """Three kills at random moments (while stepping, writing a frame or a
    checkpoint, or starting), each followed by --resume, then a resume to the
    end: every frame file equals the uninterrupted run's, bit for bit."""
    whole, killed = tmp_path / "whole", tmp_path / "killed"
    started = time.monotonic()
    done = subprocess.run(run_arguments(SCENES / scene, frames, whole), capture_output=True)
    assert done.returncode == 0, done.stderr
    duration = time.monotonic() - started
    chance = random.Random(seed)
    kills = 0
    for attempt in range(3):
        arguments = run_arguments(SCENES / scene, frames, killed) + (
            ["--resume"] if attempt else []
        )
        process = subprocess.Popen(arguments, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            process.wait(timeout=chance.uniform(0.1, 0.9) * duration)
        except subprocess.TimeoutExpired:
            process.send_signal(signal.SIGKILL)
            process.wait()
            kills += 1
    finished = subprocess.run(
        [*run_arguments(SCENES / scene, frames, killed), "--resume"], capture_output=True
    )
    assert finished.returncode == 0, finished.stderr
    assert kills >= 1, "no kill came before the run ended"
    expected, got = frame_files(whole), frame_files(killed)
    assert list(got) == list(expected)
    for name, content in expected.items():
        if isinstance(content, dict):
            for field, values in content.items():
                np.testing.assert_array_equal(got[name][field], values, err_msg=f"{name} {field}")
        else:
            assert got[name] == content, f"{name} differs from the uninterrupted run's"
    assert not [p for p in killed.rglob(".*")], "temporary files were left behind"


def small_run(root: Path) -> tuple[mb.Scene, Path]:
    """A 2D smoke run of two frames (its checkpoint is a few kilobytes)."""
    scene = mb.Scene((0, 0), (1, 1), 8)
    scene.add_smoke_source(shapes.rectangle((0.4, 0), (0.6, 0.2)), temperature=600)
    mb.Simulation(scene).run(frames=2, out=root, progress=False)
    return scene, checkpoint.folder(root, 2)


def loads_or_refuses(path: Path, scene: mb.Scene, reference: dict) -> bool:
    """Whether the checkpoint at ``path`` is refused; if it loads instead, it
    must give exactly the reference state (the damage hit nothing it reads)."""
    spec, meshes = scene.spec_json()
    try:
        _, state = checkpoint.load(path, fingerprint(spec, meshes), 24.0)
    except mb.SceneError as error:
        assert "cannot be used" in str(error)
        return True
    assert state.keys() == reference.keys()
    for key, value in reference.items():
        np.testing.assert_array_equal(state[key], value)
    return False


def test_every_damaged_byte_of_a_checkpoint_is_refused_or_harmless(tmp_path):
    scene, folder = small_run(tmp_path / "run")
    spec, meshes = scene.spec_json()
    _, reference = checkpoint.load(folder, fingerprint(spec, meshes), 24.0)
    data = (folder / "state.npz").read_bytes()
    refused = 0
    for offset in range(len(data)):
        damaged = bytearray(data)
        damaged[offset] ^= 0xFF
        (folder / "state.npz").write_bytes(bytes(damaged))
        refused += loads_or_refuses(folder, scene, reference)
    # Truncated, emptied, missing.
    for cut in (0, 10, len(data) // 2, len(data) - 1):
        (folder / "state.npz").write_bytes(data[:cut])
        assert loads_or_refuses(folder, scene, reference)
    (folder / "state.npz").unlink()
    assert loads_or_refuses(folder, scene, reference)
    # Nearly every byte is read: array data, headers, the zip's directory.
    assert refused > 0.8 * len(data), f"{refused} of {len(data)} damaged bytes refused"


def manifest_paths(value: object, path: tuple = ()) -> list[tuple]:
    """The path of every leaf of the manifest."""
    if isinstance(value, dict):
        return [p for key, item in value.items() for p in manifest_paths(item, (*path, key))]
    if isinstance(value, list):
        return [p for i, item in enumerate(value) for p in manifest_paths(item, (*path, i))]
    return [path]


def test_every_edited_field_of_a_checkpoint_manifest_is_refused(tmp_path):
    scene, folder = small_run(tmp_path / "run")
    original = json.loads((folder / "manifest.json").read_text())
    paths = manifest_paths(original)
    assert ("frame",) in paths and ("time",) in paths and ("steps",) in paths
    for path in paths:
        manifest = json.loads(json.dumps(original))
        parent = manifest
        for key in path[:-1]:
            parent = parent[key]
        old = parent[path[-1]]
        new = {str: lambda v: v + "x", bool: lambda v: not v}.get(type(old), lambda v: v * 2 + 1)
        parent[path[-1]] = new(old)
        (folder / "manifest.json").write_text(json.dumps(manifest))
        assert loads_or_refuses(folder, scene, {}), f"an edit of {path} was accepted"
    for text in ("", "{", "[]", "null", '{"format": "meltburn-checkpoint"}'):
        (folder / "manifest.json").write_text(text)
        assert loads_or_refuses(folder, scene, {})
    # Through the command line: refused with exit status 2, frames kept.
    (folder / "manifest.json").write_text(json.dumps({**original, "frame": 40}))
    before = sorted(p.name for p in (tmp_path / "run").glob("frame_*"))
    scene_file = tmp_path / "scene.py"
    scene_file.write_text(
        "import meltburn as mb\nscene = mb.Scene((0, 0), (1, 1), 8)\n"
        "scene.add_smoke_source(mb.shapes.rectangle((0.4, 0), (0.6, 0.2)), temperature=600)\n"
    )
    result = meltburn(
        "run", str(scene_file), "--frames", "4", "--out", str(tmp_path / "run"), "--resume"
    )
    assert result.returncode == 2 and "cannot be used" in result.stderr, result.stderr
    assert sorted(p.name for p in (tmp_path / "run").glob("frame_*")) == before


def test_a_failed_step_leaves_the_simulation_as_it_was():
    """A pressure solve that cannot converge fails the step: every field,
    the time and the step count are what they were, so the user can retry or save."""
    scene = mb.Scene((0, 0, 0), (1, 1, 1), 12, gas=mb.Gas(max_iterations=2, tolerance=1e-12))
    scene.add_smoke_source(shapes.box((0.4, 0, 0.4), (0.6, 0.2, 0.6)), temperature=600)
    scene.add_rigid(shapes.box((0.3, 0.6, 0.3), (0.5, 0.8, 0.5)), angular_velocity=(1, 2, 3))
    sim = mb.Simulation(scene)
    before = sim.state()
    for _ in range(2):
        with pytest.raises(mb.SolverError, match="did not converge"):
            sim.step()
        after = sim.state()
        assert after.keys() == before.keys()
        for key, value in before.items():
            np.testing.assert_array_equal(after[key], value, err_msg=key)
    assert np.isfinite(sim.fields()["velocity_x"]).all() and sim.steps == 0


def test_a_frame_that_would_need_too_many_steps_fails_by_name():
    fast = mb.Scene((0, 0, 0), (1, 1, 1), 8)
    fast.add_smoke_source(shapes.box((0.4, 0, 0.4), (0.6, 0.2, 0.6)), velocity=(0, 1e5, 0))
    with pytest.raises(mb.SolverError, match=r"max_steps_per_frame = 10000.*moves at"):
        mb.Simulation(fast).run(frames=2, progress=False)
    short = mb.Scene((0, 0, 0), (1, 1, 1), 8, max_time_step=1e-9)
    short.add_smoke_source(shapes.box((0.4, 0, 0.4), (0.6, 0.2, 0.6)))
    with pytest.raises(mb.SolverError, match=r"max_time_step = 1\.000e-9 s is that short"):
        mb.Simulation(short).run(frames=1, progress=False)


def test_a_step_that_a_solid_would_take_too_many_substeps_for_fails_by_name():
    scene = mb.Scene((0, 0, 0), (1, 1, 1), 8)
    scene.add_rigid(shapes.box((0.4, 0.4, 0.4), (0.6, 0.6, 0.6)), max_step=1e-9, coupling="none")
    sim = mb.Simulation(scene)
    with pytest.raises(mb.SolverError, match="max_step"):
        sim.step(0.05)
    assert sim.steps == 0


@pytest.mark.parametrize("mask", [0o022, 0o027, 0o077])
def test_files_and_checkpoint_folders_honour_the_umask(tmp_path, mask):
    previous = os.umask(mask)
    try:
        _, folder = small_run(tmp_path / "run")
    finally:
        os.umask(previous)
    for path in (tmp_path / "run").rglob("*"):
        expected = (0o777 if path.is_dir() else 0o666) & ~mask
        assert path.stat().st_mode & 0o777 == expected, f"{path}: {oct(path.stat().st_mode)}"
    assert folder.is_dir()


def test_abandoned_vdb_scratch_folders_are_removed_and_live_ones_kept():
    root = Path(tempfile.gettempdir())
    dead = root / f"{SCRATCH_PREFIX}999999999-test"  # above any pid_max
    alive = root / f"{SCRATCH_PREFIX}{os.getpid()}-test"
    for folder in (dead, alive):
        folder.mkdir(exist_ok=True)
        (folder / "frame.npz").write_bytes(b"half written")
    try:
        remove_abandoned_scratch()
        assert not dead.exists() and alive.is_dir()
    finally:
        for folder in (dead, alive):
            if folder.exists():
                (folder / "frame.npz").unlink()
                folder.rmdir()


def test_a_mesh_with_a_latin_1_comment_is_read(tmp_path):
    path = tmp_path / "tetra.obj"
    path.write_bytes(
        b"# caf\xe9 cr\xe8me\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
        b"f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
    )
    mesh = shapes.mesh(path)
    assert mesh.data.triangles.shape == (4, 3)


def test_droplets_are_written_as_a_point_cloud_others_read(tmp_path):
    scene = mb.Scene((0, 0, 0), (1, 1, 1), 8, walls="closed")
    scene.add_liquid(shapes.box((0, 0, 0), (1, 0.4, 1)))
    sim = mb.Simulation(scene)
    sim.add_droplets([[0.5, 0.8, 0.5], [0.3, 0.7, 0.2]], [[0, 0, 0], [1, 0, 0]], [0.01, 0.02])
    sim.run(frames=1, out=tmp_path, progress=False)
    cloud = trimesh.load(tmp_path / "frame_0001_droplets.ply")
    assert isinstance(cloud, trimesh.PointCloud)
    assert len(cloud.vertices) == len(sim.droplets()[0])
    header = (tmp_path / "frame_0001_droplets.ply").read_bytes().split(b"end_header")[0]
    assert b"element face" not in header and b"property float pscale" in header


def test_eroding_far_past_the_material_removes_it_and_the_empty_mesh_is_written(tmp_path):
    body = mb.mesh.red_green(shapes.sphere((0, 0, 0), 0.5), spacing=0.25, levels=1)
    body.erode(100.0, 1.0)  # 100 m into a ball of 0.5 m: it took 4800 substeps
    assert body.volume() == 0.0 and len(body.elements()) == 0
    written = body.write(tmp_path)
    from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader

    reader = vtkXMLUnstructuredGridReader()
    reader.SetFileName(str(written["mesh"]))
    reader.Update()
    assert reader.GetOutput().GetNumberOfCells() == 0
    assert written["surface"].stat().st_size > 0
