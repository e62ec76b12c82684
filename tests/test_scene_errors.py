"""Bad input gets a clear exception that names the offending value."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import meltburn as mb
from conftest import small_scene


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"resolution": (12, 0, 12)}, "resolution[1]"),
        ({"resolution": -4}, "resolution must be positive"),
        ({"upper": (0.5, 0.0, 0.5)}, "upper[1] = 0.0 must exceed lower[1]"),
        ({"upper": (0.5, math.nan, 0.5)}, "upper[1] must be a finite number"),
        ({"resolution": (12, 12, 12)}, "cells must be cubes"),
        ({"cfl": -1.0}, "cfl must be positive"),
        ({"max_time_step": 0.0}, "max_time_step must be positive (seconds), got 0"),
        ({"wall_friction": -0.2}, "wall_friction must be zero or positive, got -0.2"),
        ({"walls": {"top": "open"}}, "unknown side 'top'"),
    ],
)
def test_bad_domains_are_refused(kwargs, words):
    arguments = {"lower": (0, 0, 0), "upper": (0.5, 1.0, 0.5), "resolution": (12, 24, 12)}
    arguments.update(kwargs)
    with pytest.raises(ValueError, match=re.escape(words)):
        mb.Scene(**arguments)


@pytest.mark.parametrize(
    ("gas", "words"),
    [
        ({"density": -1.2}, "Gas density must be positive"),
        ({"vorticity": math.nan}, "Gas vorticity must be a finite number"),
        ({"ambient_temperature": 0.0}, "Gas ambient_temperature must be positive"),
        ({"solver": "magic"}, "Gas solver must be one of"),
        ({"tolerance": 2.0}, "Gas tolerance must lie between 0 and 1"),
    ],
)
def test_bad_gas_parameters_are_refused(gas, words):
    with pytest.raises(ValueError, match=words):
        mb.Gas(**gas)


def test_bad_shapes_and_sources_are_refused():
    with pytest.raises(ValueError, match="sphere radius must be positive"):
        mb.shapes.sphere((0, 0, 0), -0.1)
    with pytest.raises(ValueError, match=re.escape("box upper[2] = 0.0 must exceed lower[2]")):
        mb.shapes.box((0, 0, 0), (1, 1, 0))
    with pytest.raises(ValueError, match="torus minor_radius"):
        mb.shapes.torus((0, 0, 0), 0.1, 0.2)
    scene = small_scene()
    with pytest.raises(ValueError, match="smoke source temperature must be positive"):
        scene.add_smoke_source(mb.shapes.sphere((0.2, 0.2, 0.2), 0.05), temperature=-3)
    with pytest.raises(ValueError, match="smoke source density must be a finite number"):
        scene.add_smoke_source(mb.shapes.sphere((0.2, 0.2, 0.2), 0.05), density=math.nan)
    with pytest.raises(ValueError, match="smoke source density must be zero or positive"):
        scene.add_smoke_source(mb.shapes.sphere((0.2, 0.2, 0.2), 0.05), density=-1)
    with pytest.raises(ValueError, match="obstacle is 2D but the scene is 3D"):
        scene.add_obstacle(mb.shapes.sphere((0.2, 0.2), 0.05))


def test_obstacle_wholly_outside_the_domain_is_refused():
    scene = small_scene()
    scene.add_obstacle(mb.shapes.sphere((3.0, 0.5, 0.25), 0.1))
    with pytest.raises(
        mb.SceneError, match=r"obstacles\[1\] \(sphere\): lies wholly outside the domain"
    ):
        mb.Simulation(scene)


def test_obstacle_thinner_than_a_cell_is_refused():
    scene = small_scene()
    scene.add_obstacle(mb.shapes.box((0.05, 0.7, 0.05), (0.45, 0.705, 0.45)))
    with pytest.raises(mb.SceneError, match="covers no cell centre"):
        mb.Simulation(scene)


def test_open_mesh_is_refused_as_an_obstacle():
    # A cube with its top face missing.
    vertices = np.array([[x, y, z] for z in (0, 1) for y in (0, 1) for x in (0, 1)], float)
    vertices = 0.1 + 0.2 * vertices
    triangles = np.array(
        [
            [0, 2, 1],
            [1, 2, 3],
            [0, 1, 4],
            [1, 5, 4],
            [2, 6, 3],
            [3, 6, 7],
            [0, 4, 2],
            [2, 4, 6],
            [1, 3, 5],
            [3, 7, 5],
        ]
    )
    scene = small_scene()
    scene.add_obstacle(mb.shapes.mesh((vertices, triangles)))
    with pytest.raises(mb.SceneError, match="the mesh is not closed: 4 edges belong to a single"):
        mb.Simulation(scene)


def test_the_stanford_bunny_is_refused_as_a_volume(shared_mesh):
    bunny = mb.shapes.mesh(shared_mesh("stanford-bunny.obj"), scale=2.0, translate=(0.25, 0.0, 0.2))
    scene = small_scene()
    scene.add_obstacle(bunny)
    with pytest.raises(mb.SceneError, match=r"stanford-bunny.obj.*not closed"):
        mb.Simulation(scene)


def test_spot_is_accepted_as_an_obstacle(shared_mesh):
    # Closed once the vertices split at texture seams are merged.
    spot = mb.shapes.mesh(shared_mesh("spot.obj"), scale=0.25, translate=(0.25, 0.25, 0.25))
    scene = mb.Scene(lower=(0, 0, 0), upper=(0.5, 0.5, 0.5), resolution=40)
    scene.add_obstacle(spot)
    solid = mb.Simulation(scene).fields()["solid"]
    # Spot encloses about 0.7183 of its own units (shared/data/README.md); voxelised
    # at about 20 cells along its length the count is within a few per cent.
    volume = solid.sum() * scene.dx**3
    assert volume == pytest.approx(0.7183 * 0.25**3, rel=0.05)


def test_missing_mesh_file_is_refused():
    with pytest.raises(ValueError, match="does not exist"):
        mb.shapes.mesh("no/such/file.obj")


def test_nan_state_is_refused():
    sim = mb.Simulation(small_scene())
    state = sim.state()
    state["density"] = state["density"].copy()
    state["density"][3, 4, 5] = np.nan
    with pytest.raises(ValueError, match="density holds values that are not finite"):
        sim.set_state(state)


def test_bad_steps_are_refused():
    sim = mb.Simulation(small_scene())
    for dt in (0.0, -1.0, math.inf, math.nan):
        with pytest.raises(ValueError, match="dt must be a positive number"):
            sim.step(dt)
    with pytest.raises(ValueError, match="frames must be a positive integer"):
        sim.run(frames=0)
    with pytest.raises(ValueError, match="fps must be positive"):
        sim.run(frames=2, fps=0)


def test_an_empty_gravity_or_output_path_is_refused_not_replaced():
    with pytest.raises(ValueError, match="gravity"):
        mb.Scene(lower=(0, 0), upper=(1, 1), resolution=8, gravity=())
    sim = mb.Simulation(mb.Scene(lower=(0, 0), upper=(1, 1), resolution=8))
    with pytest.raises(ValueError, match="empty path"):
        sim.run(frames=1, out="", progress=False)
    with pytest.raises(TypeError, match="123"):
        sim.run(frames=1, out=123, progress=False)
