"""Seconds per step of a 3D dam break with the particle level set, marker
particle counts, and memory, at 64^3 and 128^3.

A column of water a quarter of the tank wide and half its height, against one
wall of a closed cubic tank 1 m wide, collapses onto the floor. After 0.15 s of
simulated time, five steps of the stable dt are timed by the core's clock (the
share of each step spent taking the state that a failed step restores is
shown apart); the
peak resident memory is the process's. Each resolution runs in its own process.

    .venv/bin/python benches/dam_break.py [64 128]
"""

from __future__ import annotations

import json
import platform
import resource
import subprocess
import sys

import meltburn as mb

WARMUP_TIME = 0.15
TIMED_STEPS = 5


def scene(n: int) -> mb.Scene:
    s = mb.Scene(lower=(0, 0, 0), upper=(1, 1, 1), resolution=n, walls="closed")
    s.add_liquid(mb.shapes.box((0, 0, 0), (0.25, 0.5, 1.0)))
    return s


def measure(n: int) -> dict:
    sim = mb.Simulation(scene(n))
    while sim.time < WARMUP_TIME:
        sim.step()
    dt = sim.stable_dt()
    seconds = projection = state = 0.0
    for _ in range(TIMED_STEPS):
        sim.step(dt)
        seconds += sim.last_step.seconds
        projection += sim.last_step.projection_seconds
        state += sim.last_step.state_seconds
    return {
        "n": n,
        "seconds_per_step": seconds / TIMED_STEPS,
        "projection_share": projection / seconds,
        "state_share": state / seconds,
        "particles": sim.last_step.particles,
        "droplets": sim.last_step.droplets,
        "iterations": sim.last_step.iterations,
        "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }


def main(sizes: list[int]) -> None:
    print(f"meltburn {mb.__version__}, Python {platform.python_version()}, {platform.machine()}")
    print(
        "| grid | s/step | projection share | state taken (failed-step undo) "
        "| marker particles | droplets | CG iterations | peak RSS (MiB) |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for n in sizes:
        out = subprocess.run(
            [sys.executable, __file__, "--one", str(n)], capture_output=True, text=True, check=True
        )
        r = json.loads(out.stdout.strip().splitlines()[-1])
        share = 100 * r["projection_share"]
        state = 100 * r["state_share"]
        print(
            f"| {n}^3 | {r['seconds_per_step']:.3f} | {share:.0f}% | {state:.1f}% | "
            f"{r['particles']:,} | "
            f"{r['droplets']:,} | {r['iterations']} | {r['peak_rss_mib']:.0f} |",
            flush=True,
        )


if __name__ == "__main__":
    if sys.argv[1:2] == ["--one"]:
        print(json.dumps(measure(int(sys.argv[2]))))
    else:
        main([int(a) for a in sys.argv[1:]] or [64, 128])
