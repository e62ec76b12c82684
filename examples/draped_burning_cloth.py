"""After the paper's Figure 14: burning cloth draped over a figurine. A
square of cloth falls onto Spot the cow (Keenan Crane's, CC0; read from
``../shared/data/spot.obj`` beside the project, or a capsule where that is
absent), drapes over it, and 0.3 s in is lit at a corner; its flame shows
once the cloth there burns through, 0.5 s later, and climbs over the
figure. By 2 s half the cloth is alight and a quarter of it has burnt away
(24 x 29 x 24 cells; the paper's grid was 89 x 122 x 78, 18K triangles).

    meltburn run examples/draped_burning_cloth.py --frames 48 --out out/draped
    meltburn preview out/draped
"""

from pathlib import Path

import meltburn as mb

SPOT = Path(__file__).resolve().parent.parent.parent / "shared" / "data" / "spot.obj"


def figure() -> mb.shapes.Shape:
    """Spot, 0.5 m high, standing on the floor at the middle of the room."""
    if SPOT.exists():
        # In its own units Spot spans y from -0.737 to 0.954 and z from
        # -0.669 to 1.049.
        scale = 0.3
        return mb.shapes.mesh(SPOT, scale=scale, translate=(0.5, 0.737 * scale, 0.5 - 0.19 * scale))
    return mb.shapes.capsule((0.5, 0.15, 0.3), (0.5, 0.15, 0.7), 0.15)


def build(cells: int = 24, spacing: float = 0.035) -> mb.Scene:
    """The scene on a grid ``cells`` wide, the cloth on a lattice of
    ``spacing`` (m)."""
    high = round(cells * 1.2)
    scene = mb.Scene(
        lower=(0, 0, 0),
        upper=(1, high / cells, 1),
        resolution=(cells, high, cells),
        walls={"y+": "open"},
    )
    scene.add_obstacle(figure())
    # 0.7 m square, facing up, just above the figure.
    cloth = scene.add_shell(
        mb.shapes.sheet((0.5, 0.56, 0.5), (0.7, 0.7), spacing),
        burn=mb.Burn(ignition_temperature=500.0, heating=2.0, burn_time=0.5, fuel_yield=0.05),
        spacing=spacing,
        levels=1,
        name="cloth",
    )
    # One corner of it is lit once it has draped.
    scene.add_ignition(mb.shapes.box((0.1, 0.5, 0.1), (0.25, 0.6, 0.25)), shell=cloth, time=0.3)
    return scene


params = mb.params(cells=24, spacing=0.035)
scene = build(params.cells, params.spacing)
