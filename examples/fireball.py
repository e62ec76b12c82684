"""A ball of gaseous fuel, lit at its centre, burns outward and inward at once,
expands into a fireball and rises as a mushroom of hot smoke.

    meltburn run examples/fireball.py --frames 48 --out out/fireball
    meltburn preview out/fireball
"""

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
    fire=mb.Fire(flame_speed=0.3, burnt_density=0.25, smoke_yield=0.4),
)

# A ball of fuel 0.36 m across near the floor, lit in a small ball at its centre.
scene.add_fuel(mb.shapes.sphere(center=(0.5, 0.35, 0.5), radius=0.18))
scene.add_ignition(mb.shapes.sphere(center=(0.5, 0.35, 0.5), radius=0.05))
