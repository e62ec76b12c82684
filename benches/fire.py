"""Seconds per step of a burner flame at 64^3 and 128^3, and the share spent in
the pressure projection.

The scene is a nozzle on the floor of a unit cube with open top, injecting fuel
at 2 m/s that burns at 0.5 m/s (Nguyen, Fedkiw and Jensen's typical flame).
Each resolution first simulates until the flame has formed, then times steps of
a fixed size; the figures are means over the timed steps, from the core's own
timers (wall clock), and the peak resident memory of the process.

    .venv/bin/python benches/fire.py [64 128]
"""

from __future__ import annotations

import platform
import resource
import sys
import time

import meltburn as mb

WARMUP_TIME = 0.15  # s of simulated time before timing
TIMED_STEPS = 5


def scene(n: int) -> mb.Scene:
    s = mb.Scene(lower=(0, 0, 0), upper=(1, 1, 1), resolution=n, gas=mb.Gas(vorticity=0.3))
    s.add_fuel_source(mb.shapes.cylinder((0.5, 0.05, 0.5), 0.06, 0.06), rate=2.0)
    return s


def measure(n: int) -> dict[str, float]:
    sim = mb.Simulation(scene(n))
    while sim.time < WARMUP_TIME:
        sim.step()
    dt = sim.stable_dt()
    totals = {"seconds": 0.0, "projection": 0.0, "iterations": 0.0}
    wall = time.perf_counter()
    for _ in range(TIMED_STEPS):
        sim.step(dt)
        report = sim.last_step
        totals["seconds"] += report.seconds
        totals["projection"] += report.projection_seconds
        totals["iterations"] += report.iterations
    wall = time.perf_counter() - wall
    return {
        "cells": n**3,
        "seconds_per_step": totals["seconds"] / TIMED_STEPS,
        "projection_share": totals["projection"] / totals["seconds"],
        "iterations": totals["iterations"] / TIMED_STEPS,
        "wall_per_step": wall / TIMED_STEPS,
        "fuel_cells": int((sim.fields()["fuel_phi"] < 0).sum()),
        "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }


def main(resolutions: list[int]) -> None:
    print(f"meltburn {mb.__version__}, Python {platform.python_version()}, {platform.machine()}")
    print(
        "| grid | cells | s/step | projection share | CG iterations | fuel cells | peak RSS (MiB) |"
    )
    print("|---|---|---|---|---|---|---|")
    for n in resolutions:
        r = measure(n)
        share = 100 * r["projection_share"]
        print(
            f"| {n}^3 | {r['cells']:,} | {r['seconds_per_step']:.3f} | {share:.0f}% | "
            f"{r['iterations']:.0f} | {r['fuel_cells']:,} | {r['peak_rss_mib']:.0f} |",
            flush=True,
        )


if __name__ == "__main__":
    main([int(a) for a in sys.argv[1:]] or [64, 128])
