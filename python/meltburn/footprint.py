"""How much memory a scene's run will take, estimated before it starts, so
that a wedge runs as many variants at once as the machine holds.

The estimate is a measured linear model (``benches/RESULTS.md``, "Memory of
a run"): peak resident memory of ``meltburn run`` is a fixed part (the
interpreter, numpy, VTK and the core) plus a part per grid cell that
depends on the fluid, plus a part per solid element. Counts of elements
are taken from the scene before anything is meshed: a volume meshed in
material space has about 12 tetrahedra per cube of its spacing (the BCC
lattice; Molino, Bridson, Teran and Fedkiw 2003), a sheet 4 triangles per
square, red refinement multiplying both along the boundary. The estimate
errs high by ``MARGIN``.
"""

from __future__ import annotations

import math

from .scene import Scene

MIB = 1 << 20
# Peak resident memory of a run of almost nothing: 88 to 116 MiB, and 80
# MiB more for writing its USD stage at the end (usd-core).
FIXED = 200 * MIB
# Bytes per grid cell, by fluid (measured at 16^3 to 64^3: 467, 671, 855).
PER_CELL = {"gas": 500, "fire": 700, "liquid": 900}
# Bytes per tetrahedron of an elastic volume (Newton's Hessian and its
# factor; measured 6.4 KB) and per triangle of a shell or rigid surface.
PER_TETRAHEDRON = 6_600
PER_TRIANGLE = 3_000
# A melting rigid body's material-space tetrahedron: no Hessian, only the
# mesh, its octree and its material particles.
PER_RIGID_TETRAHEDRON = 2_500
# BCC tetrahedra per cube of the lattice (each of a cube's 6 faces is an
# octahedron of 4, shared by 2 cubes), BCS triangles per square.
TETRAHEDRA_PER_CUBE = 12
TRIANGLES_PER_SQUARE = 4
MARGIN = 1.25


def _volume_and_area(shape: object) -> tuple[float, float] | None:
    """The shape's volume (m^3) and surface area (m^2); None where it cannot
    be meshed."""
    try:
        mesh = shape.to_mesh()  # type: ignore[attr-defined]
        volume, area = float(abs(mesh.volume)), float(mesh.area)
    except Exception:
        return None
    if not (math.isfinite(volume) and math.isfinite(area)):
        return None
    return volume, area


def _tetrahedra(scene: Scene, shape: object, spacing: float, levels: int) -> float:
    """Elements of ``shape`` meshed in material space: the lattice covers
    the shape grown by a spacing (the elements its boundary cuts), and red
    refinement splits those within two spacings of the boundary into 8 per
    level. A shape that cannot be measured (a 2D one, a failing mesh) is
    taken to fill the domain, wholly refined: an upper bound."""
    extent = [u - lo for lo, u in zip(scene.lower, scene.upper, strict=True)]
    if scene.dimension == 2:
        squares = math.prod(extent) / spacing**2
        return TRIANGLES_PER_SQUARE * squares * 4.0**levels
    measured = _volume_and_area(shape)
    if measured is None:
        return TETRAHEDRA_PER_CUBE * math.prod(extent) / spacing**3 * 8.0**levels
    volume, area = measured
    covered = volume + area * spacing
    boundary = min(1.0, 2.0 * area * spacing / max(covered, 1e-300))
    cubes = covered / spacing**3
    return TETRAHEDRA_PER_CUBE * cubes * (1.0 + boundary * (8.0**levels - 1.0))


def solid_elements(scene: Scene) -> tuple[float, float, float]:
    """Estimated tetrahedra of elastic volumes, tetrahedra of rigid bodies
    meshed in material space (melting ones) and triangles of the scene's
    solids."""
    tetrahedra = 0.0
    rigid_tetrahedra = 0.0
    triangles = 0.0
    for body in scene.deformables:
        tetrahedra += _tetrahedra(scene, body.shape, body.spacing, body.levels)
    for body in scene.rigids:
        if body.spacing is not None:
            rigid_tetrahedra += _tetrahedra(scene, body.shape, body.spacing, body.levels)
        else:
            try:
                triangles += len(body.shape.to_mesh().faces)  # type: ignore[attr-defined]
            except Exception:
                triangles += 5_000
    for shell in scene.shells:
        if shell.spacing is not None and shell.surface.chart is not None:
            width, height = shell.surface.chart.size
            squares = width * height / shell.spacing**2
            # Refinement follows the burning front and the outline: lines
            # across the sheet, about sqrt(squares) squares long each.
            share = min(1.0, 4.0 / math.sqrt(max(squares, 1.0)))
            triangles += TRIANGLES_PER_SQUARE * squares * (1.0 + share * (4.0**shell.levels - 1.0))
        else:
            triangles += len(shell.surface.triangles)
    return tetrahedra, rigid_tetrahedra, triangles


def estimate_memory(scene: Scene) -> int:
    """Peak resident memory, bytes, that a run of ``scene`` is expected to
    take (an estimate that errs high)."""
    cells = math.prod(scene.resolution)
    fluid = "liquid" if scene.has_liquid else "fire" if scene.has_fire else "gas"
    tetrahedra, rigid_tetrahedra, triangles = solid_elements(scene)
    total = (
        FIXED
        + PER_CELL[fluid] * cells
        + PER_TETRAHEDRON * tetrahedra
        + PER_RIGID_TETRAHEDRON * rigid_tetrahedra
        + PER_TRIANGLE * triangles
    )
    return int(MARGIN * total)
