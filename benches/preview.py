"""Seconds to render one preview frame of a 128^3-class run, with everything
a frame can hold together: a fire's glow and soot with a rigid body and an
obstacle in it, and a liquid's surface with droplets around a rigid body.

Each scene is simulated for one short frame at the given resolution (the
simulation is not timed), then ``meltburn.preview.render_frame`` renders the
frame at 640 pixels across, reading the frame's files as ``meltburn preview``
does; the least of three renders is reported.

    .venv/bin/python benches/preview.py [128]
"""

from __future__ import annotations

import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import meltburn as mb
from meltburn.preview import render_frame

RENDERS = 3
WIDTH = 640


def fire(n: int) -> mb.Scene:
    # A ball of fuel lit at its centre beside an obstacle, a crate falling
    # through the flame.
    s = mb.Scene(lower=(0, 0, 0), upper=(1, 1, 1), resolution=n, gas=mb.Gas(vorticity=0.3))
    s.add_fuel(mb.shapes.sphere((0.5, 0.35, 0.5), 0.2))
    s.add_ignition(mb.shapes.sphere((0.5, 0.35, 0.5), 0.05))
    s.add_obstacle(mb.shapes.box((0.1, 0.0, 0.1), (0.3, 0.2, 0.3)))
    s.add_rigid(mb.shapes.box((0.6, 0.7, 0.4), (0.75, 0.85, 0.55)), mb.Rigid(density=400))
    return s


def liquid(n: int) -> mb.Scene:
    # A dam break with a floating crate.
    s = mb.Scene(lower=(0, 0, 0), upper=(1, 1, 1), resolution=n)
    s.add_liquid(mb.shapes.box((0.0, 0.0, 0.0), (0.4, 0.6, 1.0)))
    s.add_rigid(mb.shapes.box((0.1, 0.65, 0.4), (0.25, 0.8, 0.55)), mb.Rigid(density=500))
    return s


def measure(name: str, scene: mb.Scene, root: Path) -> tuple[float, tuple[int, ...]]:
    out = root / name
    mb.Simulation(scene).run(frames=1, fps=60, out=out, progress=False)
    best = float("inf")
    for _ in range(RENDERS):
        started = time.perf_counter()
        image = render_frame(out, 1, width=WIDTH)
        best = min(best, time.perf_counter() - started)
    return best, image.shape


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 128
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, {n}^3")
    with tempfile.TemporaryDirectory() as folder:
        for name, build in (("fire", fire), ("liquid", liquid)):
            seconds, shape = measure(name, build(n), Path(folder))
            print(f"{name}: {seconds:.2f} s for a {shape[1]} x {shape[0]} frame")


if __name__ == "__main__":
    main()
