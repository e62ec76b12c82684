"""A tower of six rigid cubes, each dropped a little off the one below,
settles and stands.

    meltburn run examples/cube_stack.py --frames 48 --out out/stack
    meltburn preview out/stack
"""

import meltburn as mb

scene = mb.Scene(lower=(-1.0, 0.0, -1.0), upper=(1.5, 1.5, 1.0), resolution=(25, 15, 20))

side = 0.15
for level in range(6):
    low = level * side + 0.003 * (level + 1)
    shift = 0.01 * (-1) ** level
    scene.add_rigid(
        mb.shapes.box(
            lower=(shift - side / 2, low, -side / 2), upper=(shift + side / 2, low + side, side / 2)
        ),
        material=mb.Rigid(density=400, friction=0.6),
    )
