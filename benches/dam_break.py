"""Seconds per step of a 3D dam break with the particle level set, marker
particle counts, and memory, at 64^3 and 128^3.

A column of water a quarter of the tank wide and half its height, against one
wall of a closed cubic tank 1 m wide, collapses onto the floor. After 0.15 s of
simulated time, five steps of the stable dt are timed by the core's clock (the
share of each step spent taking the state that a failed step restores is
shown apart); the
peak resident memory is the process's. Each resolution runs in its own process.
"Divergence left" is the largest divergence, 1/s, of a liquid cell whose six
neighbours are liquid too, after the last timed step (the faces of the cells
at the surface are extrapolated after the projection), less the uniform
divergence that the liquid's volume control asks of every liquid cell (a few
1e-3 1/s here, Kim et al. 2007); ``--tolerance`` sets the
pressure solve's (the scene's ``mb.Gas(tolerance=...)``, a max-norm
residual relative to the right-hand side; the default is the scene's).

    .venv/bin/python benches/dam_break.py [--tolerance 1e-4] [64 128]
"""

from __future__ import annotations

import argparse
import json
import platform
import resource
import subprocess
import sys

import numpy as np

import meltburn as mb

WARMUP_TIME = 0.15
TIMED_STEPS = 5


def scene(n: int, tolerance: float | None) -> mb.Scene:
    gas = mb.Gas() if tolerance is None else mb.Gas(tolerance=tolerance)
    s = mb.Scene(lower=(0, 0, 0), upper=(1, 1, 1), resolution=n, walls="closed", gas=gas)
    s.add_liquid(mb.shapes.box((0, 0, 0), (0.25, 0.5, 1.0)))
    return s


def divergence_left(sim: mb.Simulation, n: int) -> float:
    """The largest |div u - c| of the cells inside the liquid, away from its
    surface, with c the volume control's uniform divergence, 1/s."""
    fields = sim.fields()
    u, v, w = fields["velocity_x"], fields["velocity_y"], fields["velocity_z"]
    div = (u[1:] - u[:-1]) + (v[:, 1:] - v[:, :-1]) + (w[:, :, 1:] - w[:, :, :-1])
    # Cells beyond the tank's walls count as liquid: the walls' faces are shut.
    liquid = np.pad(fields["liquid_phi"] < 0, 1, constant_values=True)
    inside = liquid[1:-1, 1:-1, 1:-1].copy()
    for axis in range(3):
        for shift in (0, 2):
            index = [slice(1, -1)] * 3
            index[axis] = slice(shift, shift + n)
            inside &= liquid[tuple(index)]
    div = div[inside] * n
    return float(np.abs(div - np.median(div)).max())


def measure(n: int, tolerance: float | None) -> dict:
    sim = mb.Simulation(scene(n, tolerance))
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
        "divergence_left": divergence_left(sim, n),
        "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }


def main(sizes: list[int], tolerance: float | None) -> None:
    print(f"meltburn {mb.__version__}, Python {platform.python_version()}, {platform.machine()}")
    print(f"pressure tolerance: {tolerance or 'the default'}")
    print(
        "| grid | s/step | projection share | state taken (failed-step undo) "
        "| marker particles | droplets | CG iterations | divergence left (1/s) | peak RSS (MiB) |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for n in sizes:
        command = [sys.executable, __file__, "--one", str(n)]
        if tolerance is not None:
            command += ["--tolerance", str(tolerance)]
        out = subprocess.run(command, capture_output=True, text=True, check=True)
        r = json.loads(out.stdout.strip().splitlines()[-1])
        share = 100 * r["projection_share"]
        state = 100 * r["state_share"]
        print(
            f"| {n}^3 | {r['seconds_per_step']:.3f} | {share:.0f}% | {state:.1f}% | "
            f"{r['particles']:,} | "
            f"{r['droplets']:,} | {r['iterations']} | {r['divergence_left']:.1e} | "
            f"{r['peak_rss_mib']:.0f} |",
            flush=True,
        )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sizes", nargs="*", type=int, default=[64, 128])
    parser.add_argument("--tolerance", type=float, default=None)
    parser.add_argument("--one", type=int, default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one is not None:
        print(json.dumps(measure(args.one, args.tolerance)))
    else:
        main(args.sizes, args.tolerance)
