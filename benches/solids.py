"""Seconds per frame (24 fps) of the solids: an elastic torus of about 22K
tetrahedra thrown onto the ground, and a 12.8K-triangle cloth falling onto a
ball with self-collision, the sizes of NVIDIA Newton's CPU examples the solid
issue compares against (Newton: 6.4 s and 5.9 s per frame on 2 cores).

Each scene runs `FRAMES` frames from rest (the torus lands in its fourth, the
cloth reaches the ball in its fourth); the figures are wall-clock seconds
per frame over all of them (impact included), the solver's Newton iterations
and steps, and the peak resident memory of the process. The cloth runs
twice: with a shell's default step (`cloth`: steps of 1/120 s cut short
after two Newton iterations, the truncated backward Euler of production
cloth solvers), and with each step of 1/240 s solved to convergence
(`cloth-converged`); for both, the largest edge stretch over the frames (all
edges, and the 99.9th percentile) and the closest approach of a vertex to
the ball say what the speed costs.

    .venv/bin/python benches/solids.py [torus cloth cloth-converged]
"""

from __future__ import annotations

import platform
import resource
import sys
import time

import numpy as np

import meltburn as mb

FRAMES = {"torus": 24, "cloth": 12, "cloth-converged": 12}
FPS = 24
BALL_CENTRE, BALL_RADIUS = np.array([0.0, 0.3, 0.0]), 0.2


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


def cloth(**shell: object) -> mb.Scene:
    scene = mb.Scene(lower=(-0.6, 0.0, -0.6), upper=(0.6, 1.0, 0.6), resolution=24)
    scene.add_obstacle(mb.shapes.sphere(tuple(BALL_CENTRE), BALL_RADIUS))
    scene.add_shell(
        mb.shapes.sheet((0.0, 0.6, 0.0), (0.8, 0.8), spacing=0.01),
        mb.Cloth(mass_damping=0.2),
        **shell,
    )
    return scene


SCENES = {
    "torus": torus,
    "cloth": cloth,
    "cloth-converged": lambda: cloth(max_step=1 / 240, newton_iterations=None),
}


class Drape:
    """The largest edge stretches and the closest approach to the ball, over frames."""

    def __init__(self, scene: mb.Scene) -> None:
        sheet = scene.shells[0].surface
        t = sheet.triangles
        edges = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
        self.edges = np.unique(np.sort(edges, axis=1), axis=0)
        self.rest = self.lengths(sheet.vertices)
        self.stretch = self.percentile = 0.0
        self.closest = np.inf

    def lengths(self, x: np.ndarray) -> np.ndarray:
        return np.linalg.norm(x[self.edges[:, 0]] - x[self.edges[:, 1]], axis=1)

    def record(self, x: np.ndarray) -> None:
        strain = self.lengths(x) / self.rest - 1
        self.stretch = max(self.stretch, float(strain.max()))
        self.percentile = max(self.percentile, float(np.percentile(strain, 99.9)))
        distance = np.linalg.norm(x - BALL_CENTRE, axis=1) - BALL_RADIUS
        self.closest = min(self.closest, float(distance.min()))


def measure(name: str) -> dict[str, float]:
    scene = SCENES[name]()
    sim = mb.Simulation(scene)
    body = sim.solids[0]
    size = len(body.elements()) if body.kind == "deformable" else len(body.surface().faces)
    drape = Drape(scene) if scene.shells else None
    iterations = substeps = 0
    wall = time.perf_counter()
    frames = FRAMES[name]
    for _ in range(frames):
        sim.step(1 / FPS)
        iterations += sim.last_step.solid_iterations
        substeps += sim.last_step.solid_substeps
        if drape is not None:
            # Outside the clock: a check of the result, not part of the step.
            paused = time.perf_counter()
            drape.record(sim.solids[0].vertices())
            wall += time.perf_counter() - paused
    seconds = time.perf_counter() - wall
    result = {
        "elements": size,
        "frames": frames,
        "seconds_per_frame": seconds / frames,
        "newton_per_step": iterations / max(substeps, 1),
        "steps_per_frame": substeps / frames,
    }
    if drape is not None:
        result |= {
            "stretch": drape.stretch,
            "stretch_999": drape.percentile,
            "closest": drape.closest,
        }
    return result


def main() -> None:
    names = sys.argv[1:] or list(SCENES)
    print(f"{platform.processor() or platform.machine()}, meltburn {mb.__version__}")
    for name in names:
        r = measure(name)
        print(
            f"{name}: {r['elements']} elements, {r['frames']} frames, "
            f"{r['seconds_per_frame']:.2f} s/frame, "
            f"{r['steps_per_frame']:.1f} steps/frame, {r['newton_per_step']:.1f} Newton "
            f"iterations/step"
        )
        if "stretch" in r:
            print(
                f"  largest edge stretch {100 * r['stretch']:.1f}% "
                f"(99.9th percentile {100 * r['stretch_999']:.2f}%), closest approach "
                f"to the ball {1000 * r['closest']:.2f} mm"
            )
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak memory {peak:.0f} MiB")


if __name__ == "__main__":
    main()
