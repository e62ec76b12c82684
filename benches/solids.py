"""Seconds per frame (24 fps) of the solids: an elastic torus of about 22K
tetrahedra thrown onto the ground, and a 12.8K-triangle cloth falling onto a
ball with self-collision, the sizes of NVIDIA Newton's CPU examples the solid
issue compares against (Newton: 6.4 s and 5.9 s per frame on 2 cores).

Each scene runs `FRAMES` frames from rest (the torus lands in its fourth, the
cloth reaches the ball in its fourth); the figures are wall-clock seconds
per frame over all of them (impact included), the solver's Newton iterations
and steps, and the peak resident memory of the process.

    .venv/bin/python benches/solids.py [torus cloth]
"""

from __future__ import annotations

import platform
import resource
import sys
import time

import meltburn as mb

FRAMES = {"torus": 24, "cloth": 12}
FPS = 24


def torus() -> mb.Scene:
    scene = mb.Scene(lower=(-0.5, 0.0, -0.75), upper=(2.5, 1.5, 0.75), resolution=32)
    scene.add_deformable(
        mb.shapes.torus((0.0, 0.5, 0.0), 0.25, 0.1, axis="z"),
        mb.Elastic(youngs_modulus=1e6, poisson_ratio=0.3, density=1000),
        spacing=0.0322,
        velocity=(1.5, 0.0, 0.0),
        max_step=1 / 48,
    )
    return scene


def cloth() -> mb.Scene:
    scene = mb.Scene(lower=(-0.6, 0.0, -0.6), upper=(0.6, 1.0, 0.6), resolution=24)
    scene.add_obstacle(mb.shapes.sphere((0.0, 0.3, 0.0), 0.2))
    scene.add_shell(
        mb.shapes.sheet((0.0, 0.6, 0.0), (0.8, 0.8), spacing=0.01),
        mb.Cloth(mass_damping=0.2),
        max_step=1 / 240,
    )
    return scene


def measure(name: str) -> dict[str, float]:
    sim = mb.Simulation({"torus": torus, "cloth": cloth}[name]())
    body = sim.solids[0]
    size = len(body.elements()) if body.kind == "deformable" else len(body.surface().faces)
    iterations = substeps = 0
    wall = time.perf_counter()
    frames = FRAMES[name]
    for _ in range(frames):
        sim.step(1 / FPS)
        iterations += sim.last_step.solid_iterations
        substeps += sim.last_step.solid_substeps
    seconds = time.perf_counter() - wall
    return {
        "elements": size,
        "frames": frames,
        "seconds_per_frame": seconds / frames,
        "newton_per_step": iterations / max(substeps, 1),
        "steps_per_frame": substeps / frames,
    }


def main() -> None:
    names = sys.argv[1:] or ["torus", "cloth"]
    print(f"{platform.processor() or platform.machine()}, meltburn {mb.__version__}")
    for name in names:
        r = measure(name)
        print(
            f"{name}: {r['elements']} elements, {r['frames']} frames, "
            f"{r['seconds_per_frame']:.2f} s/frame, "
            f"{r['steps_per_frame']:.1f} steps/frame, {r['newton_per_step']:.1f} Newton "
            f"iterations/step"
        )
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak memory {peak:.0f} MiB")


if __name__ == "__main__":
    main()
