"""Wedges (``meltburn wedge``): variants of a scene as ordinary runs, here
and on a Ray cluster; resumed, failed and refused as a user expects."""

from __future__ import annotations

import csv
import filecmp
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import meltburn as mb
from meltburn.cli import load_scene, main
from meltburn.errors import SceneError
from meltburn.wedge import run_wedge
from meltburn.wedge.folder import STATUS_FILE, frames_done
from meltburn.wedge.plan import combinations, parse_vary, variant_name
from meltburn.wedge.summary import HEADLINES, headlines

# A sheet that catches fire and burns through within a few frames, on a
# coarse grid: its wedges are quick and every headline but melting moves.
SHEET_SCENE = """
import meltburn as mb

params = mb.params(heating=6.0, burn_time=0.1, flame_speed=0.5, cells=8)
scene = mb.Scene(
    lower=(0, 0, 0),
    upper=(1, 1, 1),
    resolution=(params.cells,) * 3,
    fire=mb.Fire(flame_speed=params.flame_speed),
)
sheet = mb.shapes.sheet((0.5, 0.5, 0.5), (0.5, 0.5), 0.1, normal="z")
paper = scene.add_shell(
    sheet,
    pinned=mb.shapes.box((0, 0.7, 0.4), (1, 0.8, 0.6)),
    burn=mb.Burn(
        ignition_temperature=500.0,
        heating=params.heating,
        burn_time=params.burn_time,
        fuel_yield=0.05,
    ),
    spacing=0.1,
    levels=1,
    name="paper",
)
scene.add_ignition(mb.shapes.box((0.4, 0.2, 0.4), (0.6, 0.35, 0.6)), shell=paper)
"""

# Smoke from a ball: the source sits outside the domain for x > 1, which the
# scene file accepts and the simulation refuses when the run starts.
SMOKE_SCENE = """
import meltburn as mb

params = mb.params(x=0.5, cells=12, temperature=500.0)
scene = mb.Scene(lower=(0, 0, 0), upper=(1, 1, 1), resolution=(params.cells,) * 3)
scene.add_smoke_source(
    mb.shapes.sphere((params.x, 0.2, 0.5), 0.15), density=1.0, temperature=params.temperature
)
"""

SIX = ["--vary", "heating=2.0,6.0,12.0", "--vary", "burn_time=0.05,0.1"]
FRAMES = 4
QUIET = ("--quiet", "--no-vdb")


def _scene(folder: Path, text: str, name: str) -> Path:
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


def _files(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*") if p.is_file())


def _same_tree(a: Path, b: Path) -> None:
    """Every file of run folder ``a`` is in ``b`` with the same bytes."""
    assert _files(a) == _files(b)
    for name in _files(a):
        assert filecmp.cmp(a / name, b / name, shallow=False), name


def _summary(root: Path) -> list[dict[str, str]]:
    with (root / "summary.csv").open(encoding="utf-8") as stream:
        return list(csv.DictReader(stream))


@pytest.fixture(scope="module")
def sheet(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _scene(tmp_path_factory.mktemp("scenes"), SHEET_SCENE, "sheet.py")


@pytest.fixture(scope="module")
def whole(sheet: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The six-variant wedge, run here uninterrupted."""
    out = tmp_path_factory.mktemp("wedge") / "whole"
    code = main(["wedge", str(sheet), *SIX, "--frames", str(FRAMES), "--out", str(out), *QUIET])
    assert code == 0
    return out


def test_ranges_values_and_names():
    assert parse_vary(["seed=0:4", "speed=0.3,0.5"]) == [
        ("seed", ["0", "1", "2", "3"]),
        ("speed", ["0.3", "0.5"]),
    ]
    assert parse_vary(["n=10:0:-5"]) == [("n", ["10", "5"])]
    varied = parse_vary(["a=1,2,3", "b=x,y,z"])
    assert len(combinations(varied, zipped=False)) == 9
    assert combinations(varied, zipped=True) == [
        {"a": "1", "b": "x"},
        {"a": "2", "b": "y"},
        {"a": "3", "b": "z"},
    ]
    assert variant_name(7, {"speed": "0.5", "path": "a/b c"}) == "007_speed-0.5_path-a_b_c"
    # Only whole-number ranges are ranges; other text with a colon is a value.
    assert parse_vary(["path=C:/x", "t=-2:1"]) == [("path", ["C:/x"]), ("t", ["-2", "-1", "0"])]


def test_variants_share_the_cores_without_oversubscribing():
    from meltburn.wedge.local import cores, slots
    from meltburn.wedge.plan import Variant

    many = [Variant(f"{k:03d}", {}, {}, 100 << 20, "") for k in range(64)]
    for jobs, threads in ((None, None), (None, 2), (None, 64), (1, None)):
        share = slots(many, jobs, threads)
        assert share.jobs * share.threads <= max(cores(), share.threads), (jobs, threads)
    # A variant too large for two to fit runs alone.
    huge = [Variant(f"{k:03d}", {}, {}, 10**15, "") for k in range(4)]
    assert slots(huge, None, None).jobs == 1


@pytest.mark.parametrize(
    ("vary", "message"),
    [
        (["seed=3:3"], "empty"),
        (["seed=0:4:0"], "step"),
        (["speed=0.1:0.5"], "whole numbers"),
        (["speed="], "no values"),
        (["speed=1,,2"], "empty"),
        (["speed=1,1"], "twice"),
        (["speed"], "name=values"),
        (["a=1", "a=2"], "twice"),
        ([], "at least one"),
    ],
)
def test_bad_ranges_are_refused(vary, message):
    with pytest.raises(SceneError, match=message):
        parse_vary(vary)


def test_zip_needs_equal_lengths():
    with pytest.raises(SceneError, match="a has 2, b has 3"):
        combinations(parse_vary(["a=1,2", "b=1,2,3"]), zipped=True)


def test_wedge_matches_six_single_runs(whole, sheet, tmp_path):
    """Each variant's folder is, file for file and byte for byte, what
    ``meltburn run --set`` makes alone, and the summary's headline numbers
    are those of the single runs."""
    rows = _summary(whole)
    assert len(rows) == 6
    assert [(r["heating"], r["burn_time"]) for r in rows] == [
        (h, b) for h in ("2.0", "6.0", "12.0") for b in ("0.05", "0.1")
    ]
    for row in rows:
        single = tmp_path / row["variant"]
        given = ["--set", f"heating={row['heating']}", "--set", f"burn_time={row['burn_time']}"]
        code = main(
            ["run", str(sheet), "--frames", str(FRAMES), "--out", str(single), *QUIET, *given]
        )
        assert code == 0
        _same_tree(single, whole / row["variant"])
        assert row["status"] == "done"
        assert row["frames"] == str(FRAMES)
        assert row["error"] == ""
        for name, value in headlines(single).items():
            assert row[name] == ("" if value is None else repr(value)), name
    # The headlines follow the physics: a sheet that heats faster burns more.
    burnt = [float(r["area_burnt"]) for r in rows if r["burn_time"] == "0.05"]
    assert burnt == sorted(burnt) and burnt[0] < burnt[-1]
    assert all(float(r["max_speed"]) > 0 for r in rows)
    assert all(r["volume_melted"] == "" for r in rows)
    recorded = json.loads((whole / "000_heating-2.0_burn_time-0.05" / "scene.json").read_text())
    assert recorded["parameters"]["heating"] == 2.0


def _start_wedge(arguments: list[str]) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "meltburn", "wedge", *arguments],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
    )


def _wait_for(condition, seconds: float = 120.0) -> None:
    deadline = time.monotonic() + seconds
    while not condition():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.05)


def _variant_runs(folder: Path) -> list[tuple[int, int]]:
    """(pid, parent pid) of the ``meltburn run`` processes writing into ``folder``."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            command = (entry / "cmdline").read_bytes().split(b"\0")
            status = (entry / "status").read_text()
        except OSError:
            continue
        if b"run" in command and str(folder).encode() in b" ".join(command):
            parent = next(line for line in status.splitlines() if line.startswith("PPid:"))
            found.append((int(entry.name), int(parent.split()[1])))
    return found


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_killed_wedge_resumes_to_the_same_outputs(whole, sheet, tmp_path):
    """SIGTERM stops the running variants between steps; SIGKILL of the wedge
    takes its variants with it; each time ``--resume`` continues, and the
    outputs are those of the wedge that was never stopped."""
    out = tmp_path / "stopped"
    arguments = [str(sheet), *SIX, "--frames", str(FRAMES), "--out", str(out)]
    arguments += ["--quiet", "--no-vdb", "--jobs", "1"]
    first = out / "000_heating-2.0_burn_time-0.05"
    wedge = _start_wedge(arguments)
    _wait_for(lambda: frames_done(first) >= 1)
    wedge.send_signal(signal.SIGTERM)
    output = wedge.communicate(timeout=120)[0].decode()
    assert wedge.returncode == 143, output
    written = (first / "frame_0001.vti").stat().st_mtime_ns
    status = json.loads((out / STATUS_FILE).read_text())
    assert "interrupted" in {s["status"] for s in status.values()}
    assert frames_done(out / "005_heating-12.0_burn_time-0.1") == 0

    wedge = _start_wedge([*arguments, "--resume"])
    third = out / "002_heating-6.0_burn_time-0.05"
    _wait_for(lambda: frames_done(third) >= 1)
    runs = _variant_runs(out)
    wedge.kill()
    wedge.wait()
    # A variant does not outlive its wedge.
    for pid, _ in runs:
        _wait_for(lambda pid=pid: not Path(f"/proc/{pid}").exists() or _zombie(pid), 30)

    code = main(["wedge", *arguments, "--resume"])
    assert code == 0
    for row in _summary(whole):
        _same_tree(whole / row["variant"], out / row["variant"])
    assert [r["status"] for r in _summary(out)] == ["done"] * 6
    # Each continued where it stopped: frame 1 was not written again.
    assert (first / "frame_0001.vti").stat().st_mtime_ns == written
    log = (out / "logs" / f"{first.name}.log").read_text()
    assert "resuming" in log, log


def _zombie(pid: int) -> bool:
    try:
        return "State:\tZ" in Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return True


def test_a_failing_variant_does_not_stop_the_others(tmp_path, capsys, caplog):
    scene = _scene(tmp_path, SMOKE_SCENE, "smoke.py")
    out = tmp_path / "out"
    common = ["wedge", str(scene), "--vary", "x=0.5,5.0,0.3", "--frames", "2", "--out", str(out)]
    code = main([*common, *QUIET])
    assert code == 1
    rows = {r["x"]: r for r in _summary(out)}
    assert rows["0.5"]["status"] == rows["0.3"]["status"] == "done"
    assert rows["5.0"]["status"] == "failed"
    assert "outside the domain" in rows["5.0"]["error"]
    assert rows["5.0"]["frames"] == "0"
    assert "failed" in capsys.readouterr().out
    assert "001_x-5.0 (x=5.0): failed: smoke_sources[0].shape (sphere): lies wholly outside" in (
        caplog.text
    )
    # Resumed, the failed variant is tried again (and fails again), the
    # finished ones are left as they are.
    before = (out / "000_x-0.5" / "frame_0002.vti").stat().st_mtime_ns
    code = main([*common, *QUIET, "--resume"])
    assert code == 1
    assert (out / "000_x-0.5" / "frame_0002.vti").stat().st_mtime_ns == before


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--vary", "seed=0:4"], "no parameter 'seed'; its parameters: x, cells, temperature"),
        (["--vary", "cells=8,twelve"], "cells is an int"),
        (["--vary", "x=0.2:0.5"], "whole numbers"),
        (["--vary", "x=0.2,0.4", "--set", "x=0.3"], "both --set and --vary"),
        (["--vary", "x=0.2,0.4", "--vary", "cells=8,9,10", "--zip"], "one length"),
        (["--vary", "x=0.2,0.4", "--ray", "127.0.0.1:9"], "cannot reach a Ray cluster"),
        (["--vary", "x=0.2,0.4", "--ray", "nowhere"], "HOST:PORT"),
    ],
)
def test_bad_wedges_are_refused_and_write_nothing(tmp_path, capsys, extra, message):
    scene = _scene(tmp_path, SMOKE_SCENE, "smoke.py")
    out = tmp_path / "out"
    code = main(["wedge", str(scene), *extra, "--frames", "2", "--out", str(out), "--quiet"])
    assert code == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_a_folder_of_another_wedge_or_a_run_is_refused(tmp_path, capsys):
    scene = _scene(tmp_path, SMOKE_SCENE, "smoke.py")
    out = tmp_path / "out"
    common = [str(scene), "--frames", "1", "--out", str(out), "--quiet", "--no-vdb"]
    assert main(["wedge", *common, "--vary", "cells=6,8"]) == 0
    before = _files(out)
    for extra, message in (
        (["--vary", "cells=6,10"], "already holds another wedge"),
        (["--vary", "cells=6,10", "--resume"], "holds another wedge"),
        (["--vary", "cells=6,8"], "already holds this wedge"),
    ):
        capsys.readouterr()
        assert main(["wedge", *common, *extra]) == 2
        assert message in capsys.readouterr().err
        assert _files(out) == before
    # Replaced on request: the old variants go.
    assert main(["wedge", *common, "--vary", "cells=6,10", "--overwrite"]) == 0
    assert sorted(p.name for p in out.iterdir() if p.name[0].isdigit()) == [
        "000_cells-6",
        "001_cells-10",
    ]
    run = tmp_path / "run"
    assert main(["run", str(scene), "--frames", "1", "--out", str(run), "--quiet"]) == 0
    capsys.readouterr()
    assert main(["wedge", str(scene), "--frames", "1", "--out", str(run), "--vary", "x=0.3"]) == 2
    assert "holds a run, not a wedge" in capsys.readouterr().err


def test_refusals_leave_an_earlier_wedge_as_it_was(tmp_path, capsys):
    """A bad --overwrite, a wedge already running in the folder and a scene
    changed under a finished wedge are refused, touching nothing."""
    from meltburn.wedge.folder import lock

    scene = _scene(tmp_path, SMOKE_SCENE, "smoke.py")
    out = tmp_path / "out"
    common = [str(scene), "--frames", "1", "--out", str(out), *QUIET]
    assert main(["wedge", *common, "--vary", "cells=6,8"]) == 0
    before = {name: (out / name).read_bytes() for name in _files(out)}
    for extra, message in (
        (["--vary", "seed=1,2", "--overwrite"], "no parameter 'seed'"),
        (["--vary", "cells=6,8", "--overwrite", "--ray", "127.0.0.1:9"], "cannot reach"),
        (["--vary", "cells=6,8", "--resume", "--jobs", "0"], "jobs must be a positive"),
    ):
        capsys.readouterr()
        assert main(["wedge", *common, *extra]) == 2
        assert message in capsys.readouterr().err
        assert {name: (out / name).read_bytes() for name in _files(out)} == before
    with lock(out.resolve()):
        assert main(["wedge", *common, "--vary", "cells=6,8", "--resume"]) == 2
        assert "another wedge is running" in capsys.readouterr().err
    scene.write_text(SMOKE_SCENE.replace("0.15", "0.2"))
    assert main(["wedge", *common, "--vary", "cells=6,8", "--resume"]) == 2
    assert "was run from a different scene" in capsys.readouterr().err
    assert {name: (out / name).read_bytes() for name in _files(out)} == before


def test_ray_missing_says_how_to_install(tmp_path, monkeypatch):
    scene = _scene(tmp_path, SMOKE_SCENE, "smoke.py")
    monkeypatch.setitem(sys.modules, "ray", None)
    with pytest.raises(SceneError, match=r"pip install 'meltburn\[ray\]'"):
        run_wedge(scene, ["x=0.2,0.4"], frames=1, out=tmp_path / "out", ray_address="auto")
    assert not (tmp_path / "out").exists()


def test_contact_sheet_labels_every_variant(tmp_path, capsys):
    scene = _scene(tmp_path, SMOKE_SCENE, "smoke.py")
    out = tmp_path / "out"
    ranges = ["--vary", "temperature=400,700", "--vary", "x=0.5,5.0"]
    code = main(["wedge", str(scene), *ranges, "--frames", "2", "--out", str(out), *QUIET])
    assert code == 1  # the x=5.0 variants fail
    assert main(["preview", str(out), "--width", "160"]) == 0
    sheet = np.asarray(Image.open(out / "contact_sheet.png"))
    # Four 160-pixel stills in a row; the failed variants' tiles hold no
    # still (only the background and their text).
    assert sheet.shape[1] == 4 * (160 + 8) + 8
    assert sheet.shape[0] > 160
    left, right = sheet[8 : 8 + 100, 8 : 8 + 160], sheet[8 : 8 + 100, 176 : 176 + 160]
    assert left.std() > 5 and right.std() < left.std()


def test_memory_estimate_errs_high(tmp_path):
    """The estimate a wedge schedules by is above what a run takes, and not
    wildly so (peak resident memory of the run's own process)."""
    from meltburn.footprint import estimate_memory

    scene = _scene(tmp_path, SMOKE_SCENE, "smoke.py")
    probe = (
        "import sys\n"
        "from pathlib import Path\n"
        "from meltburn.cli import main\n"
        "main(sys.argv[1:])\n"
        "# VmHWM: this process's peak (ru_maxrss keeps the parent's across exec)\n"
        "status = Path('/proc/self/status').read_text().split('VmHWM:')[1]\n"
        "print(int(status.split()[0]) * 1024)\n"
    )
    for cells in (12, 40):
        out = tmp_path / f"run{cells}"
        run = ["run", str(scene), "--frames", "1", "--out", str(out), "--set", f"cells={cells}"]
        done = subprocess.run(
            [sys.executable, "-c", probe, *run, *QUIET],
            capture_output=True,
            text=True,
            check=True,
        )
        measured = int(done.stdout.split()[-1])
        estimate = estimate_memory(load_scene(scene, {"cells": str(cells)}))
        assert measured < estimate < 2.5 * measured, (cells, measured, estimate)


def test_frame_stats_record_the_fastest_motion(tmp_path):
    scene = load_scene(_scene(tmp_path, SMOKE_SCENE, "smoke.py"))
    sim = mb.Simulation(scene)
    sim.run(frames=2, out=tmp_path / "run", progress=False, vdb=False)
    rows = sim.frame_stats()
    assert [r["frame"] for r in rows] == [1.0, 2.0]
    assert rows[-1]["steps"] == sim.steps
    fields = sim.fields()
    # The last row is the velocity now: the largest cell-centred speed.
    u = [fields[f"velocity_{a}"] for a in "xyz"]
    centred = [
        0.5 * (np.take(c, range(c.shape[k] - 1), k) + np.take(c, range(1, c.shape[k]), k))
        for k, c in enumerate(u)
    ]
    speed = np.sqrt(sum(c.astype(np.float64) ** 2 for c in centred)).max()
    assert rows[-1]["max_fluid_speed"] == pytest.approx(speed, rel=1e-12)
    assert headlines(tmp_path / "run")["max_speed"] == max(r["max_fluid_speed"] for r in rows)
    assert set(HEADLINES) == set(headlines(tmp_path / "run"))


# --- Ray: a real local cluster of a head and a second node, loopback only.


@pytest.fixture(scope="module")
def ray_cluster(tmp_path_factory: pytest.TempPathFactory):
    """A head node and a second node on this machine, one core each, its own
    session folder and token; torn down at the end."""
    pytest.importorskip("ray")
    import secrets
    import shutil
    import socket

    ray_command = shutil.which("ray", path=str(Path(sys.executable).parent))
    if ray_command is None:
        pytest.skip("the ray command is not installed beside this Python")
    # Ray's socket paths must be short: its session folder goes in /tmp.
    temp = Path(f"/tmp/mbray{os.getpid()}")
    token = tmp_path_factory.mktemp("ray") / "token"
    token.write_text(secrets.token_hex(32))
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    saved = {k: os.environ.get(k) for k in ("RAY_AUTH_TOKEN_PATH", "RAY_USAGE_STATS_ENABLED")}
    os.environ["RAY_AUTH_TOKEN_PATH"] = str(token)
    os.environ["RAY_USAGE_STATS_ENABLED"] = "0"
    common = ["--num-cpus=1", "--node-ip-address=127.0.0.1", "--object-store-memory=100000000"]
    address = f"127.0.0.1:{port}"
    groups: list[int] = []
    try:
        head = ["--head", f"--port={port}", f"--temp-dir={temp}", "--include-dashboard=false"]
        for arguments in (head, [f"--address={address}"]):
            # Each node in a process group of its own, to be torn down whole.
            node = subprocess.Popen(
                [ray_command, "start", *arguments, *common],
                stdout=subprocess.PIPE,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
            groups.append(node.pid)
            output = node.communicate(timeout=120)[0].decode()
            assert node.returncode == 0, output
        yield address
    finally:
        for sig in (signal.SIGTERM, signal.SIGKILL):
            for group in groups:
                try:
                    os.killpg(group, sig)
                except ProcessLookupError:
                    pass
            time.sleep(1.0)
        shutil.rmtree(temp, ignore_errors=True)
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


@pytest.mark.ray_cluster
def test_ray_wedge_gives_the_same_outputs(ray_cluster, whole, sheet, tmp_path):
    out = tmp_path / "on_ray"
    on_ray = ["--ray", ray_cluster]
    frames = ["--frames", str(FRAMES)]
    code = main(["wedge", str(sheet), *SIX, *frames, "--out", str(out), *QUIET, *on_ray])
    assert code == 0
    for row in _summary(whole):
        _same_tree(whole / row["variant"], out / row["variant"])
    assert [r["status"] for r in _summary(out)] == ["done"] * 6


@pytest.mark.ray_cluster
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_ray_recovers_a_variant_whose_worker_is_killed(ray_cluster, tmp_path):
    """The Ray worker running a variant is killed mid-way: Ray runs the task
    again, the run continues from its last checkpoint, and the frames are
    those of a run never interrupted."""
    scene = _scene(tmp_path, SMOKE_SCENE, "smoke.py")
    out = tmp_path / "on_ray"
    frames = ["--frames", "24", "--set", "cells=28"]
    on_ray = ["--ray", ray_cluster, *QUIET]
    vary = ["--vary", "temperature=500,700"]
    wedge = _start_wedge([str(scene), *vary, *frames, "--out", str(out), *on_ray])
    first = out / "000_temperature-500"
    _wait_for(lambda: frames_done(first) >= 4 and _variant_runs(first))
    ((_, worker),) = _variant_runs(first)
    killed_after = frames_done(first)
    os.kill(worker, signal.SIGKILL)
    output = wedge.communicate(timeout=300)[0].decode()
    assert wedge.returncode == 0, output
    assert killed_after < 24, "the variant ended before its worker was killed"
    log = (out / "logs" / "000_temperature-500.log").read_text()
    assert "resuming" in log, log
    single = tmp_path / "single"
    given = ["--set", "temperature=500"]
    code = main(["run", str(scene), *frames, *given, "--out", str(single), *QUIET])
    assert code == 0
    _same_tree(single, first)
    assert [r["status"] for r in _summary(out)] == ["done"] * 2
