"""Shapes for obstacles and sources: implicit primitives, CSG, and triangle meshes.

Every shape is a solid region. Build them with the functions here and combine
them with ``|`` (union), ``&`` (intersection) and ``-`` (difference)::

    cup = shapes.cylinder((0, 0.1, 0), 0.3, height=0.2) - shapes.sphere((0, 0.3, 0), 0.25)

Lengths are in metres. The simulation evaluates each shape's signed distance in
the compiled core; ``to_mesh()`` gives a triangle mesh of it for output and
previews (3D shapes only).
"""

from __future__ import annotations

import io
import math
import os
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import trimesh

from ._validate import as_points, positive, vector
from .solids import SheetChart, Surface

# Mesh formats that are text only, read whatever the encoding of their comments.
_TEXT_FORMATS = ("obj", "off")

_AXES = {"x": 0, "y": 1, "z": 2, 0: 0, 1: 1, 2: 2}


def _axis(name: str, value: str | int) -> int:
    if value not in _AXES:
        raise ValueError(f"{name} must be 'x', 'y' or 'z', got {value!r}")
    return _AXES[value]


@dataclass(frozen=True)
class MeshData:
    """A triangle mesh: vertex positions (n, 3) and vertex indices (m, 3)."""

    vertices: np.ndarray
    triangles: np.ndarray
    name: str = "mesh"


class Shape(ABC):
    """A solid region of space."""

    @property
    @abstractmethod
    def dimension(self) -> int:
        """2 or 3."""

    @abstractmethod
    def spec(self, meshes: list[MeshData]) -> dict:
        """The JSON description the core reads; meshes are appended to ``meshes``."""

    @abstractmethod
    def to_mesh(self) -> trimesh.Trimesh:
        """A closed triangle mesh of the shape's surface (3D only)."""

    def __or__(self, other: Shape) -> Shape:
        return union(self, other)

    def __and__(self, other: Shape) -> Shape:
        return intersection(self, other)

    def __sub__(self, other: Shape) -> Shape:
        return difference(self, other)

    def _require_3d(self, what: str) -> None:
        if self.dimension != 3:
            raise ValueError(f"{what} needs a 3D shape, this {type(self).__name__} is 2D")


@dataclass(frozen=True)
class Sphere(Shape):
    """A ball (a disk in 2D)."""

    center: tuple[float, ...]
    radius: float

    @property
    def dimension(self) -> int:
        return len(self.center)

    def spec(self, meshes: list[MeshData]) -> dict:
        return {"type": "sphere", "center": list(self.center), "radius": self.radius}

    def to_mesh(self) -> trimesh.Trimesh:
        self._require_3d("a mesh")
        return trimesh.creation.icosphere(subdivisions=4, radius=self.radius).apply_translation(
            self.center
        )


@dataclass(frozen=True)
class Box(Shape):
    """An axis-aligned box (a rectangle in 2D) between two corners."""

    lower: tuple[float, ...]
    upper: tuple[float, ...]

    @property
    def dimension(self) -> int:
        return len(self.lower)

    def spec(self, meshes: list[MeshData]) -> dict:
        return {"type": "box", "lower": list(self.lower), "upper": list(self.upper)}

    def to_mesh(self) -> trimesh.Trimesh:
        self._require_3d("a mesh")
        lower, upper = np.array(self.lower), np.array(self.upper)
        return trimesh.creation.box(extents=upper - lower).apply_translation((lower + upper) / 2)


def _z_to_axis(axis: int) -> np.ndarray:
    """The rotation taking trimesh's z-axis primitives to coordinate ``axis``."""
    target = np.eye(3)[axis]
    return trimesh.geometry.align_vectors([0, 0, 1], target)


@dataclass(frozen=True)
class Cylinder(Shape):
    """A capped circular cylinder along a coordinate axis."""

    center: tuple[float, float, float]
    radius: float
    height: float
    axis: int

    @property
    def dimension(self) -> int:
        return 3

    def spec(self, meshes: list[MeshData]) -> dict:
        return {
            "type": "cylinder",
            "center": list(self.center),
            "radius": self.radius,
            "height": self.height,
            "axis": self.axis,
        }

    def to_mesh(self) -> trimesh.Trimesh:
        mesh = trimesh.creation.cylinder(radius=self.radius, height=self.height, sections=64)
        return mesh.apply_transform(_z_to_axis(self.axis)).apply_translation(self.center)


@dataclass(frozen=True)
class Torus(Shape):
    """A torus whose ring lies in the plane normal to a coordinate axis."""

    center: tuple[float, float, float]
    major_radius: float
    minor_radius: float
    axis: int

    @property
    def dimension(self) -> int:
        return 3

    def spec(self, meshes: list[MeshData]) -> dict:
        return {
            "type": "torus",
            "center": list(self.center),
            "major_radius": self.major_radius,
            "minor_radius": self.minor_radius,
            "axis": self.axis,
        }

    def to_mesh(self) -> trimesh.Trimesh:
        mesh = trimesh.creation.torus(
            major_radius=self.major_radius,
            minor_radius=self.minor_radius,
            major_sections=64,
            minor_sections=32,
        )
        return mesh.apply_transform(_z_to_axis(self.axis)).apply_translation(self.center)


@dataclass(frozen=True)
class Capsule(Shape):
    """A segment from ``a`` to ``b`` swept by a ball of ``radius``."""

    a: tuple[float, ...]
    b: tuple[float, ...]
    radius: float

    @property
    def dimension(self) -> int:
        return len(self.a)

    def spec(self, meshes: list[MeshData]) -> dict:
        return {"type": "capsule", "a": list(self.a), "b": list(self.b), "radius": self.radius}

    def to_mesh(self) -> trimesh.Trimesh:
        self._require_3d("a mesh")
        a, b = np.array(self.a), np.array(self.b)
        length = float(np.linalg.norm(b - a))
        mesh = trimesh.creation.capsule(height=length, radius=self.radius, count=[32, 32])
        if length > 0:
            mesh.apply_transform(trimesh.geometry.align_vectors([0, 0, 1], (b - a) / length))
        return mesh.apply_translation((a + b) / 2)


@dataclass(frozen=True)
class Polygon(Shape):
    """A simple polygon: a 2D outline (for shells)."""

    vertices: tuple[tuple[float, float], ...]

    @property
    def dimension(self) -> int:
        return 2

    def spec(self, meshes: list[MeshData]) -> dict:
        return {"type": "polygon", "vertices": [list(v) for v in self.vertices]}

    def to_mesh(self) -> trimesh.Trimesh:
        self._require_3d("a mesh")
        raise AssertionError("unreachable")


@dataclass(frozen=True)
class Mesh(Shape):
    """A closed triangle mesh, as a solid."""

    data: MeshData = field(repr=False)

    @property
    def dimension(self) -> int:
        return 3

    def spec(self, meshes: list[MeshData]) -> dict:
        meshes.append(self.data)
        return {"type": "mesh", "mesh": len(meshes) - 1, "name": self.data.name}

    def to_mesh(self) -> trimesh.Trimesh:
        mesh = trimesh.Trimesh(self.data.vertices, self.data.triangles, process=False)
        mesh.merge_vertices(merge_tex=True, merge_norm=True)
        return mesh


@dataclass(frozen=True)
class _Combination(Shape):
    parts: tuple[Shape, ...]

    @property
    def dimension(self) -> int:
        return self.parts[0].dimension

    def __post_init__(self) -> None:
        what = type(self).__name__.lower()
        if not self.parts:
            raise ValueError(f"{what} needs at least one shape")
        for i, part in enumerate(self.parts):
            if not isinstance(part, Shape):
                raise TypeError(f"{what} combines meltburn shapes; part {i} is {part!r}")
        dims = {p.dimension for p in self.parts}
        if len(dims) != 1:
            raise ValueError(f"cannot combine 2D and 3D shapes: {self.parts}")


class Union(_Combination):
    """Points in any part."""

    def spec(self, meshes: list[MeshData]) -> dict:
        return {"type": "union", "shapes": [p.spec(meshes) for p in self.parts]}

    def to_mesh(self) -> trimesh.Trimesh:
        return trimesh.boolean.union([p.to_mesh() for p in self.parts], engine="manifold")


class Intersection(_Combination):
    """Points in every part."""

    def spec(self, meshes: list[MeshData]) -> dict:
        return {"type": "intersection", "shapes": [p.spec(meshes) for p in self.parts]}

    def to_mesh(self) -> trimesh.Trimesh:
        return trimesh.boolean.intersection([p.to_mesh() for p in self.parts], engine="manifold")


class Difference(_Combination):
    """Points in the first part and in none of the others."""

    def spec(self, meshes: list[MeshData]) -> dict:
        spec = self.parts[0].spec(meshes)
        for p in self.parts[1:]:
            spec = {"type": "difference", "shape": spec, "minus": p.spec(meshes)}
        return spec

    def to_mesh(self) -> trimesh.Trimesh:
        return trimesh.boolean.difference([p.to_mesh() for p in self.parts], engine="manifold")


def sphere(center: Sequence[float], radius: float) -> Sphere:
    """A ball of ``radius`` around ``center`` (a disk for a 2D centre)."""
    return Sphere(vector("sphere center", center), positive("sphere radius", radius, " (metres)"))


def box(lower: Sequence[float], upper: Sequence[float]) -> Box:
    """The axis-aligned box between corners ``lower`` and ``upper``."""
    lo = vector("box lower", lower)
    hi = vector("box upper", upper, len(lo))
    for i, (a, b) in enumerate(zip(lo, hi, strict=True)):
        if b <= a:
            raise ValueError(f"box upper[{i}] = {b} must exceed lower[{i}] = {a}")
    return Box(lo, hi)


def cylinder(
    center: Sequence[float], radius: float, height: float, axis: str | int = "y"
) -> Cylinder:
    """A capped cylinder of ``radius`` and total ``height`` centred at ``center``."""
    return Cylinder(
        vector("cylinder center", center, 3),  # type: ignore[arg-type]
        positive("cylinder radius", radius, " (metres)"),
        positive("cylinder height", height, " (metres)"),
        _axis("cylinder axis", axis),
    )


def torus(
    center: Sequence[float], major_radius: float, minor_radius: float, axis: str | int = "y"
) -> Torus:
    """A torus around ``center`` whose ring lies in the plane normal to ``axis``."""
    major = positive("torus major_radius", major_radius, " (metres)")
    minor = positive("torus minor_radius", minor_radius, " (metres)")
    if minor >= major:
        raise ValueError(
            f"torus minor_radius = {minor} must be smaller than major_radius = {major}"
        )
    return Torus(vector("torus center", center, 3), major, minor, _axis("torus axis", axis))  # type: ignore[arg-type]


def capsule(a: Sequence[float], b: Sequence[float], radius: float) -> Capsule:
    """The segment from ``a`` to ``b`` swept by a ball of ``radius``."""
    pa = vector("capsule a", a)
    return Capsule(pa, vector("capsule b", b, len(pa)), positive("capsule radius", radius))


def _read_mesh_file(
    source: str | os.PathLike[str], what: str
) -> tuple[np.ndarray, np.ndarray, str]:
    """Vertices, triangles and file name of a mesh file trimesh can read."""
    if not isinstance(source, str | os.PathLike):
        raise TypeError(f"{what} must be a file's path, a trimesh or (vertices, triangles)")
    path = os.fspath(source)
    if os.path.isdir(path):
        raise ValueError(f"{what} file {path!r} is a folder, not a mesh file")
    if not os.path.isfile(path):
        raise ValueError(f"{what} file {path!r} does not exist")
    kind = os.path.splitext(path)[1].lower().lstrip(".")
    try:
        if kind in _TEXT_FORMATS:
            # Comments may be in any encoding; only the numbers matter.
            with open(path, "rb") as file:
                text = file.read().decode("utf-8", errors="replace")
            loaded = trimesh.load(
                io.BytesIO(text.encode("utf-8")), file_type=kind, force="mesh", process=False
            )
        else:
            loaded = trimesh.load(path, force="mesh", process=False)
    except Exception as error:
        raise ValueError(f"cannot read {what} file {path!r}: {error}") from error
    return np.asarray(loaded.vertices), np.asarray(loaded.faces), os.path.basename(path)


def mesh(
    source: str | os.PathLike[str] | tuple[object, object],
    scale: float = 1.0,
    translate: Sequence[float] = (0.0, 0.0, 0.0),
) -> Mesh:
    """A closed triangle mesh as a solid: a file (OBJ, PLY, STL, ...) or a
    ``(vertices, triangles)`` pair, scaled about the origin then translated.

    The mesh must be closed; vertices at the same position are merged first (OBJ
    files split them at texture seams). An open mesh is refused when the scene is
    built, with the number of boundary edges.
    """
    if isinstance(source, tuple):
        vertices, triangles = source
        name = "mesh"
    else:
        vertices, triangles, name = _read_mesh_file(source, "mesh")
    points = as_points("mesh vertices", vertices) * positive("mesh scale", scale)
    points = points + np.asarray(vector("mesh translate", translate, 3))
    faces = np.ascontiguousarray(triangles, dtype=np.int64)
    if faces.ndim != 2 or faces.shape[1] != 3 or len(faces) == 0:
        raise ValueError(f"mesh triangles must have shape (m, 3) with m > 0, got {faces.shape}")
    return Mesh(MeshData(points, faces, name))


def sheet(
    center: Sequence[float],
    size: Sequence[float],
    spacing: float,
    normal: str | int = "y",
    radius: float | None = None,
) -> Surface:
    """A rectangular sheet of triangles (for ``Scene.add_shell``) centred on
    ``center`` and facing along the axis ``normal``, ``size`` = (width, depth) along
    the other two axes in order (x then z for a sheet facing y), with vertices
    about ``spacing`` apart. The diagonals alternate from square to square, so the
    sheet bends alike in every direction.

    With ``radius``, the sheet is a shell bent to a cylinder of that radius
    about an axis along its depth, touching the flat sheet along its middle
    and curving toward the cross product of its width and depth axes (down,
    for a sheet facing y: an arch), its lengths those of the flat sheet.
    """
    middle = np.asarray(vector("sheet center", center, 3))
    extent = vector("sheet size", size)
    if len(extent) != 2 or min(extent) <= 0:
        raise ValueError(f"sheet size must be two positive lengths, got {size!r}")
    step = positive("sheet spacing", spacing, " (metres)")
    axis = _axis("sheet normal", normal)
    across = [a for a in range(3) if a != axis]
    counts = [max(1, round(length / step)) for length in extent]
    if (counts[0] + 1) * (counts[1] + 1) > 4_000_000:
        raise ValueError(f"a sheet of {counts} squares is too fine: raise the spacing")
    i, j = np.meshgrid(np.arange(counts[0] + 1), np.arange(counts[1] + 1), indexing="ij")
    vertices = np.tile(middle, (i.size, 1))
    vertices[:, across[0]] += (i.ravel() / counts[0] - 0.5) * extent[0]
    vertices[:, across[1]] += (j.ravel() / counts[1] - 0.5) * extent[1]
    row = counts[1] + 1
    triangles = []
    for a in range(counts[0]):
        for b in range(counts[1]):
            p00, p10 = a * row + b, (a + 1) * row + b
            p01, p11 = p00 + 1, p10 + 1
            if (a + b) % 2 == 0:
                triangles += [(p00, p10, p11), (p00, p11, p01)]
            else:
                triangles += [(p00, p10, p01), (p10, p11, p01)]
    u, v = (tuple(float(a == b) for b in range(3)) for a in across)
    corner = middle.copy()
    for a, length in zip(across, extent, strict=True):
        corner[a] -= 0.5 * length
    bend = None if radius is None else positive("sheet radius", radius, " (metres)")
    if bend is not None and extent[0] > 2.0 * math.pi * bend:
        raise ValueError(
            f"a sheet {extent[0]} m wide bent to a radius of {bend} m would wrap onto "
            f"itself: give a radius of at least {extent[0] / (2.0 * math.pi):.4g} m"
        )
    if bend is not None:
        # The chart x = corner + (c + R sin((u - c)/R)) a_u + R (1 - cos((u - c)/R)) n
        # + v a_v with c the middle line, n = a_u x a_v.
        off = vertices[:, across[0]] - middle[across[0]]
        angle = off / bend
        toward = np.cross(np.asarray(u), np.asarray(v))
        vertices[:, across[0]] = middle[across[0]] + bend * np.sin(angle)
        vertices += np.outer(bend * (1.0 - np.cos(angle)), toward)
    chart = SheetChart(
        (float(corner[0]), float(corner[1]), float(corner[2])),
        (u, v),  # type: ignore[arg-type]
        (float(extent[0]), float(extent[1])),
        step,
        bend,
    )
    return Surface(vertices, np.array(triangles, dtype=np.int64), "sheet", chart)


def surface(
    source: str | os.PathLike[str] | tuple[object, object] | trimesh.Trimesh,
    scale: float = 1.0,
    translate: Sequence[float] = (0.0, 0.0, 0.0),
) -> Surface:
    """A triangle mesh that need not be closed (for ``Scene.add_shell``): a file
    (OBJ, PLY, STL, ...), a trimesh, or a ``(vertices, triangles)`` pair, scaled
    about the origin then translated. Vertices at the same position are merged."""
    name = "surface"
    if isinstance(source, trimesh.Trimesh):
        vertices, triangles = source.vertices, source.faces
    elif isinstance(source, tuple):
        vertices, triangles = source
    else:
        vertices, triangles, name = _read_mesh_file(source, "surface")
    points = as_points("surface vertices", vertices)
    faces = _triangles("surface triangles", triangles, len(points))
    merged = trimesh.Trimesh(points, faces, process=False)
    merged.merge_vertices()
    points = np.asarray(merged.vertices) * positive("surface scale", scale)
    points = points + np.asarray(vector("surface translate", translate, 3))
    return Surface(points, np.asarray(merged.faces, dtype=np.int64), name)


def _triangles(name: str, value: object, vertex_count: int) -> np.ndarray:
    """``value`` as an (m, 3) array of vertex indices below ``vertex_count``."""
    try:
        faces = np.asarray(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an (m, 3) array of vertex indices") from None
    if faces.ndim != 2 or faces.shape[1] != 3 or len(faces) == 0:
        raise ValueError(f"{name} must have shape (m, 3) with m >= 1, got {faces.shape}")
    if not np.issubdtype(faces.dtype, np.integer):
        raise ValueError(f"{name} must hold whole vertex indices, got dtype {faces.dtype}")
    if faces.min() < 0 or faces.max() >= vertex_count:
        raise ValueError(
            f"{name} refer to vertices {faces.min()}..{faces.max()}, "
            f"but there are {vertex_count} vertices (indices 0..{vertex_count - 1})"
        )
    return faces.astype(np.int64)


def rectangle(lower: Sequence[float], upper: Sequence[float]) -> Box:
    """The 2D outline between corners ``lower`` and ``upper``."""
    return box(vector("rectangle lower", lower, 2), vector("rectangle upper", upper, 2))


def disk(center: Sequence[float], radius: float) -> Sphere:
    """The 2D outline of a disk of ``radius`` around ``center``."""
    return sphere(vector("disk center", center, 2), radius)


def polygon(vertices: Sequence[Sequence[float]]) -> Polygon:
    """The 2D outline through ``vertices`` in order (either way round). It must be
    a simple polygon: at least three vertices, no crossing edges; a crossing is
    refused when the shape is built."""
    try:
        points = np.asarray(vertices, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"polygon vertices must be (x, y) pairs, got {vertices!r}") from None
    if points.ndim != 2 or points.shape[1] != 2 or len(points) < 3:
        raise ValueError(f"polygon vertices must have shape (n, 2) with n >= 3, got {points.shape}")
    if not np.isfinite(points).all():
        raise ValueError("polygon vertices hold values that are not finite numbers")
    return Polygon(tuple((float(x), float(y)) for x, y in points))


def union(*shapes: Shape) -> Union:
    """Points in any of ``shapes``."""
    return Union(tuple(shapes))


def intersection(*shapes: Shape) -> Intersection:
    """Points in all of ``shapes``."""
    return Intersection(tuple(shapes))


def difference(shape: Shape, *minus: Shape) -> Difference:
    """Points in ``shape`` but in none of ``minus``."""
    return Difference((shape, *minus))
