"""Six elastic tori fall onto a hot table and melt where they touch it (the
paper's Figure 10): the temperature is set by a function of position, hot in
a thin band over the table's top, so each torus melts from below as it
lands, bounces and settles, and its melt runs off the table onto the floor.

    meltburn run examples/hot_table.py --frames 48 --out out/hot_table
    meltburn preview out/hot_table

The run writes ``melt.csv`` beside the frames; each frame's ``.vti`` holds
the temperature the tori feel (``temperature``, K).
"""

import numpy as np

import meltburn as mb

# A room 1.6 m square and 0.8 m tall, 4 cm cells, in air at 20 C.
scene = mb.Scene(
    lower=(0.0, 0.0, 0.0),
    upper=(1.6, 0.8, 1.6),
    resolution=(40, 20, 40),
    walls="closed",
    gas=mb.Gas(ambient_temperature=293.0),
)

# A table 1 m square, its top 0.3 m above the floor.
scene.add_obstacle(mb.shapes.box((0.3, 0.0, 0.3), (1.3, 0.3, 1.3)))


def table_heat(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """500 K on the table's top, falling off by e every 3 cm above it; the
    room's 293 K elsewhere."""
    over = (np.abs(x - 0.8) < 0.5) & (np.abs(z - 0.8) < 0.5) & (y > 0.3)
    return np.where(over, 293.0 + 207.0 * np.exp(-(y - 0.3) / 0.03), 293.0)


scene.add_heat(table_heat)

# Six jelly tori (R = 12 cm, r = 5 cm) dropped flat and tilted from
# different heights; they melt at 0.2 mm/s per kelvin above 300 K: 4 cm/s on
# the table, 2 cm/s 2 cm above it, and not at all in the room's air.
jelly = mb.Elastic(youngs_modulus=2e5, poisson_ratio=0.3, density=1000.0, mass_damping=0.5)
melt = mb.Melt(melt_temperature=300.0, coefficient=2e-4)
for k, ((x, y, z), axis) in enumerate(
    [
        ((0.55, 0.45, 0.55), "y"),
        ((1.05, 0.55, 0.55), "x"),
        ((0.8, 0.62, 0.8), "y"),
        ((0.55, 0.52, 1.05), "z"),
        ((1.05, 0.45, 1.05), "y"),
        ((0.8, 0.5, 0.45), "x"),
    ]
):
    scene.add_deformable(
        mb.shapes.torus(center=(x, y, z), major_radius=0.12, minor_radius=0.05, axis=axis),
        material=jelly,
        spacing=0.04,
        levels=1,
        velocity=(0.0, -0.5, 0.0),
        max_step=1 / 96,
        melt=melt,
        name=f"torus{k}",
    )
