"""A dam break: a column of water collapses across a tank and splashes over a
rock and up the far wall.

    meltburn run examples/dam_break.py --frames 48 --out out/dam_break
    meltburn preview out/dam_break
"""

import meltburn as mb

# A closed tank 1.2 m long, 0.5 m high and 0.5 m deep, 2.5 cm cells.
scene = mb.Scene(
    lower=(0.0, 0.0, 0.0),
    upper=(1.2, 0.5, 0.5),
    resolution=(48, 20, 20),
    walls="closed",
    liquid=mb.Liquid(density=1000.0),
)

# The water column held against the left wall: 0.35 m wide, 0.4 m high.
scene.add_liquid(mb.shapes.box(lower=(0.0, 0.0, 0.0), upper=(0.35, 0.4, 0.5)))

# A rock in the water's way.
scene.add_obstacle(mb.shapes.sphere(center=(0.75, 0.02, 0.25), radius=0.1))
