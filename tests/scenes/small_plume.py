"""A small plume past a ball, quick enough for tests (12 x 24 x 12 cells)."""

import meltburn as mb

scene = mb.Scene(lower=(0, 0, 0), upper=(0.5, 1.0, 0.5), resolution=(12, 24, 12), cfl=2.0)
scene.add_obstacle(mb.shapes.sphere((0.22, 0.45, 0.25), 0.09))
scene.add_smoke_source(
    mb.shapes.box((0.18, 0.0, 0.18), (0.32, 0.08, 0.32)),
    density=1.0,
    temperature=650.0,
    velocity=(0.0, 0.4, 0.0),
)
