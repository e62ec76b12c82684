"""A flag on a pole in a stream of smoke: the wind's pressure across the
cloth blows it round and out downstream within half a second, and the smoke
parts around it without passing through (a sheet coupled two ways with the
gas; Guendelman et al. 2005). Once it lies along the wind the flow presses
on it little (it is inviscid here: no skin friction), and the flag sags
toward the foot of the pole.

    meltburn run examples/flag.py --frames 48 --out out/flag
    meltburn preview out/flag
"""

import numpy as np

import meltburn as mb

# A wind tunnel 2 m long, open at both ends and at the top, 3 cm cells.
scene = mb.Scene(
    lower=(0.0, 0.0, 0.0),
    upper=(2.0, 1.0, 1.0),
    resolution=(64, 32, 32),
    walls={"x-": "open", "x+": "open", "y+": "open"},
)

# The wind: clear air blown in at 4 m/s over the whole inlet, with streaks
# of smoke in it to show the flow.
inlet = ((0.0, 0.05, 0.05), (0.08, 0.95, 0.95))
scene.add_smoke_source(
    mb.shapes.box(*inlet), density=0.0, temperature=293.15, velocity=(4.0, 0.0, 0.0)
)
for y in (0.55, 0.7, 0.85):
    for z in (0.3, 0.45, 0.6, 0.75):
        scene.add_smoke_source(
            mb.shapes.box((0.0, y - 0.02, z - 0.02), (0.08, y + 0.02, z + 0.02)),
            density=0.4,
            temperature=293.15,
            velocity=(4.0, 0.0, 0.0),
        )

# The pole, a static obstacle.
scene.add_obstacle(mb.shapes.box((0.48, 0.0, 0.48), (0.54, 0.95, 0.54)))

# A 0.6 m by 0.4 m flag of light fabric held along the pole from its top
# down, turned 35 degrees out of the wind about the pole: the wind catches it
# and blows it round downstream.
flat = mb.shapes.sheet(center=(0.85, 0.7, 0.51), size=(0.6, 0.4), spacing=0.025, normal="z")
turn = np.radians(35.0)
pole = np.array([0.55, 0.0, 0.51])
offset = flat.vertices - pole
turned = offset.copy()
turned[:, 0] = np.cos(turn) * offset[:, 0] - np.sin(turn) * offset[:, 2]
turned[:, 2] = np.sin(turn) * offset[:, 0] + np.cos(turn) * offset[:, 2]
scene.add_shell(
    mb.shapes.surface((turned + pole, flat.triangles)),
    material=mb.Cloth(),
    pinned=mb.shapes.box((0.54, 0.49, 0.49), (0.56, 0.91, 0.53)),
    self_collision=False,
)
