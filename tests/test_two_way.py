"""Two-way solid-fluid coupling against what physics says (Losasso et al.
2006, section VIII; Guendelman et al. 2005): bodies float at Archimedes'
draft, accelerate with the added mass of potential flow, stay at rest when
as dense as the water, and are held up by a strong enough jet."""

from __future__ import annotations

import numpy as np
import pytest

import meltburn as mb

G = 9.81
SIDE = 0.6  # the tank, m
LEVEL = 0.3  # its water, m


def _tank(resolution: int, level: float = LEVEL, **scene: object) -> mb.Scene:
    s = mb.Scene(
        lower=(0, 0, 0), upper=(SIDE,) * 3, resolution=resolution, walls={"y+": "open"}, **scene
    )
    s.add_liquid(mb.shapes.box((0, 0, 0), (SIDE, level, SIDE)))
    return s


def _level(sim: mb.Simulation) -> float:
    """The water's height in the tank's corners, far from what floats."""
    phi = sim.fields()["liquid_phi"]
    n = phi.shape[0]
    dx = SIDE / n
    heights = []
    for i, k in [(1, 1), (1, n - 2), (n - 2, 1), (n - 2, n - 2)]:
        column = phi[i, :, k]
        j = int(np.argmax(column > 0))
        heights.append((j - 0.5 + -column[j - 1] / (column[j] - column[j - 1])) * dx)
    return float(np.mean(heights))


def _drafts(n: int, relative_density: float, height: float = 0.1) -> tuple[np.ndarray, float]:
    """A flat box of `relative_density` released at its Archimedes draft in
    the tank on `n` cells a side: its draft each step over the second half
    of 1 s, as a fraction of its height, and the cell in that fraction."""
    width = 0.25
    scene = _tank(n)
    bottom = LEVEL - relative_density * height
    c = SIDE / 2
    scene.add_rigid(
        mb.shapes.box(
            (c - width / 2, bottom, c - width / 2), (c + width / 2, bottom + height, c + width / 2)
        ),
        mb.Rigid(density=1000 * relative_density),
    )
    sim = mb.Simulation(scene)
    drafts = []
    while sim.time < 1.0:
        sim.step()
        drafts.append((_level(sim) - sim.solids[0].vertices()[:, 1].min()) / height)
    return np.array(drafts[len(drafts) // 2 :]), SIDE / n / height


@pytest.mark.parametrize("relative_density", [0.25, 0.5, 0.8])
def test_a_floating_box_keeps_the_draft_archimedes_gives_it(relative_density):
    # Archimedes: a body floats with the water it displaces as heavy as
    # itself, so a box of relative density s floats with s of its height
    # under the surface. A flat box (width 2.5 times its height) floats
    # upright at every density (its metacentre is above its centre of
    # mass); a cube would tip over between 0.21 and 0.79.
    late, cell = _drafts(32, relative_density)
    assert abs(late.mean() - relative_density) < cell, (late.mean(), relative_density)
    assert np.abs(late - relative_density).max() < cell, late


@pytest.mark.validate  # about 45 s each
@pytest.mark.parametrize("relative_density", [0.25, 0.5, 0.8])
def test_on_cells_half_as_wide_the_box_keeps_its_draft_within_the_smaller_cell(relative_density):
    # The same Archimedes draft at 64 cells a side: the bound is the cell,
    # 9.4 mm, a tenth of the box's height, where it was a fifth at 32.
    late, cell = _drafts(64, relative_density)
    assert abs(late.mean() - relative_density) < cell, (late.mean(), relative_density)
    assert np.abs(late - relative_density).max() < cell, late


@pytest.mark.parametrize("density", [3000.0, 300.0])
def test_a_ball_released_in_still_water_accelerates_with_its_added_mass(density):
    # Potential flow around a sphere (Lamb, Hydrodynamics, section 92): it
    # carries half its volume of water with it, so released from rest it
    # accelerates at (rho_s - rho) g / (rho_s + rho / 2): a dense ball sinks,
    # a light one rises, neither at the rate gravity and buoyancy alone give.
    scene = _tank(32, level=0.55)
    scene.add_rigid(mb.shapes.sphere((0.3, 0.3, 0.3), 0.06), mb.Rigid(density=density))
    sim = mb.Simulation(scene)
    for _ in range(4):
        sim.step(0.005)
    ball = sim.solids[0]
    acceleration = ball.momentum()[1] / ball.mass() / sim.time
    exact = -(density - 1000) / (density + 500) * G
    assert np.sign(acceleration) == np.sign(exact)
    assert abs(acceleration / exact - 1) < 0.1, (acceleration, exact)


def _neutral_box(correction: bool, elastic: bool = False) -> tuple[float, float]:
    """The fastest a body as dense as the water, released at rest deep in a
    still tank, moves over 2 s, m/s, and the farthest it drifts, in cells:
    a rigid box, or an elastic cube off the lattice of its mesh (its
    surface cuts its boundary elements), as stiff as ice: a soft one is
    squeezed denser than the water by its depth, and sinks
    (`test_the_water_squeezes_an_elastic_cube_by_its_depth_over_its_bulk_modulus`)."""
    scene = _tank(24, level=0.45, coupling_correction=correction)
    if elastic:
        scene.add_deformable(
            mb.shapes.box((0.227, 0.123, 0.229), (0.377, 0.273, 0.379)),
            mb.Elastic(youngs_modulus=1e9, density=1000),
            spacing=0.04,
        )
    else:
        scene.add_rigid(
            mb.shapes.box((0.225, 0.125, 0.225), (0.375, 0.275, 0.375)), mb.Rigid(density=1000)
        )
    sim = mb.Simulation(scene)
    start = sim.solids[0].vertices().mean(axis=0)
    speed = drift = 0.0
    while sim.time < 2.0:
        sim.step()
        box = sim.solids[0]
        speed = max(speed, float(np.linalg.norm(box.momentum() / box.mass())))
        drift = max(drift, float(np.linalg.norm(box.vertices().mean(axis=0) - start)))
    return speed, drift / (SIDE / 24)


@pytest.mark.parametrize("elastic", [False, True], ids=["rigid", "elastic"])
def test_a_body_as_dense_as_the_water_stays_at_rest_in_it(elastic):
    # Losasso et al. 2006, section VIII: with the solid's velocity in the
    # coupled solve less what the last coupling forces gave it, a neutrally
    # buoyant body at rest in still water sees the hydrostatic pressure that
    # holds it, and stays. The elastic cube's lumped masses are centred on
    # its material's centroid, where the buoyancy acts: centred on the
    # elements' instead, it turned at 0.4 rad/s and reached 1.7e-2 m/s.
    speed, drift = _neutral_box(correction=True, elastic=elastic)
    assert speed < 1e-3 and drift < 0.5, (speed, drift)


def test_the_water_squeezes_an_elastic_cube_by_its_depth_over_its_bulk_modulus():
    # Linear elasticity under hydrostatic pressure (Timoshenko and Goodier,
    # Theory of Elasticity, section 3): a body under the pressure p all
    # round loses p / K of its volume, K = E / (3 (1 - 2 nu)); in water p is
    # rho g d at the depth d of its centre, give or take the pressure's
    # variation over the body, which squeezes it no more than that on
    # average. The paper's rule (Losasso et al. 2006, section VIII) presses
    # each surface triangle's nodes: the squeeze comes from the fluid alone.
    # Denser for it than the water, the cube then sinks, at most at the
    # rate its lost buoyancy gives without the water it carries along.
    e, nu = 1e6, 0.3
    scene = _tank(24, level=0.45)
    scene.add_deformable(
        mb.shapes.box((0.227, 0.123, 0.229), (0.377, 0.273, 0.379)),
        mb.Elastic(youngs_modulus=e, poisson_ratio=nu, density=1000),
        spacing=0.04,
    )
    sim = mb.Simulation(scene)
    rest = sim.solids[0].volume()
    speeds = []
    while sim.time < 0.45:
        sim.step()
        cube = sim.solids[0]
        speeds.append((sim.time, cube.momentum()[1] / cube.mass()))
    cube = sim.solids[0]
    depth = 0.45 - cube.vertices()[:, 1].mean()
    lost = 1 - cube.volume() / rest
    exact = 1000 * G * depth * 3 * (1 - 2 * nu) / e
    assert abs(lost / exact - 1) < 0.05, (lost, exact)
    (t0, v0), (t1, v1) = speeds[len(speeds) // 2], speeds[-1]
    sinking = -(v1 - v0) / (t1 - t0)
    assert 0.5 * G * lost < sinking < 1.05 * G * lost, (sinking, G * lost)


@pytest.mark.validate  # 20 s of make test; run by make validate
@pytest.mark.parametrize("elastic", [False, True], ids=["rigid", "elastic"])
def test_without_the_correction_a_neutral_body_does_not_stay(elastic):
    # The same bodies with the solid's plain velocity in the coupled solve:
    # the solid and the water disagree on the velocity without pressure,
    # and the coupled pressure sets them moving (the paper's argument).
    speed, drift = _neutral_box(correction=False, elastic=elastic)
    assert speed > 1e-2 and drift > 0.5, (speed, drift)


@pytest.mark.parametrize(("density", "lifted"), [(5.0, True), (500.0, False)])
def test_an_upward_jet_lifts_a_light_plate_and_not_a_heavy_one(density, lifted):
    # A jet of 10 m/s presses about rho v^2 / 2 = 60 Pa on what it meets: more
    # than a 4 cm plate of 5 kg/m^3 weighs per area (2 Pa), far less than one
    # of 500 kg/m^3 (196 Pa).
    scene = mb.Scene(lower=(0, 0, 0), upper=(1, 1, 1), resolution=24, walls={"y+": "open"})
    scene.add_smoke_source(
        mb.shapes.box((0.35, 0.0, 0.35), (0.65, 0.08, 0.65)), temperature=300, velocity=(0, 10, 0)
    )
    scene.add_rigid(mb.shapes.box((0.3, 0.14, 0.3), (0.7, 0.18, 0.7)), mb.Rigid(density=density))
    sim = mb.Simulation(scene)
    while sim.time < 1.0:
        sim.step()
    bottom = sim.solids[0].vertices()[:, 1].min()
    if lifted:
        assert bottom > 0.3, bottom
    else:
        assert bottom < 0.01, bottom


def test_a_coupling_mode_that_does_not_exist_is_refused_by_name():
    scene = _tank(8)
    with pytest.raises(ValueError, match="two-way"):
        scene.add_rigid(mb.shapes.sphere((0.3, 0.45, 0.3), 0.05), coupling="twoway")


def test_a_one_way_ball_falls_through_water_as_through_air():
    # One-way: the solid moves the water and feels nothing of it.
    scene = _tank(16)
    scene.add_rigid(
        mb.shapes.sphere((0.3, 0.2, 0.3), 0.06), mb.Rigid(density=500), coupling="one-way"
    )
    sim = mb.Simulation(scene)
    for _ in range(3):
        sim.step(0.005)
    ball = sim.solids[0]
    assert abs(ball.momentum()[1] / ball.mass() + G * sim.time) < 1e-6
    # Nothing is coupled two ways, so no coupled solve ran.
    assert sim.last_step.coupling_iterations == 0


def test_a_step_reports_the_coupled_solve_beside_the_fluids():
    scene = _tank(16)
    scene.add_rigid(mb.shapes.sphere((0.3, 0.2, 0.3), 0.06), mb.Rigid(density=500))
    sim = mb.Simulation(scene)
    # (The first step's coupled solve starts from the pressure it was primed
    # with, and may have nothing left to do.)
    for _ in range(3):
        sim.step(0.005)
    report = sim.last_step
    assert report.iterations > 0
    assert report.coupling_iterations > 0
    assert 0.0 < report.coupling_seconds < report.projection_seconds


def test_solids_that_overlap_at_the_start_are_refused():
    scene = _tank(8)
    scene.add_rigid(mb.shapes.box((0.2, 0.35, 0.2), (0.4, 0.45, 0.4)), name="lid")
    scene.add_rigid(mb.shapes.sphere((0.3, 0.45, 0.3), 0.05), name="ball")
    with pytest.raises(mb.SceneError, match="overlaps"):
        mb.Simulation(scene)
