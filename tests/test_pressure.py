"""``mb.pressure.solve`` on numpy arrays."""

from __future__ import annotations

import numpy as np
import pytest

import meltburn as mb


def random_field(shape, rng):
    return [
        rng.uniform(-1, 1, size=tuple(n + (a == axis) for axis, n in enumerate(shape))).astype(
            np.float32
        )
        for a in range(len(shape))
    ]


@pytest.mark.parametrize("solver", ["mgpcg", "pcg", "cholesky"])
def test_projection_removes_divergence_and_the_solvers_agree(solver):
    rng = np.random.default_rng(7)
    shape = (16, 12, 10)
    solid = rng.uniform(size=shape) < 0.1
    velocity = random_field(shape, rng)
    result = mb.pressure.solve(
        velocity, dx=0.05, dt=0.1, solid=solid, walls={"y+": "open"}, solver=solver, tolerance=1e-10
    )
    u, v, w = result.velocity
    div = (np.diff(u, axis=0) + np.diff(v, axis=1) + np.diff(w, axis=2)) / 0.05
    assert np.abs(div[~solid]).max() < 1e-4
    assert result.report["solver"] in ("mgpcg", "mic-pcg", "cholesky")
    assert result.report["divergence_after"] < 1e-6 * result.report["divergence_before"]
    reference = mb.pressure.solve(
        velocity,
        dx=0.05,
        dt=0.1,
        solid=solid,
        walls={"y+": "open"},
        solver="cholesky",
        tolerance=1e-10,
    )
    np.testing.assert_allclose(
        result.pressure, reference.pressure, atol=1e-7 * np.abs(reference.pressure).max()
    )


def test_hydrostatic_pressure_of_a_still_tank_is_linear():
    n = 24
    dx = 1.0 / n
    y = (np.arange(n) + 0.5) * dx
    phi = np.broadcast_to((y - 0.55)[None, :], (n, n)).astype(np.float32).copy()
    rho, g, dt = 1000.0, 9.81, 0.02
    v = np.zeros((n, n + 1), np.float32)
    v[:] = -g * dt
    u = np.zeros((n + 1, n), np.float32)
    velocity, pressure, report = mb.pressure.solve(
        (u, v), dx=dx, dt=dt, liquid=phi, density=rho, tolerance=1e-10
    )
    liquid = phi < 0
    expected = rho * g * (0.55 - np.broadcast_to(y[None, :], (n, n)))
    assert np.abs(pressure[liquid] - expected[liquid]).max() < 1e-6 * expected.max()
    assert report["stop"] == "converged"
    # The faces between liquid cells come to rest.
    _, v_after = velocity
    between = liquid[:, 1:] & liquid[:, :-1]
    assert np.abs(v_after[:, 1:-1][between]).max() < 1e-5


def test_a_solve_that_cannot_converge_raises_solver_error_with_the_residual():
    rng = np.random.default_rng(1)
    velocity = random_field((32, 32), rng)
    with pytest.raises(
        mb.SolverError, match=r"did not converge: after 2 iterations the residual is"
    ):
        mb.pressure.solve(velocity, dx=1.0, max_iterations=2, tolerance=1e-12)


def test_bad_input_is_refused():
    rng = np.random.default_rng(2)
    velocity = random_field((8, 8), rng)
    velocity[0][3, 3] = np.nan
    with pytest.raises(ValueError, match=r"velocity\[0\] holds values that are not finite"):
        mb.pressure.solve(velocity, dx=0.1)
    velocity = random_field((8, 8), rng)
    with pytest.raises(ValueError, match="dx must be positive"):
        mb.pressure.solve(velocity, dx=-0.1)
    with pytest.raises(ValueError, match="density must be positive"):
        mb.pressure.solve(velocity, dx=0.1, density=-1.0)
    with pytest.raises(ValueError, match="solver must be one of"):
        mb.pressure.solve(velocity, dx=0.1, solver="gauss")
    with pytest.raises(ValueError, match=r"velocity\[1\] has shape"):
        mb.pressure.solve([velocity[0], velocity[0]], dx=0.1)


def test_a_divergence_source_is_met_and_an_incompatible_one_is_reported():
    n, dx = 20, 0.05
    u = np.zeros((n + 1, n), np.float32)
    v = np.zeros((n, n + 1), np.float32)
    source = np.zeros((n, n), np.float32)
    source[8:12, 4:8] = 2.0  # 1/s: gas appearing, as burning fuel will make it
    velocity, _, report = mb.pressure.solve(
        (u, v), dx=dx, dt=0.01, divergence=source, walls={"y+": "open"}, tolerance=1e-10
    )
    assert report["incompatibility"] == 0
    u, v = velocity
    div = (np.diff(u, axis=0) + np.diff(v, axis=1)) / dx
    assert np.abs(div - source).max() < 1e-4
    # Everything made leaves through the open top: 2 1/s over 0.04 m^2.
    assert v[:, -1].sum() * dx == pytest.approx(2.0 * 16 * dx * dx, rel=1e-4)
    # In a closed box the gas has nowhere to go: the solve makes the source
    # compatible (removes its mean) and says how much it removed.
    _, _, closed = mb.pressure.solve((u * 0, v * 0), dx=dx, dt=0.01, divergence=source)
    assert closed["incompatibility"] > 0
