"""A tower of six rigid cubes, each dropped a little off the one below,
settles and stands; then a heavy ball rolls in at 3 m/s, knocks out its
base and brings it down.

    meltburn run examples/cube_stack.py --frames 72 --out out/stack
    meltburn preview out/stack
"""

import meltburn as mb

scene = mb.Scene(lower=(-3.5, 0.0, -1.0), upper=(1.5, 1.5, 1.0), resolution=(50, 15, 20))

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

# Rolling without slipping (angular speed v / r), it reaches the tower after
# about a second, once the cubes have settled.
radius, speed = 0.1, 3.0
scene.add_rigid(
    mb.shapes.sphere((-3.2, radius, 0.0), radius),
    material=mb.Rigid(density=3000, friction=0.6),
    velocity=(speed, 0.0, 0.0),
    angular_velocity=(0.0, 0.0, -speed / radius),
    name="ball",
)
