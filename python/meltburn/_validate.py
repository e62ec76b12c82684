"""Checks of user input that name the offending value."""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import asdict, fields
from typing import Any

import numpy as np

from . import _core


def finite(name: str, value: float) -> float:
    """``value`` as a float, or ValueError unless it is a finite number
    (TypeError for text, which is not taken for the number it spells)."""
    if isinstance(value, str | bytes):
        raise TypeError(f"{name} must be a number, got the text {value!r}")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(number):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return number


def positive(name: str, value: float, unit: str = "") -> float:
    """``value`` as a float, or ValueError unless it is finite and positive."""
    number = finite(name, value)
    if number <= 0:
        raise ValueError(f"{name} must be positive{unit}, got {value!r}")
    return number


def non_negative(name: str, value: float) -> float:
    """``value`` as a float, or ValueError unless it is finite and not negative."""
    number = finite(name, value)
    if number < 0:
        raise ValueError(f"{name} must be zero or positive, got {value!r}")
    return number


def vector(name: str, value: Sequence[float], dimension: int | None = None) -> tuple[float, ...]:
    """``value`` as a tuple of finite floats, of length ``dimension`` if given."""
    try:
        items = tuple(value)
    except TypeError:
        raise ValueError(f"{name} must be a sequence of numbers, got {value!r}") from None
    if dimension is not None and len(items) != dimension:
        raise ValueError(f"{name} must have {dimension} entries, got {len(items)}: {value!r}")
    if len(items) not in (2, 3):
        raise ValueError(f"{name} must have 2 or 3 entries, got {len(items)}: {value!r}")
    return tuple(finite(f"{name}[{i}]", v) for i, v in enumerate(items))


def as_points(name: str, value: object) -> np.ndarray:
    """``value`` as a C-contiguous float64 array of shape (n, 3) with finite entries."""
    array = np.ascontiguousarray(value, dtype=np.float64)
    if array.ndim != 2 or array.shape[1] != 3:
        raise ValueError(f"{name} must have shape (n, 3), got {array.shape}")
    if not np.isfinite(array).all():
        raise ValueError(f"{name} holds values that are not finite numbers")
    return array


def part_spec(parameters: Any) -> dict:
    """The scene description's part for the dataclass ``parameters``, as JSON
    carries it: numbers finite (JSON has no NaN), whole numbers as ints;
    ValueError naming a field that is neither. Values are otherwise kept as
    given, so a scene's description (and the fingerprint of its runs) does
    not change."""
    owner = type(parameters).__name__
    values = asdict(parameters)
    for field in fields(parameters):
        value = values[field.name]
        kind = str(field.type).split(" | ")[0]
        if value is None or kind not in ("int", "float"):
            continue
        where = f"{owner} {field.name}"
        if isinstance(value, bool):
            raise ValueError(f"{where} must be a number, got {value!r}")
        number = finite(where, value)
        if kind == "int":
            if not number.is_integer():
                raise ValueError(f"{where} must be a whole number, got {value!r}")
            if not -(2**63) <= int(value) < 2**63:
                raise ValueError(f"{where} must be a whole number below 2**63, got {value!r}")
            values[field.name] = int(value)
    return values


def whole(name: str, value: int) -> int:
    """``value`` as an int, or ValueError unless it is a whole number."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise ValueError(f"{name} must be a whole number, got {value!r}")
    return int(value)


def check_options(part: str, **values: float | int | None) -> None:
    """Checks the domain or the options of the time step or of one solid
    (``part``: ``"domain"``, ``"time_step"``, ``"deformable"``,
    ``"rigid_body"`` or ``"shell"``),
    already numbers of the right kind, by the core's rules: ValueError naming
    the first out of range."""
    _core.check_parameters("", part, json.dumps(values))


def check_parameters(parameters: Any, part: str) -> None:
    """Checks the dataclass ``parameters`` (a ``part`` of the scene: ``"gas"``,
    ``"liquid"``, ``"fire"``, ``"elastic"``, ``"cloth"``, ``"rigid"``, ``"melt"``
    or ``"burn"``) by the core's rules, the one definition of what each may be: ValueError naming
    the first out of range."""
    owner = type(parameters).__name__
    _core.check_parameters(owner, part, json.dumps(part_spec(parameters)))
