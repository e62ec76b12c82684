"""Material space, after Losasso et al. 2006, figures 4 and 6: a burning sheet's
outline and an elastic torus meshed on body-centred lattices, red-green refined
toward their boundaries, and the torus eroded as melting would erode it.

    python examples/material_space.py [OUT]      (default out/material)

Writes, into OUT:

* ``figure4.png``: the BCS lattice with the sheet's outline, the red-green mesh
  of the sheet (red and green triangles), and the quadtree on its vertices;
* ``sheet.vtu`` / ``sheet_surface.vtu``: the sheet's triangles and outline, with
  the prescore level set that marks the strip that can burn;
* ``torus_NN.vtu`` / ``torus_NN_surface.ply``: the torus's tetrahedra (level,
  green flag, level set) and its embedded surface, as it erodes at 2 cm/s.

Open the ``.vtu`` files in ParaView and the ``.ply`` files in Blender.
"""

import math
import sys
from pathlib import Path

import meltburn as mb
from meltburn.material_figure import material_figure

out = Path(sys.argv[1] if len(sys.argv) > 1 else "out/material")

# A sheet 1 m wide with a gabled top; the strip 0.3 < x < 0.45 can burn.
outline = mb.shapes.polygon([(0, 0), (1, 0), (1, 0.6), (0.5, 1.0), (0, 0.6)])
strip = mb.shapes.rectangle((0.3, -1.0), (0.45, 2.0))
sheet = mb.mesh.red_green(outline, spacing=0.1, levels=2, band=0.75, prescore=strip)
material_figure(sheet, out / "figure4.png")
sheet.write(out, name="sheet")
print(f"sheet: {len(sheet.elements())} triangles, area {sheet.volume():.4f} m^2 (exact 0.8)")

# A torus of ring radius 0.3 m and tube radius 0.1 m, finest elements 2.5 cm.
torus = mb.mesh.red_green(mb.shapes.torus((0, 0, 0), 0.3, 0.1), spacing=0.1, levels=2)
tube = 0.1
speed, dt = 0.02, 0.5
for frame in range(5):
    exact = 2 * math.pi**2 * 0.3 * tube**2
    quality = torus.quality()
    print(
        f"torus frame {frame}: {len(torus.elements())} tetrahedra, volume {torus.volume():.5f} m^3 "
        f"(exact {exact:.5f}), dihedral angles {quality['min_angle']:.1f} to "
        f"{quality['max_angle']:.1f} degrees, conforming {quality['conforming']}"
    )
    torus.write(out, name=f"torus_{frame:02d}")
    torus.erode(speed, dt)
    tube -= speed * dt
print(f"wrote {out}")
