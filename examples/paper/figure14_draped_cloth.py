"""After the paper's Figure 14: burning cloth draped over a figurine. A
square of cloth falls onto Spot the cow (Keenan Crane's, CC0; read from
``../shared/data/spot.obj`` beside the project, or a capsule where that is
absent; the paper's figure is an armadillo), drapes over it, and 0.3 s in
is lit at a corner; its flame shows once the cloth there burns through,
0.5 s later, and climbs over the figure.

At ``scale=1`` this is the paper's size: a grid of 89 x 122 x 78 cells and
a cloth of about 18K triangles (the paper's 18K), on a lattice of 1.1 cm
refined once along the front.

    meltburn run examples/paper/figure14_draped_cloth.py --set scale=0.27 \
        --frames 48 --out out/fig14
    meltburn preview out/fig14

``scale`` shrinks the grid (0.27 is 24 x 33 x 21 cells) and coarsens the
cloth with it, down to a 3.5 cm lattice.
"""

from pathlib import Path

import meltburn as mb

SPOT = Path(__file__).resolve().parents[3] / "shared" / "data" / "spot.obj"


def figure(middle: float) -> mb.shapes.Shape:
    """Spot, 0.5 m high, standing on the floor at the middle of the room,
    ``middle`` the room's middle in depth."""
    if SPOT.exists():
        # In its own units Spot spans y from -0.737 to 0.954 and z from
        # -0.669 to 1.049.
        size = 0.3
        return mb.shapes.mesh(SPOT, scale=size, translate=(0.5, 0.737 * size, middle - 0.19 * size))
    return mb.shapes.capsule((0.5, 0.15, middle - 0.2), (0.5, 0.15, middle + 0.2), 0.15)


def build(scale: float = 1.0) -> mb.Scene:
    """The scene at ``scale`` of the paper's grid."""
    if not scale > 0:
        raise ValueError(f"scale must be positive, got {scale}")
    # 1 m wide, about 1.37 m high and 0.88 m deep (the paper's proportions),
    # open above.
    cells = max(round(89 * scale), 8)
    high, deep = round(cells * 122 / 89), round(cells * 78 / 89)
    spacing = min(0.011 / scale, 0.035)
    scene = mb.Scene(
        lower=(0, 0, 0),
        upper=(1, high / cells, deep / cells),
        resolution=(cells, high, deep),
        walls={"y+": "open"},
    )
    middle = 0.5 * deep / cells
    scene.add_obstacle(figure(middle))
    # 0.7 m square, facing up, just above the figure.
    cloth = scene.add_shell(
        mb.shapes.sheet((0.5, 0.56, middle), (0.7, 0.7), spacing),
        burn=mb.Burn(ignition_temperature=500.0, heating=2.0, burn_time=0.5, fuel_yield=0.05),
        spacing=spacing,
        levels=1,
        name="cloth",
    )
    # One corner of it is lit once it has draped.
    corner = middle - 0.3
    scene.add_ignition(
        mb.shapes.box((0.1, 0.5, corner - 0.1), (0.25, 0.6, corner + 0.05)), shell=cloth, time=0.3
    )
    return scene


params = mb.params(scale=1.0)
scene = build(params.scale)
