"""A jet flame: a burner on the floor injects gaseous fuel that burns in a thin
blue core; the hot products rise, glow and cool into smoke.

    meltburn run examples/burner.py --frames 48 --out out/burner
    meltburn preview out/burner
"""

import meltburn as mb

# 0.6 m x 1.2 m x 0.6 m of air, 80 cells up, 1.5 cm cells, open all round but
# the floor: the room's air comes in from the sides, as around a burner in the
# open. Closed sides made the rising products draw their air down through the
# top and back down the walls, and in a second the floor's gas was at 1050 K.
scene = mb.Scene(
    lower=(0.0, 0.0, 0.0),
    upper=(0.6, 1.2, 0.6),
    resolution=80,
    walls={"y+": "open", "x-": "open", "x+": "open", "z-": "open", "z+": "open"},
    # Buoyancy per kelvin: the products at 2000 K rise at about 0.85 g, what
    # gas of a fifth of the air's density weighs against the air it displaces.
    gas=mb.Gas(vorticity=0.3, thermal_expansion=5e-4),
    fire=mb.Fire(flame_speed=0.5, max_temperature=2000.0, cooling=5000.0, smoke_yield=0.05),
)

# The nozzle: a flat disc 10 cm across and 2 cm high on the floor, fuel
# leaving its top straight up at 1 m/s. Along its surface's normals, fuel
# also left its rim sideways, along the floor, and the flame spread over it.
nozzle = mb.shapes.cylinder(center=(0.3, 0.01, 0.3), radius=0.05, height=0.02)
scene.add_fuel_source(nozzle, rate=1.0, direction=(0.0, 1.0, 0.0))
