"""A cloud of gaseous fuel, lit at its centre, burns from its lumpy surface and
from the inside at once, swells into a fireball and rises as hot smoke.

    meltburn run examples/fireball.py --frames 48 --out out/fireball
    meltburn preview out/fireball
"""

import math

import meltburn as mb

# 1 m x 1.5 m x 1 m of air, open above, 2.5 cm cells.
scene = mb.Scene(
    lower=(0.0, 0.0, 0.0),
    upper=(1.0, 1.5, 1.0),
    resolution=60,
    walls={"y+": "open"},
    # Buoyancy per kelvin: the products at 2000 K rise at about 0.85 g, what
    # gas of a fifth of the air's density weighs against the air it displaces.
    gas=mb.Gas(vorticity=0.3, thermal_expansion=5e-4),
    # A slow front (0.12 m/s) burns the cloud over 0.37 s, long enough for the
    # rising products to fold it; at 0.3 m/s it burnt in 0.12 s into an even
    # ball of products. Fast cooling keeps the glow close to the front.
    fire=mb.Fire(flame_speed=0.12, burnt_density=0.25, smoke_yield=0.4, cooling=8000.0),
)

# A released cloud is never a ball: a core 0.26 m across with eight puffs of
# 12 to 18 cm on its surface, spread on a golden-angle spiral.
centre = (0.5, 0.35, 0.5)
puffs = [mb.shapes.sphere(center=centre, radius=0.13)]
for k in range(8):
    height = 1.0 - 2.0 * (k + 0.5) / 8
    around = math.sqrt(1.0 - height * height)
    angle = k * math.pi * (3.0 - math.sqrt(5.0))
    offset = (around * math.cos(angle), height, around * math.sin(angle))
    puffs.append(
        mb.shapes.sphere(
            center=tuple(c + 0.13 * o for c, o in zip(centre, offset, strict=True)),
            radius=0.06 + 0.015 * (k % 3),
        )
    )
scene.add_fuel(mb.shapes.union(*puffs))
scene.add_ignition(mb.shapes.sphere(center=centre, radius=0.05))
