"""The pressure projection on its own, on numpy arrays.

``solve`` makes a MAC-grid velocity field divergence free (or gives it a
prescribed divergence) with the same solvers the simulations use::

    velocity, pressure, report = mb.pressure.solve((u, v, w), dx=0.01, dt=0.01)

Arrays are indexed ``[i, j, k]``; the face array of axis ``a`` has one more
entry along ``a`` than there are cells. It solves, in every fluid cell,

    div(dt / rho grad p) = div u* - s,     u = u* - dt / rho grad p,

with Neumann conditions (no flow, or ``solid_velocity``) on faces against
``solid`` cells and closed walls, ``p = 0`` on open walls, and, given a liquid
level set, the second-order ghost fluid condition ``p = 0`` on the free surface
(Gibou, Fedkiw, Cheng and Kang 2002). A flame front (Nguyen, Fedkiw and Jensen
2002) adds its pressure and normal velocity jumps. Solvers: ``"mgpcg"``
(conjugate gradients with a multigrid V-cycle, McAdams, Sifakis and Teran 2010;
the default), ``"pcg"`` (with MIC(0)) and ``"cholesky"`` (faer's sparse
Cholesky, exact, for small grids). A pure-Neumann problem (a closed box) is
solved after making its right-hand side compatible; the pressure then has zero
mean.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from . import _core
from ._validate import positive
from .scene import PRESSURE_SOLVERS, _walls


@dataclass(frozen=True)
class Solution:
    """What ``solve`` returns: the projected face velocities, the pressure (Pa,
    per cell; zero outside the fluid) and a report of the solve (solver,
    iterations, residual, relative_residual, stop, incompatibility,
    divergence_before, divergence_after)."""

    velocity: tuple[np.ndarray, ...]
    pressure: np.ndarray
    report: dict

    def __iter__(self):  # noqa: ANN204
        return iter((self.velocity, self.pressure, self.report))


def _float32(name: str, array: object) -> np.ndarray:
    values = np.ascontiguousarray(array, dtype=np.float32)
    if not np.isfinite(values).all():
        raise ValueError(f"{name} holds values that are not finite numbers")
    return values


def solve(
    velocity: Sequence[np.ndarray],
    dx: float,
    dt: float = 1.0,
    *,
    solid: np.ndarray | None = None,
    liquid: np.ndarray | None = None,
    walls: str | Mapping[str, str] = "closed",
    density: float | Sequence[np.ndarray] = 1.0,
    divergence: np.ndarray | None = None,
    solid_velocity: Sequence[np.ndarray] | None = None,
    front: Mapping[str, object] | None = None,
    solver: str = "mgpcg",
    tolerance: float = 1e-6,
    max_iterations: int = 5000,
) -> Solution:
    """Projects ``velocity`` (one face array per axis, m/s) on cells of side ``dx``
    (m) for a step ``dt`` (s).

    ``solid``: boolean mask of cells inside solids. ``liquid``: a level set per
    cell, negative in the liquid; cells where it is not negative are air at zero
    pressure. ``walls``: ``"closed"``, ``"open"`` or a mapping of sides
    (``"x-"``, ``"y+"``, ...). ``density``: kg/m^3, one number or one face array
    per axis (variable density, or a solid's density inside it for coupling).
    ``divergence``: the divergence to reach per cell, 1/s. ``solid_velocity``: face
    arrays whose values are imposed on the faces of ``solid`` cells and closed
    walls. ``front``: a dict with ``phi`` (level set, negative in the fuel),
    ``pressure_jump``, ``velocity_jump``, ``fuel_density``, ``burnt_density``.
    ``tolerance``: the solve stops at a max-norm residual of ``tolerance`` times
    the right-hand side's; it raises ``meltburn.SolverError`` after
    ``max_iterations``.
    """
    components = [_float32(f"velocity[{a}]", v) for a, v in enumerate(velocity)]
    dimension = len(components)
    if dimension not in (2, 3):
        raise ValueError(f"velocity needs 2 or 3 components, got {dimension}")
    if solver not in PRESSURE_SOLVERS:
        raise ValueError(f"solver must be one of {PRESSURE_SOLVERS}, got {solver!r}")
    if isinstance(density, int | float):
        density = positive("density", density, " (kg/m^3)")
    else:
        density = [_float32(f"density[{a}]", d) for a, d in enumerate(density)]
    return Solution(
        *_core.project(
            components,
            positive("dx", dx, " (metres)"),
            positive("dt", dt, " (seconds)"),
            [tuple(pair) for pair in _walls(walls, dimension)],
            solid=None if solid is None else np.ascontiguousarray(solid, dtype=bool),
            liquid=None if liquid is None else _float32("liquid", liquid),
            density=density,
            divergence=None if divergence is None else _float32("divergence", divergence),
            solid_velocity=None
            if solid_velocity is None
            else [_float32(f"solid_velocity[{a}]", v) for a, v in enumerate(solid_velocity)],
            front=None
            if front is None
            else {
                k: (_float32("front phi", v) if k == "phi" else float(v)) for k, v in front.items()
            },
            solver=solver,
            tolerance=tolerance,
            max_iterations=max_iterations,
        )
    )
