"""Burning sheets meshed in material space (Losasso et al. 2006, sections III
and VII): the level set ``phi = Y - Y_full`` erodes the sheet where it has
burnt through, the mesh refines along the front, the sheet tears, and what
burns free falls. The material that goes is the fuel the fire gets."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

import meltburn as mb
from meltburn import preview
from meltburn.cli import main

HEIGHT = 0.4  # the sheet's, m
BOTTOM = 0.9  # its lower edge, m


def _held_at_its_corners(
    burn_edges: bool = True, levels: int = 1, top_lit: float = 0.0, char_fraction: float = 1.0
) -> tuple[mb.Scene, object]:
    """A 0.4 m square sheet standing in a fire scene, held at its four
    corners; its bottom edge (corners and all) is lit at the start and its
    top edge at ``top_lit`` (s), and they are all that can burn, leaving
    ``char_fraction`` of their mass until they burn through."""
    scene = mb.Scene(lower=(0, 0, 0), upper=(1.0, 1.5, 0.5), resolution=(16, 24, 8))
    sheet = mb.shapes.sheet((0.5, BOTTOM + HEIGHT / 2, 0.25), (HEIGHT, HEIGHT), 0.04, normal="z")

    def corner(x: float, y: float) -> mb.shapes.Shape:
        return mb.shapes.box((x - 0.03, y - 0.03, 0.2), (x + 0.03, y + 0.03, 0.3))

    corners = [corner(x, y) for x in (0.3, 0.7) for y in (BOTTOM, BOTTOM + HEIGHT)]
    edges = [
        mb.shapes.box((0.25, y - 0.035, 0.2), (0.75, y + 0.035, 0.3))
        for y in (BOTTOM, BOTTOM + HEIGHT)
    ]
    burn = mb.Burn(
        ignition_temperature=600.0,
        heating=2.0,
        burn_time=0.1,
        fuel_yield=0.5,
        prescore=mb.shapes.union(*edges),
        char_fraction=char_fraction,
    )
    shell = scene.add_shell(
        sheet,
        pinned=mb.shapes.union(*corners),
        burn=burn,
        spacing=0.04,
        levels=levels,
        name="paper",
    )
    if burn_edges:
        for edge, time in zip(edges, (0.0, top_lit), strict=True):
            scene.add_ignition(edge, shell=shell, time=time)
    return scene, shell


@pytest.mark.parametrize("char_fraction", [1.0, 0.2])
def test_a_sheet_held_at_its_corners_falls_once_its_top_edge_burns_through(char_fraction):
    # Figure 1 of the paper: held at its four corners, the sheet burns from
    # below and hangs from its top corners; when its top edge burns through,
    # it falls. Its lowest point drops by more than its height within 1 s of
    # the top edge catching fire (free fall covers 0.4 m in 0.29 s).
    top_lit = 0.3
    scene, _ = _held_at_its_corners(top_lit=top_lit, char_fraction=char_fraction)
    sim = mb.Simulation(scene)
    start = sim.solids[0]
    triangles = len(start.surface().faces)
    assert start.vertices()[:, 1].min() == pytest.approx(BOTTOM)
    lowest = BOTTOM
    while sim.time < top_lit:
        sim.step()
    # The bottom edge has burnt away; the top corners hold the rest.
    assert sim.burnt()["burnt_area"] > 0.3 * HEIGHT * 0.07
    held = sim.solids[0].vertices()[:, 1].min()
    assert held > BOTTOM - 0.05, held
    while sim.time < top_lit + 1.0 and lowest > BOTTOM - HEIGHT - 0.05:
        sim.step()
        lowest = sim.solids[0].vertices()[:, 1].min()
    assert lowest < BOTTOM - HEIGHT, (sim.time, lowest)
    sheet = sim.solids[0]
    # It tore: triangles burnt through at every corner are gone (those with
    # a corner left keep its part), and nothing is held.
    burnt = sheet.burning()["burnt"] > 0
    faces = sheet.surface().faces
    assert burnt.any() and not np.any(burnt[faces].all(axis=1))
    # Refined where the cut runs: more, smaller triangles than the lattice's.
    assert len(faces) > triangles
    assert np.all(np.abs(sheet.velocities()[:, 1]) > 0.0)
    # The fuel made is the yield of the mass the sheet lost (5%), and the
    # mass it lost is what the report calls burnt.
    report = sim.burnt()
    assert report["mass"] - sheet.mass() == pytest.approx(report["burnt_mass"], rel=1e-9)
    assert report["burnt_mass"] > 0.1 * report["mass"]
    assert report["fuel_made"] == pytest.approx(0.5 * report["burnt_mass"], rel=0.05)
    areal = 300.0 * 5e-4
    if char_fraction == 1.0:
        # The material keeps its mass until it burns through: the mass lost
        # is the area lost, weighed.
        assert report["burnt_mass"] == pytest.approx(areal * report["burnt_area"], rel=1e-6)
    else:
        # Burning thins the sheet before its area goes: the mass lost is
        # more than the area lost weighed.
        assert report["burnt_mass"] > areal * report["burnt_area"]


def test_a_sheet_that_does_not_burn_through_stays_held():
    # The same sheet, never lit: its corners hold it where it is.
    scene, _ = _held_at_its_corners(burn_edges=False)
    sim = mb.Simulation(scene)
    while sim.time < 0.3:
        sim.step()
    sheet = sim.solids[0]
    assert sheet.vertices()[:, 1].min() > BOTTOM - 0.05
    assert sim.burnt()["burnt_mass"] == 0.0


def test_a_burning_sheet_in_material_space_resumes_exactly():
    # Thinning as it burns: the density per vertex is part of the state.
    scene, _ = _held_at_its_corners(char_fraction=0.2)
    first = mb.Simulation(scene)
    for _ in range(5):
        first.step(1.0 / 96.0)
    state = first.state()
    second = mb.Simulation(_held_at_its_corners(char_fraction=0.2)[0])
    second.set_state(state)
    for sim in (first, second):
        for _ in range(8):
            sim.step(1.0 / 96.0)
    a, b = first.solids[0], second.solids[0]
    assert np.array_equal(a.vertices(), b.vertices())
    assert np.array_equal(a.surface().faces, b.surface().faces)
    for key, values in a.burning().items():
        assert np.array_equal(values, b.burning()[key]), key
    assert first.burnt() == second.burnt()


def test_its_frames_show_the_torn_sheet_charred(tmp_path):
    scene_file = tmp_path / "scene.py"
    scene_file.write_text(
        "import meltburn as mb\n"
        "scene = mb.Scene(lower=(0, 0, 0), upper=(1, 1, 1), resolution=12,\n"
        "                 fire=mb.Fire(max_temperature=350.0))\n"
        "sheet = mb.shapes.sheet((0.5, 0.5, 0.5), (0.6, 0.6), 0.1)\n"
        "scene.add_shell(sheet, pinned=mb.shapes.box((0, 0.4, 0), (1, 0.6, 1)),\n"
        "                burn=mb.Burn(ignition_temperature=400.0, heating=4.0, burn_time=0.05),\n"
        "                spacing=0.1, levels=1, name='paper')\n"
        "scene.add_heat(mb.shapes.box((0, 0, 0), (0.35, 1, 1)), 900.0)\n"
    )
    out = tmp_path / "out"
    assert main(["run", str(scene_file), "--frames", "4", "--out", str(out)]) == 0
    first = trimesh.load(out / "frame_0001_solid_paper.ply", process=False)
    last = trimesh.load(out / "frame_0004_solid_paper.ply", process=False)
    # The heated third has burnt away; every vertex written belongs to a
    # triangle, and carries the burning.
    assert last.vertices[:, 0].min() > 0.25 > first.vertices[:, 0].min()
    assert len(np.unique(last.faces)) == len(last.vertices)
    raw = last.metadata["_ply_raw"]["vertex"]["data"]
    assert np.any(raw["ignition_time"] > 0) and np.any(raw["ignition_time"] == -1)
    colors = [tuple(color) for _, _, color in preview._surfaces(out, 4)]
    assert preview.SOLID_COLORS[0] in colors


def test_material_space_asks_for_a_flat_sheet_held_by_a_shape():
    scene = mb.Scene(lower=(0, 0, 0), upper=(1, 1, 1), resolution=8)
    sheet = mb.shapes.sheet((0.5, 0.5, 0.5), (0.6, 0.6), 0.1)
    with pytest.raises(mb.SceneError, match="held by a shape"):
        scene.add_shell(sheet, pinned=[0, 1], spacing=0.1)
    with pytest.raises(ValueError, match="levels"):
        scene.add_shell(sheet, levels=9)
    with pytest.raises(ValueError, match="spacing"):
        scene.add_shell(sheet, spacing=-0.1)
    with pytest.raises(ValueError, match="wrap onto itself"):
        mb.shapes.sheet((0.5, 0.5, 0.5), (0.6, 0.6), 0.1, radius=0.09)
    curved = mb.shapes.surface((sheet.vertices, sheet.triangles))
    with pytest.raises(mb.SceneError, match=r"mb\.shapes\.sheet"):
        scene.add_shell(curved, spacing=0.1)


def test_a_bent_shell_in_material_space_rests_in_its_rest_shape():
    # A sheet bent to a cylinder (an isometric chart from the material
    # plane) is a shell: with no load, it stays as it was made, its bending
    # at rest; it weighs its material area, and it burns and tears as a flat
    # sheet does.
    scene = mb.Scene(lower=(0, 0, 0), upper=(1, 1, 1), resolution=8, gravity=(0, 0, 0))
    arch = mb.shapes.sheet((0.5, 0.7, 0.5), (0.6, 0.4), 0.05, radius=0.3)
    # Only its left end can burn (its own flame would light the rest).
    left = mb.shapes.box((0, 0, 0), (0.35, 1, 1))
    burn = mb.Burn(ignition_temperature=400.0, heating=4.0, burn_time=0.1, prescore=left)
    shell = scene.add_shell(arch, spacing=0.05, levels=1, burn=burn, coupling="none")
    scene.add_ignition(left, shell=shell, time=0.2)
    sim = mb.Simulation(scene)
    start = sim.solids[0].vertices().copy()
    # On the cylinder of radius 0.3 about the axis x = 0.5, y = 0.4.
    radial = np.hypot(start[:, 0] - 0.5, start[:, 1] - 0.4)
    assert np.allclose(radial, 0.3, atol=1e-12)
    assert sim.solids[0].mass() == pytest.approx(0.6 * 0.4 * 300.0 * 5e-4, rel=2e-3)
    while sim.time < 0.2:
        sim.step()
    assert np.abs(sim.solids[0].vertices() - start).max() < 1e-9
    while sim.time < 0.5:
        sim.step()
    assert sim.burnt()["burnt_area"] > 0.05
    assert sim.solids[0].vertices()[:, 0].min() > 0.25
