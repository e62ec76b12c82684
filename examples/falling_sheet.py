"""The paper's Figure 1: a sheet held at its four corners catches fire, lit
at its lower edge and at its top corners. The flame climbs it; where the
material burns through it goes, and the sheet tears. When the top corners
have burnt away from the rest, what is left of the sheet falls, still
alight.

The sheet is meshed in material space (``spacing``, ``levels``): a lattice
of 4 cm squares, refined twice along the burning front, where each vertex
heats toward the air around it (at 1.5 per second), ignites at 500 K and
is burnt through 0.5 s later. The preview draws fresh cloth in its colour,
the burning part orange and what is charred dark; the flame glows.

    meltburn run examples/falling_sheet.py --frames 48 --out out/falling_sheet
    meltburn preview out/falling_sheet

``--set cells=121 --set spacing=0.012`` is the paper's grid, 121 x 193 x
121, with about as many triangles as its 13K (``benches/burning.py``).
"""

import meltburn as mb


def build(cells: int = 24, spacing: float = 0.04, flame_speed: float = 0.5) -> mb.Scene:
    """The scene on a grid ``cells`` wide, its sheet on a lattice of
    ``spacing`` (m), the fuel it gives off burning at ``flame_speed`` (m/s)."""
    # 1 m wide and deep and about 1.6 m high (the paper's proportions), open
    # above for the hot products to leave.
    high = round(cells * 193 / 121)
    scene = mb.Scene(
        lower=(0, 0, 0),
        upper=(1, high / cells, 1),
        resolution=(cells, high, cells),
        walls={"y+": "open"},
        fire=mb.Fire(flame_speed=flame_speed),
    )
    # 0.6 m wide and 0.8 m high, facing z, held at its four corners.
    sheet = mb.shapes.sheet((0.5, 0.75, 0.5), (0.6, 0.8), spacing, normal="z")

    def corner(x: float, y: float) -> mb.shapes.Shape:
        return mb.shapes.box((x - 0.03, y - 0.03, 0.45), (x + 0.03, y + 0.03, 0.55))

    paper = scene.add_shell(
        sheet,
        pinned=mb.shapes.union(*(corner(x, y) for x in (0.2, 0.8) for y in (0.35, 1.15))),
        burn=mb.Burn(ignition_temperature=500.0, heating=1.5, burn_time=0.5, fuel_yield=0.05),
        spacing=spacing,
        levels=2,
        name="paper",
    )
    # Lit at the middle of its lower edge, and at its top corners.
    scene.add_ignition(mb.shapes.box((0.45, 0.33, 0.45), (0.55, 0.4, 0.55)), shell=paper)
    for x in (0.2, 0.8):
        scene.add_ignition(corner(x, 1.15), shell=paper)
    return scene


params = mb.params(cells=24, spacing=0.04, flame_speed=0.5)
scene = build(params.cells, params.spacing, params.flame_speed)
