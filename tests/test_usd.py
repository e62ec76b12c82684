"""The run's USD stage (``run.usdc``): every frame's solids, liquid,
droplets and volumes on one stage that USD's own validators pass."""

from __future__ import annotations

import sys

import numpy as np
import pytest

import meltburn as mb
from conftest import small_scene
from meltburn.cli import main
from meltburn.errors import SceneError
from meltburn.output import read_points
from meltburn.usd import STAGE, check, write_stage
from meltburn.vdb import openvdb_python

pxr = pytest.importorskip("pxr")
from pxr import Usd, UsdGeom, UsdVol  # noqa: E402


def _melting_ball() -> mb.Scene:
    """A ball melting into the liquid below it (remeshed every frame)."""
    scene = mb.Scene(lower=(0, 0, 0), upper=(1, 1, 1), resolution=(10, 10, 10))
    scene.add_deformable(
        mb.shapes.sphere((0.5, 0.35, 0.5), 0.2),
        material=mb.Elastic(youngs_modulus=1e5, density=900),
        spacing=1 / 12,
        levels=1,
        melt=mb.Melt(rate=0.1),
        name="ball",
    )
    return scene


def _samples(attribute: object) -> list[float]:
    return list(attribute.GetTimeSamples())  # type: ignore[attr-defined]


def test_a_melting_run_is_one_stage_of_every_frame(tmp_path):
    mb.Simulation(_melting_ball()).run(frames=4, fps=12, out=tmp_path, progress=False)
    path = tmp_path / STAGE
    assert path.is_file()  # written by the run itself
    assert check(path) == []
    stage = Usd.Stage.Open(str(path))
    assert UsdGeom.GetStageMetersPerUnit(stage) == 1.0
    assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.y
    assert stage.GetTimeCodesPerSecond() == stage.GetFramesPerSecond() == 12.0
    assert (stage.GetStartTimeCode(), stage.GetEndTimeCode()) == (1.0, 4.0)
    assert stage.GetDefaultPrim().GetPath() == "/Run"

    ball = UsdGeom.Mesh(stage.GetPrimAtPath("/Run/Solids/ball"))
    assert ball.GetSubdivisionSchemeAttr().Get() == UsdGeom.Tokens.none
    indices = ball.GetFaceVertexIndicesAttr()
    assert _samples(indices) == [1.0, 2.0, 3.0, 4.0]
    # The melting ball is remeshed as it recedes: its topology changes, and
    # each frame's sample is that frame's file.
    counts = {len(indices.Get(t)) for t in (1, 4)}
    assert len(counts) == 2
    for frame in (1, 4):
        written = np.asarray(
            __import__("trimesh")
            .load(tmp_path / f"frame_{frame:04d}_solid_ball.ply", process=False)
            .vertices
        )
        np.testing.assert_allclose(
            np.asarray(ball.GetPointsAttr().Get(frame)), written, rtol=0, atol=1e-6
        )

    liquid = UsdGeom.Mesh(stage.GetPrimAtPath("/Run/Liquid"))
    assert _samples(liquid.GetPointsAttr()) == [1.0, 2.0, 3.0, 4.0]
    released = UsdGeom.Points(stage.GetPrimAtPath("/Run/ReleasedLiquid"))
    positions, attributes = read_points(tmp_path / "frame_0004_melt.ply")
    assert len(released.GetPointsAttr().Get(4)) == len(positions) > 0
    np.testing.assert_allclose(
        np.asarray(released.GetWidthsAttr().Get(4)), 2 * attributes["pscale"], rtol=1e-6
    )
    assert len(released.GetVelocitiesAttr().Get(4)) == len(positions)


def test_the_scene_s_camera_is_on_the_stage(tmp_path):
    scene = small_scene()
    eye, target = np.array([1.2, 0.6, 1.5]), np.array([0.25, 0.3, 0.25])
    scene.set_camera(eye=eye, target=target, vertical_fov=40, aspect=0.75)
    mb.Simulation(scene).run(frames=1, out=tmp_path, progress=False)
    assert check(tmp_path / STAGE) == []
    stage = Usd.Stage.Open(str(tmp_path / STAGE))
    camera = UsdGeom.Camera(stage.GetPrimAtPath("/Run/Camera")).GetCamera(1)
    assert camera.GetFieldOfView(pxr.Gf.Camera.FOVVertical) == pytest.approx(40)
    assert camera.aspectRatio == pytest.approx(1 / 0.75)
    transform = camera.transform
    assert np.allclose(transform.ExtractTranslation(), eye)
    seen = np.array(transform.TransformDir(pxr.Gf.Vec3d(0, 0, -1)))
    assert np.allclose(seen / np.linalg.norm(seen), (target - eye) / np.linalg.norm(target - eye))
    assert np.array(transform.TransformDir(pxr.Gf.Vec3d(0, 1, 0)))[1] > 0
    near, far = camera.clippingRange.min, camera.clippingRange.max
    assert near <= 0.01 and far >= 1e3


@pytest.mark.skipif(openvdb_python() is None, reason="OpenVDB's Python module is not installed")
def test_smoke_is_a_volume_of_the_frames_openvdb_grids(tmp_path):
    mb.Simulation(small_scene()).run(frames=2, out=tmp_path, progress=False, vdb=True)
    stage = Usd.Stage.Open(str(tmp_path / STAGE))
    assert check(tmp_path / STAGE) == []
    volume = UsdVol.Volume(stage.GetPrimAtPath("/Run/Volume"))
    fields = volume.GetFieldPaths()
    assert set(fields) == {"density", "temperature", "velocity"}
    for name, field_path in fields.items():
        field = UsdVol.OpenVDBAsset(stage.GetPrimAtPath(field_path))
        assert field.GetFieldNameAttr().Get() == name
        for frame in (1, 2):
            asset = field.GetFilePathAttr().Get(frame)
            assert asset.resolvedPath == str(tmp_path / f"frame_{frame:04d}.vdb")


def test_a_burning_sheet_carries_its_burning_state_per_vertex(tmp_path):
    scene = mb.Scene(lower=(0, 0, 0), upper=(1, 1, 1), resolution=(8, 8, 8))
    sheet = mb.shapes.sheet((0.5, 0.5, 0.5), (0.5, 0.5), 0.1, normal="z")
    paper = scene.add_shell(
        sheet,
        pinned=mb.shapes.box((0, 0.7, 0.4), (1, 0.8, 0.6)),
        burn=mb.Burn(ignition_temperature=500.0, heating=6.0, burn_time=0.1, fuel_yield=0.05),
        spacing=0.1,
        levels=1,
        name="paper",
    )
    scene.add_ignition(mb.shapes.box((0.4, 0.2, 0.4), (0.6, 0.35, 0.6)), shell=paper)
    mb.Simulation(scene).run(frames=3, out=tmp_path, progress=False, vdb=False)
    stage = Usd.Stage.Open(str(tmp_path / STAGE))
    primvars = UsdGeom.PrimvarsAPI(stage.GetPrimAtPath("/Run/Solids/paper"))
    burnt = primvars.GetPrimvar("burnt")
    lit = primvars.GetPrimvar("ignition_time")
    assert burnt and lit and burnt.GetInterpolation() == UsdGeom.Tokens.vertex
    assert max(lit.Get(3)) >= 0  # some vertices have ignited
    assert check(tmp_path / STAGE) == []


def test_the_usd_command_and_its_refusals(tmp_path, capsys, monkeypatch):
    run = tmp_path / "run"
    mb.Simulation(small_scene()).run(frames=1, out=run, progress=False, vdb=False, usd=False)
    assert not (run / STAGE).exists()
    assert main(["usd", str(run)]) == 0
    assert (run / STAGE).is_file()
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["usd", str(empty)]) == 2
    assert "scene.json" in capsys.readouterr().err
    monkeypatch.setitem(sys.modules, "pxr", None)
    monkeypatch.setitem(sys.modules, "pxr.Usd", None)
    with pytest.raises(SceneError, match="pip install usd-core"):
        write_stage(run)


def test_a_frame_without_a_file_is_empty_and_hidden_never_held_over(tmp_path):
    """Every part has a sample at every frame: where a frame lacks its file
    the part is empty and invisible, and a volume's file is blocked, so no
    importer shows another frame's geometry there."""
    mb.Simulation(_melting_ball()).run(frames=3, fps=12, out=tmp_path, progress=False, usd=False)
    (tmp_path / "frame_0002_droplets.ply").unlink()
    (tmp_path / "frame_0002_solid_ball.ply").unlink()
    for frame in (1, 3):  # the volume's files are referenced, not read
        (tmp_path / f"frame_{frame:04d}.vdb").write_bytes(b"")
    (tmp_path / "frame_0002.vdb").unlink(missing_ok=True)
    stage = Usd.Stage.Open(str(write_stage(tmp_path)))
    for path in ("/Run/Solids/ball", "/Run/Droplets"):
        part = UsdGeom.PointBased(stage.GetPrimAtPath(path))
        imageable = UsdGeom.Imageable(part.GetPrim())
        assert [imageable.ComputeVisibility(t) for t in (1, 2, 3)] == [
            UsdGeom.Tokens.inherited,
            UsdGeom.Tokens.invisible,
            UsdGeom.Tokens.inherited,
        ]
        assert len(part.GetPointsAttr().Get(2)) == 0
        for attribute in (part.GetPointsAttr(), part.GetExtentAttr()):
            assert _samples(attribute) == [1.0, 2.0, 3.0]
        for t in (1, 3):
            points = np.asarray(part.GetPointsAttr().Get(t))
            if not len(points):
                continue
            extent = np.asarray(part.GetExtentAttr().Get(t))
            assert np.all(extent[0] <= points.min(axis=0) + 1e-6)
            assert np.all(extent[1] >= points.max(axis=0) - 1e-6)
    ball = UsdGeom.Mesh(stage.GetPrimAtPath("/Run/Solids/ball"))
    for attribute in (ball.GetFaceVertexCountsAttr(), ball.GetFaceVertexIndicesAttr()):
        assert _samples(attribute) == [1.0, 2.0, 3.0]
    volume = UsdVol.Volume(stage.GetPrimAtPath("/Run/Volume"))
    assert set(volume.GetFieldPaths()) == {"surface", "velocity"}
    surface = UsdVol.OpenVDBAsset(stage.GetPrimAtPath(volume.GetFieldPaths()["surface"]))
    assert surface.GetFieldClassAttr().Get() == "levelSet"
    assert surface.GetFilePathAttr().Get(1).path == "./frame_0001.vdb"
    assert surface.GetFilePathAttr().Get(2) is None
    velocity = UsdVol.OpenVDBAsset(stage.GetPrimAtPath(volume.GetFieldPaths()["velocity"]))
    assert velocity.GetFieldDataTypeAttr().Get() == "float3"
    assert velocity.GetVectorDataRoleHintAttr().Get() == "Vector"
