"""A jet flame: a burner on the floor injects gaseous fuel that burns in a thin
blue core; the hot products rise, glow and cool into smoke.

    meltburn run examples/burner.py --frames 48 --out out/burner
    meltburn preview out/burner
"""

import meltburn as mb

# 0.6 m x 1.2 m x 0.6 m of air, open above: 80 cells up, 1.5 cm cells.
scene = mb.Scene(
    lower=(0.0, 0.0, 0.0),
    upper=(0.6, 1.2, 0.6),
    resolution=80,
    walls={"y+": "open"},
    # Buoyancy per kelvin: the products at 2000 K rise at about 0.85 g, what
    # gas of a fifth of the air's density weighs against the air it displaces.
    gas=mb.Gas(vorticity=0.3, thermal_expansion=5e-4),
    fire=mb.Fire(flame_speed=0.5, max_temperature=2000.0, cooling=5000.0, smoke_yield=0.05),
)

# The nozzle: a cylinder 8 cm across, fuel leaving its surface at 1 m/s.
nozzle = mb.shapes.cylinder(center=(0.3, 0.05, 0.3), radius=0.04, height=0.06)
scene.add_fuel_source(nozzle, rate=1.0)
