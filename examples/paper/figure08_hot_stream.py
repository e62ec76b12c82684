"""Ten ice cubes heaped in a tank are melted by a stream of hot water poured
onto them (the paper's Figure 8): rigid bodies that tumble into a heap,
float up as the tank fills, jostle and melt where the hot water runs over
them, the water carrying its heat (the paper's Figure 9 draws that
temperature).

At ``scale=1`` this is the paper's grid, 101 x 201 x 101 cells over a tank
0.6 m square and 1.2 m tall.

    meltburn run examples/paper/figure08_hot_stream.py --set scale=0.3 \
        --frames 48 --out out/fig08
    meltburn preview out/fig08

``scale`` shrinks the grid (0.3 is 30 x 60 x 30 cells). The run writes
``melt.csv`` beside the frames, and each frame's ``.vti`` holds the
temperature the ice feels (``temperature``, K).
"""

import meltburn as mb


def build(scale: float = 1.0) -> mb.Scene:
    """The scene at ``scale`` of the paper's grid."""
    if not scale > 0:
        raise ValueError(f"scale must be positive, got {scale}")
    # A tank 0.6 m square and 1.2 m tall, open at the top, in air at 0 C.
    cells = max(round(101 * scale), 8)
    high = round(cells * 201 / 101)
    scene = mb.Scene(
        lower=(0.0, 0.0, 0.0),
        upper=(0.6, 0.6 * high / cells, 0.6),
        resolution=(cells, high, cells),
        walls={"y+": "open"},
        gas=mb.Gas(ambient_temperature=273.0),
    )

    # Ten cubes of ice (900 kg/m^3) of 8 cm, dropped in three layers onto the
    # floor and turned a little each, so that they tumble into a heap, then float
    # and jostle as the tank fills.
    ice = mb.Rigid(density=900.0, friction=0.3)
    melt = mb.Melt(melt_temperature=273.0, coefficient=3e-4)  # 2.4 cm/s in 80 K water
    half = 0.04
    layers = [
        (0.05, [(0.22, 0.22), (0.38, 0.22), (0.22, 0.38), (0.38, 0.38)]),
        (0.16, [(0.30, 0.18), (0.18, 0.31), (0.42, 0.30), (0.31, 0.43)]),
        (0.27, [(0.255, 0.30), (0.355, 0.31)]),
    ]
    for k, (y, places) in enumerate(layers):
        for n, (x, z) in enumerate(places):
            spin = ((-1) ** n * 1.5, 0.5 * k, (-1) ** k * 1.0)
            scene.add_rigid(
                mb.shapes.box((x - half, y - half, z - half), (x + half, y + half, z + half)),
                material=ice,
                angular_velocity=spin,
                melt=melt,
                levels=1,
                name=f"ice{4 * k + n}" if k < 2 else f"ice{8 + n}",
            )

    # A jet of water at 80 C, 8 cm across, pouring down onto the heap at 1.5 m/s.
    scene.add_liquid_source(
        mb.shapes.cylinder(center=(0.3, 0.78, 0.3), radius=0.04, height=0.04),
        velocity=(0.0, -1.5, 0.0),
        temperature=353.0,
    )
    # Previews look down at the heap from in front of the tank, 0.9 m up.
    scene.set_camera(eye=(0.85, 0.9, 1.5), target=(0.3, 0.3, 0.3), vertical_fov=40, aspect=0.9)
    return scene


params = mb.params(scale=1.0)
scene = build(params.scale)
