"""The paper's Figure 10: six elastic tori fall onto a hot table and melt
where they touch it. The temperature is set by a function of position, hot
in a thin band over the table's top, so each torus melts from below as it
lands, bounces and settles, and its melt runs off the table onto the floor.

At ``scale=1`` this is the paper's size: a room 1.81 m square and 0.61 m
tall on a grid of 181 x 61 x 181 cells, and six tori of about 26K
tetrahedra each, 158K in all (the paper's 160K).

    meltburn run examples/paper/figure10_hot_table.py --set scale=0.22 \
        --frames 48 --out out/fig10
    meltburn preview out/fig10

``scale`` shrinks the grid (0.22 is 40 x 13 x 40 cells) and coarsens the
tori with it, down to a 4 cm lattice. The run writes ``melt.csv`` beside
the frames; each frame's ``.vti`` holds the temperature the tori feel
(``temperature``, K).
"""

import math

import numpy as np

import meltburn as mb

WIDTH = 1.81
TABLE_TOP = 0.15


def table_heat(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """500 K on the table's top, falling off by e every 3 cm above it; the
    room's 293 K elsewhere."""
    middle = WIDTH / 2
    over = (np.abs(x - middle) < 0.5) & (np.abs(z - middle) < 0.5) & (y > TABLE_TOP)
    return np.where(over, 293.0 + 207.0 * np.exp(-(y - TABLE_TOP) / 0.03), 293.0)


def build(scale: float = 1.0) -> mb.Scene:
    """The scene at ``scale`` of the paper's grid."""
    if not scale > 0:
        raise ValueError(f"scale must be positive, got {scale}")
    cells = max(round(181 * scale), 8)
    # The paper's proportions, but never a ceiling under 0.58 m, which the
    # highest torus's top (0.57 m) would pass on a coarse grid.
    high = max(round(cells * 61 / 181), math.ceil(0.58 * cells / WIDTH))
    scene = mb.Scene(
        lower=(0.0, 0.0, 0.0),
        upper=(WIDTH, WIDTH * high / cells, WIDTH),
        resolution=(cells, high, cells),
        walls="closed",
        gas=mb.Gas(ambient_temperature=293.0),
    )
    # A table 1 m square in the middle of the room, its top 15 cm above the
    # floor.
    middle = WIDTH / 2
    scene.add_obstacle(
        mb.shapes.box((middle - 0.5, 0.0, middle - 0.5), (middle + 0.5, TABLE_TOP, middle + 0.5))
    )
    scene.add_heat(table_heat)
    # Previews look at the table from the front, above its near edge.
    scene.set_camera(
        eye=(middle + 0.6, 1.05, middle + 1.85),
        target=(middle, TABLE_TOP, middle),
        vertical_fov=30,
        aspect=0.6,
    )

    # Six jelly tori (R = 12 cm, r = 5 cm) dropped flat and tilted from 15 to
    # 32 cm over the table; they melt at 0.2 mm/s per kelvin above 300 K:
    # 4 cm/s on the table, 2 cm/s 2 cm above it, and not at all in the
    # room's air.
    jelly = mb.Elastic(youngs_modulus=2e5, poisson_ratio=0.3, density=1000.0, mass_damping=0.5)
    melt = mb.Melt(melt_temperature=300.0, coefficient=2e-4)
    for k, ((x, y, z), axis) in enumerate(
        [
            ((-0.25, 0.15, -0.25), "y"),
            ((0.25, 0.25, -0.25), "x"),
            ((0.0, 0.32, 0.0), "y"),
            ((-0.25, 0.22, 0.25), "z"),
            ((0.25, 0.15, 0.25), "y"),
            ((0.0, 0.2, -0.35), "x"),
        ]
    ):
        scene.add_deformable(
            mb.shapes.torus(
                center=(middle + x, TABLE_TOP + y, middle + z),
                major_radius=0.12,
                minor_radius=0.05,
                axis=axis,
            ),
            material=jelly,
            spacing=min(0.03 / scale, 0.04),
            levels=1,
            velocity=(0.0, -0.5, 0.0),
            max_step=1 / 96,
            melt=melt,
            name=f"torus{k}",
        )
    return scene


params = mb.params(scale=1.0)
scene = build(params.scale)
