"""A square of cloth falls onto a ball and drapes over it, folding onto
itself without passing through.

    meltburn run examples/cloth_drape.py --frames 48 --out out/cloth
    meltburn preview out/cloth
"""

import meltburn as mb

scene = mb.Scene(lower=(-0.6, 0.0, -0.6), upper=(0.6, 1.0, 0.6), resolution=24)

# The ball the cloth falls on: a static obstacle.
scene.add_obstacle(mb.shapes.sphere(center=(0.0, 0.3, 0.0), radius=0.2))

# A 0.8 m square of light fabric, 2 cm between vertices, 10 cm above the ball.
scene.add_shell(
    mb.shapes.sheet(center=(0.0, 0.6, 0.0), size=(0.8, 0.8), spacing=0.02),
    material=mb.Cloth(youngs_modulus=5e6, thickness=5e-4, density=300, mass_damping=0.2),
    max_step=1 / 240,
)
