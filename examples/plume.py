"""A hot smoke plume rising past a ball and a slab: the scene of `meltburn demo`
(built in meltburn/demo.py, which reads as a scene file).

    meltburn run examples/plume.py --frames 48 --out out/plume
    meltburn preview out/plume
"""

from meltburn.demo import plume_scene

# 40 cells across the 1 m width: 2.5 cm cells. Raise it for finer smoke.
scene = plume_scene(resolution=40)
