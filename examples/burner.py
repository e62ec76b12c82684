"""A jet flame: a burner on the floor injects gaseous fuel that burns in a thin
blue core; the hot products rise, glow and cool into smoke.

    meltburn run examples/burner.py --frames 48 --out out/burner
    meltburn preview out/burner
"""

import meltburn as mb

# 0.6 m x 1.2 m x 0.6 m of air, open above, 1.25 cm cells.
scene = mb.Scene(
    lower=(0.0, 0.0, 0.0),
    upper=(0.6, 1.2, 0.6),
    resolution=48,
    walls={"y+": "open"},
    gas=mb.Gas(vorticity=0.3),
    fire=mb.Fire(flame_speed=0.5, max_temperature=2000.0, cooling=5000.0, smoke_yield=0.05),
)

# The nozzle: a cylinder 4 cm across, fuel leaving its surface at 3 m/s.
scene.add_fuel_source(
    mb.shapes.cylinder(center=(0.3, 0.04, 0.3), radius=0.04, height=0.05), rate=3.0
)
