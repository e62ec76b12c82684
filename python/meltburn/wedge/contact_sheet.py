"""A wedge's contact sheet: the last frame of every variant side by side,
each labelled with its parameters, to compare them at a glance."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..errors import SceneError
from .folder import CONTACT_SHEET, read_status, recorded_plan

BACKGROUND = (24, 24, 24)
LABEL_COLOR = (235, 235, 235)
FAILED_COLOR = (240, 110, 90)
GAP = 8


def _font(size: int) -> object:
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow before 10.1 has one size
        return ImageFont.load_default()


def contact_sheet(
    root: Path, width: int = 640, columns: int | None = None, exposure: float = 0.0
) -> Path:
    """Renders the last frame of each variant of the wedge in ``root`` at
    ``width`` pixels (``exposure`` stops brighter, as ``preview``), labels it
    with the variant's parameters and writes them in a grid to
    ``root/contact_sheet.png``. A variant without frames gets a tile that
    says why."""
    from PIL import Image, ImageDraw

    from ..preview import frame_numbers, render_frame, write_png

    if isinstance(width, bool) or not isinstance(width, int) or not 16 <= width <= 8192:
        raise ValueError(f"width must be a whole number of pixels from 16 to 8192, got {width!r}")
    recorded = recorded_plan(root)
    variants = recorded["variants"]
    # The plan is recorded with sorted keys: label in the order of --vary.
    order = [name for name, _ in recorded.get("vary", [])]
    if not variants:
        raise SceneError(f"{root}: the wedge has no variants")
    status = read_status(root)
    stills: list[np.ndarray | None] = []
    for variant in variants:
        folder = root / variant["name"]
        try:
            frames = frame_numbers(folder)
        except SceneError:
            stills.append(None)
            continue
        stills.append(render_frame(folder, frames[-1], width, exposure))
    height = max((s.shape[0] for s in stills if s is not None), default=round(width * 0.75))
    size = max(12, width // 32)
    font = _font(size)
    label_height = 2 * size + 3 * GAP
    # Up to four side by side; more in a square-ish grid.
    count = len(variants)
    columns = columns or (count if count <= 4 else math.ceil(math.sqrt(count)))
    rows = math.ceil(len(variants) / columns)
    sheet = Image.new(
        "RGB",
        (columns * (width + GAP) + GAP, rows * (height + label_height + GAP) + GAP),
        BACKGROUND,
    )
    draw = ImageDraw.Draw(sheet)
    for index, (variant, still) in enumerate(zip(variants, stills, strict=True)):
        x = GAP + (index % columns) * (width + GAP)
        y = GAP + (index // columns) * (height + label_height + GAP)
        record = status.get(variant["name"], {})
        state = record.get("status", "pending")
        if still is not None:
            sheet.paste(Image.fromarray(still), (x, y))
        else:
            draw.text((x + GAP, y + height // 2), f"no frames ({state})", LABEL_COLOR, font=font)
        parameters = variant.get("parameters", {})
        values = variant["values"]
        names = [n for n in order if n in values] + [n for n in values if n not in order]
        label = "  ".join(f"{n}={parameters.get(n, values[n])}" for n in names)
        draw.text((x, y + height + GAP), label, LABEL_COLOR, font=font)
        if state != "done":
            draw.text((x, y + height + 2 * GAP + size), state, FAILED_COLOR, font=font)
    path = root / CONTACT_SHEET
    write_png(path, np.asarray(sheet))
    return path
