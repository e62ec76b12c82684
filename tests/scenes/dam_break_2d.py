"""A 2D dam break: a column of water collapses across a closed tank (quick
enough for tests)."""

import meltburn as mb

scene = mb.Scene(lower=(0, 0), upper=(1, 0.5), resolution=(40, 20), walls="closed")
scene.add_liquid(mb.shapes.rectangle((0, 0), (0.3, 0.4)))
scene.add_obstacle(mb.shapes.disk((0.6, 0.08), 0.06))
