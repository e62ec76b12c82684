"""Every kind of solid at once, in rising smoke: a box thrown tumbling, an
elastic ball, and a cloth pinned at two corners (small enough for tests)."""

import meltburn as mb

scene = mb.Scene(lower=(0, 0, 0), upper=(1, 1, 1), resolution=10, walls="closed", cfl=2.0)
scene.add_smoke_source(
    mb.shapes.box((0.4, 0.0, 0.4), (0.6, 0.1, 0.6)), temperature=500.0, velocity=(0, 0.5, 0)
)
scene.add_rigid(
    mb.shapes.box((0.15, 0.55, 0.15), (0.35, 0.7, 0.3)),
    material=mb.Rigid(density=400.0, restitution=0.5),
    velocity=(1.0, 1.0, 0.5),
    angular_velocity=(4.0, 7.0, 2.0),
    name="box",
)
scene.add_deformable(
    mb.shapes.sphere((0.7, 0.6, 0.7), 0.12),
    material=mb.Elastic(youngs_modulus=2e4, density=300.0),
    spacing=0.08,
    velocity=(-0.5, 0.0, 0.3),
    name="ball",
)
cloth = mb.shapes.sheet((0.5, 0.85, 0.5), (0.5, 0.5), spacing=0.05)
scene.add_shell(cloth, pinned=[0, 10], name="cloth")
