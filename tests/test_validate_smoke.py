"""Validation at production resolution (``make validate``): the demo plume at 64
cells across (64 x 128 x 64) for one second of simulated time."""

from __future__ import annotations

import numpy as np
import pytest

import meltburn as mb
from meltburn.demo import plume_scene

pytestmark = pytest.mark.validate


def test_plume_at_64_cells_across_stays_divergence_free_and_respects_obstacles():
    scene = plume_scene(resolution=64)
    sim = mb.Simulation(scene)
    dx = scene.dx
    while sim.time < 1.0:
        sim.step()
        r = sim.last_step
        assert r.relative_residual <= scene.gas.tolerance
        assert (
            r.divergence_after
            <= scene.gas.tolerance * r.divergence_before + 1e-6 * r.max_speed / dx
        )
    f = sim.fields()
    solid = f["solid"]
    for axis, name in enumerate(("velocity_x", "velocity_y", "velocity_z")):
        u = f[name]
        blocked = np.zeros(u.shape, bool)
        upper = [slice(None)] * 3
        lower = [slice(None)] * 3
        upper[axis] = slice(1, None)
        lower[axis] = slice(None, -1)
        blocked[tuple(upper)] |= solid
        blocked[tuple(lower)] |= solid
        assert np.all(u[blocked] == 0), name
    # After a second the plume's head has risen past the ball's centre (0.75 m).
    d = f["density"]
    y = (np.arange(d.shape[1]) + 0.5) * dx
    assert d[:, y > 0.75].sum() > 0.05 * d.sum()
    assert np.isfinite(f["pressure"]).all()
