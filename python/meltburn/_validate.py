"""Checks of user input that name the offending value."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np


def finite(name: str, value: float) -> float:
    """``value`` as a float, or ValueError unless it is a finite number."""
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
