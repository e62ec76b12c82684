"""Material-space meshes from Python: lattices, red-green meshes of shapes, the
embedded boundary, the matched tree, erosion, particles, output and errors."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import meshio
import numpy as np
import pytest
import trimesh

import meltburn as mb
from meltburn.material_figure import material_figure

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def dihedral_angles(tet: np.ndarray) -> list[float]:
    angles = []
    for i, j in [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]:
        k, m = (n for n in range(4) if n not in (i, j))
        e = tet[j] - tet[i]
        e /= np.linalg.norm(e)
        a = tet[k] - tet[i]
        b = tet[m] - tet[i]
        a -= a.dot(e) * e
        b -= b.dot(e) * e
        angles.append(math.degrees(math.acos(a.dot(b) / np.linalg.norm(a) / np.linalg.norm(b))))
    return sorted(angles)


def test_the_bcc_lattice_has_dihedral_angles_of_60_and_90_degrees():
    lattice = mb.mesh.bcc_lattice((0.0, 0.0, 0.0), (3, 2, 2), 0.5)
    corners, centres = 4 * 3 * 3, 3 * 2 * 2
    assert lattice.vertices.shape == (corners + centres, 3)
    inner_faces = 2 * 2 * 2 + 3 * 1 * 2 + 3 * 2 * 1
    assert lattice.elements.shape == (4 * inner_faces, 4)
    for tet in lattice.elements:
        angles = dihedral_angles(lattice.vertices[tet])
        assert np.allclose(angles, [60, 60, 60, 60, 90, 90])


def test_the_bcs_lattice_has_four_triangles_per_square():
    lattice = mb.mesh.bcs_lattice((0.0, 0.0), (3, 2), 0.5)
    assert lattice.elements.shape == (24, 3)
    v = lattice.vertices

    def area(a: int, b: int, c: int) -> float:
        (x1, y1), (x2, y2) = v[b] - v[a], v[c] - v[a]
        return 0.5 * abs(x1 * y2 - x2 * y1)

    areas = [area(*tri) for tri in lattice.elements]
    assert math.isclose(sum(areas), 1.5)


def test_a_refined_torus_is_conforming_closed_and_of_the_right_volume():
    torus = mb.mesh.red_green(mb.shapes.torus((0, 0, 0), 0.3, 0.1), spacing=0.1, levels=2)
    quality = torus.quality()
    assert quality["conforming"]
    assert quality["min_angle"] >= 30.0 - 1e-9 and quality["max_angle"] <= 116.566
    exact = 2 * math.pi**2 * 0.3 * 0.1**2
    assert abs(torus.volume() - exact) / exact < 0.01
    surface = torus.surface()
    closed = trimesh.Trimesh(surface["points"], surface["faces"], process=False)
    assert closed.is_watertight and closed.is_winding_consistent
    assert math.isclose(closed.volume, torus.volume(), rel_tol=1e-9)
    assert torus.components()[1] == 1
    # Each surface point lies on its mesh edge.
    v = torus.vertices()
    ends, t = surface["ends"], surface["t"]
    on_edge = (1 - t)[:, None] * v[ends[:, 0]] + t[:, None] * v[ends[:, 1]]
    assert np.allclose(on_edge, surface["points"])
    levels = torus.levels()
    assert levels.max() == 2 and levels.min() < 2


def test_every_mesh_vertex_is_a_tree_node_and_copies_exactly():
    ball = mb.mesh.red_green(mb.shapes.sphere((0, 0, 0), 0.3), spacing=0.1, levels=2)
    tree = ball.tree()
    rows = tree["vertex"]
    assert set(rows[rows >= 0]) == set(range(len(ball.vertices())))
    assert np.array_equal(tree["nodes"][rows >= 0], ball.vertices()[rows[rows >= 0]])
    assert np.array_equal(tree["phi"][rows >= 0], ball.phi()[rows[rows >= 0]])


def test_erosion_shrinks_a_ball_at_the_given_speed():
    ball = mb.mesh.red_green(mb.shapes.sphere((0, 0, 0), 0.3), spacing=0.125, levels=2)
    speed, dt, steps = 0.1, 0.1, 5
    for _ in range(steps):
        report = ball.erode(speed, dt)
        assert report["born"] >= 0 and report["freed"] >= 0
    radius = (3 * ball.volume() / (4 * math.pi)) ** (1 / 3)
    finest = 0.125 / 4
    assert abs(radius - (0.3 - speed * dt * steps)) < 0.3 * finest
    assert ball.quality()["conforming"]


def test_particles_are_seeded_reproducibly_and_released_by_erosion():
    ball = mb.mesh.red_green(mb.shapes.sphere((0, 0, 0), 0.3), spacing=0.125, levels=2)
    ball.seed_particles(fluid_dx=0.03, seed=4)
    first = ball.particles()
    ball.seed_particles(fluid_dx=0.03, seed=4)
    assert np.array_equal(first["positions"], ball.particles()["positions"])
    radii = first["radii"]
    assert radii.min() >= 0.003 - 1e-12 and radii.max() <= 0.015 + 1e-12
    r = np.linalg.norm(first["positions"], axis=1)
    assert r.max() < 0.3 + 0.003 and r.min() > 0.3 - 0.09 - 0.003
    released = ball.erode(0.1, 0.2)
    out = released["released_positions"]
    assert len(out) > 0 and len(out) + len(ball.particles()["radii"]) == len(radii)
    depth = 0.3 - np.linalg.norm(out, axis=1)
    assert np.all(depth + released["released_radii"] < 0.02 + 0.01)


def test_a_shell_outline_with_a_prescore():
    outline = mb.shapes.polygon([(0, 0), (1, 0), (1, 0.6), (0.5, 1.0), (0, 0.6)])
    prescore = mb.shapes.rectangle((0.3, -1.0), (0.45, 2.0))
    sheet = mb.mesh.red_green(outline, spacing=0.1, levels=2, band=0.75, prescore=prescore)
    assert sheet.dimension == 2
    assert math.isclose(sheet.volume(), 0.8, rel_tol=1e-9)
    values = sheet.prescore()
    x = sheet.vertices()[:, 0]
    inside = (x > 0.3 + 1e-9) & (x < 0.45 - 1e-9)
    assert np.all(values[inside] < 0) and np.all(values[~inside & ((x < 0.3) | (x > 0.45))] > 0)
    assert sheet.elements().shape[1] == 3
    curve = sheet.surface()
    assert curve["faces"].shape[1] == 2


def test_meshes_and_figures_are_written(tmp_path):
    torus = mb.mesh.red_green(mb.shapes.torus((0, 0, 0), 0.3, 0.1), spacing=0.1, levels=1)
    files = torus.write(tmp_path, name="torus")
    volume = meshio.read(files["mesh"])
    assert volume.cells_dict["tetra"].shape == torus.elements().shape
    assert np.allclose(volume.point_data["phi"], torus.phi())
    surface = trimesh.load(files["surface"], process=False)
    assert len(surface.faces) == len(torus.surface()["faces"])
    disk = mb.mesh.red_green(mb.shapes.disk((0, 0), 0.3), spacing=0.1, levels=2)
    assert meshio.read(disk.write(tmp_path)["surface"]).cells_dict["line"].shape[1] == 2
    png = material_figure(disk, tmp_path / "figure.png")
    assert png.stat().st_size > 10_000


def test_a_closed_triangle_mesh_is_meshed(shared_mesh):
    spot = mb.shapes.mesh(shared_mesh("spot.obj"), scale=0.25)
    mesh = mb.mesh.red_green(spot, spacing=0.05, levels=1)
    # Enclosed volume of spot, 0.7183 in its own units (shared/data/README.md).
    exact = 0.7183 * 0.25**3
    assert abs(mesh.volume() - exact) / exact < 0.05


def test_bad_input_is_refused_with_a_clear_message(shared_mesh):
    ball = mb.shapes.sphere((0, 0, 0), 0.3)
    with pytest.raises(ValueError, match="spacing must be positive"):
        mb.mesh.red_green(ball, spacing=-0.1)
    with pytest.raises(ValueError, match="levels must be a whole number"):
        mb.mesh.red_green(ball, spacing=0.1, levels=1.5)
    with pytest.raises(ValueError, match="band must be a finite number"):
        mb.mesh.red_green(ball, spacing=0.1, band=math.nan)
    bunny = mb.shapes.mesh(shared_mesh("stanford-bunny.obj"))
    with pytest.raises(mb.SceneError, match="not closed"):
        mb.mesh.red_green(bunny, spacing=0.05)
    cube = trimesh.creation.box()
    twice = trimesh.util.concatenate([cube, cube.copy().apply_translation((0.5, 0.3, 0.2))])
    crossing = mb.shapes.mesh((twice.vertices, twice.faces))
    with pytest.raises(mb.SceneError, match="intersects itself"):
        mb.mesh.red_green(crossing, spacing=0.2)
    with pytest.raises(mb.SceneError, match="edges cross"):
        mb.mesh.red_green(mb.shapes.polygon([(0, 0), (1, 1), (1, 0), (0, 1)]), spacing=0.1)
    # Refused on memory where the lattice alone cannot fit, else on its size.
    with pytest.raises(ValueError, match=r"coarser spacing|larger spacing or fewer levels"):
        mb.mesh.red_green(ball, spacing=1e-3, levels=20)
    with pytest.raises(ValueError, match="larger spacing or fewer levels"):
        mb.mesh.red_green(ball, spacing=0.1, levels=12)
    mesh = mb.mesh.red_green(ball, spacing=0.1, levels=1)
    with pytest.raises(ValueError, match="speed"):
        mesh.erode(-1.0, 0.1)
    with pytest.raises(ValueError, match="dt must be positive"):
        mesh.erode(0.1, 0.0)
    with pytest.raises(ValueError, match="the tree has"):
        mesh.erode(np.zeros(3), 0.1)


def test_the_material_space_example_writes_its_files(tmp_path):
    run = subprocess.run(
        [sys.executable, str(EXAMPLES / "material_space.py"), str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr
    names = {p.name for p in tmp_path.iterdir()}
    assert {"figure4.png", "sheet.vtu", "torus_00.vtu", "torus_04_surface.ply"} <= names
    assert "conforming True" in run.stdout
