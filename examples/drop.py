"""A drop of water falls into a pool: the crown splash throws droplets that
rain back down.

    meltburn run examples/drop.py --frames 36 --out out/drop
    meltburn preview out/drop
"""

import meltburn as mb

# A closed basin 0.6 m square and 0.6 m high, 1.5 cm cells.
scene = mb.Scene(
    lower=(0.0, 0.0, 0.0),
    upper=(0.6, 0.6, 0.6),
    resolution=40,
    walls="closed",
)

# A pool 0.15 m deep, and a drop of 6 cm radius above it.
scene.add_liquid(mb.shapes.box(lower=(0.0, 0.0, 0.0), upper=(0.6, 0.15, 0.6)))
scene.add_liquid(mb.shapes.sphere(center=(0.3, 0.42, 0.3), radius=0.06))
