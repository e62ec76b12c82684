"""Liquid scenes through the Python API: physics, output, resume, errors."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

import meltburn as mb
from conftest import meltburn_command
from meltburn.output import read_points, read_vti


def tank(resolution=(24, 12, 12), **liquid) -> mb.Scene:
    """A 0.6 x 0.3 x 0.3 m tank with a water column against its left wall."""
    scene = mb.Scene(
        lower=(0, 0, 0),
        upper=(0.6, 0.3, 0.3),
        resolution=resolution,
        walls="closed",
        liquid=mb.Liquid(**liquid),
    )
    scene.add_liquid(mb.shapes.box((0, 0, 0), (0.2, 0.2, 0.3)))
    return scene


def test_a_still_pool_stays_still_and_keeps_its_volume():
    scene = mb.Scene(lower=(0, 0), upper=(1, 0.5), resolution=(32, 16), walls="closed")
    scene.add_liquid(mb.shapes.box((-1, -1), (2, 0.2)))
    sim = mb.Simulation(scene)
    volume = sim.liquid_volume()
    assert volume == pytest.approx(0.2, rel=1e-4)
    while sim.time < 0.5:
        sim.step()
    speed = max(np.abs(sim.fields()[k]).max() for k in ("velocity_x", "velocity_y"))
    assert speed < 1e-4
    assert sim.liquid_volume() == pytest.approx(volume, rel=1e-4)


def test_a_dam_break_writes_a_closed_surface_droplets_and_volumes(tmp_path):
    sim = mb.Simulation(tank())
    volume = sim.liquid_volume()
    sim.run(frames=3, fps=24, out=tmp_path, progress=False)
    surface = trimesh.load(tmp_path / "frame_0003_liquid.ply")
    assert surface.is_watertight and surface.is_winding_consistent
    positions, attributes = read_points(tmp_path / "frame_0003_droplets.ply")
    assert positions.shape[1] == 3 and len(attributes["pscale"]) == len(positions)
    # The closed surface holds what the level set measures (the droplets aside),
    # but for how each closes the liquid against the walls (the mesh mirrors the
    # level set into ghost cells, the measure holds it constant to the wall).
    droplets = (4 / 3 * np.pi * attributes["pscale"].astype(float) ** 3).sum()
    assert surface.volume == pytest.approx(sim.liquid_volume() - droplets, rel=0.03)
    # A violent collapse at 12 cells of height: the liquid keeps its volume to 5%.
    assert sim.liquid_volume() == pytest.approx(volume, rel=0.05)
    arrays, _, _ = read_vti(tmp_path / "frame_0003.vti")
    np.testing.assert_array_equal(arrays["liquid_phi"], sim.fields()["liquid_phi"])
    assert "density" not in arrays
    # The column has collapsed: liquid now reaches past its start.
    phi = arrays["liquid_phi"]
    assert (phi[10:] < 0).any()


def test_injected_droplets_fall_and_rejoin_the_pool():
    scene = mb.Scene(lower=(0, 0), upper=(1, 1), resolution=(32, 32), walls="closed")
    scene.add_liquid(mb.shapes.box((-1, -1), (2, 0.3)))
    sim = mb.Simulation(scene)
    sim.add_droplets([[0.5, 0.8], [0.3, 0.9]], [[0.0, 0.0], [0.5, 0.0]], [0.005, 0.005])
    assert len(sim.droplets()[0]) == 2
    while sim.time < 0.5:
        sim.step()
    # A fall of 0.6 m takes 0.35 s: both have landed and rejoined as markers.
    assert len(sim.droplets()[0]) == 0
    with pytest.raises(ValueError, match="radius"):
        sim.add_droplets([[0.5, 0.5]], [[0.0, 0.0]], [-1.0])


def test_resume_of_a_liquid_run_repeats_it(tmp_path):
    whole, resumed = tmp_path / "whole", tmp_path / "resumed"
    mb.Simulation(tank()).run(frames=4, out=whole, progress=False)
    mb.Simulation(tank()).run(frames=2, out=resumed, progress=False)
    mb.Simulation(tank()).run(frames=4, out=resumed, resume=True, progress=False)
    for frame in ("frame_0003.vti", "frame_0004.vti"):
        a, _, _ = read_vti(whole / frame)
        b, _, _ = read_vti(resumed / frame)
        np.testing.assert_array_equal(a["liquid_phi"], b["liquid_phi"])
        np.testing.assert_array_equal(a["velocity"], b["velocity"])


def test_bad_liquids_are_refused():
    scene = tank()
    scene.add_obstacle(mb.shapes.box((0, 0, 0), (0.2, 0.2, 0.3)))
    with pytest.raises(mb.SceneError, match="leave no cell of liquid outside the obstacles"):
        mb.Simulation(scene)
    outside = mb.Scene(lower=(0, 0), upper=(1, 1), resolution=(8, 8))
    outside.add_liquid(mb.shapes.sphere((3, 3), 0.5))
    with pytest.raises(mb.SceneError, match=r"liquids\[0\] \(sphere\): lies wholly outside"):
        mb.Simulation(outside)
    with pytest.raises(ValueError, match="particles_per_cell must be at least 1"):
        mb.Liquid(particles_per_cell=0)
    with pytest.raises(ValueError, match="Liquid density must be positive"):
        mb.Liquid(density=-1000)
    smoky = tank()
    with pytest.raises(mb.SceneError, match="both liquid and smoke"):
        smoky.add_smoke_source(mb.shapes.sphere((0.4, 0.2, 0.15), 0.05))
    sim = mb.Simulation(tank())
    state = sim.state()
    state["velocity_x"] = state["velocity_x"].copy()
    state["velocity_x"][2, 2, 2] = np.nan
    with pytest.raises(ValueError, match="velocity holds values that are not finite"):
        sim.set_state(state)


def test_a_liquid_preview_renders(tmp_path):
    mb.Simulation(tank()).run(frames=2, out=tmp_path, progress=False)
    result = meltburn_command("preview", str(tmp_path), "--width", "256")
    assert result.returncode == 0, result.stderr
    from PIL import Image

    image = np.asarray(Image.open(tmp_path / "preview.png"))
    # Water is drawn blue: more blue than red somewhere in the picture.
    assert (image[..., 2].astype(int) - image[..., 0] > 40).any()


def test_a_liquid_source_fills_a_tank_at_its_inflow_rate():
    # A 2D nozzle 0.1 m wide pouring down at 1 m/s into an empty tank: 0.1 m^2/s.
    scene = mb.Scene(lower=(0, 0), upper=(1, 1), resolution=(40, 40), walls="closed")
    scene.add_liquid_source(mb.shapes.box((0.45, 0.8), (0.55, 0.9)), velocity=(0.0, -1.0))
    sim = mb.Simulation(scene)
    start = sim.liquid_volume()
    while sim.time < 0.4:
        sim.step()
    gained = sim.liquid_volume() - start
    # The nozzle fills (0.01 m^2) and stays full; the jet leaves it at the inflow
    # rate. Measured: 2% over without volume control (the outside markers left in
    # a refilled source once carved it out, and half the inflow was lost); with
    # it, whose target counts the nozzle's section times its speed, 0.02% over.
    assert gained == pytest.approx(0.1 * 0.1 + 0.1 * sim.time, rel=0.02)


def test_water_falling_from_an_open_lid_draws_no_water_in():
    # A slab of water hanging from the open top of a 2D tank falls freely: air
    # comes in behind it through the lid. The level set's schemes repeat the
    # edge value beyond the grid, which brought water in instead (a ball
    # splashing against an open lid at 24 x 36 x 24 drew in 130% of its volume
    # in two seconds). Without volume control, so the rule alone is seen.
    scene = mb.Scene(
        lower=(0, 0),
        upper=(1, 1),
        resolution=(32, 32),
        walls={"y+": "open"},
        liquid=mb.Liquid(volume_control=False),
    )
    scene.add_liquid(mb.shapes.box((-1, 0.7), (2, 2)))
    sim = mb.Simulation(scene)
    start = sim.liquid_volume()
    while sim.time < 0.2:
        sim.step()
    phi = sim.fields()["liquid_phi"]
    # The slab's top has left the lid by g t^2 / 2 = 0.196 m, six cells.
    # Measured: the slab 1.1% thicker than it started (the measure cannot see
    # a surface between the lid and the centres of the cells under it, and
    # counts them full until it passes them); 37% before air came in.
    assert (phi[:, -4:] > 0).all()
    assert sim.liquid_volume() == pytest.approx(start, rel=0.02)


def test_air_particles_caught_in_sloshing_water_do_not_eat_it():
    """Enright, Marschner and Fedkiw (2002) delete outside particles that stay
    escaped after the reinitialisation. Kept as markers, an air particle caught
    in the liquid carves a bubble of its radius at every correction, and the
    water of a sloshing tank (96 x 48, released from a tilted surface, CFL 0.5)
    lost 7.0% in 3 s with the default WENO5 transport; measured now: 0.9%."""
    scene = mb.Scene(lower=(0, 0), upper=(1, 0.5), resolution=(96, 48), walls="closed", cfl=0.5)
    scene.add_liquid(mb.shapes.box((-1, -1), (2, 0.2)) | mb.shapes.box((-1, -1), (0.3, 0.3)))
    sim = mb.Simulation(scene)
    volume = sim.liquid_volume()
    while sim.time < 3.0:
        sim.step()
    assert sim.liquid_volume() == pytest.approx(volume, rel=0.02)


def _hot_pour() -> mb.Scene:
    """A 2D nozzle pouring water at 350 K into a pool at 290 K."""
    scene = mb.Scene(
        lower=(0, 0),
        upper=(1, 1),
        resolution=(32, 32),
        walls="closed",
        gas=mb.Gas(ambient_temperature=280.0),
    )
    scene.add_liquid(mb.shapes.box((-1, -1), (2, 0.3)), temperature=290.0)
    scene.add_liquid_source(
        mb.shapes.box((0.45, 0.8), (0.55, 0.9)), velocity=(0.0, -1.5), temperature=350.0
    )
    return scene


def test_hot_water_poured_into_a_cold_pool_carries_its_heat():
    """The liquid's temperature is carried with it, T_t + u . grad T = 0
    (Losasso et al. 2006, Figures 8 and 9: hot water injected into a scene):
    the nozzle's cells hold 350 K, the jet brings 350 K water into the 290 K
    pool, and transport makes no temperature outside the range it was given.
    The felt temperature (what melts solids) is the liquid's in the liquid
    and the air's ambient elsewhere."""
    sim = mb.Simulation(_hot_pour())
    start = sim.fields()
    assert start["liquid_temperature"][:, :5].max() == pytest.approx(290.0)
    assert start["liquid_temperature"][15, 27] == pytest.approx(350.0)
    while sim.time < 0.4:
        sim.step()
    fields = sim.fields()
    carried, felt = fields["liquid_temperature"], fields["temperature"]
    assert carried.min() >= 280.0 - 1e-3 and carried.max() <= 350.0 + 1e-3
    assert carried[15, 27] == pytest.approx(350.0)
    # Where the jet meets the pool, below the nozzle: warmed by the jet.
    pool = fields["liquid_phi"] < 0
    below = np.zeros_like(pool)
    below[13:19, :9] = True
    assert carried[pool & below].max() > 330.0
    # Far from the jet, the pool keeps its own temperature.
    assert carried[:4, :4].max() == pytest.approx(290.0, abs=0.5)
    air = fields["liquid_phi"] > sim.scene.dx
    assert np.all(felt[air] == 280.0)
    deep = fields["liquid_phi"] < -sim.scene.dx
    np.testing.assert_allclose(felt[deep], carried[deep], atol=1e-3)


def test_resume_of_a_run_with_a_warm_liquid_repeats_it(tmp_path):
    whole, resumed = tmp_path / "whole", tmp_path / "resumed"
    mb.Simulation(_hot_pour()).run(frames=4, out=whole, progress=False)
    mb.Simulation(_hot_pour()).run(frames=2, out=resumed, progress=False)
    mb.Simulation(_hot_pour()).run(frames=4, out=resumed, resume=True, progress=False)
    for frame in ("frame_0003.vti", "frame_0004.vti"):
        a, _, _ = read_vti(whole / frame)
        b, _, _ = read_vti(resumed / frame)
        np.testing.assert_array_equal(a["temperature"], b["temperature"])
        np.testing.assert_array_equal(a["liquid_phi"], b["liquid_phi"])


def test_bad_liquid_temperatures_are_refused():
    scene = tank()
    with pytest.raises(ValueError, match="liquid temperature must be positive"):
        scene.add_liquid(mb.shapes.box((0.3, 0, 0), (0.4, 0.1, 0.3)), temperature=-5.0)
    with pytest.raises(ValueError, match="liquid source temperature"):
        scene.add_liquid_source(
            mb.shapes.box((0.3, 0, 0), (0.4, 0.1, 0.3)),
            velocity=(0, 0, 0),
            temperature=float("nan"),
        )
    sim = mb.Simulation(_hot_pour())
    state = sim.state()
    state["liquid_temperature"] = state["liquid_temperature"].copy()
    state["liquid_temperature"][3, 3] = -1.0
    with pytest.raises(ValueError, match="temperature"):
        sim.set_state(state)
