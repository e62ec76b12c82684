"""Seconds per step of a sheet hung across a stream of air, coupled two ways,
one way, and not at all: what a sheet costs the gas (closing its faces,
the crossing test of every characteristic and sample near it, and, two
ways, the coupled solve and the pressure on its triangles).

The wind tunnel of `tests/test_sheets.py` (2 m by 1 m by 1 m, a 2 m/s
stream, a 0.6 m square sheet of 4 cm triangles pinned along its top edge) at
`2n x n x n` cells. After warm-up steps, each mode takes the same steps of
a fixed dt, timed by the core's clock, in its own process.

    .venv/bin/python benches/flag_in_wind.py [32 64]
"""

from __future__ import annotations

import json
import platform
import subprocess
import sys

import meltburn as mb

WARMUP_STEPS = 5
TIMED_STEPS = 10
DT = 0.005
MODES = ("two-way", "one-way", "none")


def scene(n: int, coupling: str) -> mb.Scene:
    s = mb.Scene(
        lower=(0, 0, 0),
        upper=(2, 1, 1),
        resolution=(2 * n, n, n),
        walls={"x-": "open", "x+": "open", "y+": "open"},
    )
    s.add_smoke_source(
        mb.shapes.box((0.0, 0.05, 0.05), (0.1, 0.95, 0.95)),
        density=1.0,
        temperature=293.15,
        velocity=(2.0, 0.0, 0.0),
    )
    sheet = mb.shapes.sheet(center=(0.7, 0.55, 0.5), size=(0.6, 0.6), spacing=0.04, normal="x")
    s.add_shell(
        sheet,
        pinned=mb.shapes.box((0.6, 0.83, 0.1), (0.8, 0.9, 0.9)),
        coupling=coupling,
        self_collision=False,
    )
    return s


def measure(n: int, coupling: str) -> dict:
    sim = mb.Simulation(scene(n, coupling))
    for _ in range(WARMUP_STEPS):
        sim.step(DT)
    totals = {"step": 0.0, "projection": 0.0, "coupling": 0.0, "solids": 0.0}
    for _ in range(TIMED_STEPS):
        sim.step(DT)
        r = sim.last_step
        totals["step"] += r.seconds
        totals["projection"] += r.projection_seconds
        totals["coupling"] += r.coupling_seconds
        totals["solids"] += r.solid_seconds
    return {k: v / TIMED_STEPS for k, v in totals.items()}


def main() -> None:
    if len(sys.argv) == 4 and sys.argv[1] == "--one":
        print(json.dumps(measure(int(sys.argv[2]), sys.argv[3])))
        return
    sizes = [int(a) for a in sys.argv[1:]] or [32]
    print(f"# {platform.processor() or platform.machine()}, meltburn {mb.__version__}")
    for n in sizes:
        results = {}
        for mode in MODES:
            out = subprocess.run(
                [sys.executable, __file__, "--one", str(n), mode],
                check=True,
                capture_output=True,
                text=True,
            )
            results[mode] = json.loads(out.stdout.strip().splitlines()[-1])
        line = ", ".join(
            f"{m} {r['step']:.3f} s/step (coupled solve and forces {r['coupling']:.3f},"
            f" projection {r['projection']:.3f}, solids {r['solids']:.3f})"
            for m, r in results.items()
        )
        print(f"{2 * n}x{n}x{n}: {line}")


if __name__ == "__main__":
    main()
