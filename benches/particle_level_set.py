"""What each part of the liquid's particle level set costs and gains, on the
interface-tracking benchmarks of Enright, Fedkiw, Ferziger and Mitchell (2002),
section 5, driven by their prescribed velocities: Zalesak's disk (100^2, one
revolution), the single vortex (128^2, T = 8) and the 3D deformation test
(LeVeque's field, T = 3, at the resolution given, 100 published).

Each row is one variant: the level set alone (transported, then reinitialised
every step, through ``mb.levelset``), and the liquid's own particle level set
(``mb.ParticleLevelSet``) with either transport and several reinitialisation
intervals. Columns: the volume (area) change with droplets counted, the
largest distance from the exact surface of a cell on the wrong side, marker
particles at the end, and wall-clock seconds per step.

    .venv/bin/python benches/particle_level_set.py [--deformation N]
"""

from __future__ import annotations

import argparse
import platform
import time
from collections.abc import Callable

import numpy as np

import meltburn as mb

L = mb.levelset
PI = np.pi


def slotted_disk(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    disk = np.hypot(x - 50, y - 75) - 15
    qx = np.abs(x - 50) - 2.5
    qy = np.abs(y - 70) - 15
    slot = np.hypot(np.maximum(qx, 0), np.maximum(qy, 0)) + np.minimum(np.maximum(qx, qy), 0)
    return np.maximum(disk, -slot)


def zalesak() -> tuple:
    cells, dx = (100, 100), 1.0
    omega = PI / 314
    u = L.faces_from_stream_function(
        lambda x, y: -0.5 * omega * ((x - 50) ** 2 + (y - 50) ** 2), cells, dx
    )
    return L.from_function(slotted_disk, cells, dx), dx, 628, 1.0, lambda _t: u


def vortex() -> tuple:
    cells, dx = (128, 128), 1 / 128
    base = L.faces_from_stream_function(
        lambda x, y: np.sin(PI * x) ** 2 * np.sin(PI * y) ** 2 / PI, cells, dx
    )
    steps = round(8.0 / (0.5 * dx))
    phi = L.from_function(lambda x, y: np.hypot(x - 0.5, y - 0.75) - 0.15, cells, dx)
    return phi, dx, steps, 8.0 / steps, reversed_by(base, 8.0)


def deformation(n: int) -> tuple:
    cells, dx = (n, n, n), 1 / n
    base = L.faces(
        lambda x, y, z: (
            2 * np.sin(PI * x) ** 2 * np.sin(2 * PI * y) * np.sin(2 * PI * z),
            -np.sin(2 * PI * x) * np.sin(PI * y) ** 2 * np.sin(2 * PI * z),
            -np.sin(2 * PI * x) * np.sin(2 * PI * y) * np.sin(PI * z) ** 2,
        ),
        cells,
        dx,
    )
    steps = round(3.0 / (0.25 * dx))
    phi = L.from_function(
        lambda x, y, z: np.sqrt((x - 0.35) ** 2 + (y - 0.35) ** 2 + (z - 0.35) ** 2) - 0.15,
        cells,
        dx,
    )
    return phi, dx, steps, 3.0 / steps, reversed_by(base, 3.0)


def reversed_by(base: list[np.ndarray], period: float) -> Callable[[float], list[np.ndarray]]:
    return lambda t: [u * np.float32(np.cos(PI * t / period)) for u in base]


def misplaced(phi: np.ndarray, start: np.ndarray, dx: float) -> float:
    reference = L.reinitialize(start, dx)
    wrong = (phi < 0) != (reference < 0)
    return float(np.abs(reference[wrong]).max()) / dx if wrong.any() else 0.0


def level_set_alone(case: tuple, scheme: str) -> tuple[float, float, int, float]:
    phi0, dx, steps, dt, velocity = case
    phi = L.reinitialize(phi0, dx)
    volume = L.inside_volume(phi, dx)
    start = time.perf_counter()
    for k in range(steps):
        phi = L.advect(phi, velocity((k + 0.5) * dt), dt, dx, scheme=scheme)
        phi = L.reinitialize(phi, dx)
    seconds = (time.perf_counter() - start) / steps
    return L.inside_volume(phi, dx) / volume - 1, misplaced(phi, phi0, dx), 0, seconds


def particle_level_set(case: tuple, scheme: str, every: int) -> tuple[float, float, int, float]:
    phi0, dx, steps, dt, velocity = case
    surface = mb.ParticleLevelSet(phi0, dx=dx, scheme=scheme, reinitialize_every=every)
    volume = surface.volume()
    start = time.perf_counter()
    for k in range(steps):
        surface.step(velocity((k + 0.5) * dt), dt)
    seconds = (time.perf_counter() - start) / steps
    particles = len(surface.particles()["radius"])
    return surface.volume() / volume - 1, misplaced(surface.phi, phi0, dx), particles, seconds


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--deformation", type=int, default=40, help="cells per side (0: skip)")
    args = parser.parse_args()
    print(f"meltburn {mb.__version__}, Python {platform.python_version()}, {platform.machine()}")
    cases = [("Zalesak 100^2", zalesak), ("single vortex 128^2, T = 8", vortex)]
    if args.deformation:
        n = args.deformation
        cases.append((f"3D deformation {n}^3", lambda: deformation(n)))
    variants = [
        ("level set alone, semi-Lagrangian", lambda c: level_set_alone(c, "semi-lagrangian")),
        ("level set alone, WENO5", lambda c: level_set_alone(c, "weno5")),
        (
            "particles, semi-Lagrangian, every 5",
            lambda c: particle_level_set(c, "semi-lagrangian", 5),
        ),
        ("particles, WENO5, every 1", lambda c: particle_level_set(c, "weno5", 1)),
        ("particles, WENO5, every 5 (default)", lambda c: particle_level_set(c, "weno5", 5)),
        ("particles, WENO5, every 20", lambda c: particle_level_set(c, "weno5", 20)),
    ]
    print("| benchmark | variant | volume change | misplaced (cells) | particles | ms/step |")
    print("|---|---|---|---|---|---|")
    for name, make in cases:
        case = make()
        for label, run in variants:
            if name.startswith("3D") and label.startswith("level set alone, semi"):
                continue  # loses the sphere within a few hundred steps
            change, off, particles, seconds = run(case)
            print(
                f"| {name} | {label} | {100 * change:+.2f}% | {off:.2f} | {particles:,} "
                f"| {1000 * seconds:.1f} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
