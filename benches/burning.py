"""Seconds per frame of the paper's burning scenes, and the share of burning
in them: the sheets' fuel band, their nodes' heat and reaction, and their
erosion and remeshing (`StepReport.burn_seconds`), against the solids' own
steps, the projection and the rest. The scenes are Figure 1 (a sheet held at
its corners, `examples/falling_sheet.py`) and Figure 12 (a prescored sheet,
`examples/prescored_sheet.py`), each built on a grid `cells` wide with its
sheet on a lattice of `spacing` metres (the examples' own: 24 and 0.04 or
0.035; the paper's grids: 121, with a lattice that gives about the paper's
triangle count).

Each scene runs for a number of frames at 24 frames per second from its
start; every step's report is summed, by the core's clock.

    .venv/bin/python benches/burning.py FRAMES EXAMPLE CELLS SPACING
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


def main(frames: int, example: str, cells: int, spacing: float) -> None:
    build = runpy.run_path(str(EXAMPLES / f"{example}.py"))["build"]
    scene = build(cells, spacing)
    sim = mb.Simulation(scene)
    totals = {"step": 0.0, "burn": 0.0, "solids": 0.0, "projection": 0.0, "state": 0.0}
    steps = 0
    triangles = 0
    started = time.perf_counter()
    for frame in range(1, frames + 1):
        target = frame / 24
        while sim.time < target:
            report = sim._world.step_toward(target)
            totals["step"] += report.seconds
            totals["burn"] += report.burn_seconds
            totals["solids"] += report.solid_seconds
            totals["projection"] += report.projection_seconds
            totals["state"] += report.state_seconds
            steps += 1
        triangles = max(triangles, len(sim.solids[0].surface().faces))
    wall = time.perf_counter() - started
    print(
        json.dumps(
            {
                "scene": example,
                "grid": list(scene.resolution),
                "lattice": spacing,
                "most_triangles": triangles,
                "machine": f"{platform.machine()}, {platform.processor() or 'cpu'}",
                "frames": frames,
                "steps": steps,
                "seconds_per_frame": round(wall / frames, 3),
                "share": {
                    k: round(v / totals["step"], 3) for k, v in totals.items() if k != "step"
                },
                "burnt": sim.burnt(),
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main(int(sys.argv[1]), sys.argv[2], int(sys.argv[3]), float(sys.argv[4]))
