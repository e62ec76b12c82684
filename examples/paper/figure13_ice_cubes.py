"""Ice cubes dropped into a tank of warm water splash in, bob, float with a
tenth of their height above the surface and melt (the paper's Figure 13):
rigid bodies coupled two ways with the liquid, melting where the water
touches them.

The paper's caption gives no grid that survives in our copy of its text;
``scale=1`` is 101^3 cells over a tank 0.8 m square, Figure 8's width in
cells.

    meltburn run examples/paper/figure13_ice_cubes.py --set scale=0.4 \
        --frames 72 --out out/fig13
    meltburn preview out/fig13

``scale`` shrinks the grid (0.4 is 40^3 cells).

The run writes, beside the frames, ``melt.csv``: per frame the ice's volume,
what it has lost, what its particles carried into the water, and the water's
gain.
"""

import meltburn as mb


def build(scale: float = 1.0) -> mb.Scene:
    """The scene at ``scale`` of the grid."""
    if not scale > 0:
        raise ValueError(f"scale must be positive, got {scale}")
    # A tank 0.8 m square, open at the top, in air at -5 C.
    cells = max(round(101 * scale), 8)
    scene = mb.Scene(
        lower=(0.0, 0.0, 0.0),
        upper=(0.8, 0.8, 0.8),
        resolution=cells,
        walls={"y+": "open"},
        gas=mb.Gas(ambient_temperature=268.0),
    )

    # Warm water, 25 C, 0.3 m deep.
    scene.add_liquid(mb.shapes.box(lower=(0.0, 0.0, 0.0), upper=(0.8, 0.3, 0.8)), temperature=298.0)

    # Four cubes of ice (900 kg/m^3) of 10 cm, dropped from different heights,
    # tumbling. Ice melts at 0 C, 0.6 mm/s for every kelvin the water around it is
    # warmer: 1.5 cm/s in this water, nothing in the cold air.
    ice = mb.Rigid(density=900.0)
    melt = mb.Melt(melt_temperature=273.0, coefficient=6e-4)
    for (x, y, z), spin in [
        ((0.25, 0.45, 0.3), (2.0, 0.0, 1.0)),
        ((0.55, 0.55, 0.3), (0.0, 1.0, -2.0)),
        ((0.3, 0.65, 0.55), (-1.5, 0.5, 0.0)),
        ((0.58, 0.42, 0.58), (0.0, -1.0, 1.5)),
    ]:
        scene.add_rigid(
            mb.shapes.box((x - 0.05, y - 0.05, z - 0.05), (x + 0.05, y + 0.05, z + 0.05)),
            material=ice,
            angular_velocity=spin,
            melt=melt,
            levels=1,
        )
    # Previews look down into the tank from above its front edge.
    scene.set_camera(eye=(0.75, 1.25, 1.45), target=(0.4, 0.28, 0.4), vertical_fov=38, aspect=0.75)
    return scene


params = mb.params(scale=1.0)
scene = build(params.scale)
