"""A wedge's summary: a row per variant with its parameters, how it stands,
and the scene's headline numbers read from its run folder."""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

from .. import run_folder
from ..output import read_csv, write_text
from .folder import SUMMARY_FILE, frames_done
from .plan import Plan

# The headline numbers, from the run's per-frame reports.
HEADLINES = ("volume_melted", "area_burnt", "fuel_made", "max_speed")


def _last(rows: list[dict[str, float]], key: str) -> float | None:
    return rows[-1].get(key) if rows else None


def headlines(folder: Path) -> dict[str, float | None]:
    """What the run in ``folder`` did, from its reports: the volume its
    bodies lost to melting (m^3, ``melt.csv``), the area and fuel its sheets
    burnt and made (m^2 and kg, ``burn.csv``) and the fastest fluid or
    solid over its frames (m/s, ``stats.csv``); None where it has no such
    thing."""
    try:
        melt = read_csv(folder / run_folder.MELT_REPORT)
        burn = read_csv(folder / run_folder.BURN_REPORT)
        stats = read_csv(folder / run_folder.STATS)
    except (OSError, ValueError):
        melt, burn, stats = [], [], []
    speeds = [max(r.get("max_fluid_speed", 0.0), r.get("max_solid_speed", 0.0)) for r in stats]
    return {
        "volume_melted": _last(melt, "melted"),
        "area_burnt": _last(burn, "burnt_area"),
        "fuel_made": _last(burn, "fuel_made"),
        "max_speed": max(speeds) if speeds else None,
    }


def rows(root: Path, plan: Plan, status: dict[str, dict]) -> list[dict[str, object]]:
    """The summary's rows: per variant its name, its varied parameters,
    ``status``, ``frames`` done, ``wall_seconds``, the headline numbers and
    its ``error`` (empty when none)."""
    out = []
    for variant in plan.variants:
        record = status.get(variant.name, {})
        row: dict[str, object] = {"variant": variant.name}
        for name in variant.values:
            row[name] = variant.parameters.get(name, variant.values[name])
        row["status"] = record.get("status", "pending")
        row["frames"] = frames_done(root / variant.name)
        row["wall_seconds"] = round(float(record.get("seconds", 0.0)), 2)
        row.update(headlines(root / variant.name))
        row["error"] = record.get("error") or ""
        out.append(row)
    return out


def _cell(value: object) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ""
    return str(value)


def write(root: Path, table: list[dict[str, object]]) -> Path:
    """Writes the rows as ``summary.csv``, atomically."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    if table:
        writer.writerow(list(table[0]))
        for row in table:
            writer.writerow([_cell(v) for v in row.values()])
    path = root / SUMMARY_FILE
    write_text(path, buffer.getvalue())
    return path


def _short(value: object) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def format_table(table: list[dict[str, object]]) -> str:
    """The rows as an aligned text table (errors shortened to a line)."""
    if not table:
        return ""
    keys = [k for k in table[0] if k != "error"]
    cells = [[_short(row[k]) for k in keys] for row in table]
    widths = [max(len(k), *(len(c[i]) for c in cells)) for i, k in enumerate(keys)]
    lines = ["  ".join(k.ljust(w) for k, w in zip(keys, widths, strict=True))]
    for row, line in zip(table, cells, strict=True):
        text = "  ".join(c.ljust(w) for c, w in zip(line, widths, strict=True))
        error = str(row.get("error") or "")
        if error:
            text += f"  {error.splitlines()[0][:120]}"
        lines.append(text.rstrip())
    return "\n".join(lines)
