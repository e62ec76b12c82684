"""Level sets on numpy arrays: the operators the liquid and the fire use.

A level set ``phi`` is a float32 array of cell-centred values, negative inside,
on cells of spacing ``dx`` whose lower corner is ``lower`` (the origin by
default); the centre of cell ``[i, j, k]`` is ``lower + (i + 1/2, j + 1/2, k +
1/2) dx``. A velocity is a MAC field: one float32 face array per axis, with one
more entry along its own axis than there are cells (``faces`` samples a
function there)::

    import meltburn as mb

    phi = mb.levelset.from_function(lambda x, y: np.hypot(x - 50, y - 75) - 15,
                                    cells=(100, 100), dx=1.0)
    velocity = mb.levelset.faces(lambda x, y: (np.pi / 314 * (50 - y),
                                               np.pi / 314 * (x - 50)),
                                 cells=(100, 100), dx=1.0)
    surface = mb.ParticleLevelSet(phi, dx=1.0)
    for _ in range(628):
        surface.step(velocity, dt=1.0)
    surface.volume()

``ParticleLevelSet`` is the liquid's own surface, the code a liquid runs each
step (Enright, Fedkiw, Ferziger and Mitchell 2002, with the removed particles
of Enright, Marschner and Fedkiw 2002), here driven by a prescribed velocity so
that it can be held to the interface-tracking benchmarks.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from . import _core
from ._validate import positive, vector

ParticleLevelSet = _core.ParticleLevelSet

SCHEMES = ("semi-lagrangian", "weno5")


def _float32(name: str, array: object) -> np.ndarray:
    values = np.ascontiguousarray(array, dtype=np.float32)
    if not np.isfinite(values).all():
        raise ValueError(f"{name} holds values that are not finite numbers")
    return values


def _velocity(velocity: Sequence[np.ndarray]) -> list[np.ndarray]:
    return [_float32(f"velocity[{a}]", v) for a, v in enumerate(velocity)]


def centres(
    cells: Sequence[int], dx: float, lower: Sequence[float] | None = None
) -> tuple[np.ndarray, ...]:
    """The coordinates of the cell centres, one array per axis (``indexing="ij"``)."""
    cells, dx, lower = _grid(cells, dx, lower)
    axes = [lo + (np.arange(n) + 0.5) * dx for lo, n in zip(lower, cells, strict=True)]
    return _meshgrid(cells, axes)


def _grid(
    cells: Sequence[int], dx: float, lower: Sequence[float] | None
) -> tuple[tuple[int, ...], float, list[float]]:
    """``cells`` (2 or 3 positive whole numbers), ``dx`` and ``lower``, checked."""
    try:
        counts = tuple(cells)
    except TypeError:
        raise TypeError(f"cells must be 2 or 3 whole numbers, got {cells!r}") from None
    if len(counts) not in (2, 3) or not all(
        isinstance(n, int | np.integer) and not isinstance(n, bool) and n >= 1 for n in counts
    ):
        raise ValueError(f"cells must be 2 or 3 positive whole numbers, got {cells!r}")
    corner = [0.0] * len(counts) if lower is None else list(vector("lower", lower, len(counts)))
    return tuple(int(n) for n in counts), positive("dx", dx), corner


def _meshgrid(cells: Sequence[int], axes: list[np.ndarray]) -> tuple[np.ndarray, ...]:
    try:
        return tuple(np.meshgrid(*axes, indexing="ij"))
    except MemoryError as error:
        raise ValueError(
            f"a grid of {'x'.join(map(str, cells))} points cannot fit: {error}"
        ) from None


def from_function(
    function: Callable[..., np.ndarray],
    cells: Sequence[int],
    dx: float,
    lower: Sequence[float] | None = None,
) -> np.ndarray:
    """``function(x, y[, z])`` evaluated at the cell centres, as float32."""
    return _float32("phi", function(*centres(cells, dx, lower)))


def faces(
    function: Callable[..., Sequence[np.ndarray]],
    cells: Sequence[int],
    dx: float,
    lower: Sequence[float] | None = None,
) -> list[np.ndarray]:
    """A MAC velocity: component ``a`` of ``function(x, y[, z])`` (which returns
    one array per axis) sampled at the centres of the faces normal to axis ``a``."""
    cells, dx, lower = _grid(cells, dx, lower)
    dimension = len(cells)
    out = []
    for a in range(dimension):
        axes = []
        for b, (lo, n) in enumerate(zip(lower, cells, strict=True)):
            if b == a:
                axes.append(lo + np.arange(n + 1) * dx)
            else:
                axes.append(lo + (np.arange(n) + 0.5) * dx)
        points = _meshgrid(cells, axes)
        out.append(_float32(f"velocity[{a}]", function(*points)[a]))
    return out


def faces_from_stream_function(
    psi: Callable[[np.ndarray, np.ndarray], np.ndarray],
    cells: Sequence[int],
    dx: float,
    lower: Sequence[float] | None = None,
) -> list[np.ndarray]:
    """The 2D MAC velocity ``u = d psi / dy, v = -d psi / dx`` from the stream
    function sampled at the cell corners: exactly divergence free on the grid."""
    cells, dx, lower = _grid(cells, dx, lower)
    if len(cells) != 2:
        raise ValueError("a stream function gives a 2D velocity: cells needs 2 entries")
    x = lower[0] + np.arange(cells[0] + 1) * dx
    y = lower[1] + np.arange(cells[1] + 1) * dx
    corners = np.asarray(psi(*_meshgrid(cells, [x, y])), dtype=np.float64)
    u = (corners[:, 1:] - corners[:, :-1]) / dx
    v = -(corners[1:, :] - corners[:-1, :]) / dx
    return [_float32("velocity[0]", u), _float32("velocity[1]", v)]


def advect(
    phi: np.ndarray,
    velocity: Sequence[np.ndarray],
    dt: float,
    dx: float,
    scheme: str = "weno5",
    lower: Sequence[float] | None = None,
) -> np.ndarray:
    """``phi`` carried by the MAC ``velocity`` over ``dt``: semi-Lagrangian
    (second-order back-traces, trilinear samples) or fifth-order HJ-WENO with
    third-order TVD Runge-Kutta (Jiang and Peng 2000), substepped at CFL 0.5."""
    if scheme not in SCHEMES:
        raise ValueError(f"scheme must be one of {SCHEMES}, got {scheme!r}")
    return _core.levelset_advect(
        _float32("phi", phi),
        _velocity(velocity),
        dt,
        dx,
        scheme=scheme,
        lower=None if lower is None else list(lower),
    )


def reinitialize(phi: np.ndarray, dx: float, band: float | None = None) -> np.ndarray:
    """``phi`` made a signed distance within ``band`` (5 cells by default) of its
    zero set, which stays where it is: the reinitialisation equation of Sussman,
    Smereka and Osher (1994) with the sub-cell fix of Russo and Smereka (2000)."""
    return _core.levelset_reinitialize(_float32("phi", phi), dx, band)


def extrapolate(
    values: np.ndarray, known: np.ndarray, layers: int
) -> tuple[np.ndarray, np.ndarray]:
    """``values`` extended from where ``known`` holds into ``layers`` rings of
    neighbours, each new entry the mean of its known face neighbours; returns
    the values and the new mask."""
    if layers < 0:
        raise ValueError(f"layers must not be negative, got {layers}")
    mask = np.ascontiguousarray(known, dtype=bool)
    return _core.levelset_extrapolate(_float32("values", values), mask, layers)


def inside_volume(phi: np.ndarray, dx: float) -> float:
    """The area (2D) or volume (3D) where ``phi < 0``, to sub-cell accuracy."""
    return _core.levelset_inside_measure(_float32("phi", phi), dx)


__all__ = [
    "SCHEMES",
    "ParticleLevelSet",
    "advect",
    "centres",
    "extrapolate",
    "faces",
    "faces_from_stream_function",
    "from_function",
    "inside_volume",
    "reinitialize",
]
