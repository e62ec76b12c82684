"""Runs: frames on disk, checkpoints, resuming after a real kill, the CLI."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import trimesh

import meltburn as mb
from conftest import SCENES, meltburn_command, small_scene
from meltburn import checkpoint
from meltburn.output import read_pvd, read_vti

SCENE_FILE = SCENES / "small_plume.py"


def frames_of(root: Path) -> dict[str, dict[str, np.ndarray]]:
    return {p.name: read_vti(p)[0] for p in sorted(root.glob("frame_*.vti"))}


def test_a_run_writes_volumes_meshes_index_and_checkpoints(tmp_path):
    sim = mb.Simulation(small_scene())
    summary = sim.run(frames=3, fps=24, out=tmp_path, progress=False)
    assert (summary.first_frame, summary.last_frame) == (1, 3)
    assert sim.time == 3 / 24
    arrays, origin, spacing = read_vti(tmp_path / "frame_0003.vti")
    fields = sim.fields()
    assert origin == (0.0, 0.0, 0.0) and spacing == pytest.approx(0.5 / 12)
    np.testing.assert_array_equal(arrays["density"], fields["density"])
    np.testing.assert_array_equal(arrays["temperature"], fields["temperature"])
    assert arrays["velocity"].shape == (12, 24, 12, 3)
    np.testing.assert_array_equal(arrays["solid"].astype(bool), fields["solid"])
    mesh = trimesh.load(tmp_path / "obstacles.ply")
    assert not (tmp_path / "frame_0003_obstacles.ply").exists()
    assert mesh.is_watertight and mesh.volume == pytest.approx(4 / 3 * np.pi * 0.09**3, rel=0.02)
    assert read_pvd(tmp_path / "fields.pvd") == [
        (1 / 24, "frame_0001.vti"),
        (2 / 24, "frame_0002.vti"),
        (3 / 24, "frame_0003.vti"),
    ]
    recorded = json.loads((tmp_path / "scene.json").read_text())
    assert recorded["meltburn_version"] == mb.__version__ and recorded["fps"] == 24
    assert checkpoint.complete(tmp_path) == [2, 3]
    assert not [p for p in tmp_path.rglob(".*")], "temporary files were left behind"


def test_an_existing_run_is_refused_unless_resumed_or_overwritten(tmp_path):
    mb.Simulation(small_scene()).run(frames=1, out=tmp_path, progress=False)
    with pytest.raises(mb.SceneError, match="already holds frames of another run"):
        mb.Simulation(small_scene()).run(frames=2, out=tmp_path, progress=False)
    before = (tmp_path / "frame_0001.vti").read_bytes()
    mb.Simulation(small_scene()).run(frames=2, out=tmp_path, overwrite=True, progress=False)
    assert (tmp_path / "frame_0001.vti").read_bytes() == before
    assert (tmp_path / "frame_0002.vti").is_file()


def test_an_unwritable_output_folder_is_refused(tmp_path):
    if os.geteuid() == 0:
        # Root may write anywhere but in sysfs, which refuses new folders.
        if not Path("/sys/kernel").is_dir():
            pytest.skip("no sysfs to stand in for an unwritable folder as root")
        target = Path("/sys/kernel/meltburn-run")
    else:
        locked = tmp_path / "locked"
        locked.mkdir()
        locked.chmod(0o500)
        target = locked / "run"
    try:
        with pytest.raises(mb.SceneError, match="cannot write to output folder"):
            mb.Simulation(small_scene()).run(frames=1, out=target, progress=False)
    finally:
        if os.geteuid() != 0:
            target.parent.chmod(0o700)


def test_an_output_path_that_is_a_file_is_refused(tmp_path):
    target = tmp_path / "taken"
    target.write_text("not a folder")
    with pytest.raises(mb.SceneError, match="is not a folder"):
        mb.Simulation(small_scene()).run(frames=1, out=target, progress=False)


def test_resume_after_a_real_kill_gives_the_frames_of_an_uninterrupted_run(tmp_path):
    whole, killed = tmp_path / "whole", tmp_path / "killed"
    done = meltburn_command("run", str(SCENE_FILE), "--frames", "8", "--out", str(whole), "--quiet")
    assert done.returncode == 0, done.stderr
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "meltburn",
            "run",
            str(SCENE_FILE),
            "--frames",
            "8",
            "--out",
            str(killed),
            "--quiet",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 120
    while not checkpoint.folder(killed, 3).is_dir():
        assert process.poll() is None, "the run ended before it could be killed"
        assert time.monotonic() < deadline
        time.sleep(0.005)
    process.send_signal(signal.SIGKILL)
    process.wait()
    assert not (killed / "frame_0008.vti").exists(), "the kill came too late to test anything"
    resumed = meltburn_command(
        "run", str(SCENE_FILE), "--frames", "8", "--out", str(killed), "--resume", "--quiet"
    )
    assert resumed.returncode == 0, resumed.stderr
    assert "resuming" in resumed.stderr
    expected, got = frames_of(whole), frames_of(killed)
    assert list(got) == list(expected) and len(got) == 8
    for name, arrays in expected.items():
        for field, values in arrays.items():
            np.testing.assert_array_equal(got[name][field], values, err_msg=f"{name}: {field}")
    assert not [p for p in killed.rglob(".*")], "temporary files were left behind"


@pytest.mark.parametrize(("stop", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_ctrl_c_or_sigterm_stops_between_steps_and_the_run_resumes(tmp_path, stop, status):
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "meltburn",
            "run",
            str(SCENE_FILE),
            "--frames",
            "400",
            "--out",
            str(tmp_path),
            "--quiet",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        # A job started in the background of a shell inherits SIGINT ignored;
        # the run gets the handling of a terminal's Ctrl-C whatever started it.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.monotonic() + 120
    while not checkpoint.folder(tmp_path, 2).is_dir():
        assert process.poll() is None and time.monotonic() < deadline
        time.sleep(0.005)
    process.send_signal(stop)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == status, stderr
    assert "interrupted after frame" in stderr and "--resume" in stderr
    last = checkpoint.complete(tmp_path)[-1]
    frame, state = checkpoint.load(checkpoint.folder(tmp_path, last), *_identity(tmp_path))
    assert frame == last and state["time"] == pytest.approx(last / 24)
    assert not [p for p in tmp_path.rglob(".*")]


def _identity(root: Path) -> tuple[str, float]:
    recorded = json.loads((root / "scene.json").read_text())
    return recorded["fingerprint"], recorded["fps"]


def test_a_corrupt_checkpoint_is_refused_with_a_clear_error(tmp_path):
    mb.Simulation(small_scene()).run(frames=2, out=tmp_path, progress=False)
    state = checkpoint.folder(tmp_path, 2) / "state.npz"
    data = bytearray(state.read_bytes())
    data[len(data) // 2] ^= 0xFF
    state.write_bytes(bytes(data))
    with pytest.raises(
        mb.SceneError, match=r"checkpoint .*frame_0002 cannot be used: .*(corrupt|unreadable)"
    ):
        mb.Simulation(small_scene()).run(frames=4, out=tmp_path, resume=True, progress=False)
    # Nothing already written was lost.
    assert (tmp_path / "frame_0002.vti").is_file()
    (checkpoint.folder(tmp_path, 2) / "manifest.json").write_text("{not json")
    with pytest.raises(mb.SceneError, match=r"manifest\.json is unreadable"):
        mb.Simulation(small_scene()).run(frames=4, out=tmp_path, resume=True, progress=False)


def test_a_foreign_checkpoint_is_refused(tmp_path):
    mb.Simulation(small_scene()).run(frames=2, out=tmp_path, progress=False)
    other = small_scene(gas=mb.Gas(vorticity=0.7))
    with pytest.raises(mb.SceneError, match="written by a different scene"):
        mb.Simulation(other).run(frames=4, out=tmp_path, resume=True, progress=False)
    # A checkpoint folder copied in from another scene's run is refused on its own too.
    elsewhere = tmp_path / "elsewhere"
    mb.Simulation(other).run(frames=1, out=elsewhere, progress=False)
    shutil.copytree(checkpoint.folder(elsewhere, 1), checkpoint.folder(tmp_path, 3))
    with pytest.raises(
        mb.SceneError, match="frame_0003 cannot be used: it was written by a different scene"
    ):
        mb.Simulation(small_scene()).run(frames=4, out=tmp_path, resume=True, progress=False)


def test_cli_reports_errors_with_exit_status_2(tmp_path):
    bad = tmp_path / "bad_scene.py"
    bad.write_text(
        "import meltburn as mb\nscene = mb.Scene((0, 0, 0), (1, 1, 1), resolution=(4, 4, -4))\n"
    )
    result = meltburn_command("run", str(bad), "--frames", "2", "--out", str(tmp_path / "o"))
    assert result.returncode == 2
    assert f"meltburn: error: {bad}:2: resolution[2] must be a positive integer, got -4" in (
        result.stderr
    )
    # The user's own mistakes in a scene file: its file and line, no traceback.
    for name, text, expected in [
        ("syntax.py", "import meltburn as mb\nscene = mb.Scene((0, 0, 0)\n", ":2: syntax error"),
        ("raises.py", "x = 1\nscene = 1 / 0\n", ":2: ZeroDivisionError: division by zero"),
        ("imports.py", "import no_such_module_here\n", ":1: ModuleNotFoundError: No module"),
    ]:
        path = tmp_path / name
        path.write_text(text)
        result = meltburn_command("run", str(path), "--frames", "1", "--out", str(tmp_path / "o"))
        assert result.returncode == 2, result.stderr
        assert f"{path}{expected}" in result.stderr and "Traceback" not in result.stderr
    result = meltburn_command("run", str(tmp_path), "--frames", "1", "--out", str(tmp_path / "o"))
    assert result.returncode == 2 and "is a folder; give the scene's .py file" in result.stderr
    empty = tmp_path / "empty.py"
    empty.write_text("x = 1\n")
    result = meltburn_command("run", str(empty), "--frames", "2", "--out", str(tmp_path / "o"))
    assert result.returncode == 2 and "must define `scene`" in result.stderr
    result = meltburn_command("preview", str(tmp_path / "nothing-here"))
    assert result.returncode == 2 and "is not a folder of meltburn frames" in result.stderr


def test_preview_renders_png_frames_and_an_mp4(tmp_path):
    mb.Simulation(small_scene()).run(frames=4, out=tmp_path, progress=False)
    result = meltburn_command("preview", str(tmp_path), "--width", "256")
    assert result.returncode == 0, result.stderr
    import imageio.v2 as imageio
    from PIL import Image

    image = np.asarray(Image.open(tmp_path / "preview.png"))
    assert image.shape[1] == 256 and image.shape[2] == 3
    assert len(list((tmp_path / "preview").glob("frame_*.png"))) == 4
    with imageio.get_reader(tmp_path / "preview.mp4", format="FFMPEG") as movie:
        frames = [frame for frame in movie]
    assert len(frames) == 4 and frames[0].shape == image.shape
    # Smoke is lighter than the background: the rendered plume shows.
    assert image.max() > image[0, 0].max() + 60


def test_a_preview_looks_from_the_scene_s_camera(tmp_path):
    framed, chosen = tmp_path / "framed", tmp_path / "chosen"
    mb.Simulation(small_scene()).run(frames=1, out=framed, progress=False)
    scene = small_scene()
    # From straight ahead and low, half as high as wide.
    scene.set_camera(eye=(0.25, 0.1, 2.0), target=(0.25, 0.3, 0.25), vertical_fov=30, aspect=0.5)
    mb.Simulation(scene).run(frames=1, out=chosen, progress=False)
    recorded = json.loads((chosen / "scene.json").read_text())["camera"]
    assert recorded["eye"] == [0.25, 0.1, 2.0] and recorded["aspect"] == 0.5
    from meltburn.preview import render_frame

    default = render_frame(framed, 1, width=256)
    looked = render_frame(chosen, 1, width=256)
    assert looked.shape == (128, 256, 3) and default.shape != looked.shape
    # From another eye, the same frame looks different.
    elsewhere = tmp_path / "elsewhere"
    scene.set_camera(eye=(1.5, 0.6, 1.5), target=(0.25, 0.3, 0.25), vertical_fov=30, aspect=0.5)
    mb.Simulation(scene).run(frames=1, out=elsewhere, progress=False)
    moved = np.abs(render_frame(elsewhere, 1, width=256).astype(int) - looked).max(axis=2)
    assert (moved > 20).mean() > 0.01
    # The camera changes no physics: both runs wrote the same volume.
    a, _, _ = read_vti(framed / "frame_0001.vti")
    b, _, _ = read_vti(chosen / "frame_0001.vti")
    np.testing.assert_array_equal(a["density"], b["density"])


@pytest.mark.parametrize(
    ("camera", "named"),
    [
        ({"eye": (0, 1, 0), "target": (0, 1, 0)}, "must differ"),
        ({"eye": (0, 2, 0), "target": (0, 0, 0)}, "straight up or down"),
        ({"eye": (0, 1, 2), "target": (0, 0, 0), "vertical_fov": 200}, "vertical_fov"),
        ({"eye": (0, 1, 2), "target": (0, 0, 0), "aspect": 0}, "aspect"),
        ({"eye": (0, float("nan"), 2), "target": (0, 0, 0)}, "camera eye"),
    ],
)
def test_an_impossible_camera_is_refused(camera, named):
    with pytest.raises(ValueError, match=named):
        small_scene().set_camera(**camera)


def test_the_command_tells_its_version():
    result = meltburn_command("--version")
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == f"meltburn {mb.__version__}"


@pytest.mark.parametrize(
    ("option", "value", "named"),
    [
        ("--fps", "0", "fps"),
        ("--fps", "nan", "fps"),
        ("--width", "-64", "width"),
        ("--exposure", "nan", "exposure"),
        ("--exposure", "12", "exposure"),
    ],
)
def test_a_preview_with_an_impossible_size_or_rate_is_refused(tmp_path, option, value, named):
    result = meltburn_command("preview", str(tmp_path), option, value)
    assert result.returncode == 2
    assert named in result.stderr and value in result.stderr
    assert "Traceback" not in result.stderr
