"""A small burner: gaseous fuel injected at the floor burns into hot products
(quick enough for tests)."""

import meltburn as mb

scene = mb.Scene(lower=(0, 0, 0), upper=(0.5, 0.75, 0.5), resolution=(10, 15, 10))
scene.add_fuel_source(mb.shapes.box((0.2, 0.0, 0.2), (0.3, 0.05, 0.3)), rate=1.0)
scene.add_ignition(mb.shapes.box((0.15, 0.0, 0.15), (0.35, 0.15, 0.35)))
