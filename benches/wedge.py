"""What a wedge's scheduling rests on, measured.

    python benches/wedge.py memory    # each run's peak memory against its estimate
    python benches/wedge.py sharing   # variants side by side or one after another

``memory`` runs scenes of every fluid and solid for two frames, each in a
process of its own, and prints its peak resident memory beside
``meltburn.footprint.estimate_memory``. ``sharing`` runs one wedge of four
variants of the falling sheet twice: one variant at a time on every core,
and one variant per core.
"""

from __future__ import annotations

import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from meltburn.cli import load_scene
from meltburn.footprint import estimate_memory

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "examples" / "paper"

GRID = """
import meltburn as mb
p = mb.params(n=16, kind="smoke")
scene = mb.Scene(lower=(0, 0, 0), upper=(1, 1, 1), resolution=(p.n, p.n, p.n))
if p.kind == "smoke":
    scene.add_smoke_source(mb.shapes.sphere((0.5, 0.2, 0.5), 0.1), density=1.0, temperature=600.0)
elif p.kind == "fire":
    scene.add_fuel_source(mb.shapes.sphere((0.5, 0.2, 0.5), 0.1), rate=1.0)
else:
    scene.add_liquid(mb.shapes.box((0, 0, 0), (0.5, 0.5, 1)))
"""

BALL = """
import meltburn as mb
p = mb.params(spacing=0.05)
scene = mb.Scene(lower=(0, 0, 0), upper=(1, 1, 1), resolution=(8, 8, 8))
scene.add_deformable(
    mb.shapes.sphere((0.5, 0.5, 0.5), 0.3),
    material=mb.Elastic(youngs_modulus=1e5, density=500),
    spacing=p.spacing,
)
"""

QUIET = ("--quiet", "--no-vdb")
WEDGE = (sys.executable, "-m", "meltburn", "wedge")
PROBE = (
    "import sys\n"
    "from pathlib import Path\n"
    "from meltburn.cli import main\n"
    "main(sys.argv[1:])\n"
    "# VmHWM: this process's peak (ru_maxrss keeps the parent's across exec)\n"
    "status = Path('/proc/self/status').read_text().split('VmHWM:')[1]\n"
    "print(int(status.split()[0]) * 1024)\n"
)


def peak_memory(scene: Path, sets: list[str], out: Path) -> int:
    """Peak resident memory, bytes, of two frames of ``scene`` in a process of its own."""
    given = [w for s in sets for w in ("--set", s)]
    done = subprocess.run(
        [
            sys.executable,
            "-c",
            PROBE,
            "run",
            str(scene),
            "--frames",
            "2",
            *QUIET,
            *given,
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    return int(done.stdout.split()[-1])


def memory() -> None:
    with tempfile.TemporaryDirectory() as folder:
        work = Path(folder)
        (work / "grid.py").write_text(GRID)
        (work / "ball.py").write_text(BALL)
        cases = [
            ("gas 32^3", work / "grid.py", ["n=32", "kind=smoke"]),
            ("gas 64^3", work / "grid.py", ["n=64", "kind=smoke"]),
            ("gas 96^3", work / "grid.py", ["n=96", "kind=smoke"]),
            ("fire 64^3", work / "grid.py", ["n=64", "kind=fire"]),
            ("liquid 64^3", work / "grid.py", ["n=64", "kind=liquid"]),
            ("elastic ball, 0.04 m", work / "ball.py", ["spacing=0.04"]),
            ("elastic ball, 0.03 m", work / "ball.py", ["spacing=0.03"]),
            (
                "falling sheet (Fig. 1), 24 cells",
                PAPER / "figure01_falling_sheet.py",
                ["scale=0.2"],
            ),
            ("melting torus, 62 x 31 x 31", PAPER / "figure07_melting_torus.py", ["scale=0.26"]),
            ("ice cubes, 40^3", PAPER / "figure13_ice_cubes.py", ["scale=0.4"]),
        ]
        print(f"| scene | peak MiB | estimate MiB | estimate / peak |  ({platform.node()})")
        print("|---|---|---|---|")
        for index, (label, scene, sets) in enumerate(cases):
            given = dict(s.split("=", 1) for s in sets)
            estimate = estimate_memory(load_scene(scene, given))
            peak = peak_memory(scene, sets, work / f"run{index}")
            ratio = estimate / peak
            print(f"| {label} | {peak / 2**20:.0f} | {estimate / 2**20:.0f} | {ratio:.2f} |")


def sharing() -> None:
    scene = PAPER / "figure01_falling_sheet.py"
    vary = ["--vary", "flame_speed=0.3,0.5,0.8,1.2"]
    with tempfile.TemporaryDirectory() as folder:
        for jobs, threads in ((1, 2), (2, 1)):
            out = Path(folder) / f"jobs{jobs}"
            more = ["--threads", str(threads), "--frames", "12", "--set", "scale=0.2"]
            started = time.perf_counter()
            subprocess.run(
                [*WEDGE, str(scene), *vary, "--out", str(out), *QUIET, "--jobs", str(jobs), *more],
                check=True,
                capture_output=True,
            )
            seconds = time.perf_counter() - started
            print(f"{jobs} at once, {threads} threads each: {seconds:.1f} s for 4 variants")


if __name__ == "__main__":
    {"memory": memory, "sharing": sharing}[sys.argv[1] if len(sys.argv) > 1 else "memory"]()
