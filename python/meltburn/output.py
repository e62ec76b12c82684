"""Writing what a run produces: volumes, meshes, the index files.

Every file is written under a temporary name in its folder and renamed into
place, so a reader never sees half a file and an interrupted run leaves none.
Volumes are VTK image data (``.vti``), written and read by VTK itself, with a
``.pvd`` collection so ParaView plays the sequence; meshes are binary PLY
through trimesh.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Iterator, Mapping
from pathlib import Path

import numpy as np
import trimesh


def umask() -> int:
    """The process's file mode creation mask (read by setting and restoring it)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def honour_umask(path: Path, directory: bool = False) -> None:
    """Gives ``path``, made by ``tempfile`` (which makes files 0600 and folders
    0700 whatever the umask), the mode an ordinary ``open`` or ``mkdir`` gives:
    0666 or 0777 less the umask, so a render farm's other accounts can read
    what the umask lets them."""
    os.chmod(path, (0o777 if directory else 0o666) & ~umask())


@contextlib.contextmanager
def atomic_path(path: Path, suffix: str = ".tmp") -> Iterator[Path]:
    """A temporary path beside ``path`` (ending in ``suffix``, for writers that go
    by extension) that is renamed to ``path`` if the body succeeds and removed if
    it fails; the file gets the mode the umask gives."""
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=path.parent)
    os.close(handle)
    temporary = Path(name)
    honour_umask(temporary)
    try:
        yield temporary
        os.replace(temporary, path)
    finally:
        temporary.unlink(missing_ok=True)


def write_text(path: Path, text: str) -> None:
    """Writes ``text`` to ``path`` atomically."""
    with atomic_path(path) as temporary:
        temporary.write_text(text, encoding="utf-8")


def write_json(path: Path, data: object) -> None:
    """Writes ``data`` as indented JSON to ``path`` atomically."""
    write_text(path, json.dumps(data, indent=2, sort_keys=True, allow_nan=False) + "\n")


def write_csv(path: Path, rows: list[dict[str, float]]) -> None:
    """Writes ``rows`` (each the same keys, numbers) as CSV with a header line,
    atomically."""
    if not rows:
        return
    keys = list(rows[0])
    lines = [",".join(keys)] + [",".join(repr(float(row[k])) for k in keys) for row in rows]
    write_text(path, "\n".join(lines) + "\n")


def read_csv(path: Path) -> list[dict[str, float]]:
    """The rows ``write_csv`` wrote to ``path`` (none if it does not exist)."""
    if not path.exists():
        return []
    lines = path.read_text(encoding="utf-8").splitlines()
    if not lines:
        return []
    keys = lines[0].split(",")
    return [dict(zip(keys, map(float, line.split(",")), strict=True)) for line in lines[1:]]


def _vtk_image(
    cells: Mapping[str, np.ndarray], origin: tuple[float, ...], spacing: float
) -> object:
    from vtkmodules.util.numpy_support import numpy_to_vtk
    from vtkmodules.vtkCommonDataModel import vtkImageData

    # The grid has one axis per coordinate of the origin; a vector field's
    # last axis holds its components.
    shape = next(iter(cells.values())).shape[: len(origin)]
    image = vtkImageData()
    dims = [n + 1 for n in shape] + [1] * (3 - len(shape))
    image.SetDimensions(*dims)
    image.SetOrigin(*(list(origin) + [0.0] * (3 - len(origin))))
    image.SetSpacing(spacing, spacing, spacing)
    for name, values in cells.items():
        # VTK orders cells with x fastest: Fortran order of an [i, j, k] array.
        if values.ndim == len(shape):
            flat = np.ascontiguousarray(values.ravel(order="F"))
        else:
            components = range(values.shape[-1])
            flat = np.stack([values[..., c].ravel(order="F") for c in components], axis=1)
        array = numpy_to_vtk(flat, deep=True)
        array.SetName(name)
        image.GetCellData().AddArray(array)
    return image


def write_vti(
    path: Path, cells: Mapping[str, np.ndarray], origin: tuple[float, ...], spacing: float
) -> None:
    """Writes cell-centred arrays (``[i, j, k]`` or ``[i, j, k, component]``) as VTK
    image data, zlib-compressed, atomically."""
    from vtkmodules.vtkIOXML import vtkXMLImageDataWriter

    image = _vtk_image(cells, origin, spacing)
    with atomic_path(path) as temporary:
        writer = vtkXMLImageDataWriter()
        writer.SetFileName(str(temporary))
        writer.SetInputData(image)
        writer.SetDataModeToAppended()
        writer.EncodeAppendedDataOff()
        writer.SetCompressorTypeToZLib()
        if writer.Write() != 1:
            raise OSError(f"VTK could not write {path}")


def read_vti(path: Path) -> tuple[dict[str, np.ndarray], tuple[float, ...], float]:
    """The cell arrays of a ``.vti`` file as ``[i, j, k]`` arrays, with its origin
    and spacing."""
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOXML import vtkXMLImageDataReader

    if not path.is_file():
        raise FileNotFoundError(f"no volume file {path}")
    reader = vtkXMLImageDataReader()
    reader.SetFileName(str(path))
    reader.Update()
    image = reader.GetOutput()
    dims = [d - 1 for d in image.GetDimensions()]
    shape = tuple(d for d in dims if d > 0) if dims[2] == 0 else tuple(dims)
    data = image.GetCellData()
    arrays = {}
    for index in range(data.GetNumberOfArrays()):
        array = data.GetArray(index)
        values = vtk_to_numpy(array)
        components = array.GetNumberOfComponents()
        if components == 1:
            arrays[array.GetName()] = values.reshape(shape, order="F")
        else:
            arrays[array.GetName()] = np.stack(
                [values[:, c].reshape(shape, order="F") for c in range(components)], axis=-1
            )
    origin = tuple(image.GetOrigin())[: len(shape)]
    return arrays, origin, image.GetSpacing()[0]


def write_pvd(path: Path, entries: list[tuple[float, str]]) -> None:
    """Writes a ParaView collection listing ``(time, file)`` pairs, atomically."""
    root = ET.Element("VTKFile", type="Collection", version="0.1", byte_order="LittleEndian")
    collection = ET.SubElement(root, "Collection")
    for time, file in entries:
        ET.SubElement(collection, "DataSet", timestep=repr(time), group="", part="0", file=file)
    ET.indent(root)
    write_text(path, ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n")


def read_pvd(path: Path) -> list[tuple[float, str]]:
    """The ``(time, file)`` pairs of a ParaView collection."""
    root = ET.parse(path).getroot()
    return [(float(d.get("timestep", "0")), d.get("file", "")) for d in root.iter("DataSet")]


def write_mesh(path: Path, mesh: trimesh.Trimesh) -> None:
    """Writes a triangle mesh as binary PLY (or OBJ, by extension), atomically."""
    kind = path.suffix.lstrip(".").lower()
    with atomic_path(path) as temporary:
        mesh.export(str(temporary), file_type=kind)


def write_points(path: Path, positions: np.ndarray, attributes: Mapping[str, np.ndarray]) -> None:
    """Writes a point cloud as binary little-endian PLY: one ``vertex`` element
    with ``x y z`` and float per-point attributes (Houdini reads ``pscale`` as
    the points' radius; a vector attribute ``v`` becomes ``vx vy vz``), and no
    faces, atomically. An empty cloud is written with no points."""
    positions = np.asarray(positions, dtype=np.float64)
    count = len(positions)
    columns: dict[str, np.ndarray] = {}
    for a, axis in enumerate("xyz"):
        inside = positions.ndim == 2 and a < positions.shape[1]
        columns[axis] = positions[:, a] if inside else np.zeros(count)
    for name, values in attributes.items():
        values = np.asarray(values, dtype=np.float32)
        if values.ndim == 2:
            for a, axis in enumerate("xyz"[: values.shape[1]]):
                columns[f"{name}{axis}"] = values[:, a]
        else:
            columns[name] = values
    kinds = {"x": "<f8", "y": "<f8", "z": "<f8"}
    records = np.empty(count, dtype=[(name, kinds.get(name, "<f4")) for name in columns])
    for name, values in columns.items():
        records[name] = values
    types = {"<f8": "double", "<f4": "float"}
    header = ["ply", "format binary_little_endian 1.0", f"element vertex {count}"]
    header += [f"property {types[kinds.get(name, '<f4')]} {name}" for name in columns]
    header.append("end_header")
    with atomic_path(path, suffix=".ply") as temporary:
        with open(temporary, "wb") as file:
            file.write(("\n".join(header) + "\n").encode("ascii"))
            file.write(records.tobytes())


def write_tetrahedra(
    path: Path, points: np.ndarray, tetrahedra: np.ndarray, point_data: Mapping[str, np.ndarray]
) -> None:
    """Writes a tetrahedral mesh as VTK unstructured grid (``.vtu``) through
    meshio, with per-point arrays, atomically."""
    import meshio

    mesh = meshio.Mesh(
        np.asarray(points, dtype=np.float64),
        [("tetra", np.asarray(tetrahedra, dtype=np.int64))],
        point_data={k: np.asarray(v) for k, v in point_data.items()},
    )
    with atomic_path(path, suffix=".vtu") as temporary:
        meshio.write(str(temporary), mesh, file_format="vtu")


def read_points(path: Path) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The positions (n, 3) and per-point attributes of a binary PLY point
    cloud as :func:`write_points` writes it."""
    with open(path, "rb") as file:
        lines = []
        while not lines or lines[-1] != "end_header":
            line = file.readline()
            if not line:
                raise ValueError(f"{path} is not a PLY file: its header does not end")
            lines.append(line.decode("ascii").strip())
        body = file.read()
    if lines[0] != "ply" or lines[1] != "format binary_little_endian 1.0":
        raise ValueError(f"{path} is not a binary little-endian PLY file")
    count = next(int(line.split()[2]) for line in lines if line.startswith("element vertex"))
    types = {"double": "<f8", "float": "<f4"}
    dtype = [
        (line.split()[2], types[line.split()[1]]) for line in lines if line.startswith("property ")
    ]
    records = np.frombuffer(body, dtype=dtype, count=count)
    positions = np.stack([records[a] for a in "xyz"], axis=-1)
    attributes = {name: records[name].copy() for name, _ in dtype if name not in ("x", "y", "z")}
    return positions, attributes
