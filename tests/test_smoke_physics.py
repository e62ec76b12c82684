"""The smoke simulation through the Python API, against what physics demands."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

import meltburn as mb
from conftest import small_scene


def test_every_projection_leaves_divergence_below_the_solver_tolerance():
    sim = mb.Simulation(small_scene(gas=mb.Gas(tolerance=1e-8)))
    dx = sim.scene.dx
    for _ in range(8):
        sim.step()
        report = sim.last_step
        assert report.relative_residual <= 1e-8
        # The residual is dx^2/dt times the divergence; f32 storage adds ~1e-7 |u|/dx.
        bound = 1e-8 * report.divergence_before + 1e-6 * report.max_speed / dx
        assert report.divergence_after <= bound


def test_the_fields_are_divergence_free_and_obstacle_faces_carry_no_flow():
    sim = mb.Simulation(small_scene())
    for _ in range(10):
        sim.step()
    f = sim.fields()
    u, v, w, solid = f["velocity_x"], f["velocity_y"], f["velocity_z"], f["solid"]
    assert u.shape == (13, 24, 12) and v.shape == (12, 25, 12) and w.shape == (12, 24, 13)
    divergence = (np.diff(u, axis=0) + np.diff(v, axis=1) + np.diff(w, axis=2)) / sim.scene.dx
    fluid = ~solid
    assert np.abs(divergence[fluid]).max() < 1e-3 * np.abs(v).max() / sim.scene.dx
    blocked_x = np.zeros(u.shape, bool)
    blocked_x[1:] |= solid
    blocked_x[:-1] |= solid
    assert solid.any() and np.all(u[blocked_x] == 0)
    # Closed side walls carry no flow; the open top lets gas out.
    assert np.all(u[0] == 0) and np.all(u[-1] == 0) and np.all(w[:, :, 0] == 0)
    assert np.abs(v[:, -1]).max() > 0


def test_closed_box_of_uniform_smoke_stays_at_rest():
    scene = mb.Scene(
        lower=(0, 0, 0),
        upper=(1, 1, 1),
        resolution=12,
        walls="closed",
        gas=mb.Gas(smoke_weight=0.4, vorticity=0.5, tolerance=1e-10),
    )
    sim = mb.Simulation(scene)
    state = sim.state()
    state["density"] = np.full_like(state["density"], 0.8)
    state["temperature"] = np.full_like(state["temperature"], 330.0)
    sim.set_state(state)
    for _ in range(10):
        sim.step(0.02)
    f = sim.fields()
    speed = max(np.abs(f[k]).max() for k in ("velocity_x", "velocity_y", "velocity_z"))
    # Each step's buoyancy alone would be 9.81 * (37/293 - 0.32) * 0.02 = 0.04 m/s.
    assert speed < 1e-5
    assert np.allclose(f["density"], 0.8, atol=1e-5)
    # Hydrostatics: the pressure balances the uniform buoyancy, so it is linear in y.
    p = f["pressure"]
    gradient = np.diff(p, axis=1) / scene.dx
    assert np.allclose(gradient, gradient.mean(), rtol=1e-4)
    rho, g = 1.2, -9.81
    buoyancy = g * (0.4 * 0.8 - (330.0 - 293.15) / 293.15)
    assert gradient.mean() == pytest.approx(rho * buoyancy, rel=1e-4)


@pytest.mark.parametrize("dimension", [2, 3])
def test_smoke_at_rest_around_an_obstacle_stays_at_rest_with_every_force_on(dimension):
    # Uniform smoke at a uniform temperature in a closed box, a ball in it:
    # buoyancy is balanced by a hydrostatic pressure, so nothing may move
    # (Fedkiw, Stam and Jensen 2001's forces act on a fluid at rest). Vorticity
    # confinement once took the curl of the velocity after buoyancy, which
    # jumps at the obstacle's faces: 2e-3 m/s after 50 steps in 3D.
    centre = (0.5, 0.5, 0.5)[:dimension]
    scene = mb.Scene(
        lower=(0,) * dimension,
        upper=(1,) * dimension,
        resolution=16,
        walls="closed",
        gas=mb.Gas(smoke_weight=0.4, vorticity=0.5, tolerance=1e-10),
    )
    scene.add_obstacle(mb.shapes.sphere(centre, 0.2))
    sim = mb.Simulation(scene)
    state = sim.state()
    state["density"] = np.full_like(state["density"], 0.8)
    state["temperature"] = np.full_like(state["temperature"], 330.0)
    sim.set_state(state)
    for _ in range(50):
        sim.step(0.02)
    f = sim.fields()
    axes = ("velocity_x", "velocity_y", "velocity_z")[:dimension]
    speed = max(np.abs(f[k]).max() for k in axes)
    # Each step's buoyancy alone would be 0.04 m/s.
    assert speed < 1e-6


def test_hot_smoke_rises_and_a_2d_scene_works_too():
    scene = mb.Scene(lower=(0, 0), upper=(1, 2), resolution=(24, 48))
    scene.add_smoke_source(mb.shapes.sphere((0.5, 0.2), 0.1), temperature=500)
    sim = mb.Simulation(scene)
    sim.step()

    def height(f):
        d = f["density"]
        y = (np.arange(d.shape[1]) + 0.5) * scene.dx
        return float((d.sum(axis=0) * y).sum() / d.sum())

    start = height(sim.fields())
    while sim.time < 0.5:
        sim.step()
    assert height(sim.fields()) > start + 0.1


def test_long_steps_release_the_gil():
    scene = mb.Scene(lower=(0, 0, 0), upper=(1, 1, 1), resolution=40, walls="closed")
    scene.add_smoke_source(mb.shapes.sphere((0.5, 0.3, 0.5), 0.15), temperature=500)
    sim = mb.Simulation(scene)
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    sim.step(0.01)
    thread = threading.Thread(target=count)
    thread.start()
    started = time.perf_counter()
    sim.step(0.01)
    finished = time.perf_counter()
    stop.set()
    thread.join()
    during = [t for t in ticks if started < t < finished]
    # Had the step held the GIL, the counter could not have run meanwhile.
    assert finished - started > 0.02
    assert len(during) >= 3
