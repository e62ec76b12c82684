"""The paper's Figure 1: a sheet held at its four corners catches fire, lit
at its lower edge and at its top corners. The flame climbs it; where the
material burns through it goes, and the sheet tears. When the top corners
have burnt away from the rest, what is left of the sheet falls, still
alight.

At ``scale=1`` this is the paper's size: a grid of 121 x 193 x 121 cells
and a sheet of about 13K triangles (the paper's 13K). The sheet is meshed
in material space: a lattice of 1.33 cm squares, refined twice along the
burning front, where each vertex heats toward the air around it (at 1.5
per second), ignites at 500 K and is burnt through 0.5 s later. The
preview draws fresh cloth in its colour, the burning part orange and what
is charred dark; the flame glows.

    meltburn run examples/paper/figure01_falling_sheet.py --set scale=0.2 \
        --frames 48 --out out/fig01
    meltburn preview out/fig01

``scale`` shrinks the grid (0.2 is 24 x 38 x 24 cells, minutes on a laptop)
and coarsens the sheet with it, down to 4 cm squares.
"""

import meltburn as mb


def build(scale: float = 1.0, flame_speed: float = 0.5) -> mb.Scene:
    """The scene at ``scale`` of the paper's grid, the fuel the sheet gives
    off burning at ``flame_speed`` (m/s)."""
    if not scale > 0:
        raise ValueError(f"scale must be positive, got {scale}")
    # 1 m wide and deep and about 1.6 m high (the paper's proportions), open
    # above for the hot products to leave.
    cells = max(round(121 * scale), 8)
    high = round(cells * 193 / 121)
    spacing = min(0.0133 / scale, 0.04)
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


params = mb.params(scale=1.0, flame_speed=0.5)
scene = build(params.scale, params.flame_speed)
