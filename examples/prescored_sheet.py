"""After the paper's Figure 12: a prescore, a level set given with the
sheet, marks part of it as inflammable. Here it is a ring 5 cm wide on a
sheet hung from its top edge. Lit at the ring's foot, the fire runs round
the ring and nowhere else, however hot the sheet beside it gets; the disc
inside burns free and falls out.

    meltburn run examples/prescored_sheet.py --frames 48 --out out/prescored_sheet
    meltburn preview out/prescored_sheet

``--set cells=121 --set spacing=0.0073`` is the paper's grid, 121 x 193 x 85,
with about its 37K triangles (``benches/burning.py``).
"""

import meltburn as mb


def build(cells: int = 24, spacing: float = 0.035) -> mb.Scene:
    """The scene on a grid ``cells`` wide, its sheet on a lattice of
    ``spacing`` (m)."""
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


params = mb.params(cells=24, spacing=0.035)
scene = build(params.cells, params.spacing)
