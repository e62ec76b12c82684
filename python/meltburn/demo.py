"""The default scene: a hot smoke plume rising past a sphere and a box."""

from __future__ import annotations

from . import shapes
from .scene import Gas, Scene


def plume_scene(resolution: int = 40) -> Scene:
    """A 1 m x 2 m x 1 m column of air, open at the top. A disk-shaped burner on
    the floor emits smoke at 700 K; the plume rises into a ball that sits off its
    axis, parts around it, and meets a slab higher up on the other side.

    ``resolution`` is the number of cells across the 1 m width (the height gets
    twice as many).
    """
    scene = Scene(
        lower=(0.0, 0.0, 0.0),
        upper=(1.0, 2.0, 1.0),
        resolution=(resolution, 2 * resolution, resolution),
        walls={"y+": "open"},
        gas=Gas(vorticity=0.25),
        cfl=2.0,
    )
    scene.add_obstacle(shapes.sphere(center=(0.44, 0.75, 0.5), radius=0.15))
    scene.add_obstacle(shapes.box(lower=(0.52, 1.3, 0.28), upper=(0.86, 1.4, 0.72)))
    scene.add_smoke_source(
        shapes.cylinder(center=(0.5, 0.06, 0.5), radius=0.12, height=0.08, axis="y"),
        density=1.0,
        temperature=700.0,
        velocity=(0.0, 0.6, 0.0),
    )
    return scene
