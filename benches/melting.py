"""Seconds per frame of the paper's melting scenes, and the share of the
phase change in them: the erosion on the material tree, the remeshing and
the body following it, and the released particles entering the liquid
(`StepReport.melt_seconds`), against the solids' own steps, the projection
and the rest. The scenes are the examples of Figure 7 (the melting torus,
`examples/melting_torus.py`) and Figure 10 (six tori on a hot table,
`examples/hot_table.py`).

Each scene runs for a number of frames at 24 frames per second from its
start; every step's report is summed, by the core's clock.

    .venv/bin/python benches/melting.py [frames] [melting_torus|hot_table ...]
"""

from __future__ import annotations

import json
import platform
import runpy
import sys
import time
from pathlib import Path

import meltburn as mb

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def main(frames: int, example: str) -> None:
    scene = runpy.run_path(str(EXAMPLES / f"{example}.py"))["scene"]
    sim = mb.Simulation(scene)
    totals = {"step": 0.0, "melt": 0.0, "solids": 0.0, "projection": 0.0, "state": 0.0}
    steps = 0
    started = time.perf_counter()
    for frame in range(1, frames + 1):
        target = frame / 24
        while sim.time < target:
            report = sim._world.step_toward(target)
            totals["step"] += report.seconds
            totals["melt"] += report.melt_seconds
            totals["solids"] += report.solid_seconds
            totals["projection"] += report.projection_seconds
            totals["state"] += report.state_seconds
            steps += 1
    wall = time.perf_counter() - started
    melted = sim.melted() or {}
    print(
        json.dumps(
            {
                "scene": example,
                "machine": f"{platform.machine()}, {platform.processor() or 'cpu'}",
                "frames": frames,
                "steps": steps,
                "seconds_per_frame": round(wall / frames, 3),
                "share": {
                    k: round(v / totals["step"], 3) for k, v in totals.items() if k != "step"
                },
                "melted_m3": round(melted.get("melted", 0.0), 6),
                "solid_m3": round(melted.get("solid_volume", 0.0), 6),
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    frames = int(sys.argv[1]) if len(sys.argv) > 1 else 12
    for example in sys.argv[2:] or ["melting_torus", "hot_table"]:
        main(frames, example)
