"""Seconds per frame of the melting torus (the paper's Figure 7,
`examples/melting_torus.py`), and the share of the phase change in them:
the erosion on the material tree, the remeshing and the body following it,
and the released particles entering the liquid (`StepReport.melt_seconds`),
against the solids' own steps, the projection and the rest.

The scene runs for a number of frames at 24 frames per second from its
start (the torus falls, bounces and rolls, melting all the while); every
step's report is summed, by the core's clock.

    .venv/bin/python benches/melting.py [frames]
"""

from __future__ import annotations

import json
import platform
import runpy
import sys
import time
from pathlib import Path

import meltburn as mb

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "melting_torus.py"


def main(frames: int) -> None:
    scene = runpy.run_path(str(EXAMPLE))["scene"]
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
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 12)
