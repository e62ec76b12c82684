"""A light box dropped tumbling into a small tank of water (quick enough for tests)."""

import meltburn as mb

scene = mb.Scene(lower=(0, 0, 0), upper=(0.6, 0.6, 0.6), resolution=12, walls="closed")
scene.add_liquid(mb.shapes.box((0, 0, 0), (0.6, 0.25, 0.6)))
scene.add_rigid(
    mb.shapes.box((0.2, 0.35, 0.22), (0.38, 0.45, 0.36)),
    material=mb.Rigid(density=500.0),
    angular_velocity=(2.0, 0.0, 3.0),
    name="box",
)
