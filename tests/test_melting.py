"""Melting (Losasso et al. 2006, sections V and VI): elastic volumes and rigid
bodies whose material erodes at a constant rate or with the temperature,
through scenes."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

import meltburn as mb
from meltburn.output import read_csv


def _empty_box(resolution: int = 12, **scene: object) -> mb.Scene:
    return mb.Scene(lower=(0, 0, 0), upper=(1, 1, 1), resolution=(resolution,) * 3, **scene)


def _ball(
    scene: mb.Scene, melt: mb.Melt, radius: float = 0.2, levels: int = 3, **body: object
) -> None:
    scene.add_deformable(
        mb.shapes.sphere((0.5, 0.5, 0.5), radius),
        material=mb.Elastic(youngs_modulus=1e5, density=900),
        spacing=1 / 8,
        levels=levels,
        melt=melt,
        coupling="none",
        name="ball",
        **body,
    )


def _frames(sim: mb.Simulation, frames: int, fps: float = 5) -> list[dict[str, float]]:
    rows = []
    for frame in range(1, frames + 1):
        sim.run(frames=frame, fps=fps, progress=False)
        report = sim.melted()
        assert report is not None
        rows.append(report)
    return rows


def test_a_ball_melted_at_a_constant_rate_keeps_the_exact_volume():
    """phi_t = v |grad phi| moves a sphere's surface inward at v: V(t) = 4/3 pi
    (R0 - v t)^3 (Losasso et al. 2006, Figure 7 melts at a constant rate). The
    ball stays 10 or more of its finest cells (1/64 m) across."""
    scene = _empty_box(gravity=(0, 0, 0))
    radius, rate = 0.2, 0.05
    _ball(scene, mb.Melt(rate=rate), radius)
    sim = mb.Simulation(scene)
    initial = sim.melted()
    assert initial is not None
    for k, report in enumerate(_frames(sim, 5), start=1):
        t = k / 5
        exact = 4 / 3 * math.pi * (radius - rate * t) ** 3
        assert 2 * (radius - rate * t) * 64 >= 10
        error = report["solid_volume"] / exact - 1
        assert abs(error) < 0.02, f"t = {t}: volume off by {error:+.2%}"
        # What left the ball is what it lost.
        assert report["melted"] == pytest.approx(
            initial["solid_volume"] - report["solid_volume"], rel=1e-9
        )


def test_the_temperature_law_melts_at_its_rate_above_the_melting_point_only():
    """f = c max(0, T - T_melt) (Losasso et al. 2006, section V): in a uniform
    373 K, c = 1e-3 m/(s K) and T_melt = 323 K melt as fast as a rate of 0.05
    m/s; at 300 K nothing melts."""

    def volumes(ambient: float, melt: mb.Melt) -> tuple[float, float]:
        scene = _empty_box(gravity=(0, 0, 0), gas=mb.Gas(ambient_temperature=ambient))
        _ball(scene, melt, levels=1)
        sim = mb.Simulation(scene)
        start = sim.melted()
        assert start is not None
        return start["solid_volume"], _frames(sim, 3)[-1]["solid_volume"]

    law = mb.Melt(melt_temperature=323.0, coefficient=1e-3)
    start, warm = volumes(373.0, law)
    assert warm == pytest.approx(volumes(373.0, mb.Melt(rate=0.05))[1], rel=1e-4)
    assert warm < 0.8 * start
    start, cold = volumes(300.0, law)
    assert cold == start


def test_a_ball_under_warm_water_melts_at_the_water_s_rate_and_one_in_cold_air_stays():
    """Melting under water feels the water's temperature (Losasso et al. 2006,
    Figure 13: ice in warm water), in the air the air's: in 330 K water with
    T_melt = 320 K and c = 5e-3 m/(s K), a submerged ball melts at 0.05 m/s
    and keeps 4/3 pi (R0 - v t)^3 within 2% (measured 0.5%) at 10 or more
    of its finest cells across; a ball above the water, in 300 K air, loses
    nothing at all."""
    scene = _empty_box(gravity=(0, 0, 0), gas=mb.Gas(ambient_temperature=300.0))
    scene.add_liquid(mb.shapes.box((0, 0, 0), (1, 0.8, 1)), temperature=330.0)
    law = mb.Melt(melt_temperature=320.0, coefficient=5e-3)
    radius = 0.2
    _ball(scene, law, radius, levels=2)
    scene.add_deformable(
        mb.shapes.sphere((0.5, 0.9, 0.5), 0.07),
        material=mb.Elastic(youngs_modulus=1e5, density=900),
        spacing=1 / 16,
        levels=1,
        melt=law,
        coupling="none",
        name="dry",
    )
    sim = mb.Simulation(scene)
    dry = sim.solids[1].volume()
    for frame in range(1, 4):
        sim.run(frames=frame, fps=5, progress=False)
        t = frame / 5
        assert 2 * (radius - 0.05 * t) * 32 >= 10
        exact = 4 / 3 * math.pi * (radius - 0.05 * t) ** 3
        assert sim.solids[0].volume() == pytest.approx(exact, rel=0.02)
        assert sim.solids[1].volume() == dry


def test_a_heat_function_of_position_melts_as_the_temperature_it_gives():
    """Heat from a Python function of position (Losasso et al. 2006, Figure
    10: "the temperature was defined procedurally"): a function giving 373 K
    everywhere melts a ball with c (T - T_melt) = 0.05 m/s exactly as that
    rate does; one giving the ambient 300 K melts nothing."""

    def melted(function: object, melt: mb.Melt) -> float:
        scene = _empty_box(gravity=(0, 0, 0), gas=mb.Gas(ambient_temperature=300.0))
        if function is not None:
            scene.add_heat(function)
        _ball(scene, melt, levels=1)
        sim = mb.Simulation(scene)
        return _frames(sim, 3)[-1]["solid_volume"]

    law = mb.Melt(melt_temperature=323.0, coefficient=1e-3)
    hot = melted(lambda x, y, z: np.full_like(x, 373.0), law)
    assert hot == pytest.approx(melted(None, mb.Melt(rate=0.05)), rel=1e-4)
    assert melted(lambda x, y, z: np.full_like(x, 300.0), law) == melted(None, law)


def test_a_heat_function_that_gives_no_temperature_per_cell_is_refused():
    scene = _empty_box()
    with pytest.raises(ValueError, match=r"returned shape \(12, 12\); .* shape \(12, 12, 12\)"):
        scene.add_heat(lambda x, y, z: x[:, :, 0])
    with pytest.raises(ValueError, match=r"positive temperatures in K; it returned nan at cell"):
        scene.add_heat(lambda x, y, z: np.where(y > 0.5, np.nan, 300.0))
    with pytest.raises(ValueError, match="failed on the grid"):
        scene.add_heat(lambda x, y: x)  # type: ignore[arg-type, misc]
    with pytest.raises(ValueError, match="pass no temperature"):
        scene.add_heat(lambda x, y, z: 300.0 + 0 * x, temperature=400.0)
    with pytest.raises(ValueError, match="needs a temperature"):
        scene.add_heat(mb.shapes.box((0, 0, 0), (1, 0.1, 1)))
    flat = mb.Scene(lower=(0, 0), upper=(1, 1), resolution=(8, 8))
    with pytest.raises(mb.SceneError, match="3D scene"):
        flat.add_heat(lambda x, y, z: 300.0 + 0 * x)


def test_a_cube_over_a_hot_plate_melts_from_below():
    """Heat from a hot plate (Losasso et al. 2006, Figure 10): the cube's
    bottom, inside the plate's hot region, recedes; its top, in the cool air,
    stays."""
    scene = _empty_box(gravity=(0, 0, 0), gas=mb.Gas(ambient_temperature=280.0))
    scene.add_heat(mb.shapes.box((0, 0, 0), (1, 0.35, 1)), temperature=400.0)
    scene.add_deformable(
        mb.shapes.box((0.35, 0.3, 0.35), (0.65, 0.6, 0.65)),
        material=mb.Elastic(youngs_modulus=1e5, density=900),
        spacing=1 / 16,
        levels=1,
        melt=mb.Melt(melt_temperature=300.0, coefficient=5e-4),
        coupling="none",
        name="cube",
    )
    sim = mb.Simulation(scene)
    _frames(sim, 3)
    surface = sim.solids[0].surface()
    bottom, top = surface.vertices[:, 1].min(), surface.vertices[:, 1].max()
    # 0.05 m/s for 0.6 s: the bottom rises by about 0.03 m; the top keeps its
    # place within a hair.
    assert bottom > 0.3 + 0.02, bottom
    assert top == pytest.approx(0.6, abs=1e-6)


def test_a_body_melted_away_is_removed_and_all_of_it_is_released():
    """Every particle of a body carries an equal share of its volume, so that
    a body melted whole releases exactly its volume as liquid; once it holds
    next to nothing it goes, and its liquid stays counted. A ball melted whole
    in a closed empty box: the liquid gained is the solid lost (measured:
    3% over)."""
    scene = _empty_box(gravity=(0, 0, 0))
    _ball(scene, mb.Melt(rate=0.3), radius=0.12)
    sim = mb.Simulation(scene)
    report = _frames(sim, 4)[-1]
    volume = 4 / 3 * math.pi * 0.12**3
    assert report["solid_volume"] == 0.0
    assert sim.solids[0].surface().faces.shape[0] == 0
    assert report["released"] == pytest.approx(report["melted"], rel=0.03)
    assert report["released"] == pytest.approx(volume, rel=0.03)
    # The liquid holds what it was given (its volume control), in flight and
    # in the level set: liquid gained equals solid lost.
    assert report["liquid_gained"] == pytest.approx(report["melted"], rel=0.05)
    positions, _, radii = sim.droplets(melt=True)
    in_flight = float(np.sum(4 / 3 * np.pi * radii.astype(float) ** 3))
    # Melt not yet in the level set flies as droplets of the volume it carries.
    assert in_flight > 0.0
    assert len(positions) == len(radii)


def test_a_melting_ball_in_free_flight_keeps_the_velocity_of_its_centre_of_mass():
    """Newton's first law through every remesh: a spinning ball flying with
    no gravity and no fluid force melts to 6% of its mass, the melt leaving
    with the velocity of the material it left, and new vertices taking the
    velocity of the edge they split; the velocity of its centre of mass
    stays what it was (measured: within 0.53% of 0.5 m/s)."""
    scene = mb.Scene(lower=(0, 0, 0), upper=(2, 1, 1), resolution=(24, 12, 12), gravity=(0, 0, 0))
    scene.add_deformable(
        mb.shapes.sphere((0.6, 0.5, 0.5), 0.2),
        material=mb.Elastic(youngs_modulus=1e5, density=900),
        spacing=1 / 8,
        levels=2,
        velocity=(0.5, 0, 0),
        angular_velocity=(0, 0, 3.0),
        melt=mb.Melt(rate=0.1),
        coupling="none",
        name="ball",
    )
    sim = mb.Simulation(scene)
    start = sim.solids[0].mass()
    for frame in range(1, 13):
        sim.run(frames=frame, fps=10, progress=False)
        ball = sim.solids[0]
        velocity = ball.momentum() / ball.mass()
        assert np.linalg.norm(velocity - (0.5, 0, 0)) < 0.01 * 0.5, (sim.time, velocity)
    assert ball.mass() < 0.1 * start


@pytest.mark.validate
def test_a_torus_bouncing_while_it_melts_gains_no_energy_from_its_remeshes():
    """A jelly wheel rolls off a bounce, topples as its tube thins and melts
    to 6% of its mass: at every frame its mechanical energy per kilogram,
    kinetic plus g times its centre's height, is at most what it started with
    (its elastic energy, not counted, is never negative; the melt leaves with
    its own share): a remesh that kicked it would show. Measured: at most
    0.42% under the start, 96% under by the end."""
    scene = mb.Scene(lower=(-0.5, 0, -0.5), upper=(1.5, 1.0, 0.5), resolution=(24, 12, 12))
    scene.add_deformable(
        mb.shapes.torus(center=(0.0, 0.5, 0.0), major_radius=0.2, minor_radius=0.08, axis="z"),
        material=mb.Elastic(youngs_modulus=2e5, poisson_ratio=0.3, density=1000),
        spacing=0.04,
        levels=1,
        velocity=(0.5, 0.0, 0.0),
        melt=mb.Melt(rate=0.03),
        coupling="none",
        max_step=1 / 96,
        name="torus",
    )
    sim = mb.Simulation(scene)

    def per_kilogram() -> float:
        torus = sim.solids[0]
        height = torus.surface().center_mass[1]
        return torus.kinetic_energy() / torus.mass() + 9.81 * height

    start, mass = per_kilogram(), sim.solids[0].mass()
    for frame in range(1, 45):
        sim.run(frames=frame, fps=24, progress=False)
        assert per_kilogram() <= 1.001 * start, (sim.time, per_kilogram() / start)
    assert sim.solids[0].mass() < 0.15 * mass


def _pieces(mesh: trimesh.Trimesh) -> int:
    """How many connected pieces the triangles of ``mesh`` make."""
    parent = list(range(len(mesh.vertices)))

    def root(v: int) -> int:
        while parent[v] != v:
            parent[v] = parent[parent[v]]
            v = parent[v]
        return v

    for a, b, c in mesh.faces:
        for other in (b, c):
            parent[root(a)] = root(other)
    return len({root(v) for v in np.unique(mesh.faces)})


@pytest.mark.validate  # 19 s of make test; run by make validate
def test_a_spinning_dumbbell_melted_in_two_flies_apart_as_two_pieces():
    """A body that melts into separate pieces stays one body whose pieces move
    on their own (nothing joins them once the material between them is gone):
    a dumbbell spinning at 2 rad/s with no gravity keeps its length while its
    rod holds, and once the rod has melted through, its balls fly off along
    their tangents: each end, r from the centre at speed w r, is then
    sqrt(r^2 + (w r (t - t_s))^2) from it, t_s the moment of the split."""
    shapes = mb.shapes
    scene = mb.Scene(lower=(0, 0, 0), upper=(2, 2, 1), resolution=(16, 16, 8), gravity=(0, 0, 0))
    dumbbell = shapes.union(
        shapes.sphere((0.7, 1, 0.5), 0.15),
        shapes.sphere((1.3, 1, 0.5), 0.15),
        shapes.capsule((0.7, 1, 0.5), (1.3, 1, 0.5), 0.05),
    )
    scene.add_deformable(
        dumbbell,
        material=mb.Elastic(youngs_modulus=1e6, density=900),
        spacing=1 / 16,
        levels=1,
        angular_velocity=(0, 0, 2.0),
        melt=mb.Melt(rate=0.04),
        coupling="none",
        name="dumbbell",
    )
    sim = mb.Simulation(scene)
    start = sim.solids[0].vertices()
    ends = [
        int(np.argmin(np.linalg.norm(start - c, axis=1))) for c in ((0.7, 1, 0.5), (1.3, 1, 0.5))
    ]
    length = np.linalg.norm(start[ends[0]] - start[ends[1]])
    separation, pieces = {}, {}
    for frame in range(1, 19):
        sim.run(frames=frame, fps=10, progress=False)
        body = sim.solids[0]
        x = body.vertices()
        separation[frame] = float(np.linalg.norm(x[ends[0]] - x[ends[1]]))
        pieces[frame] = _pieces(body.surface())
    # The rod (r = 0.05 m) melts through at 0.04 m/s in about 1.25 s.
    whole = [f for f in pieces if pieces[f] == 1]
    assert max(whole) >= 8 and pieces[18] == 2
    for f in whole:
        assert separation[f] == pytest.approx(length, rel=0.01)
    # The split's moment from the separation at 1.5 s, then the one at 1.8 s
    # predicted from it (measured: 1.0% short).
    r, speed = length / 2, 2.0 * length / 2
    flown = np.sqrt((separation[15] / 2) ** 2 - r**2) / speed
    split = 1.5 - flown
    predicted = 2 * np.sqrt(r**2 + (speed * (1.8 - split)) ** 2)
    assert separation[18] == pytest.approx(predicted, rel=0.03)
    assert split == pytest.approx(1.0, abs=0.2)


def test_a_cube_melting_in_a_tank_keeps_the_liquid_and_the_solid_together():
    """A floating ice-like cube (900 kg/m^3) melts whole in a closed tank half
    full of water: at every frame the water and the cube's volume together
    are what they were at the start (the issue's tolerance 5%; measured at
    12^3: within 1.9%, 0.07% at the end), and the water gains what the cube
    lost."""
    scene = mb.Scene(lower=(0, 0, 0), upper=(1, 1, 1), resolution=(12,) * 3, walls="closed")
    scene.add_liquid(mb.shapes.box((0, 0, 0), (1, 0.5, 1)))
    scene.add_deformable(
        mb.shapes.box((0.35, 0.25, 0.35), (0.65, 0.55, 0.65)),
        material=mb.Elastic(youngs_modulus=1e5, density=900),
        spacing=1 / 10,
        levels=2,
        melt=mb.Melt(rate=0.1),
        name="cube",
    )
    sim = mb.Simulation(scene)
    start = sim.liquid_volume() + 0.3**3
    worst = 0.0
    for frame in range(1, 17):
        sim.run(frames=frame, fps=10, progress=False)
        report = sim.melted()
        assert report is not None
        total = sim.liquid_volume() + report["solid_volume"]
        worst = max(worst, abs(total / start - 1.0))
    assert report["solid_volume"] == 0.0
    assert worst < 0.05, worst
    assert report["liquid_gained"] == pytest.approx(report["melted"], rel=0.05)


def _ice_cube(side: float = 0.3) -> mb.Scene:
    """A rigid cube of ice on the floor of a closed empty well, narrow so that
    its melt pools several cells deep."""
    scene = mb.Scene(lower=(0, 0, 0), upper=(0.4, 0.6, 0.4), resolution=(8, 12, 8), walls="closed")
    low, high = 0.2 - side / 2, 0.2 + side / 2
    scene.add_rigid(
        mb.shapes.box((low, 0.0, low), (high, side, high)),
        material=mb.Rigid(density=900),
        melt=mb.Melt(rate=0.1),
        spacing=1 / 10,
        levels=2,
        name="ice",
    )
    return scene


def test_a_melting_rigid_cube_weighs_its_volume_times_its_density():
    """A rigid cube melting at a constant rate v on the floor: its mass is its
    material's volume times its density at every frame, to rounding (the
    issue's "exactly"; measured 3e-14), its volume follows the eroded cube
    (a - 2 v t)^3 within 3% while it is 5 or more of its finest cells across
    (measured within 1.1%), and once melted away it is removed and the
    liquid holds what it lost within 5% (measured 0.5% over)."""
    sim = mb.Simulation(_ice_cube())
    first = sim.solids[0]
    assert first.volume() == pytest.approx(0.3**3, rel=1e-9)
    assert first.mass() == pytest.approx(900 * first.volume(), rel=1e-12)
    for frame in range(1, 5):
        sim.run(frames=frame, fps=5, progress=False)
        ice = sim.solids[0]
        volume = ice.volume()
        assert ice.mass() == pytest.approx(900 * volume, rel=1e-12)
        side = 0.3 - 2 * 0.1 * sim.time
        assert volume == pytest.approx(side**3, rel=0.03), (frame, volume / side**3)
        report = sim.melted()
        assert report is not None
        assert report["solid_volume"] == pytest.approx(volume, rel=1e-12)
    sim.run(frames=9, fps=5, progress=False)
    report = sim.melted()
    assert report is not None
    assert report["solid_volume"] == 0.0
    assert sim.solids[0].surface().faces.shape[0] == 0
    assert sim.solids[0].mass() == 0.0
    assert report["released"] == pytest.approx(0.3**3, rel=1e-9)
    assert report["liquid_gained"] == pytest.approx(report["melted"], rel=0.05)


def test_a_melting_rigid_cube_resumes_exactly(tmp_path):
    """The material, the surface, mass and inertia of a melting rigid body
    come back from a checkpoint: the resumed run writes the same frames."""
    whole, split = tmp_path / "whole", tmp_path / "split"
    mb.Simulation(_ice_cube()).run(frames=4, fps=10, out=whole, progress=False)
    mb.Simulation(_ice_cube()).run(frames=2, fps=10, out=split, progress=False)
    mb.Simulation(_ice_cube()).run(frames=4, fps=10, out=split, resume=True, progress=False)
    assert read_csv(split / "melt.csv") == read_csv(whole / "melt.csv")
    for frame in (3, 4):
        for suffix in ("solid_ice.ply", "melt.ply"):
            name = f"frame_{frame:04d}_{suffix}"
            assert (whole / name).read_bytes() == (split / name).read_bytes(), name


def test_a_melting_run_writes_its_report_and_resumes_exactly(tmp_path):
    def scene() -> mb.Scene:
        s = _empty_box(resolution=10)
        s.add_deformable(
            mb.shapes.sphere((0.5, 0.35, 0.5), 0.2),
            material=mb.Elastic(youngs_modulus=1e5, density=900),
            spacing=1 / 12,
            levels=1,
            melt=mb.Melt(rate=0.1),
            name="ball",
        )
        return s

    whole = tmp_path / "whole"
    sim = mb.Simulation(scene())
    sim.run(frames=6, fps=12, out=whole, progress=False)
    rows = read_csv(whole / "melt.csv")
    assert [r["frame"] for r in rows] == [1, 2, 3, 4, 5, 6]
    assert rows == sim.melt_report()
    assert rows[-1]["melted"] > rows[0]["melted"] > 0
    assert rows[-1]["difference"] == pytest.approx(rows[-1]["liquid_gained"] - rows[-1]["melted"])

    split = tmp_path / "split"
    mb.Simulation(scene()).run(frames=3, fps=12, out=split, progress=False)
    resumed = mb.Simulation(scene())
    resumed.run(frames=6, fps=12, out=split, resume=True, progress=False)
    assert read_csv(split / "melt.csv") == rows
    for frame in range(4, 7):
        for suffix in ("solid_ball.ply", "melt.ply", "droplets.ply"):
            name = f"frame_{frame:04d}_{suffix}"
            assert (whole / name).read_bytes() == (split / name).read_bytes(), name
    a = trimesh.load(whole / "frame_0006_solid_ball.ply", process=False)
    b = trimesh.load(whole / "frame_0001_solid_ball.ply", process=False)
    # The surface is remeshed as it melts: frames need not share vertices.
    assert a.volume < b.volume


@pytest.mark.parametrize(
    ("melt", "words"),
    [
        (dict(rate=-0.1), "rate"),
        (dict(rate=float("nan")), "rate"),
        (dict(melt_temperature=float("inf"), coefficient=1e-3), "melt_temperature"),
        (dict(melt_temperature=300.0, coefficient=-1.0), "coefficient"),
        (dict(melt_temperature=300.0), "melt_temperature with a coefficient"),
        (dict(rate=0.1, melt_temperature=300.0, coefficient=1e-3), "either a rate"),
        (dict(), "either a rate"),
    ],
)
def test_a_melt_law_that_makes_no_sense_is_refused_by_name(melt, words):
    with pytest.raises(ValueError, match=words):
        mb.Melt(**melt)


def test_bad_melting_scenes_are_refused():
    scene = _empty_box()
    with pytest.raises(TypeError, match="melt"):
        scene.add_deformable(mb.shapes.sphere((0.5, 0.5, 0.5), 0.2), melt=0.1)  # type: ignore[arg-type]
    with pytest.raises(mb.SceneError, match="pinned"):
        scene.add_deformable(
            mb.shapes.sphere((0.5, 0.5, 0.5), 0.2),
            melt=mb.Melt(rate=0.1),
            pinned=mb.shapes.box((0.4, 0.4, 0.4), (0.6, 0.6, 0.6)),
        )
    with pytest.raises(ValueError, match="temperature"):
        scene.add_heat(mb.shapes.box((0, 0, 0), (1, 0.1, 1)), temperature=-5.0)
    outside = _empty_box()
    outside.add_heat(mb.shapes.box((2, 2, 2), (3, 3, 3)), temperature=400.0)
    outside.add_deformable(mb.shapes.sphere((0.5, 0.5, 0.5), 0.2), melt=mb.Melt(rate=0.1))
    with pytest.raises(mb.SceneError, match=r"heats\[0\].shape.*outside the domain"):
        mb.Simulation(outside)
    smoky = _empty_box()
    smoky.add_smoke_source(mb.shapes.sphere((0.5, 0.2, 0.5), 0.1), density=1.0, temperature=400.0)
    with pytest.raises(mb.SceneError, match="liquid"):
        smoky.add_deformable(mb.shapes.sphere((0.5, 0.6, 0.5), 0.2), melt=mb.Melt(rate=0.1))
    with pytest.raises(mb.SceneError, match="liquid"):
        smoky.add_rigid(mb.shapes.sphere((0.5, 0.6, 0.5), 0.2), melt=mb.Melt(rate=0.1))
    with pytest.raises(TypeError, match="melt"):
        scene.add_rigid(mb.shapes.sphere((0.5, 0.5, 0.5), 0.2), melt=0.1)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="spacing"):
        scene.add_rigid(
            mb.shapes.sphere((0.5, 0.5, 0.5), 0.2), melt=mb.Melt(rate=0.1), spacing=-1.0
        )
    thin = _empty_box()
    thin.add_rigid(
        mb.shapes.box((0.4, 0.4, 0.4), (0.6, 0.6, 0.6)), melt=mb.Melt(rate=0.1), spacing=1.0
    )
    with pytest.raises(mb.SceneError, match=r"rigids\[0\]"):
        mb.Simulation(thin)
