"""The paper's scenes (`examples/paper/`, Losasso et al. 2006, Figures 1, 7,
8, 10, 12, 13 and 14): each at the paper's grid and element counts at
``scale=1``, and each, at a scale that runs in seconds to minutes, showing
through ``meltburn run`` what its figure shows."""

from __future__ import annotations

import runpy
from pathlib import Path

import numpy as np
import pytest
import trimesh

import meltburn as mb
from meltburn.cli import main
from meltburn.output import read_csv, read_vti

PAPER = Path(__file__).resolve().parent.parent / "examples" / "paper"

# The grids of the paper's captions (Figure 8's from the authors' code;
# Figure 13's caption lost its grid in the text, and the scene takes
# Figure 8's width in cells).
GRIDS = {
    "figure01_falling_sheet": (121, 193, 121),
    "figure07_melting_torus": (242, 121, 121),
    "figure08_hot_stream": (101, 201, 101),
    "figure10_hot_table": (181, 61, 181),
    "figure12_prescored_sheet": (121, 193, 85),
    "figure13_ice_cubes": (101, 101, 101),
    "figure14_draped_cloth": (89, 122, 78),
}


def _build(figure: str, scale: float) -> mb.Scene:
    return runpy.run_path(str(PAPER / f"{figure}.py"))["build"](scale)


def _run(tmp_path: Path, figure: str, scale: float, frames: int) -> Path:
    """``meltburn run`` of a figure's scene at ``scale``; its folder."""
    command = ["run", str(PAPER / f"{figure}.py"), "--set", f"scale={scale}"]
    command += ["--frames", str(frames), "--out", str(tmp_path), "--no-usd"]
    assert main(command) == 0
    return tmp_path


def _surface(folder: Path, frame: int, name: str) -> trimesh.Trimesh:
    return trimesh.load(folder / f"frame_{frame:04d}_solid_{name}.ply", process=False)


def test_every_scene_is_there_and_at_scale_1_has_the_paper_s_grid():
    assert sorted(path.stem for path in PAPER.glob("figure*.py")) == sorted(GRIDS)
    for figure, grid in GRIDS.items():
        assert _build(figure, 1.0).resolution == grid, figure


def test_a_scale_shrinks_the_grid_and_one_that_is_not_positive_is_refused(tmp_path, capsys):
    assert _build("figure01_falling_sheet", 0.2).resolution == (24, 38, 24)
    assert _build("figure10_hot_table", 0.22).resolution == (40, 13, 40)
    path, out = PAPER / "figure01_falling_sheet.py", tmp_path / "run"
    assert main(["run", str(path), "--set", "scale=0", "--frames", "1", "--out", str(out)]) == 2
    assert "scale must be positive, got 0.0" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.validate  # 20 s of meshing
@pytest.mark.parametrize(
    ("figure", "elements", "paper"),
    [
        # The captions' counts: triangles for sheets, tetrahedra for volumes.
        ("figure01_falling_sheet", "triangles", 13_000),
        ("figure07_melting_torus", "tetrahedra", 22_000),
        ("figure10_hot_table", "tetrahedra", 160_000),
        ("figure12_prescored_sheet", "triangles", 37_000),
        ("figure14_draped_cloth", "triangles", 18_000),
    ],
)
def test_at_scale_1_the_solids_have_the_paper_s_element_counts(figure, elements, paper):
    sim = mb.Simulation(_build(figure, 1.0))
    if elements == "tetrahedra":
        count = sum(len(solid.elements()) for solid in sim.solids)
    else:
        count = sum(len(solid.surface().faces) for solid in sim.solids)
    assert count == pytest.approx(paper, rel=0.15)


def _wrote(folder: Path, frame: int, names: list[str]) -> None:
    for name in [f"frame_{frame:04d}.vti", *(f"frame_{frame:04d}_{n}.ply" for n in names)]:
        assert (folder / name).stat().st_size > 0, name


def _burning(folder: Path, frame: int, name: str) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """A burning sheet's vertices at ``frame`` and their burning state."""
    mesh = _surface(folder, frame, name)
    raw = mesh.metadata["_ply_raw"]["vertex"]["data"]
    return mesh.vertices, {k: np.asarray(raw[k]) for k in ("temperature", "ignition_time")}


def test_figure_12_in_its_first_frames_only_the_prescore_burns(tmp_path):
    # What the figure shows first: lit at the ring's foot, the fire runs
    # round the prescored ring (radii 0.17 to 0.22 m about the sheet's
    # centre, 0.8 m up) and nowhere else, although the sheet beside the
    # ring grows hotter than the ignition temperature (500 K).
    folder = _run(tmp_path, "figure12_prescored_sheet", 0.2, 10)
    _wrote(folder, 10, ["solid_paper"])
    x, burning = _burning(folder, 10, "paper")
    lit = burning["ignition_time"] >= 0
    radius = np.hypot(x[:, 0] - 0.5, x[:, 1] - 0.8)
    # Within the ring, to a hundredth of its width.
    assert lit.sum() > 50
    assert radius[lit].min() > 0.17 - 5e-4 and radius[lit].max() < 0.22 + 5e-4
    outside = (radius < 0.165) | (radius > 0.225)
    assert np.any(burning["temperature"][outside] > 500.0)
    # From the lighter (x within 5 cm of the middle, up to 14 degrees at
    # the ring) round the ring both ways.
    angle = np.degrees(np.arctan2(x[lit, 0] - 0.5, 0.8 - x[lit, 1]))
    assert angle.min() < -25.0 and angle.max() > 25.0
    assert read_csv(folder / "burn.csv")[-1]["burnt_area"] > 0


def _dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.einsum("...k,...k->...", u, v)


def _winding_numbers(mesh: trimesh.Trimesh, points: np.ndarray) -> np.ndarray:
    """The winding number of a closed mesh about each point: 1 inside, 0
    outside (the solid angles of its triangles, van Oosterom and Strackee
    1983)."""
    corners = mesh.vertices[mesh.faces]
    total = np.zeros(len(points))
    for start in range(0, len(points), 256):
        p = points[start : start + 256, None, None, :]
        a, b, c = np.moveaxis(corners[None] - p, 2, 0)
        la, lb, lc = (np.linalg.norm(v, axis=-1) for v in (a, b, c))
        numerator = _dot(a, np.cross(b, c))
        denominator = la * lb * lc + _dot(a, b) * lc + _dot(b, c) * la + _dot(c, a) * lb
        total[start : start + 256] = np.arctan2(numerator, denominator).sum(axis=1)
    return total / (2 * np.pi)


def test_figure_14_the_cloth_falls_over_the_figure_and_is_lit(tmp_path):
    # Half a second (12 frames at scale 0.27): the cloth, dropped just
    # above the figure, rests on its top, hangs down its sides into the
    # lowest quarter of its height (measured: 1.2% over Spot, 19% over the
    # scene's capsule where Spot's file is not beside the project, still
    # falling) without passing into it, and is lit at its corner 0.3 s in.
    folder = _run(tmp_path, "figure14_draped_cloth", 0.27, 12)
    _wrote(folder, 12, ["solid_cloth"])
    figure = trimesh.load(folder / "obstacles.ply", process=False)
    top = figure.bounds[1, 1]
    cloth = _vertices(folder, 12, "cloth")
    assert top - 0.05 < cloth[:, 1].max() < top + 0.05
    assert cloth[:, 1].min() < 0.25 * top
    assert np.all(_winding_numbers(figure, cloth) < 0.5)
    _, burning = _burning(folder, 12, "cloth")
    lit = burning["ignition_time"][burning["ignition_time"] >= 0]
    assert len(lit) > 0 and lit.min() >= 0.3 - 1e-9


def test_figure_13_the_ice_cubes_plunge_rise_and_melt(tmp_path):
    # 1.5 s at scale 0.25: dropped in, the cubes of ice (900 kg/m^3) plunge
    # to the floor of the tank of water 0.3 m deep, and the water, a tenth
    # denser, lifts them back to its surface (Archimedes) while it melts
    # them.
    folder = _run(tmp_path, "figure13_ice_cubes", 0.25, 36)
    _wrote(folder, 36, ["liquid", "solid_rigid0"])
    lowest = [
        min(_surface(folder, f, f"rigid{k}").vertices[:, 1].min() for f in range(8, 16))
        for k in range(4)
    ]
    end = [_surface(folder, 36, f"rigid{k}").vertices[:, 1] for k in range(4)]
    for k in range(4):
        assert lowest[k] < 0.05, k
        assert end[k].min() > lowest[k] + 0.08, k
    assert sum(cube.max() > 0.3 for cube in end) >= 3
    rows = read_csv(folder / "melt.csv")
    assert rows[-1]["melted"] > 0
    assert 0 < rows[-1]["liquid_gained"] <= rows[-1]["melted"]


def _table_heat_above(spacing: float) -> float:
    """Figure 10's table heat, 293 + 207 exp(-d / 3 cm), at the first cell
    centres above the table's top (0.15 m) on cells of ``spacing``."""
    centre = (np.floor(0.15 / spacing - 0.5) + 1.5) * spacing
    return 293.0 + 207.0 * np.exp(-(centre - 0.15) / 0.03)


def _felt_heat(folder: Path) -> tuple[float, float]:
    """The hottest cell of a run's first frame, K, and its cells' spacing."""
    cells, _, spacing = read_vti(folder / "frame_0001.vti")
    return cells["temperature"].max(), spacing


def test_figure_8_the_hot_stream_pours_into_the_tank(tmp_path):
    # Figure 8 as a user runs it for a quick look: the cubes, the water and
    # the melt report; the jet's 353 K water; and the jet, 8 cm across at
    # 1.5 m/s, pouring pi r^2 v = 7.5e-3 m^3/s into the tank (the cubes melt
    # later: `make validate`).
    folder = _run(tmp_path, "figure08_hot_stream", 0.3, 6)
    for name in ("frame_0006_solid_ice0.ply", "frame_0006.vti", "melt.csv"):
        assert (folder / name).stat().st_size > 0, name
    hottest, _ = _felt_heat(folder)
    assert 350.0 <= hottest <= 353.01
    end = read_csv(folder / "melt.csv")[-1]
    poured = np.pi * 0.04**2 * 1.5 * end["time"]
    assert end["liquid_gained"] == pytest.approx(poured + end["melted"], rel=0.1)


def test_figure_10_the_tori_begin_to_melt_on_the_table_into_liquid(tmp_path):
    # Figure 10 for a quick look (8 frames): the table's heat, at the first
    # cell centres above its top; the tori landing on it lose volume as it
    # melts them from below, and their first melt becomes liquid.
    folder = _run(tmp_path, "figure10_hot_table", 0.22, 8)
    for name in ("frame_0008_solid_torus0.ply", "frame_0008.vti", "melt.csv"):
        assert (folder / name).stat().st_size > 0, name
    hottest, spacing = _felt_heat(folder)
    expected = _table_heat_above(spacing)
    assert expected - 0.01 <= hottest <= expected + 0.01
    rows = read_csv(folder / "melt.csv")
    start, end = rows[0], rows[-1]
    assert end["melted"] > 0.05 * start["solid_volume"]
    lost = start["solid_volume"] - end["solid_volume"]
    assert lost == pytest.approx(end["melted"], abs=0.01 * start["solid_volume"])
    assert 0 < end["liquid_gained"] <= end["melted"]


def test_figure_7_the_torus_melts_into_the_liquid(tmp_path):
    # The torus, its melt and the report, for a quick look.
    folder = _run(tmp_path, "figure07_melting_torus", 0.26, 5)
    for name in ("frame_0005_solid_torus.ply", "frame_0005_melt.ply", "frame_0005.vti"):
        assert (folder / name).stat().st_size > 0, name
    rows = read_csv(folder / "melt.csv")
    assert [r["frame"] for r in rows] == [1, 2, 3, 4, 5]
    # Melting 3 cm/s all round, the torus (R = 0.25 m, r = 0.1 m) has lost
    # 2 pi^2 R (r^2 - (r - v t)^2) by t; its surface moves in the steps of
    # the erosion on the material tree, which trail that by up to one.
    exact = 2 * np.pi**2 * 0.25 * (0.1**2 - (0.1 - 0.03 * 5 / 24) ** 2)
    assert rows[0]["melted"] == 0
    assert 0.6 * exact < rows[4]["melted"] <= 1.05 * exact
    assert 0 < rows[4]["liquid_gained"] <= rows[4]["melted"]


def test_figure_1_the_sheet_burns_and_falls_once_its_top_corners_burn_away(tmp_path):
    # Held at corners 0.35 and 1.15 m up, lit at its foot and its top
    # corners (alight in its second frame): by 1 s the top corners have
    # burnt free and the sheet falls (24 frames at scale 0.2, about 40 s in
    # make test).
    folder = _run(tmp_path, "figure01_falling_sheet", 0.2, 24)
    _wrote(folder, 24, ["solid_paper"])
    _, burning = _burning(folder, 2, "paper")
    assert np.any(burning["ignition_time"] >= 0)
    assert _vertices(folder, 1, "paper")[:, 1].max() == pytest.approx(1.15, abs=0.01)
    assert _vertices(folder, 24, "paper")[:, 1].max() < 0.9
    # What has gone is the corners and the foot: 0.01 m^2 of the 0.48.
    assert read_csv(folder / "burn.csv")[-1]["burnt_area"] > 0.005


@pytest.mark.validate
def test_figure_1_burns_and_falls_to_frame_36_at_three_flame_speeds(tmp_path):
    """The falling sheet of Figure 1 as the README's wedge runs it: every
    variant reaches frame 36 (1.5 s), through the crumpling that once made
    its Newton matrix lose its single-precision pivots (flame speed 0.8, at
    frame 27) and its implicit solve fail to converge."""
    from meltburn.wedge import run_wedge

    result = run_wedge(
        PAPER / "figure01_falling_sheet.py",
        ["flame_speed=0.3,0.5,0.8"],
        frames=36,
        out=tmp_path,
        sets=["scale=0.2"],
        progress=False,
        vdb=False,
    )
    assert result.unfinished == [], result.rows
    for row in result.rows:
        assert row["area_burnt"] > 0.25, row


def _vertices(folder: Path, frame: int, name: str) -> np.ndarray:
    """The vertices a solid's triangles use at ``frame``."""
    mesh = _surface(folder, frame, name)
    return mesh.vertices[np.unique(mesh.faces)]


@pytest.mark.validate  # 36 frames, about 5 minutes
def test_figure_12_the_prescored_ring_burns_out_and_the_disc_inside_falls(tmp_path):
    # What the figure shows: only the prescore burns, all of it, and what it
    # held falls free. The ring is 5 cm wide between radii 0.17 and 0.22 m,
    # its centre 0.8 m up; the sheet's foot starts at 0.45 m.
    folder = _run(tmp_path, "figure12_prescored_sheet", 0.2, 36)
    ring = np.pi * (0.22**2 - 0.17**2)
    burnt = read_csv(folder / "burn.csv")[-1]["burnt_area"]
    assert burnt == pytest.approx(ring, rel=0.1)
    assert _vertices(folder, 1, "paper")[:, 1].min() == pytest.approx(0.45, abs=0.01)
    # The disc inside the ring (0.34 m across) has dropped out of it.
    assert _vertices(folder, 36, "paper")[:, 1].min() < 0.25


@pytest.mark.validate  # 48 frames, about 5 minutes
def test_figure_14_the_cloth_drapes_over_the_figure_and_burns(tmp_path):
    folder = _run(tmp_path, "figure14_draped_cloth", 0.27, 48)
    figure = trimesh.load(folder / "obstacles.ply", process=False)
    top = figure.bounds[1, 1]
    cloth = _vertices(folder, 48, "cloth")
    # It rests on the figure's top and hangs down its sides to the floor.
    assert top - 0.05 < cloth[:, 1].max() < top + 0.05
    assert cloth[:, 1].min() < 0.25 * top
    # Lit at a corner 0.3 s in, by 2 s a tenth of the 0.49 m^2 has burnt.
    assert read_csv(folder / "burn.csv")[-1]["burnt_area"] > 0.05


@pytest.mark.validate  # 12 frames, about a minute
def test_figure_10_the_tori_melt_on_the_table_into_liquid(tmp_path):
    # Six tori of 2 pi^2 R r^2 = 5.9e-3 m^3 each (less what their lattice
    # does not resolve) land on the hot table and melt from below; their
    # melt becomes the liquid.
    folder = _run(tmp_path, "figure10_hot_table", 0.22, 12)
    rows = read_csv(folder / "melt.csv")
    start, end = rows[0], rows[-1]
    assert start["solid_volume"] == pytest.approx(6 * 2 * np.pi**2 * 0.12 * 0.05**2, rel=0.02)
    assert end["melted"] > 0.1 * start["solid_volume"]
    # What the tori lost is what melted (to the remeshes' 0.3% of their volume).
    lost = start["solid_volume"] - end["solid_volume"]
    assert lost == pytest.approx(end["melted"], abs=0.01 * start["solid_volume"])
    assert 0 < end["liquid_gained"] <= end["melted"]


@pytest.mark.validate  # 48 frames, about 3 minutes
def test_figure_13_the_ice_cubes_float_in_the_warm_water_and_melt(tmp_path):
    # Ice (900 kg/m^3) in water 0.3 m deep floats with a tenth of its
    # height out (Archimedes); the cubes, dropped in, plunge, rise and by
    # 2 s float at the surface, each shrunk by its melting.
    folder = _run(tmp_path, "figure13_ice_cubes", 0.4, 48)
    for k in range(4):
        cube = _surface(folder, 48, f"rigid{k}").vertices
        assert cube[:, 1].min() > 0.15, k
        assert abs(cube[:, 1].max() - 0.3) < 0.04, k
    rows = read_csv(folder / "melt.csv")
    assert rows[-1]["melted"] > 0.25 * rows[0]["solid_volume"]
    assert 0 < rows[-1]["liquid_gained"] <= rows[-1]["melted"]


@pytest.mark.validate  # 18 frames, about 2 minutes
def test_figure_8_the_hot_stream_fills_the_tank_and_melts_the_cubes(tmp_path):
    # The jet, 8 cm across at 1.5 m/s, pours pi r^2 v = 7.5e-3 m^3/s of
    # 353 K water onto the heap of ten 8 cm cubes, which melt where it runs.
    folder = _run(tmp_path, "figure08_hot_stream", 0.3, 18)
    rows = read_csv(folder / "melt.csv")
    start, end = rows[0], rows[-1]
    assert start["solid_volume"] == pytest.approx(10 * 0.08**3, rel=0.01)
    assert end["melted"] > 0.03 * start["solid_volume"]
    poured = np.pi * 0.04**2 * 1.5 * end["time"]
    assert end["liquid_gained"] == pytest.approx(poured + end["melted"], rel=0.1)
