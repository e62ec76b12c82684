"""An elastic torus thrown onto the ground bounces, then rolls away (the
paper's Figure 7, before it melts).

    meltburn run examples/torus.py --frames 48 --out out/torus
    meltburn preview out/torus
"""

import meltburn as mb

# A room 3 m long; the solids meet its closed floor and walls.
scene = mb.Scene(lower=(-0.5, 0.0, -0.75), upper=(2.5, 1.5, 0.75), resolution=32)

# A jelly torus standing like a wheel, thrown forward and spinning backward a
# little, so it skids before it rolls.
scene.add_deformable(
    mb.shapes.torus(center=(0.0, 0.8, 0.0), major_radius=0.25, minor_radius=0.1, axis="z"),
    material=mb.Elastic(youngs_modulus=1e6, poisson_ratio=0.3, density=1000),
    spacing=0.04,
    velocity=(1.5, 0.0, 0.0),
    angular_velocity=(0.0, 0.0, 2.0),
    max_step=1 / 48,
)
