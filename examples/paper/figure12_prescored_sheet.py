"""After the paper's Figure 12: a prescore, a level set given with the
sheet, marks part of it as inflammable. Here it is a ring 5 cm wide on a
sheet hung from its top edge. Lit at the ring's foot, the fire runs round
the ring and nowhere else, however hot the sheet beside it gets; the disc
inside burns free and falls out.

At ``scale=1`` this is the paper's size: a grid of 121 x 193 x 85 cells
and a sheet of about 37K triangles (the paper's 37K), on a lattice of
8 mm refined twice along the front.

    meltburn run examples/paper/figure12_prescored_sheet.py --set scale=0.2 \
        --frames 48 --out out/fig12
    meltburn preview out/fig12

``scale`` shrinks the grid (0.2 is 24 x 38 x 17 cells) and coarsens the
sheet with it, down to a 3.5 cm lattice.
"""

import meltburn as mb


def build(scale: float = 1.0) -> mb.Scene:
    """The scene at ``scale`` of the paper's grid."""
    if not scale > 0:
        raise ValueError(f"scale must be positive, got {scale}")
    cells = max(round(121 * scale), 8)
    spacing = min(0.008 / scale, 0.035)
    # 1 m wide, about 1.6 m high and 0.7 m deep (the paper's proportions),
    # open above.
    high, deep = round(cells * 193 / 121), round(cells * 85 / 121)
    scene = mb.Scene(
        lower=(0, 0, 0),
        upper=(1, high / cells, deep / cells),
        resolution=(cells, high, deep),
        walls={"y+": "open"},
    )
    # 0.7 m square, facing z, held along its top edge.
    centre = (0.5, 0.8, 0.5 * deep / cells)
    sheet = mb.shapes.sheet(centre, (0.7, 0.7), spacing, normal="z")
    ring = mb.shapes.difference(
        mb.shapes.cylinder(centre, 0.22, 0.2, axis="z"),
        mb.shapes.cylinder(centre, 0.17, 0.2, axis="z"),
    )
    paper = scene.add_shell(
        sheet,
        pinned=mb.shapes.box((0, 1.12, 0), (1, 1.2, 1)),
        burn=mb.Burn(
            ignition_temperature=500.0, heating=3.0, burn_time=0.3, fuel_yield=0.05, prescore=ring
        ),
        spacing=spacing,
        levels=2,
        name="paper",
    )
    # Lit where the ring passes lowest.
    scene.add_ignition(mb.shapes.box((0.45, 0.56, 0), (0.55, 0.62, 1)), shell=paper)
    return scene


params = mb.params(scale=1.0)
scene = build(params.scale)
