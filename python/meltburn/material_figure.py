"""A picture of a 2D material-space mesh in the manner of Losasso et al. 2006,
figure 4: the BCS lattice with the shape's boundary, the red-green mesh of the
material (red and green elements), and the quadtree over it with the mesh
vertices on its nodes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from .mesh import MaterialMesh, bcs_lattice
from .output import atomic_path

_RED = (214, 69, 65)
_GREEN = (76, 160, 90)
_INK = (40, 40, 40)
_CURVE = (20, 70, 200)


def _transform(lower: np.ndarray, upper: np.ndarray, size: int, margin: int):  # noqa: ANN202
    scale = (size - 2 * margin) / float(np.max(upper - lower))

    def to_pixels(points: np.ndarray) -> list[tuple[float, float]]:
        p = (np.asarray(points) - lower) * scale
        return [(margin + x, size - margin - y) for x, y in p]

    return to_pixels


def material_figure(mesh: MaterialMesh, path: str | Path, size: int = 480) -> Path:
    """Draws the three panels side by side into the PNG ``path``."""
    if mesh.dimension != 2:
        raise ValueError("the material figure shows 2D (BCS) meshes")
    lattice = mesh.lattice
    lower = np.asarray(lattice["origin"], dtype=float)
    upper = lower + np.asarray(lattice["cells"]) * lattice["spacing"]
    margin = 12
    to_px = _transform(lower, upper, size, margin)
    image = Image.new("RGB", (3 * size, size), "white")
    surface = mesh.surface()
    curve = [to_px(surface["points"][list(f)]) for f in surface["faces"]]

    base = Image.new("RGB", (size, size), "white")
    draw = ImageDraw.Draw(base)
    coarse = bcs_lattice(tuple(lower), tuple(lattice["cells"]), lattice["spacing"])
    for tri in coarse.elements:
        draw.polygon(to_px(coarse.vertices[tri]), outline=_INK)
    for segment in curve:
        draw.line(segment, fill=_CURVE, width=3)
    image.paste(base, (0, 0))

    refined = Image.new("RGB", (size, size), "white")
    draw = ImageDraw.Draw(refined)
    vertices = mesh.vertices()
    for tri, green in zip(mesh.elements(), mesh.green(), strict=True):
        fill = tuple(int(0.35 * c + 0.65 * 255) for c in (_GREEN if green else _RED))
        draw.polygon(to_px(vertices[tri]), fill=fill, outline=_INK)
    for segment in curve:
        draw.line(segment, fill=_CURVE, width=3)
    image.paste(refined, (size, 0))

    overlay = Image.new("RGB", (size, size), "white")
    draw = ImageDraw.Draw(overlay)
    tree = mesh.tree()
    for corner, side in zip(tree["leaf_lower"], tree["leaf_side"], strict=True):
        (x0, y1), (x1, y0) = to_px(np.array([corner, corner + side]))
        draw.rectangle((x0, y0, x1, y1), outline=(150, 150, 150))
    for tri in mesh.elements():
        draw.polygon(to_px(vertices[tri]), outline=_RED)
    for x, y in to_px(vertices):
        draw.ellipse((x - 1.5, y - 1.5, x + 1.5, y + 1.5), fill=_INK)
    image.paste(overlay, (2 * size, 0))

    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(out) as tmp:
        image.save(tmp, format="PNG")
    return out
