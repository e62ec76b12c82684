"""A tower of rigid cubes, each dropped a little off the one below, settles
and stands; a heavy ball thrown at it knocks it down.

    meltburn run examples/cube_stack.py --frames 72 --out out/stack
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

# A heavy ball rolls in along the floor and reaches the tower after it has
# settled, about a second in.
scene.add_rigid(
    mb.shapes.sphere(center=(1.3, 0.1, 0.0), radius=0.1),
    material=mb.Rigid(density=3000, restitution=0.3),
    velocity=(-1.2, 0.0, 0.0),
)
