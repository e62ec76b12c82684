"""Seconds per step of a tank of water with ten floating rigid cubes coupled
two ways, against the same tank with the cubes as static obstacles: what
two-way coupling costs, and where its time goes.

A tank 1 m square and 0.5 m high, open at the top, holds water 0.3 m deep; ten cubes of
10 cm and 600 kg/m^3 float in it at their Archimedes draft, in a ring. After
a few warm-up steps, each scene takes the same steps of a fixed dt, timed by
the core's clock; the step report splits out the coupled solve and the
surface forces (`coupling_seconds`) and the solids' own steps. Each scene
runs in its own process.

    .venv/bin/python benches/floating_cubes.py [64 128]
"""

from __future__ import annotations

import json
import math
import platform
import subprocess
import sys

import meltburn as mb

WARMUP_STEPS = 3
TIMED_STEPS = 4
DT = 0.004
SIDE, HEIGHT, LEVEL, CUBE, DENSITY = 1.0, 0.5, 0.3, 0.1, 600.0


def scene(n: int, coupled: bool) -> mb.Scene:
    s = mb.Scene(
        lower=(0, 0, 0),
        upper=(SIDE, HEIGHT, SIDE),
        resolution=(n, n // 2, n),
        walls={"y+": "open"},
    )
    s.add_liquid(mb.shapes.box((0, 0, 0), (SIDE, LEVEL, SIDE)))
    bottom = LEVEL - DENSITY / 1000 * CUBE
    for k in range(10):
        angle = 2 * math.pi * k / 10
        x, z = 0.5 + 0.3 * math.cos(angle), 0.5 + 0.3 * math.sin(angle)
        box = mb.shapes.box(
            (x - CUBE / 2, bottom, z - CUBE / 2), (x + CUBE / 2, bottom + CUBE, z + CUBE / 2)
        )
        if coupled:
            s.add_rigid(box, mb.Rigid(density=DENSITY))
        else:
            s.add_obstacle(box)
    return s


def measure(n: int, coupled: bool) -> dict:
    sim = mb.Simulation(scene(n, coupled))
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
        print(json.dumps(measure(int(sys.argv[2]), sys.argv[3] == "coupled")))
        return
    sizes = [int(a) for a in sys.argv[1:]] or [64]
    print(f"# {platform.processor() or platform.machine()}, meltburn {mb.__version__}")
    for n in sizes:
        results = {}
        for kind in ("coupled", "static"):
            out = subprocess.run(
                [sys.executable, __file__, "--one", str(n), kind],
                check=True,
                capture_output=True,
                text=True,
            )
            results[kind] = json.loads(out.stdout.strip().splitlines()[-1])
        c, s = results["coupled"], results["static"]
        print(
            f"{n}: coupled {c['step']:.3f} s/step (coupled solve and forces {c['coupling']:.3f},"
            f" projection {c['projection']:.3f}, solids {c['solids']:.3f});"
            f" static {s['step']:.3f} s/step (projection {s['projection']:.3f});"
            f" coupling adds {100 * (c['step'] / s['step'] - 1):.0f}%"
        )


if __name__ == "__main__":
    main()
