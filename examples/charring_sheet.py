"""A sheet hung from its top edge against a hot ball (1200 K) chars where the
ball touches it: each vertex heats toward the air around it, ignites at
500 K and is burnt through 0.4 s later. The preview draws fresh cloth in its
colour, the alight rim orange and the charred disc dark.

    meltburn run examples/charring_sheet.py --frames 24 --out out/charring_sheet
    meltburn preview out/charring_sheet
"""

import meltburn as mb

scene = mb.Scene(lower=(0, 0, 0), upper=(1, 1, 1), resolution=16)

# 0.6 m square, facing z, vertices 2 cm apart, held along its top edge.
sheet = mb.shapes.sheet((0.5, 0.6, 0.5), (0.6, 0.6), 0.02, normal="z")
scene.add_shell(
    sheet,
    pinned=mb.shapes.box((0, 0.85, 0), (1, 1, 1)),
    burn=mb.Burn(ignition_temperature=500.0, heating=3.0, burn_time=0.4),
    name="paper",
)

# The hot ball: a region held at 1200 K, reaching through the sheet's lower left.
scene.add_heat(mb.shapes.sphere((0.35, 0.4, 0.5), 0.15), 1200.0)
