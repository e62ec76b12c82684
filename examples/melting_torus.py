"""An elastic torus thrown onto the ground bounces and rolls while it melts at
a constant rate (the paper's Figure 7); its melt falls as liquid and pools.

    meltburn run examples/melting_torus.py --frames 48 --out out/melting_torus
    meltburn preview out/melting_torus

The run writes, beside the frames, ``melt.csv``: per frame the torus's volume,
what it has lost, what its particles carried into the liquid, and the
liquid's gain.
"""

import meltburn as mb

# A room 2 m long; the torus meets its closed floor and walls, and so does
# its melt.
scene = mb.Scene(lower=(-0.5, 0.0, -0.5), upper=(1.5, 1.0, 0.5), resolution=32)

# A jelly torus standing like a wheel, thrown forward and spinning backward a
# little, so it skids before it rolls, melting 3 cm a second all round.
scene.add_deformable(
    mb.shapes.torus(center=(0.0, 0.6, 0.0), major_radius=0.25, minor_radius=0.1, axis="z"),
    material=mb.Elastic(youngs_modulus=1e6, poisson_ratio=0.3, density=1000),
    spacing=0.04,
    levels=1,
    velocity=(1.2, 0.0, 0.0),
    angular_velocity=(0.0, 0.0, 2.0),
    max_step=1 / 48,
    melt=mb.Melt(rate=0.03),
    name="torus",
)
