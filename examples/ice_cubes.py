"""Ice cubes dropped into a tank of water splash in, bob and float with a
tenth of their height above the surface (the paper's Figure 13, before they
melt): rigid bodies coupled two ways with the liquid.

    meltburn run examples/ice_cubes.py --frames 72 --out out/ice_cubes
    meltburn preview out/ice_cubes
"""

import meltburn as mb

# A closed tank 0.8 m square, open at the top, 2 cm cells.
scene = mb.Scene(
    lower=(0.0, 0.0, 0.0),
    upper=(0.8, 0.8, 0.8),
    resolution=40,
    walls={"y+": "open"},
)

# Water 0.3 m deep.
scene.add_liquid(mb.shapes.box(lower=(0.0, 0.0, 0.0), upper=(0.8, 0.3, 0.8)))

# Four cubes of ice (900 kg/m^3) of 10 cm, dropped from different heights,
# tumbling.
ice = mb.Rigid(density=900.0)
for (x, y, z), spin in [
    ((0.25, 0.45, 0.3), (2.0, 0.0, 1.0)),
    ((0.55, 0.55, 0.3), (0.0, 1.0, -2.0)),
    ((0.3, 0.65, 0.55), (-1.5, 0.5, 0.0)),
    ((0.58, 0.42, 0.58), (0.0, -1.0, 1.5)),
]:
    scene.add_rigid(
        mb.shapes.box((x - 0.05, y - 0.05, z - 0.05), (x + 0.05, y + 0.05, z + 0.05)),
        material=ice,
        angular_velocity=spin,
    )
