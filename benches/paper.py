"""Seconds per frame of the paper's scenes (`examples/paper/`), at the
paper's size or at a scale of it, with the share of each stage of the time
step and the peak memory.

Each scene runs in a process of its own, for a number of frames at 24
frames per second from its start, through the same step the run loop takes
(`step_toward` a frame's time), without writing frames. Every step's report
is summed by the core's clock into its stages: the solids' own steps, the
projection (the fluid's pressure solves, the coupled solve with the solids
included), melting, burning, the state kept for a failed step, and the rest
(advection, forces, the level set and its particles, the solids'
rasterising and the fluid's forces on them). The coupling (the coupled
solve and the forces on the solids) is given beside them: its solve is
also in the projection. The mean iterations a step of the fluid's solve
and of the coupled solve are given too. A scene with burning sheets also
reports what they burnt by the end (`Simulation.burnt`: mass, area, fuel
made).
Building the scene (meshing its solids, seeding its liquid) is timed
apart. Peak memory is the process's largest resident set.

    .venv/bin/python benches/paper.py [--scale S] [--frames N] [FIGURE ...]

FIGURE is a scene's name or its figure's number (`1`, `figure07`,
`figure10_hot_table`); all seven by default. One JSON line per scene.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import runpy
import subprocess
import sys
import time
from pathlib import Path

PAPER = Path(__file__).resolve().parent.parent / "examples" / "paper"

# Each stage, by the name of its seconds in `StepReport`.
STAGES = {
    "solids": "solid_seconds",
    "projection": "projection_seconds",
    "melt": "melt_seconds",
    "burn": "burn_seconds",
    "state": "state_seconds",
}


def machine() -> str:
    """The processor's model and the cores this process may use."""
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{model}, {len(os.sched_getaffinity(0))} cores"


def scenes(names: list[str]) -> list[Path]:
    """The scene files that ``names`` pick: all of them if none."""
    every = sorted(PAPER.glob("figure*.py"))
    if not names:
        return every
    chosen = []
    for name in names:
        key = f"figure{int(name):02d}" if name.isdigit() else name
        matches = [path for path in every if path.stem.startswith(key)]
        if len(matches) != 1:
            known = ", ".join(path.stem for path in every)
            raise SystemExit(f"no single paper scene is {name!r}; they are {known}")
        chosen.append(matches[0])
    return chosen


def measure(path: Path, scale: float, frames: int) -> dict[str, object]:
    """Runs one scene in this process and returns its figures."""
    import meltburn as mb

    started = time.perf_counter()
    scene = runpy.run_path(str(path))["build"](scale)
    sim = mb.Simulation(scene)
    built = time.perf_counter() - started
    elements = 0
    triangles = 0
    for solid in sim.solids:
        elements += len(solid.elements())
        triangles += len(solid.surface().faces)
    totals = dict.fromkeys(("step", "coupling", *STAGES), 0.0)
    iterations = {"projection": 0, "coupled": 0}
    steps = 0
    started = time.perf_counter()
    for frame in range(1, frames + 1):
        target = frame / 24
        while sim.time < target:
            report = sim._world.step_toward(target)
            totals["step"] += report.seconds
            totals["coupling"] += report.coupling_seconds
            for stage in STAGES:
                totals[stage] += getattr(report, STAGES[stage])
            iterations["projection"] += report.iterations
            iterations["coupled"] += report.coupling_iterations
            steps += 1
    wall = time.perf_counter() - started
    burnt = sim.burnt()
    share = {stage: totals[stage] / totals["step"] for stage in STAGES}
    share["rest"] = 1.0 - sum(share.values())
    share["coupling"] = totals["coupling"] / totals["step"]
    return {
        "scene": path.stem,
        "scale": scale,
        "grid": list(scene.resolution),
        "tetrahedra": elements,
        "surface_triangles": triangles,
        "frames": frames,
        "steps": steps,
        "build_seconds": round(built, 2),
        "seconds_per_frame": round(wall / frames, 2),
        "share": {stage: round(value, 3) for stage, value in share.items()},
        # Mean iterations a step of the fluid's solve and of the coupled one.
        "iterations": {solve: round(n / max(steps, 1), 1) for solve, n in iterations.items()},
        "peak_memory_mib": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024),
        "machine": machine(),
        # What the burning sheets burnt and made by the end (none: nothing burns).
        "burnt": burnt and {key: float(f"{value:.6g}") for key, value in burnt.items()},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("figures", nargs="*", metavar="FIGURE")
    parser.add_argument("--scale", type=float, default=1.0)
    parser.add_argument("--frames", type=int, default=2)
    parser.add_argument("--one", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one is not None:
        print(json.dumps(measure(args.one, args.scale, args.frames)), flush=True)
        return
    for path in scenes(args.figures):
        # A process per scene, so that each peak memory is its own.
        command = [sys.executable, __file__, "--one", str(path)]
        command += ["--scale", str(args.scale), "--frames", str(args.frames)]
        subprocess.run(command, check=True)


if __name__ == "__main__":
    main()
