"""Solids as the fluid's moving boundary (Losasso et al. 2006, section VIII):
the projection holds the faces of the cells a solid covers at the solid's
effective velocity, its motion over the step."""

from __future__ import annotations

import numpy as np

import meltburn as mb


def _gas_with_a_rigid_ball(
    velocity: tuple[float, float, float], coupling: str = "one-way"
) -> mb.Simulation:
    scene = mb.Scene(lower=(0, 0, 0), upper=(1.0, 1.0, 1.0), resolution=24, gravity=(0.0, 0.0, 0.0))
    # A faint source keeps the gas stepping; it is far from the ball.
    scene.add_smoke_source(mb.shapes.box((0.85, 0.0, 0.85), (0.95, 0.04, 0.95)), temperature=300)
    scene.add_rigid(
        mb.shapes.sphere((0.4, 0.5, 0.5), 0.15),
        mb.Rigid(density=500),
        velocity=velocity,
        coupling=coupling,
    )
    return mb.Simulation(scene)


def test_a_ball_moving_through_air_pushes_it_at_its_own_speed():
    # Guendelman et al. 2005: the faces of the cells inside a moving solid
    # are Neumann faces at the solid's velocity, so the fluid beside them
    # moves with the solid's normal velocity.
    speed = 0.5
    sim = _gas_with_a_rigid_ball((speed, 0.0, 0.0))
    sim.step(0.01)
    fields = sim.fields()
    u = fields["velocity_x"]
    dx = 1.0 / 24
    # x faces whose centre lies inside the ball after the step: its velocity.
    centre = np.array([0.4 + speed * 0.01, 0.5, 0.5])
    i, j, k = np.meshgrid(
        np.arange(u.shape[0]), np.arange(u.shape[1]), np.arange(u.shape[2]), indexing="ij"
    )
    faces = np.stack([i * dx, (j + 0.5) * dx, (k + 0.5) * dx], axis=-1)
    inside = np.linalg.norm(faces - centre, axis=-1) < 0.15 - 1.5 * dx
    assert inside.sum() > 20
    np.testing.assert_allclose(u[inside], speed, rtol=1e-5)
    # Ahead of the ball the air is pushed forward, behind it drawn after it.
    ahead = u[int(0.62 / dx), 12, 12]
    behind = u[int(0.18 / dx), 12, 12]
    assert ahead > 0.1 * speed and behind > 0.1 * speed, (ahead, behind)


def test_a_ball_at_rest_leaves_still_air_still():
    sim = _gas_with_a_rigid_ball((0.0, 0.0, 0.0))
    sim.step(0.01)
    fields = sim.fields()
    for axis in "xyz":
        near_ball = fields[f"velocity_{axis}"][4:16, 6:18, 6:18]
        assert np.abs(near_ball).max() < 1e-3


def test_a_run_with_a_moving_solid_resumes_to_the_frames_of_an_uninterrupted_run(tmp_path):
    # The moving boundary is rebuilt from the solids at every step, so a run
    # resumed from a checkpoint meets the same boundary as one that was not
    # stopped, and writes the same fields.
    def scene() -> mb.Scene:
        s = mb.Scene(lower=(0, 0, 0), upper=(1.0, 1.0, 1.0), resolution=16)
        s.add_smoke_source(mb.shapes.box((0.4, 0.0, 0.4), (0.6, 0.06, 0.6)), temperature=600)
        s.add_rigid(mb.shapes.sphere((0.2, 0.6, 0.5), 0.12), velocity=(2.0, 0.5, 0.0))
        return s

    whole, parts = tmp_path / "whole", tmp_path / "parts"
    mb.Simulation(scene()).run(frames=4, fps=24, out=whole, progress=False)
    mb.Simulation(scene()).run(frames=2, fps=24, out=parts, progress=False)
    mb.Simulation(scene()).run(frames=4, fps=24, out=parts, resume=True, progress=False)
    for name in ("frame_0003.vti", "frame_0004.vti", "frame_0004_solid_rigid0.ply"):
        assert (whole / name).read_bytes() == (parts / name).read_bytes(), name
