"""An elastic torus falls flat into a tank of water, throws up a splash and
floats, bobbing: an elastic volume coupled two ways with the liquid.

    meltburn run examples/torus_tank.py --frames 72 --out out/torus_tank
    meltburn preview out/torus_tank
"""

import meltburn as mb

# A tank 1 m square and 0.8 m high, open at the top, 2.5 cm cells.
scene = mb.Scene(
    lower=(0.0, 0.0, 0.0),
    upper=(1.0, 0.8, 1.0),
    resolution=40,
    walls={"y+": "open"},
)

# Water 0.3 m deep.
scene.add_liquid(mb.shapes.box(lower=(0.0, 0.0, 0.0), upper=(1.0, 0.3, 1.0)))

# A rubbery torus (600 kg/m^3: it floats) lying flat, tilted a little,
# released 0.25 m above the water.
scene.add_deformable(
    mb.shapes.torus(center=(0.5, 0.6, 0.5), major_radius=0.22, minor_radius=0.07, axis="y"),
    material=mb.Elastic(youngs_modulus=1e6, poisson_ratio=0.3, density=600),
    spacing=0.035,
    velocity=(0.0, -0.5, 0.0),
    angular_velocity=(0.6, 0.0, 0.0),
    max_step=1 / 96,
)
