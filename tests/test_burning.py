"""Burning shells (Losasso et al. 2006, section VII): each node of a sheet
heats toward the air around it, ``dT/dt = k (T_air - T)``, ignites at the
ignition temperature and burns for ``burn_time`` seconds; a prescore marks
what can burn."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

import meltburn as mb
from meltburn import preview
from meltburn.cli import main
from meltburn.solids import SolidView

AMBIENT = 293.15  # the gas's default, K


# The fire a burning sheet feeds, kept cooler than any ignition temperature
# here: what the sheet's own fire does is tested on its own below.
TAME = mb.Fire(max_temperature=350.0)


def _sheet_scene(burn: mb.Burn, hot: float | None = None) -> mb.Scene:
    """A sheet 0.6 m square held flat across the middle of a 1 m box of
    still air; the half of it with x < 0.5 in a region held at ``hot`` K."""
    s = mb.Scene(lower=(0, 0, 0), upper=(1, 1, 1), resolution=16, fire=TAME)
    sheet = mb.shapes.sheet((0.5, 0.5, 0.5), (0.6, 0.6), 0.05)
    s.add_shell(sheet, pinned=mb.shapes.box((0, 0.4, 0), (1, 0.6, 1)), burn=burn)
    if hot is not None:
        s.add_heat(mb.shapes.box((0.1, 0.3, 0.1), (0.49, 0.7, 0.9)), hot)
    return s


def test_every_node_in_hot_air_ignites_when_the_heat_equation_says():
    # dT/dt = k (T_air - T) from T0 reaches T_ign at ln((T_air - T0) /
    # (T_air - T_ign)) / k; the node then burns, its reaction coordinate the
    # time since. Nodes in the ambient air (below T_ign) never light.
    burn = mb.Burn(ignition_temperature=500.0, heating=2.0, burn_time=1.0)
    sim = mb.Simulation(_sheet_scene(burn, hot=900.0))
    dt = 1.0 / 48.0
    while sim.time < 1.0 - 1e-9:
        sim.step(dt)
    sheet = sim.solids[0]
    state = sheet.burning()
    assert state is not None
    heated = sheet.vertices()[:, 0] < 0.49
    exact = math.log((900.0 - AMBIENT) / (900.0 - 500.0)) / 2.0
    lit = state["ignition_time"][heated]
    assert np.all(np.abs(lit - exact) < dt), (lit.min(), lit.max(), exact)
    assert np.allclose(state["reaction"][heated], sim.time - lit)
    expected = 900.0 + (AMBIENT - 900.0) * math.exp(-2.0 * sim.time)
    assert np.allclose(state["temperature"][heated], expected, rtol=1e-6)
    # The tame fire the lit half feeds warms the rest, never to 500 K.
    assert np.all(state["ignition_time"][~heated] == -1.0)
    assert np.all(state["temperature"][~heated] < 400.0)
    # Lit 0.79 s ago, with a burn time of 1 s: not burnt through yet.
    assert not state["burnt"].any()


def test_nothing_outside_the_prescore_burns_and_everything_inside_does():
    # Figure 12 of the paper: a prescored sheet burns only along its score.
    score = mb.shapes.box((0.1, 0.3, 0.1), (0.9, 0.7, 0.425))
    burn = mb.Burn(ignition_temperature=400.0, heating=5.0, burn_time=0.2, prescore=score)
    scene = _sheet_scene(burn)
    scene.add_heat(mb.shapes.box((0, 0, 0), (1, 1, 1)), 1000.0)
    sim = mb.Simulation(scene)
    while sim.time < 0.5:
        sim.step(1.0 / 48.0)
    sheet = sim.solids[0]
    state = sheet.burning()
    inside = sheet.vertices()[:, 2] < 0.425
    assert inside.any() and (~inside).any()
    assert np.all(state["burnt"][inside] == 1.0)
    assert np.all(state["ignition_time"][~inside] == -1.0)
    assert not state["burnt"][~inside].any()


def _over_a_burner() -> SolidView:
    """A sheet pinned at its corners 0.55 m over a burner's nozzle, after 1 s."""
    scene = mb.Scene(
        lower=(0, 0, 0),
        upper=(0.6, 1.2, 0.6),
        resolution=24,
        walls={"y+": "open"},
        gas=mb.Gas(vorticity=0.3, thermal_expansion=5e-4),
        fire=mb.Fire(flame_speed=0.5, max_temperature=2000.0, cooling=5000.0),
    )
    nozzle = mb.shapes.cylinder(center=(0.3, 0.05, 0.3), radius=0.04, height=0.06)
    scene.add_fuel_source(nozzle, rate=1.0)
    sheet = mb.shapes.sheet((0.3, 0.6, 0.3), (0.4, 0.4), 0.04)
    corners = [
        i
        for i, p in enumerate(sheet.vertices)
        if abs(abs(p[0] - 0.3) - 0.2) < 1e-6 and abs(abs(p[2] - 0.3) - 0.2) < 1e-6
    ]
    scene.add_shell(sheet, pinned=corners, burn=mb.Burn(ignition_temperature=600.0, heating=2.0))
    sim = mb.Simulation(scene)
    while sim.time < 1.0:
        sim.step()
    return sim.solids[0]


def test_a_sheet_over_a_flame_heats_up_and_catches_fire():
    # The air heats the nodes: the flame's products, deflected along the
    # sheet and around its edges, bring most of it past the ignition
    # temperature within a second. (Straight over the nozzle it stays
    # cooler: the jet's core is fuel still at 298 K.)
    state = _over_a_burner().burning()
    lit = state["ignition_time"] >= 0
    assert lit.mean() > 0.5, lit.mean()
    assert state["temperature"].max() > 800.0
    # Nothing lit before the products could rise the 0.5 m to it.
    assert state["ignition_time"][lit].min() > 0.3


def test_a_burning_sheet_resumes_exactly_from_its_state():
    burn = mb.Burn(ignition_temperature=500.0, heating=2.0, burn_time=1.0)
    first = mb.Simulation(_sheet_scene(burn, hot=900.0))
    for _ in range(12):
        first.step(1.0 / 48.0)
    state = first.state()
    second = mb.Simulation(_sheet_scene(burn, hot=900.0))
    second.set_state(state)
    for sim in (first, second):
        for _ in range(6):
            sim.step(1.0 / 48.0)
    a, b = first.solids[0].burning(), second.solids[0].burning()
    for key in a:
        assert np.array_equal(a[key], b[key]), key


def test_its_frames_carry_the_burning_as_vertex_attributes(tmp_path):
    # A renderer chars the sheet from these (the paper: "used for browning
    # effects at render time").
    scene_file = tmp_path / "scene.py"
    scene_file.write_text(
        "import meltburn as mb\n"
        "scene = mb.Scene(lower=(0, 0, 0), upper=(1, 1, 1), resolution=12,\n"
        "                 fire=mb.Fire(max_temperature=350.0))\n"
        "sheet = mb.shapes.sheet((0.5, 0.5, 0.5), (0.6, 0.6), 0.1)\n"
        "scene.add_shell(sheet, pinned=mb.shapes.box((0, 0.4, 0), (1, 0.6, 1)),\n"
        "                burn=mb.Burn(ignition_temperature=400.0, heating=4.0, burn_time=0.05),\n"
        "                name='paper')\n"
        "scene.add_heat(mb.shapes.box((0, 0, 0), (0.5, 1, 1)), 900.0)\n"
    )
    out = tmp_path / "out"
    assert main(["run", str(scene_file), "--frames", "6", "--out", str(out)]) == 0
    mesh = trimesh.load(out / "frame_0006_solid_paper.ply", process=False)
    raw = mesh.metadata["_ply_raw"]["vertex"]["data"]
    for name in ("temperature", "reaction", "ignition_time", "burnt"):
        assert name in raw.dtype.names, raw.dtype.names
    x = np.asarray(mesh.vertices)[:, 0]
    assert np.all(raw["ignition_time"][x < 0.45] > 0)
    assert np.all(raw["ignition_time"][x > 0.55] == -1)
    # The preview draws the charred half dark and the fresh half in the
    # sheet's colour.
    colors = [tuple(color) for _, _, color in preview._surfaces(out, 6)]
    assert preview.CHARRED_COLOR in colors and preview.SOLID_COLORS[0] in colors


@pytest.mark.parametrize(
    ("make", "error", "names"),
    [
        (lambda: mb.Burn(heating=0.0), ValueError, "heating"),
        (lambda: mb.Burn(heating=-1.0), ValueError, "heating"),
        (lambda: mb.Burn(burn_time=0.0), ValueError, "burn_time"),
        (lambda: mb.Burn(burn_time=float("nan")), ValueError, "burn_time"),
        (lambda: mb.Burn(fuel_yield=0.0), ValueError, "fuel_yield"),
        (lambda: mb.Burn(fuel_yield=1.5), ValueError, "fuel_yield"),
        (lambda: mb.Burn(char_fraction=0.0), ValueError, "char_fraction"),
        (lambda: mb.Burn(char_fraction=1.2), ValueError, "char_fraction"),
        (lambda: mb.Burn(ignition_temperature=-10.0), ValueError, "ignition_temperature"),
        (lambda: mb.Burn(prescore="a box"), TypeError, "prescore"),
    ],
)
def test_bad_burning_parameters_are_refused_by_name(make, error, names):
    with pytest.raises(error, match=names):
        make()


def test_an_ignition_temperature_below_the_ambient_is_refused():
    scene = _sheet_scene(mb.Burn(ignition_temperature=250.0))
    with pytest.raises(mb.SceneError, match=r"shells\[0\]\.burn\.ignition_temperature"):
        mb.Simulation(scene)


def test_burning_volumes_are_refused_saying_only_shells_burn():
    scene = mb.Scene(lower=(0, 0, 0), upper=(1, 1, 1), resolution=8)
    ball = mb.shapes.sphere((0.5, 0.5, 0.5), 0.2)
    for add in (scene.add_deformable, scene.add_rigid):
        with pytest.raises(mb.SceneError, match="only shells burn"):
            add(ball, burn=mb.Burn())
    sheet = mb.shapes.sheet((0.5, 0.5, 0.5), (0.4, 0.4), 0.1)
    with pytest.raises(TypeError, match=r"meltburn\.Burn"):
        scene.add_shell(sheet, burn={"ignition_temperature": 500})


def test_a_sheet_that_does_not_burn_says_so():
    scene = mb.Scene(lower=(0, 0, 0), upper=(1, 1, 1), resolution=8)
    scene.add_shell(mb.shapes.sheet((0.5, 0.5, 0.5), (0.4, 0.4), 0.1))
    sim = mb.Simulation(scene)
    assert sim.solids[0].burning() is None


def test_an_ignition_lights_the_sheet_where_and_when_it_is_placed():
    # Figure 1 of the paper starts from a lit corner: vertices lit by an
    # ignition burn from its time on, in air that would never light them.
    burn = mb.Burn(ignition_temperature=500.0, heating=2.0, burn_time=1.0)
    scene = _sheet_scene(burn)
    shell = scene.shells[0]
    corner = mb.shapes.box((0.15, 0.4, 0.15), (0.31, 0.6, 0.31))
    scene.add_ignition(corner, shell=shell, time=0.25)
    scene.add_ignition((0.8, 0.5, 0.8), shell=shell)
    sim = mb.Simulation(scene)
    while sim.time < 0.5 - 1e-9:
        sim.step(1.0 / 48.0)
    sheet = sim.solids[0]
    state = sheet.burning()
    x = sheet.vertices()
    in_corner = np.all((x > [0.15, 0.4, 0.15]) & (x < [0.31, 0.6, 0.31]), axis=1)
    nearest = int(np.argmin(np.linalg.norm(x - [0.8, 0.5, 0.8], axis=1)))
    assert in_corner.sum() == 9  # 3 x 3 vertices 5 cm apart
    assert np.allclose(state["ignition_time"][in_corner], 0.25)
    assert np.allclose(state["reaction"][in_corner], sim.time - 0.25)
    assert state["ignition_time"][nearest] == 0.0
    others = ~in_corner
    others[nearest] = False
    assert np.all(state["ignition_time"][others] == -1.0)


def test_an_ignition_off_the_sheet_or_on_a_sheet_that_cannot_burn_is_refused():
    scene = _sheet_scene(mb.Burn())
    scene.add_ignition(mb.shapes.box((0.9, 0.9, 0.9), (1, 1, 1)), shell=scene.shells[0])
    with pytest.raises(mb.SceneError, match=r"shells\[0\]\.burn\.ignitions\[0\]"):
        mb.Simulation(scene)
    plain = mb.Scene(lower=(0, 0, 0), upper=(1, 1, 1), resolution=8)
    cloth = plain.add_shell(mb.shapes.sheet((0.5, 0.5, 0.5), (0.4, 0.4), 0.1))
    with pytest.raises(mb.SceneError, match="does not burn"):
        plain.add_ignition((0.5, 0.5, 0.5), shell=cloth)
    with pytest.raises(ValueError, match="ignition time"):
        scene.add_ignition((0.5, 0.5, 0.5), shell=scene.shells[0], time=-1.0)


def test_a_sheet_lit_at_a_corner_feeds_its_own_fire_and_the_fire_spreads_over_it():
    # Section VII: around its burning vertices the sheet makes fuel, with a
    # divergence in the fire's projection; the flame heats the air, the air
    # the vertices, and the fire spreads along the sheet by itself. The fuel
    # made is the yield of the mass burnt.
    scene = mb.Scene(lower=(0, 0, 0), upper=(1, 1, 1), resolution=16, walls={"y+": "open"})
    sheet = mb.shapes.sheet((0.5, 0.5, 0.5), (0.6, 0.6), 0.04, normal="z")
    body = scene.add_shell(
        sheet,
        pinned=mb.shapes.box((0, 0.75, 0), (1, 1, 1)),
        burn=mb.Burn(ignition_temperature=400.0, heating=4.0, burn_time=1.0, fuel_yield=0.5),
    )
    corner = mb.shapes.box((0.15, 0.15, 0.4), (0.3, 0.3, 0.6))
    scene.add_ignition(corner, shell=body)
    sim = mb.Simulation(scene)
    assert sim.burnt()["fuel_made"] == 0.0
    lit_at_start = None
    while sim.time < 0.5:
        sim.step()
        if lit_at_start is None:
            lit_at_start = int((sim.solids[0].burning()["ignition_time"] >= 0).sum())
    state = sim.solids[0].burning()
    lit = state["ignition_time"] >= 0
    assert lit.sum() > 3 * lit_at_start, (lit.sum(), lit_at_start)
    # It spreads from the corner: the farther a vertex, the later it lit.
    x = sim.solids[0].vertices()
    away = np.hypot(x[:, 0] - 0.225, x[:, 1] - 0.225)
    assert np.corrcoef(away[lit], state["ignition_time"][lit])[0, 1] > 0.8
    assert sim.fuel_volume() > 0.0
    report = sim.burnt()
    assert report["burnt_mass"] > 0.0
    assert report["fuel_made"] == pytest.approx(0.5 * report["burnt_mass"], rel=1e-12)
    assert report["burnt_area"] == pytest.approx(report["burnt_mass"] / (300.0 * 5e-4), rel=1e-12)
