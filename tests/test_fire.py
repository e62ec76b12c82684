"""Fire scenes through the Python API: physics, sources, output, resume, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

import meltburn as mb
from conftest import meltburn_command
from meltburn.output import read_vti


def burner(resolution=(12, 24, 12), **fire) -> mb.Scene:
    """A nozzle on the floor of a 0.3 x 0.6 x 0.3 m box, open above."""
    scene = mb.Scene(
        lower=(0, 0, 0),
        upper=(0.3, 0.6, 0.3),
        resolution=resolution,
        fire=mb.Fire(**fire),
    )
    scene.add_fuel_source(mb.shapes.cylinder((0.15, 0.04, 0.15), 0.04, 0.05), rate=1.5)
    return scene


def test_a_disc_of_fuel_in_2d_burns_inward_at_the_flame_speed():
    # Without gravity a disc of fuel shrinks at the flame speed S: the fuel
    # inside stays at rest while the products it becomes stream outward at
    # rho_f / rho_h times the speed (Nguyen, Fedkiw and Jensen 2002, section 3).
    # The rate is measured after the first steps, which start the flow.
    scene = mb.Scene(
        lower=(0, 0),
        upper=(1, 1),
        resolution=64,
        walls="open",
        gravity=(0, 0),
        fire=mb.Fire(flame_speed=0.5),
    )
    scene.add_fuel(mb.shapes.sphere((0.5, 0.5), 0.3))
    sim = mb.Simulation(scene)
    assert sim.fuel_volume() == pytest.approx(math.pi * 0.09, rel=0.01)

    def radius() -> float:
        return math.sqrt(sim.fuel_volume() / math.pi)

    for _ in range(10):
        sim.step()
    start, r0 = sim.time, radius()
    while sim.time < 0.2:
        sim.step()
    speed = (r0 - radius()) / (sim.time - start)
    assert speed == pytest.approx(0.5, rel=0.05)
    fields = sim.fields()
    outside = fields["fuel_phi"] > 0.05
    speed_out = np.abs(fields["velocity_x"][1:] + fields["velocity_x"][:-1]) / 2
    # The products leave the front at (rho_f / rho_h - 1) S = 2 m/s.
    assert speed_out[outside].max() == pytest.approx(2.0, rel=0.1)


def test_a_burner_makes_a_hot_rising_smoky_flame(tmp_path):
    sim = mb.Simulation(burner())
    sim.run(frames=6, fps=24, out=tmp_path, progress=False)
    fields = sim.fields()
    assert (fields["fuel_phi"] < 0).any(), "the nozzle keeps a blue core of fuel"
    hot = fields["temperature"] > 1000
    assert hot.any()
    # Products rise: the hot gas lies above the nozzle and flows upward there.
    _, j, _ = np.nonzero(hot)
    assert j.max() * sim.scene.dx > 0.12
    assert fields["velocity_y"].max() > 1.0
    assert fields["density"].max() > 0.0
    assert 0.0 < fields["emission"].max() <= 1.0
    arrays, _, _ = read_vti(tmp_path / "frame_0006.vti")
    for name in ("density", "temperature", "fuel_phi", "flame"):
        assert arrays[name].shape == (12, 24, 12), name
    np.testing.assert_array_equal(arrays["flame"], fields["emission"])
    np.testing.assert_array_equal(arrays["fuel_phi"], fields["fuel_phi"])


def test_a_fire_preview_glows_in_blackbody_colours(tmp_path):
    mb.Simulation(burner()).run(frames=4, out=tmp_path, progress=False)
    result = meltburn_command("preview", str(tmp_path), "--width", "256")
    assert result.returncode == 0, result.stderr
    from PIL import Image

    image = np.asarray(Image.open(tmp_path / "preview.png")).astype(int)
    # Hot gas glows orange: bright pixels far redder than blue somewhere.
    assert ((image[..., 0] > 180) & (image[..., 0] - image[..., 2] > 80)).any()


def test_a_flame_lights_its_smoke_and_the_floor_and_the_smoke_darkens_above_it():
    # The flame as a light (inverse-square law, dimmed by the smoke between
    # by Beer-Lambert): soot just above it is lit orange, soot far above it
    # is nearly as dark as the dusk, and the floor beside it is lit.
    n = 32
    temperature = np.full((n, n, n), 293.0, dtype=np.float32)
    temperature[12:20, 1:5, 12:20] = 2000.0
    smoke = np.zeros((n, n, n), dtype=np.float32)
    smoke[12:20, 5:31, 12:20] = 0.05

    def image(flame: np.ndarray) -> np.ndarray:
        return mb._core.render_volume(
            smoke,
            [0.0, 0.0, 0.0],
            1.0 / n,
            [0.5, 0.9, 3.0],
            [0.5, 0.45, 0.5],
            96,
            96,
            flame=(flame, None),
            extinction=60.0,
            smoke_albedo=0.25,
            key_light=0.25,
        ).astype(int)

    lit = image(temperature)
    unlit = image(np.full_like(temperature, 293.0))
    brightness, dark = lit.sum(axis=2), unlit.sum(axis=2)
    flame_row = int(np.argmax(brightness[:, 48]))
    smoke_rows = np.nonzero(dark[:, 48] > dark[0:4, 48].mean() + 40)[0]
    top = slice(smoke_rows.min(), smoke_rows.min() + 6)
    # Just above the flame the soot is lit orange; at the top of the column
    # its light is within a few levels of what the dusk gives it.
    just_above = lit[flame_row - 14 : flame_row - 8, 46:51]
    assert just_above[..., 0].mean() > just_above[..., 2].mean() + 60
    assert brightness[top, 46:51].mean() < dark[top, 46:51].mean() + 40
    assert brightness[top, 46:51].mean() < just_above.sum(axis=2).mean() - 100
    # The floor beside the flame and in front of it.
    floor = (slice(flame_row + 4, flame_row + 10), slice(26, 36))
    assert brightness[floor].mean() > dark[floor].mean() + 60


def test_fire_glows_only_where_it_is_hot():
    # Planck's law (as Nguyen, Fedkiw and Jensen 2002 light their fire): gas at
    # 1200 K glows 3e-4 as bright as at the fire's 2000 K, so a column of it
    # beside the flame stays nearly as dark as the background (measured: 6
    # levels of 255 redder, the flame 176); a stop less exposure darkens the
    # flame.
    n = 16
    temperature = np.full((n, n, n), 293.0, dtype=np.float32)
    temperature[2:7, 2:14, 6:10] = 2000.0
    temperature[9:14, 2:14, 6:10] = 1200.0
    empty = np.zeros((n, n, n), dtype=np.float32)

    def image(exposure: float) -> np.ndarray:
        return mb._core.render_volume(
            empty,
            [0.0, 0.0, 0.0],
            1.0 / n,
            [0.5, 0.5, 3.0],
            [0.5, 0.5, 0.5],
            64,
            64,
            flame=(temperature, None),
            flame_temperature=2000.0,
            exposure=exposure,
        ).astype(int)

    seen = image(0.0)
    darker = image(-1.0)
    hot, cool, background = seen[32, 22], seen[32, 40], seen[32, 4]
    assert hot[0] - background[0] > 150 and hot[0] > hot[2] + 60
    assert np.abs(cool - background).max() <= 10
    assert (darker[32, 22] < hot).all()


def test_resume_of_a_fire_run_repeats_it(tmp_path):
    whole, resumed = tmp_path / "whole", tmp_path / "resumed"
    mb.Simulation(burner()).run(frames=4, out=whole, progress=False)
    mb.Simulation(burner()).run(frames=2, out=resumed, progress=False)
    mb.Simulation(burner()).run(frames=4, out=resumed, resume=True, progress=False)
    for frame in ("frame_0003.vti", "frame_0004.vti"):
        a, _, _ = read_vti(whole / frame)
        b, _, _ = read_vti(resumed / frame)
        for name in ("fuel_phi", "temperature", "density", "velocity"):
            np.testing.assert_array_equal(a[name], b[name], err_msg=name)


def _unburning_open_box(side: float, cells: int) -> mb.Scene:
    """A weightless 2D square of ``side`` m, open on every side, whose fuel
    does not burn (no flame speed): what is made stays fuel."""
    return mb.Scene(
        lower=(0, 0),
        upper=(side, side),
        resolution=cells,
        walls="open",
        gravity=(0, 0),
        max_time_step=0.005,
        fire=mb.Fire(flame_speed=0.0),
    )


@pytest.mark.parametrize("direction", [None, (0.0, 1.0)])
def test_a_fuel_source_injects_its_rate_through_the_surface_it_leaves_by(direction):
    # Unburnt fuel (no flame speed) leaving a block 10 cm wide and 5 cm high on
    # the floor at 0.5 m/s: along its normals through its top and both sides,
    # the fuel grows by 0.5 (0.1 + 2 x 0.05) m^2/s; as a nozzle pointing up,
    # through its top only, by 0.5 x 0.1 (mass balance across the surface;
    # measured: 0.91 and 0.99 of those, the block's corner faces leaving at
    # slants).
    scene = _unburning_open_box(0.4, 80)
    scene.add_fuel_source(mb.shapes.box((0.15, 0.0), (0.25, 0.05)), rate=0.5, direction=direction)
    sim = mb.Simulation(scene)
    sim.step()
    start, before = sim.time, sim.fuel_volume()
    while sim.time < 0.1:
        sim.step()
    leaving = 0.1 if direction else 0.2
    grown = sim.fuel_volume() - before
    assert grown == pytest.approx(0.5 * leaving * (sim.time - start), rel=0.1)


@pytest.mark.parametrize("direction", [(0.0, 0.0, 0.0), (0.0, float("nan"), 1.0), (0.0, 1.0)])
def test_a_fuel_source_direction_must_be_a_direction(direction):
    with pytest.raises(ValueError, match="fuel source direction"):
        burner().add_fuel_source(
            mb.shapes.cylinder((0.15, 0.04, 0.15), 0.04, 0.05), rate=1.0, direction=direction
        )


def test_a_divergence_band_makes_fuel_at_its_rate():
    # A band of radius 0.1 m making gas at 2 volumes per volume and second in a
    # 2D box open on all sides, with no flame speed: the fuel it makes pushes outward,
    # and the fuel area grows by the integrated rate, pi r^2 * 2 per second.
    scene = _unburning_open_box(1.0, 64)
    scene.add_fuel(mb.shapes.sphere((0.5, 0.5), 0.1))
    sim = mb.Simulation(scene)
    n = 64
    centres = (np.arange(n) + 0.5) / n
    x, y = np.meshgrid(centres, centres, indexing="ij")
    band = np.hypot(x - 0.5, y - 0.5) - 0.1
    sim.set_divergence_band(band, 2.0)
    made = 2.0 * np.count_nonzero(band < 0) / n**2
    # The level set moves with the velocity of the step before: the first step
    # starts the flow, the growth is measured after it.
    sim.step()
    start, before = sim.time, sim.fuel_volume()
    while sim.time < 0.1:
        sim.step()
    grown = sim.fuel_volume() - before
    assert grown == pytest.approx(made * (sim.time - start), rel=0.05)
    sim.set_divergence_band(None)
    with pytest.raises(ValueError, match="shape"):
        sim.set_divergence_band(np.zeros((3, 3)), 1.0)
    with pytest.raises(ValueError, match="must not be negative"):
        sim.set_divergence_band(band, -1.0)
    with pytest.raises(ValueError, match="needs its rate"):
        sim.set_divergence_band(band)
    smoke = mb.Simulation(mb.Scene(lower=(0, 0), upper=(1, 1), resolution=8))
    with pytest.raises(mb.SceneError, match="only a fire scene"):
        smoke.set_divergence_band(np.zeros((8, 8)), 1.0)


def test_bad_fires_are_refused():
    with pytest.raises(ValueError, match=r"Fire flame_speed must be zero or positive, got -0\.5"):
        mb.Fire(flame_speed=-0.5)
    with pytest.raises(ValueError, match=r"burnt_density .* must be below fuel_density"):
        mb.Fire(fuel_density=1.0, burnt_density=1.0)
    with pytest.raises(ValueError, match="Fire cooling"):
        mb.Fire(cooling=float("nan"))
    scene = burner()
    with pytest.raises(ValueError, match="fuel source rate"):
        scene.add_fuel_source(mb.shapes.sphere((0.1, 0.1, 0.1), 0.05), rate=float("nan"))
    with pytest.raises(ValueError, match="fuel source rate"):
        scene.add_fuel_source(mb.shapes.sphere((0.1, 0.1, 0.1), 0.05), rate=-1.0)
    outside = burner()
    outside.add_fuel_source(mb.shapes.sphere((3, 3, 3), 0.1), rate=1.0)
    with pytest.raises(mb.SceneError, match=r"fuel_sources\[1\]\.shape \(sphere\): lies wholly"):
        mb.Simulation(outside)
    hidden = burner()
    hidden.add_obstacle(mb.shapes.box((0.05, 0.0, 0.05), (0.25, 0.2, 0.25)))
    with pytest.raises(mb.SceneError, match=r"fuel_sources\[0\] \(cylinder\): has no face"):
        mb.Simulation(hidden)
    with pytest.raises(mb.SceneError, match="both liquid and fire"):
        burner().add_liquid(mb.shapes.box((0, 0, 0), (0.3, 0.1, 0.3)))
    cold = burner(max_temperature=250.0)
    with pytest.raises(mb.SceneError, match=r"fire\.max_temperature: .* must exceed the ambient"):
        mb.Simulation(cold)
    thin = mb.Scene(lower=(0, 0), upper=(1, 1), resolution=8)
    thin.add_fuel(mb.shapes.sphere((0.5, 0.5), 0.01))
    with pytest.raises(mb.SceneError, match="leave no cell of fuel"):
        mb.Simulation(thin)
    sim = mb.Simulation(burner())
    state = sim.state()
    state["fuel_phi"] = state["fuel_phi"].copy()
    state["fuel_phi"][1, 1, 1] = np.inf
    with pytest.raises(ValueError, match="not finite"):
        sim.set_state(state)
