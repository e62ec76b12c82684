"""A sheet hung from its top edge against a hot ball (1200 K) catches fire
where the ball touches it: each vertex heats toward the air around it,
ignites at 500 K and is burnt through 0.4 s later. Around its burning
vertices the sheet makes fuel gas (a twentieth of the mass burnt), whose
flame heats the cloth beside it, and the fire creeps outward from the
ball. The preview draws fresh cloth in its colour, the burning part orange
and what has burnt through dark.

    meltburn run examples/burning_sheet.py --frames 24 --out out/burning_sheet
    meltburn preview out/burning_sheet
"""

import meltburn as mb

# 1 m x 1.5 m x 1 m of air, open above for the hot products to leave.
scene = mb.Scene(lower=(0, 0, 0), upper=(1, 1.5, 1), resolution=24, walls={"y+": "open"})

# 0.6 m square, facing z, vertices 2 cm apart, held along its top edge.
sheet = mb.shapes.sheet((0.5, 0.6, 0.5), (0.6, 0.6), 0.02, normal="z")
scene.add_shell(
    sheet,
    pinned=mb.shapes.box((0, 0.85, 0), (1, 1, 1)),
    burn=mb.Burn(ignition_temperature=500.0, heating=3.0, burn_time=0.4, fuel_yield=0.05),
    name="paper",
)

# The hot ball: a region held at 1200 K, reaching through the sheet's lower left.
scene.add_heat(mb.shapes.sphere((0.35, 0.4, 0.5), 0.15), 1200.0)
