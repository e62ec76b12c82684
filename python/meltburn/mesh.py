"""Material space: BCS / BCC lattices, red-green meshes of shapes, their embedded
boundary, the matched quadtree / octree, and erosion (Losasso, Irving, Guendelman
and Fedkiw 2006, sections III and IV).

A solid is meshed in material space on a body-centred lattice (BCS triangles in
2D for shells, BCC tetrahedra in 3D for volumes), red refined toward its
boundary and made conforming by green refinement. The boundary is the zero
isocontour of a level set on the mesh vertices, extracted by marching
triangles / tetrahedra; elements wholly outside are not part of the solid. A
quadtree / octree whose nodes include every mesh vertex carries the level set
equations (erosion, reinitialisation)::

    import meltburn as mb

    torus = mb.mesh.red_green(mb.shapes.torus((0, 0, 0), 0.3, 0.1), spacing=0.1, levels=2)
    torus.elements().shape, torus.volume()
    torus.erode(speed=0.05, dt=0.1)          # melts 5 mm off the surface, remeshes
    torus.write("out/torus")                 # torus.vtu (tetrahedra) and surface.ply
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import meshio
import numpy as np
import trimesh

from . import _core
from ._validate import non_negative, positive, vector
from .output import atomic_path
from .shapes import MeshData, Shape

__all__ = [
    "Lattice",
    "MaterialMesh",
    "bcc_lattice",
    "bcs_lattice",
    "red_green",
]


@dataclass(frozen=True)
class Lattice:
    """An unrefined lattice: vertex positions ``(n, D)`` and simplices ``(m, D + 1)``."""

    vertices: np.ndarray
    elements: np.ndarray


def _lattice(lower: tuple[float, ...], cells: tuple[int, ...], spacing: float) -> Lattice:
    if len(cells) != len(lower) or any(int(c) != c or c < 1 for c in cells):
        raise ValueError(f"cells must be {len(lower)} positive whole numbers, got {cells!r}")
    vertices, elements = _core.lattice(list(lower), spacing, [int(c) for c in cells])
    return Lattice(vertices, elements)


def bcc_lattice(
    lower: tuple[float, float, float], cells: tuple[int, int, int], spacing: float
) -> Lattice:
    """The BCC lattice of ``cells`` cubes of side ``spacing`` from ``lower``: cube
    corners and centres, four tetrahedra in the octahedron around each inner face."""
    return _lattice(vector("lower", lower, 3), tuple(cells), positive("spacing", spacing, " m"))


def bcs_lattice(lower: tuple[float, float], cells: tuple[int, int], spacing: float) -> Lattice:
    """The BCS lattice of ``cells`` squares of side ``spacing`` from ``lower``:
    square corners and centres, four triangles per square."""
    return _lattice(vector("lower", lower, 2), tuple(cells), positive("spacing", spacing, " m"))


class MaterialMesh:
    """A red-green mesh of a solid in material space; see :func:`red_green`.

    Vertex arrays are numbered by row; rows are renumbered when the mesh changes
    (erosion), element arrays follow the same order as one another.
    """

    def __init__(self, core: _core.MaterialMesh) -> None:
        self._core = core

    @property
    def dimension(self) -> int:
        """2 (triangles) or 3 (tetrahedra)."""
        return int(self._core.dimension)

    @property
    def lattice(self) -> dict:
        """The lattice: ``origin``, level-0 ``spacing``, ``cells`` and ``levels``."""
        return dict(self._core.lattice())

    def vertices(self) -> np.ndarray:
        """Material positions of the vertices, ``(n, D)``."""
        return self._core.vertices()

    def phi(self) -> np.ndarray:
        """The level set at the vertices (negative inside), ``(n,)``."""
        return self._core.phi()

    def prescore(self) -> np.ndarray | None:
        """The prescore level set at the vertices, if one was given."""
        return self._core.prescore()

    def elements(self, include_outside: bool = False) -> np.ndarray:
        """Vertex rows of the elements holding material, ``(m, D + 1)``; with
        ``include_outside=True``, every element of the refined lattice."""
        return self._core.elements(include_outside)

    def levels(self, include_outside: bool = False) -> np.ndarray:
        """Refinement level of each element (0 for the lattice)."""
        return self._core.levels(include_outside)

    def green(self, include_outside: bool = False) -> np.ndarray:
        """Whether each element is a green child."""
        return self._core.green(include_outside)

    def surface(self) -> dict[str, np.ndarray]:
        """The embedded boundary: ``points``, ``faces`` (outward triangles in 3D,
        segments with the material on their left in 2D), and each point's mesh
        edge ``ends`` (two vertex rows) with its place ``t`` along it."""
        return dict(self._core.surface())

    def volume(self) -> float:
        """The material's volume (3D) or area (2D), exact for the level set."""
        return float(self._core.measure())

    def components(self) -> tuple[np.ndarray, int]:
        """The piece of each material element, and the number of pieces."""
        labels, count = self._core.components()
        return labels, int(count)

    def quality(self) -> dict:
        """Smallest and largest (dihedral) angle in degrees and whether the mesh
        conforms (every inner facet shared by exactly two elements)."""
        return dict(self._core.quality())

    def tree(self) -> dict[str, np.ndarray]:
        """The matched tree: ``nodes``, the vertex row at each node (``vertex``,
        -1 where a node is not a vertex), ``leaf_lower`` and ``leaf_side`` of the
        leaf cells, and the level set ``phi`` on the nodes."""
        return dict(self._core.tree())

    def erode(self, speed: float | np.ndarray, dt: float) -> dict:
        """Moves the boundary into the material at normal ``speed`` (m/s: one
        number, or one per tree node) for ``dt`` seconds, then remeshes. Returns
        the particles released (``released_positions``, ``released_radii``) and
        the numbers of vertices ``born`` and ``freed``."""
        if not isinstance(speed, np.ndarray):
            speed = non_negative("speed", speed)
        else:
            speed = np.ascontiguousarray(speed, dtype=np.float64)
        return dict(self._core.erode(speed, positive("dt", dt, " s")))

    def seed_particles(
        self, fluid_dx: float, per_cell: float = 8.0, depth: float | None = None, seed: int = 0
    ) -> None:
        """Seeds particles in the material within ``depth`` (default 3 fluid
        cells) of its boundary at ``per_cell`` per fluid cell, radii uniform in
        [0.1, 0.5] ``fluid_dx``; the same ``seed`` gives the same particles."""
        dx = positive("fluid_dx", fluid_dx, " m")
        band = 3.0 * dx if depth is None else positive("depth", depth, " m")
        self._core.seed_particles(positive("per_cell", per_cell), dx, band, int(seed))

    def particles(self) -> dict[str, np.ndarray]:
        """The particles still in the material: ``positions`` and ``radii``."""
        return dict(self._core.particles())

    def write(self, folder: str | Path, name: str = "material") -> dict[str, Path]:
        """Writes ``name.vtu`` (the elements holding material, with their level,
        green flag and the vertex level set) and ``name_surface.ply`` (3D) or
        ``name_surface.vtu`` (2D, segments) into ``folder``."""
        out = Path(folder)
        out.mkdir(parents=True, exist_ok=True)
        points = self.vertices()
        if self.dimension == 2:
            points = np.column_stack([points, np.zeros(len(points))])
        cell = "tetra" if self.dimension == 3 else "triangle"
        volume = meshio.Mesh(
            points,
            [(cell, self.elements())],
            point_data={"phi": self.phi()},
            cell_data={
                "level": [self.levels().astype(np.int32)],
                "green": [self.green().astype(np.int32)],
            },
        )
        written = {"mesh": out / f"{name}.vtu"}
        with atomic_path(written["mesh"]) as tmp:
            meshio.write(tmp, volume, file_format="vtu")
        surface = self.surface()
        if self.dimension == 3:
            written["surface"] = out / f"{name}_surface.ply"
            # A wholly eroded body has an empty surface: (0, 3) arrays still.
            boundary = trimesh.Trimesh(
                np.reshape(surface["points"], (-1, 3)),
                np.reshape(surface["faces"], (-1, 3)),
                process=False,
            )
            with atomic_path(written["surface"]) as tmp:
                boundary.export(tmp, file_type="ply")
        else:
            written["surface"] = out / f"{name}_surface.vtu"
            curve = np.reshape(surface["points"], (-1, 2))
            curve = np.column_stack([curve, np.zeros(len(curve))])
            with atomic_path(written["surface"]) as tmp:
                meshio.write(
                    tmp,
                    meshio.Mesh(curve, [("line", np.reshape(surface["faces"], (-1, 2)))]),
                    file_format="vtu",
                )
        return written

    def __repr__(self) -> str:
        lattice = self.lattice
        return (
            f"MaterialMesh({self.dimension}D, {len(self.elements())} elements, "
            f"spacing {lattice['spacing']} m, {lattice['levels']} levels)"
        )


def red_green(
    shape: Shape,
    spacing: float,
    levels: int = 2,
    band: float = 1.0,
    prescore: Shape | None = None,
) -> MaterialMesh:
    """Meshes ``shape`` in material space: a BCC (3D) or BCS (2D) lattice of side
    ``spacing`` over its bounds padded by one lattice cell, red refined ``levels``
    times wherever the boundary is within ``band`` element spacings, made
    conforming by green refinement; the signed distance is set on every vertex.
    With ``prescore`` (shells), a second level set is carried on the vertices and
    the mesh is refined along its boundary too.

    A triangle mesh shape must be closed and must not intersect itself; a shape
    that cannot be meshed raises ``SceneError``.
    """
    if not isinstance(shape, Shape):
        raise ValueError(f"shape must be a meltburn shape, got {shape!r}")
    if prescore is not None and prescore.dimension != shape.dimension:
        raise ValueError("prescore must have the dimension of the shape")
    if int(levels) != levels or not 0 <= levels <= 20:
        raise ValueError(f"levels must be a whole number from 0 to 20, got {levels!r}")
    meshes: list[MeshData] = []
    spec = shape.spec(meshes)
    prescore_spec = None if prescore is None else prescore.spec(meshes)
    core = _core.MaterialMesh(
        json.dumps(spec),
        shape.dimension,
        positive("spacing", spacing, " m"),
        int(levels),
        non_negative("band", band),
        None if prescore_spec is None else json.dumps(prescore_spec),
        [(m.vertices, m.triangles) for m in meshes],
    )
    return MaterialMesh(core)
