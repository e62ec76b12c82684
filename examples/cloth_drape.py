"""A square of cloth falls onto a ball and drapes over it, folding without
passing through it or itself.

    meltburn run examples/cloth_drape.py --frames 48 --out out/cloth
    meltburn preview out/cloth
"""

import meltburn as mb

scene = mb.Scene(lower=(-0.6, 0.0, -0.6), upper=(0.6, 1.0, 0.6), resolution=24)

# The ball the cloth falls on: a static obstacle.
scene.add_obstacle(mb.shapes.sphere(center=(0.0, 0.3, 0.0), radius=0.15))

# A half-metre square of light fabric (the default mb.Cloth), 2.5 cm between
# vertices, 5 cm above the ball.
scene.add_shell(
    mb.shapes.sheet(center=(0.0, 0.5, 0.0), size=(0.5, 0.5), spacing=0.025),
    material=mb.Cloth(),
)
