"""Solids through the Python API: rigid stacks, elastic volumes, cloth, output,
resume and errors."""

from __future__ import annotations

import re

import numpy as np
import pytest
import trimesh
from PIL import Image

import meltburn as mb
from conftest import meltburn_command


def room(**kwargs: object) -> mb.Scene:
    """A 1 x 1 x 1 m room of still air with a floor at y = 0."""
    return mb.Scene(lower=(-0.5, 0, -0.5), upper=(0.5, 1, 0.5), resolution=8, **kwargs)


def test_a_stack_of_rigid_cubes_comes_to_rest():
    """Guendelman, Bridson and Fedkiw (2003), section 7: boxes stacked with
    small gaps fall onto one another and rest, each on the one below."""
    scene = room()
    side = 0.1
    for level in range(3):
        low = level * side + 0.002 * (level + 1)
        scene.add_rigid(
            mb.shapes.box((-0.05, low, -0.05), (0.05, low + side, 0.05)),
            mb.Rigid(density=500),
        )
    sim = mb.Simulation(scene)
    assert not sim.fluid_active
    while sim.time < 1.5:
        sim.step(1 / 24)
    for level, cube in enumerate(sim.solids):
        centre = cube.vertices().mean(axis=0)
        assert centre[1] == pytest.approx(side * (level + 0.5), abs=1e-3 * side)
        assert np.abs(cube.velocities()).max() < 1e-3
        assert cube.volume() == pytest.approx(side**3, rel=1e-9)


def test_an_elastic_torus_falls_bounces_and_rests_on_the_floor():
    scene = room()
    torus = mb.shapes.torus((0, 0.3, 0), 0.15, 0.06, axis="z")
    scene.add_deformable(torus, mb.Elastic(youngs_modulus=1e6, density=1000), spacing=0.03)
    sim = mb.Simulation(scene)
    body = sim.solids[0]
    assert body.kind == "deformable" and len(body.elements()) > 1000
    rest_volume = body.volume()
    assert rest_volume == pytest.approx(2 * np.pi**2 * 0.15 * 0.06**2, rel=0.05)
    # It weighs its material, not the whole of the elements around it.
    assert body.mass() == pytest.approx(1000 * rest_volume, rel=1e-6)
    faces = body.surface().faces.copy()
    lowest = np.inf
    while sim.time < 1.0:
        sim.step(1 / 24)
        lowest = min(lowest, sim.solids[0].surface().vertices[:, 1].min())
    body = sim.solids[0]
    # It reached the floor without passing through it, and keeps its volume
    # (the embedded surface's vertex ids never changed).
    assert lowest > -0.005
    assert body.surface().vertices[:, 1].min() < 0.005
    assert body.volume() == pytest.approx(rest_volume, rel=0.05)
    assert np.array_equal(body.surface().faces, faces)


def test_a_soft_torus_thrown_onto_the_floor_lands():
    # Soft rubber (0.1 MPa) at 2.5 m/s with frame-sized steps squashes
    # elements flat against the floor on impact; every step must converge.
    scene = mb.Scene(lower=(-0.5, 0.0, -0.75), upper=(2.5, 1.5, 0.75), resolution=16)
    torus = mb.shapes.torus((0.0, 0.5, 0.0), 0.25, 0.1, axis="z")
    soft = mb.Elastic(youngs_modulus=1e5, poisson_ratio=0.3, density=1000)
    scene.add_deformable(torus, soft, spacing=0.05, velocity=(1.5, -2.0, 0.0), max_step=1 / 48)
    sim = mb.Simulation(scene)
    rest_volume = sim.solids[0].volume()
    lowest = np.inf
    for _ in range(8):
        sim.step(1 / 24)
        lowest = min(lowest, sim.solids[0].surface().vertices[:, 1].min())
    assert lowest > -0.005
    assert sim.solids[0].volume() == pytest.approx(rest_volume, rel=0.1)


@pytest.mark.parametrize("friction", [0.0, 0.5, 1.0])
def test_an_elastic_ball_hitting_a_free_box_conserves_momentum(friction):
    """Newton's third law across the solid coupling: without gravity, an
    elastic ball thrown at a rigid box at rest pushes it away, and what the
    box gains the ball loses, so the total momentum stays m v, with friction
    or without."""
    scene = mb.Scene(
        lower=(-0.5, 0, -0.5), upper=(1, 1, 0.5), resolution=(6, 4, 4), gravity=(0, 0, 0)
    )
    scene.add_deformable(
        mb.shapes.sphere((-0.2, 0.5, 0), 0.1),
        mb.Elastic(youngs_modulus=2e5, density=1000),
        spacing=0.03,
        velocity=(1, 0, 0),
    )
    scene.add_rigid(
        mb.shapes.box((0, 0.4, -0.1), (0.2, 0.6, 0.1)), mb.Rigid(density=500, friction=friction)
    )
    sim = mb.Simulation(scene)
    ball, box = sim.solids
    before = ball.momentum()
    assert before[0] == pytest.approx(ball.mass())
    while sim.time < 0.4:
        sim.step(1 / 48)
    ball, box = sim.solids
    after = ball.momentum() + box.momentum()
    # Measured: 2e-4 of m v at friction 1, 1e-10 below (1.6% at 0.5 before
    # the friction's answer through the step's Hessian gave the box its
    # share of the penalty's change).
    assert np.abs(after - before).max() < 1e-3 * before[0]
    # The box took most of the ball's momentum: it moves off faster than the
    # ball follows (an inelastic impact would leave them at one speed).
    box_speed = box.momentum()[0] / box.mass()
    ball_speed = ball.momentum()[0] / ball.mass()
    assert box_speed > ball_speed > 0


def test_an_elastic_slab_holds_up_a_rigid_box_dropped_on_it():
    """The deformable's contacts push the rigid body back: a box dropped onto
    a soft slab lands on it and stays on top instead of passing through."""
    scene = room()
    scene.add_deformable(
        mb.shapes.box((-0.15, 0, -0.15), (0.15, 0.1, 0.15)),
        mb.Elastic(youngs_modulus=1e5, density=500),
        spacing=0.05,
    )
    scene.add_rigid(mb.shapes.box((-0.05, 0.15, -0.05), (0.05, 0.25, 0.05)), mb.Rigid(density=1000))
    sim = mb.Simulation(scene)
    lowest = np.inf
    while sim.time < 0.75:
        sim.step(1 / 24)
        slab, box = sim.solids
        top = slab.surface().vertices[:, 1].max()
        lowest = min(lowest, box.vertices()[:, 1].min())
    # Landing at 1 m/s on a punch stiffness of about E a = 10^4 N/m (a 0.1 m
    # box on 0.1 MPa) dents the slab by about v sqrt(m / k) = 1 cm; resting,
    # 1 kg on 0.01 m^2 strains it 1%, a millimetre. Passing through would
    # leave the box on the floor, 0.1 m down.
    assert lowest > top - 0.03
    assert box.vertices()[:, 1].min() == pytest.approx(top, abs=0.01)


@pytest.mark.parametrize("newton_iterations", [None, 2])
def test_cloth_drapes_over_a_sphere_without_passing_through_it(newton_iterations):
    """Converged steps, and steps cut short after two Newton iterations."""
    scene = room()
    ball = mb.shapes.sphere((0, 0.3, 0), 0.15)
    scene.add_obstacle(ball)
    sheet = mb.shapes.sheet((0, 0.5, 0), (0.5, 0.5), spacing=0.025)
    scene.add_shell(sheet, mb.Cloth(), newton_iterations=newton_iterations)
    sim = mb.Simulation(scene)
    closest = np.inf
    while sim.time < 0.75:
        sim.step(1 / 24)
        points = sim.solids[0].vertices()
        closest = min(closest, (np.linalg.norm(points - (0, 0.3, 0), axis=1) - 0.15).min())
    points = sim.solids[0].vertices()
    # It rests on the ball's top and hangs down its sides. The converged
    # steps' penalty holds it within a millimetre; a capped step puts any
    # vertex left inside back on the surface.
    assert closest > (-1e-3 if newton_iterations is None else -1e-4)
    assert points[:, 1].max() < 0.47
    assert points[:, 1].min() < 0.3


def draped_cloth(**shell: object) -> tuple[mb.Simulation, int, int]:
    """The solids benchmark's cloth (`benches/solids.py`): a 0.8 m sheet of
    12.8K triangles falling onto a ball of 0.2 m radius, run for 1.5 s (36
    frames at 24 per second). Returns the simulation, and the Newton
    iterations and steps its solver took."""
    scene = mb.Scene(lower=(-0.6, 0.0, -0.6), upper=(0.6, 1.0, 0.6), resolution=24)
    scene.add_obstacle(mb.shapes.sphere((0.0, 0.3, 0.0), 0.2))
    sheet = mb.shapes.sheet((0.0, 0.6, 0.0), (0.8, 0.8), spacing=0.01)
    scene.add_shell(sheet, mb.Cloth(mass_damping=0.2), **shell)
    sim = mb.Simulation(scene)
    iterations = steps = 0
    for _ in range(36):
        sim.step(1 / 24)
        iterations += sim.last_step.solid_iterations
        steps += sim.last_step.solid_substeps
    return sim, iterations, steps


def test_a_shell_step_is_cut_short_after_two_newton_iterations_by_default():
    """Baraff and Witkin (1998): a cloth step of one implicit solve, not
    iterated to convergence, is what production cloth solvers take; the
    default takes at most two Newton iterations a step of 1/120 s."""
    scene = room()
    scene.add_obstacle(mb.shapes.sphere((0, 0.3, 0), 0.15))
    scene.add_shell(mb.shapes.sheet((0, 0.5, 0), (0.5, 0.5), spacing=0.05), mb.Cloth())
    sim = mb.Simulation(scene)
    iterations = 0
    while sim.time < 0.5:
        sim.step(1 / 24)
        report = sim.last_step
        assert report.solid_substeps == 5
        # Falling freely, a capped step starts at its exact answer and
        # takes none; on the ball, at most two.
        assert report.solid_iterations <= 2 * report.solid_substeps
        iterations += report.solid_iterations
    assert iterations > 0


@pytest.mark.validate
def test_the_default_cloth_drapes_within_a_few_centimetres_of_the_converged_one():
    """Baraff and Witkin (1998) against Newton's method solved to convergence:
    the solids benchmark's cloth draped over a ball for 1.5 s, by the
    default step (two Newton iterations, 1/120 s) and by converged steps of
    1/240 s. Folds are chaotic, so the two drapes are compared as a
    converged drape is with itself: halving the converged step (1/120 s
    against 1/240 s) moves the sheet's vertices by 1.4 cm on average and
    5.4 cm at the 99th percentile (`benches/RESULTS.md`). The default must
    stay within 2.5 cm on average (3% of the sheet's 0.8 m), 8 cm at the
    99th percentile, 2 cm of the converged sheet's lowest point and 5 cm of
    its width, outside the ball and stretched by less than 1%."""
    capped, iterations, steps = draped_cloth()
    assert iterations <= 2 * steps
    converged, iterations, steps = draped_cloth(max_step=1 / 240, newton_iterations=None)
    assert iterations > 3 * steps
    x, reference = capped.solids[0].vertices(), converged.solids[0].vertices()
    moved = np.linalg.norm(x - reference, axis=1)
    assert moved.mean() < 0.025
    assert np.percentile(moved, 99) < 0.08
    assert abs(x[:, 1].min() - reference[:, 1].min()) < 0.02
    np.testing.assert_allclose(
        np.ptp(x[:, [0, 2]], axis=0), np.ptp(reference[:, [0, 2]], axis=0), atol=0.05
    )
    assert (np.linalg.norm(x - (0.0, 0.3, 0.0), axis=1) - 0.2).min() > -1e-4
    sheet = mb.shapes.sheet((0.0, 0.6, 0.0), (0.8, 0.8), spacing=0.01)
    t = sheet.triangles
    edges = np.unique(
        np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1), axis=0
    )

    def lengths(points: np.ndarray) -> np.ndarray:
        return np.linalg.norm(points[edges[:, 0]] - points[edges[:, 1]], axis=1)

    assert np.percentile(lengths(x) / lengths(sheet.vertices), 99.9) < 1.01


@pytest.mark.parametrize("newton_iterations", [None, 2])
def test_pinned_vertices_hold_a_hanging_sheet(newton_iterations):
    scene = room()
    sheet = mb.shapes.sheet((0, 0.8, 0), (0.3, 0.3), spacing=0.05, normal="z")
    top = mb.shapes.box((-1, 0.94, -1), (1, 1, 1))
    scene.add_shell(
        sheet, mb.Cloth(mass_damping=1.0), pinned=top, newton_iterations=newton_iterations
    )
    sim = mb.Simulation(scene)
    pinned = sheet.vertices[:, 1] > 0.94
    assert pinned.sum() == 7
    while sim.time < 0.5:
        sim.step(1 / 24)
    points = sim.solids[0].vertices()
    np.testing.assert_allclose(points[pinned], sheet.vertices[pinned], atol=1e-12)
    assert points[~pinned, 1].min() < 0.66


def test_runs_write_surfaces_with_stable_ids_and_resume_exactly(tmp_path):
    def scene() -> mb.Scene:
        s = room()
        s.add_rigid(mb.shapes.box((-0.05, 0.2, -0.05), (0.05, 0.3, 0.05)), name="crate")
        s.add_shell(mb.shapes.sheet((0, 0.5, 0), (0.3, 0.3), spacing=0.05), name="cloth")
        return s

    whole = tmp_path / "whole"
    mb.Simulation(scene()).run(frames=4, fps=24, out=whole, progress=False)
    names = sorted(p.name for p in whole.glob("frame_0004_*"))
    assert names == ["frame_0004_solid_cloth.ply", "frame_0004_solid_crate.ply"]
    assert not list(whole.glob("*.vti"))
    first = trimesh.load(whole / "frame_0001_solid_cloth.ply", process=False)
    last = trimesh.load(whole / "frame_0004_solid_cloth.ply", process=False)
    assert np.array_equal(first.faces, last.faces)
    assert not np.allclose(first.vertices, last.vertices)

    split = tmp_path / "split"
    mb.Simulation(scene()).run(frames=2, fps=24, out=split, progress=False)
    mb.Simulation(scene()).run(frames=4, fps=24, out=split, resume=True, progress=False)
    for name in names:
        a = trimesh.load(whole / name, process=False).vertices
        b = trimesh.load(split / name, process=False).vertices
        np.testing.assert_array_equal(a, b)

    result = meltburn_command("preview", str(whole), "--width", "160")
    assert result.returncode == 0, result.stderr
    image = np.asarray(Image.open(whole / "preview.png")).astype(int)
    # The red crate and the blue cloth show against the grey floor.
    assert ((image[..., 0] - image[..., 2]) > 40).sum() > 20
    assert ((image[..., 2] - image[..., 0]) > 40).sum() > 20


def test_a_deformable_writes_its_tetrahedra(tmp_path):
    scene = room()
    scene.add_deformable(mb.shapes.sphere((0, 0.3, 0), 0.1), spacing=0.04, name="ball")
    mb.Simulation(scene).run(frames=1, fps=24, out=tmp_path, progress=False)
    import meshio

    mesh = meshio.read(tmp_path / "frame_0001_solid_ball.vtu")
    assert mesh.cells_dict["tetra"].shape[1] == 4
    assert mesh.point_data["velocity"].shape == mesh.points.shape


def test_bad_solids_are_refused():
    with pytest.raises(ValueError, match="density"):
        mb.Rigid(density=-1)
    with pytest.raises(ValueError, match="poisson_ratio"):
        mb.Elastic(poisson_ratio=0.5)
    with pytest.raises(ValueError, match="youngs_modulus"):
        mb.Elastic(youngs_modulus=float("nan"))
    with pytest.raises(ValueError, match="restitution"):
        mb.Rigid(restitution=1.5)
    with pytest.raises(ValueError, match="thickness"):
        mb.Cloth(thickness=0)

    scene = room()
    sheet = mb.shapes.sheet((0, 0.5, 0), (0.2, 0.2), spacing=0.05)
    with pytest.raises(ValueError, match="pinned vertex 1000 does not exist"):
        scene.add_shell(sheet, pinned=[1000])
    for iterations in (0, -1, 101, 2.5, True):
        with pytest.raises(ValueError, match="newton_iterations"):
            scene.add_shell(sheet, newton_iterations=iterations)
    ball = mb.shapes.sphere((0, 0.5, 0), 0.1)
    for options, words in (
        ({"levels": 5}, "levels must be a whole number from 0 to 4, got 5"),
        ({"levels": 1.5}, "levels must be a whole number, got 1.5"),
        ({"spacing": -0.1}, "spacing must be positive (metres), got -0.1"),
        ({"max_step": 0.0}, "max_step must be positive (seconds), got 0"),
    ):
        with pytest.raises(ValueError, match=re.escape(words)):
            scene.add_deformable(ball, **options)
    with pytest.raises(ValueError, match=re.escape("max_step must be positive (seconds)")):
        scene.add_rigid(ball, max_step=-1.0)
    with pytest.raises(ValueError, match=re.escape("max_step must be positive (seconds)")):
        scene.add_shell(sheet, max_step=0.0)
    with pytest.raises(TypeError, match="Surface"):
        scene.add_shell(mb.shapes.sphere((0, 0.5, 0), 0.1))
    with pytest.raises(TypeError, match="Elastic"):
        scene.add_deformable(mb.shapes.sphere((0, 0.5, 0), 0.1), mb.Rigid())
    scene.add_rigid(mb.shapes.sphere((0, 0.5, 0), 0.1), name="ball")
    with pytest.raises(ValueError, match="already"):
        scene.add_rigid(mb.shapes.sphere((0, 0.5, 0), 0.1), name="ball")

    flat = mb.Scene(lower=(0, 0), upper=(1, 1), resolution=8)
    with pytest.raises(mb.SceneError, match="3D"):
        flat.add_rigid(mb.shapes.disk((0.5, 0.5), 0.1))

    outside = room()
    outside.add_deformable(mb.shapes.sphere((0, 0.95, 0), 0.1), spacing=0.04)
    with pytest.raises(mb.SceneError, match="outside the domain"):
        mb.Simulation(outside)

    # An open mesh cannot bound a rigid body.
    cup = trimesh.creation.box(extents=(0.2, 0.2, 0.2))
    cup = trimesh.Trimesh(cup.vertices + np.array([0, 0.5, 0]), cup.faces[:-2], process=False)
    open_body = room()
    open_body.add_rigid(mb.shapes.mesh((cup.vertices, cup.faces)))
    with pytest.raises(mb.SceneError, match="rigid"):
        mb.Simulation(open_body)

    pin_nothing = room()
    pin_nothing.add_shell(sheet, pinned=mb.shapes.sphere((0.4, 0.1, 0.4), 0.01))
    with pytest.raises(mb.SceneError, match="holds no vertex"):
        mb.Simulation(pin_nothing)


@pytest.mark.parametrize("restitution", [0.5, 0.8, 1.0])
def test_a_ball_rebounds_to_e_squared_of_its_drop_height_at_the_default_step(restitution):
    """Guendelman, Bridson and Fedkiw (2003): collision, velocity update and
    contact in that order return a ball with restitution e to e^2 of its drop
    height; at 1/240 s it once rose 1.8% short (e = 1) or 2.1% over (e = 0.5)."""
    scene = mb.Scene(lower=(-0.5, 0, -0.5), upper=(0.5, 2, 0.5), resolution=(8, 16, 8))
    scene.add_rigid(mb.shapes.sphere((0, 1.1, 0), 0.1), mb.Rigid(restitution=restitution))
    sim = mb.Simulation(scene)
    drop = sim.solids[0].vertices()[:, 1].min()
    bounced, peak = False, 0.0
    while sim.time < 2.0:
        sim.step(1 / 240)
        ball = sim.solids[0]
        rising = ball.velocities()[:, 1].mean() > 0
        bounced = bounced or rising
        if bounced:
            peak = max(peak, ball.vertices()[:, 1].min())
            if not rising:
                break
    assert bounced
    assert peak == pytest.approx(restitution**2 * drop, rel=0.005)


def cantilever_sag(per_thickness: float) -> tuple[float, float]:
    """A 1 m cantilever, 0.1 x 0.1 m, E = 1e8 Pa, nu = 0, clamped (pinned) over
    its first 0.1 m, sagging under its own weight to rest: the mean sag of
    its tip's face and Euler-Bernoulli's q L^4 / (8 E I) (Timoshenko and Gere,
    Mechanics of Materials). Its lattice starts at the beam's lower corner:
    where ``per_thickness`` is not a whole number, elements straddle its top,
    far side and tip."""
    rho, g, youngs, length, h = 1000.0, 9.81, 1e8, 1.0, 0.1
    scene = mb.Scene(lower=(-0.3, -0.4, -0.3), upper=(1.3, 0.4, 0.3), resolution=(16, 8, 6))
    scene.add_deformable(
        mb.shapes.box((-0.1, -h / 2, -h / 2), (length, h / 2, h / 2)),
        mb.Elastic(youngs_modulus=youngs, poisson_ratio=0.0, density=rho, mass_damping=2.0),
        spacing=h / per_thickness,
        pinned=mb.shapes.box((-0.2, -1, -1), (0.0, 1, 1)),
        max_step=1 / 24,
    )
    sim = mb.Simulation(scene)
    start = sim.solids[0].vertices()
    face = np.asarray(sim.solids[0].surface().vertices)
    tip = face[:, 0] > length - 1e-6
    clamped = start[:, 0] < 0.0
    for _ in range(24):
        sim.step(1 / 24)
    end = sim.solids[0].vertices()
    assert np.abs(end[clamped] - start[clamped]).max() < 1e-12
    sag = -(np.asarray(sim.solids[0].surface().vertices)[tip, 1] - face[tip, 1]).mean()
    euler_bernoulli = rho * g * h * h * length**4 / (8 * youngs * h**4 / 12)
    return sag, euler_bernoulli


def test_a_pinned_cantilever_converges_to_euler_bernoulli():
    # Each element's energy is weighted by the material it holds, as its
    # mass is. Measured, the sag over Euler-Bernoulli's at 2, 4 and 8
    # elements through the thickness: 0.82, 0.90, 0.995 (with every element's
    # whole stiffness: 0.52, 0.50, 0.85); off the lattice at 7.5, 0.999 (0.86).
    ratios = [sag / exact for sag, exact in map(cantilever_sag, (2, 4, 8))]
    assert ratios[0] < ratios[1] < ratios[2]
    assert ratios[2] == pytest.approx(1.0, abs=0.1)
    off_lattice, exact = cantilever_sag(7.5)
    assert off_lattice / exact == pytest.approx(1.0, abs=0.1)


def test_a_pinned_region_off_the_body_is_refused():
    scene = room()
    scene.add_deformable(
        mb.shapes.box((-0.1, 0.2, -0.1), (0.1, 0.4, 0.1)),
        mb.Elastic(),
        spacing=0.05,
        pinned=mb.shapes.box((0.3, 0.7, 0.3), (0.4, 0.8, 0.4)),
    )
    with pytest.raises(mb.SceneError, match="pinned_region"):
        mb.Simulation(scene)


def test_a_tumbling_rigid_body_comes_back_from_its_state_bit_for_bit(tmp_path):
    # A checkpoint holds the rotation as it was: restoring it must not
    # normalise it again (a rounding unit that the tumbling then grows: 54 of
    # 200 round trips changed it).
    def scene() -> mb.Scene:
        s = room()
        s.add_rigid(
            mb.shapes.box((-0.05, 0.4, -0.05), (0.05, 0.5, 0.05)),
            name="die",
            angular_velocity=(7.0, 3.0, -5.0),
        )
        return s

    sim = mb.Simulation(scene())
    for _ in range(100):
        sim.step(1 / 240)
        state = sim.state()
        sim.set_state(state)
        again = sim.state()
        for key in ("rigid_bodies", "rigid_0"):
            np.testing.assert_array_equal(np.asarray(state[key]), np.asarray(again[key]))

    whole = tmp_path / "whole"
    mb.Simulation(scene()).run(frames=8, fps=24, out=whole, progress=False)
    split = tmp_path / "split"
    mb.Simulation(scene()).run(frames=3, fps=24, out=split, progress=False)
    mb.Simulation(scene()).run(frames=8, fps=24, out=split, resume=True, progress=False)
    for frame in range(4, 9):
        name = f"frame_{frame:04d}_solid_die.ply"
        a = trimesh.load(whole / name, process=False).vertices
        b = trimesh.load(split / name, process=False).vertices
        np.testing.assert_array_equal(a, b, err_msg=name)


def test_a_solid_reports_its_kinetic_energy():
    """1/2 M v^2, and for a rigid box spinning about z also 1/2 I_zz w^2 with
    I_zz = M (a^2 + b^2) / 12 (a solid cuboid's inertia)."""
    scene = mb.Scene(lower=(0, 0, 0), upper=(2, 2, 2), resolution=8, gravity=(0, 0, 0))
    scene.add_rigid(
        mb.shapes.box((0.2, 0.2, 0.2), (0.6, 0.4, 0.4)),
        material=mb.Rigid(density=500.0),
        velocity=(1.0, 0.0, 0.0),
        angular_velocity=(0.0, 0.0, 3.0),
        coupling="none",
    )
    scene.add_deformable(
        mb.shapes.box((1.2, 1.2, 1.2), (1.6, 1.6, 1.6)),
        material=mb.Elastic(density=800.0),
        spacing=0.1,
        velocity=(0.0, 2.0, 0.0),
        coupling="none",
    )
    sim = mb.Simulation(scene)
    elastic, rigid = sim.solids
    assert elastic.kinetic_energy() == pytest.approx(0.5 * elastic.mass() * 4.0, rel=1e-9)
    spin = rigid.mass() * (0.4**2 + 0.2**2) / 12
    expected = 0.5 * rigid.mass() * 1.0 + 0.5 * spin * 9.0
    assert rigid.kinetic_energy() == pytest.approx(expected, rel=1e-6)
