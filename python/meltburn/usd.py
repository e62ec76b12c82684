"""One USD stage for a whole run (``DIR/run.usdc``), for Blender, Houdini and
usdview: every solid and the liquid's surface as meshes sampled at every
frame (their topology may change from frame to frame, as melting and
burning remesh them), droplets and released liquid as points with widths
and velocities, and the smoke or fire as a ``UsdVol`` volume whose fields
are the frames' OpenVDB grids. Metres, y up, a time code per frame at the
run's frame rate (frame ``n`` at time code ``n``, ``n / fps`` seconds).

The stage is written from the run folder's files with Pixar's ``usd-core``
(``pxr``), and ``check`` runs USD's own validators on it (those of
``usdchecker``).
"""

from __future__ import annotations

import json
import logging
import re
from collections import defaultdict
from pathlib import Path

import numpy as np

from .errors import SceneError
from .output import atomic_path, read_points
from .run_folder import FRAME_FILE, OBSTACLES

log = logging.getLogger("meltburn")

STAGE = "run.usdc"
ROOT = "/Run"
# frame_NNNN_solid_NAME.ply, frame_NNNN_liquid.ply, frame_NNNN_droplets.ply, ...
PART = re.compile(r"^frame_(\d{4,})(?:_(solid)_(.+)|_(liquid|droplets|melt))?\.(ply|vdb)$")


def available() -> bool:
    """Whether Pixar's USD Python module (``usd-core``) imports here."""
    try:
        import pxr.Usd  # noqa: F401
    except ImportError:
        return False
    return True


def _require_usd() -> None:
    if not available():
        raise SceneError(
            "writing a USD stage needs Pixar's USD Python module: pip install usd-core"
        )


def _recorded(root: Path) -> dict:
    try:
        return json.loads((root / "scene.json").read_text(encoding="utf-8"))
    except (OSError, ValueError) as error:
        raise SceneError(f"{root} holds no readable scene.json of a run ({error})") from None


def _parts(root: Path) -> dict[tuple[str, str], dict[int, Path]]:
    """The run's per-frame files by (kind, name): ``("solid", NAME)``,
    ``("liquid", "")``, ``("droplets", "")``, ``("melt", "")`` and
    ``("volume", "")``, each frame to its file."""
    parts: dict[tuple[str, str], dict[int, Path]] = defaultdict(dict)
    for path in sorted(root.iterdir()):
        if not FRAME_FILE.match(path.name):
            continue
        match = PART.match(path.name)
        if match is None:
            continue
        frame, solid, name, other, suffix = match.groups()
        if suffix == "vdb" and solid is None and other is None:
            parts[("volume", "")][int(frame)] = path
        elif suffix == "ply" and solid:
            parts[("solid", name)][int(frame)] = path
        elif suffix == "ply" and other:
            parts[(other, "")][int(frame)] = path
    return parts


def _mesh_data(path: Path) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """Vertices, triangles and the per-vertex attributes of a PLY mesh."""
    import trimesh
    from pxr import Tf

    mesh = trimesh.load(path, force="mesh", process=False)
    vertices = np.asarray(mesh.vertices, dtype=np.float64).reshape(-1, 3)
    triangles = np.asarray(mesh.faces, dtype=np.int64).reshape(-1, 3)
    raw = getattr(mesh, "metadata", {}).get("_ply_raw", {}).get("vertex", {}).get("data")
    attributes: dict[str, np.ndarray] = {}
    if raw is not None and raw.dtype.names is not None:
        for name in raw.dtype.names:
            if name not in ("x", "y", "z") and len(raw[name]) == len(vertices):
                attributes[Tf.MakeValidIdentifier(name)] = np.asarray(raw[name], np.float32)
    return vertices, triangles, attributes


# Each grid's USD field data type and class ("" for none).
GRID_KINDS = {
    "density": ("float", "fogVolume"),
    "temperature": ("float", ""),
    "flame": ("float", "fogVolume"),
    "fuel": ("float", "levelSet"),
    "surface": ("float", "levelSet"),
    # Cell-centred, not staggered.
    "velocity": ("float3", ""),
}


def _grid_names(recorded: dict) -> list[str]:
    """The grids each frame's ``.vdb`` holds (as ``Simulation.run`` writes them)."""
    scene = recorded.get("scene", {})
    if scene.get("liquid") is not None:
        names = ["surface"]
    else:
        names = ["density", "temperature"]
        if scene.get("fire") is not None:
            names += ["flame", "fuel"]
    return [*names, "velocity"]


def write_stage(root: str | Path) -> Path:
    """Writes ``root/run.usdc`` from the run in ``root``; returns its path."""
    _require_usd()
    from pxr import Gf, Sdf, Tf, Usd, UsdGeom, UsdVol, Vt

    root = Path(root)
    if not root.is_dir():
        raise SceneError(f"{root} is not a folder of meltburn frames")
    recorded = _recorded(root)
    fps = float(recorded.get("fps", 24.0))
    parts = _parts(root)
    volumes = sorted(int(p.name[6:-4]) for p in root.glob("frame_*.vti") if p.name[6:-4].isdigit())
    frames = sorted({f for files in parts.values() for f in files} | set(volumes))
    if volumes and ("volume", "") not in parts:
        log.warning(
            "%s: its volumes are .vti files only; a USD stage holds volumes as OpenVDB "
            "files, which runs write where OpenVDB is installed (apt install python3-openvdb)",
            root,
        )
    if not frames:
        raise SceneError(f"{root} holds no frames to put on a stage; run a scene first")
    stage = Usd.Stage.CreateInMemory()
    UsdGeom.SetStageMetersPerUnit(stage, UsdGeom.LinearUnits.meters)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    stage.SetTimeCodesPerSecond(fps)
    stage.SetFramesPerSecond(fps)
    stage.SetStartTimeCode(frames[0])
    stage.SetEndTimeCode(frames[-1])
    run = UsdGeom.Xform.Define(stage, ROOT)
    stage.SetDefaultPrim(run.GetPrim())
    stage.GetRootLayer().documentation = f"meltburn {recorded.get('meltburn_version', '')} run"

    def mesh_prim(path: str, double_sided: bool) -> object:
        mesh = UsdGeom.Mesh.Define(stage, path)
        # Triangles as they are, not a subdivision surface's cage.
        mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
        mesh.CreateDoubleSidedAttr(double_sided)
        return mesh

    empty_extent = Vt.Vec3fArray([Gf.Vec3f(0.0), Gf.Vec3f(0.0)])
    # The per-vertex primvars written so far, per mesh.
    written_primvars: dict[str, set[str]] = {}

    def visible(prim: object, shown: bool, frame: int) -> None:
        token = UsdGeom.Tokens.inherited if shown else UsdGeom.Tokens.invisible
        prim.GetVisibilityAttr().Set(token, Usd.TimeCode(frame))  # type: ignore[attr-defined]

    def sample_mesh(mesh: object, file: Path | None, time: float | None) -> None:
        """One sample of every attribute of ``mesh``, from ``file`` (None: an
        empty mesh), so that no sample is held over from another frame."""
        if file is None:
            vertices, triangles = np.zeros((0, 3)), np.zeros((0, 3), np.int64)
            attributes: dict[str, np.ndarray] = {}
        else:
            vertices, triangles, attributes = _mesh_data(file)
        at = Usd.TimeCode.Default() if time is None else Usd.TimeCode(time)
        points = Vt.Vec3fArray.FromNumpy(vertices.astype(np.float32))
        mesh.GetPointsAttr().Set(points, at)
        counts = np.full(len(triangles), 3, dtype=np.int32)
        mesh.GetFaceVertexCountsAttr().Set(Vt.IntArray.FromNumpy(counts), at)
        indices = triangles.astype(np.int32).ravel()
        mesh.GetFaceVertexIndicesAttr().Set(Vt.IntArray.FromNumpy(indices), at)
        extent = UsdGeom.PointBased.ComputeExtent(points) if len(points) else empty_extent
        mesh.GetExtentAttr().Set(extent, at)
        primvars = UsdGeom.PrimvarsAPI(mesh)
        made = written_primvars.setdefault(str(mesh.GetPath()), set())
        for name in made - set(attributes):
            # One the frame's file lacks is empty, not the last frame's.
            primvars.GetPrimvar(name).Set(Vt.FloatArray(), at)
        made.update(attributes)
        for name, values in attributes.items():
            primvar = primvars.CreatePrimvar(
                name, Sdf.ValueTypeNames.FloatArray, UsdGeom.Tokens.vertex
            )
            primvar.Set(Vt.FloatArray.FromNumpy(values), at)

    def sample_points(points: object, file: Path | None, frame: int) -> None:
        at = Usd.TimeCode(frame)
        positions, attributes = (np.zeros((0, 3)), {}) if file is None else read_points(file)
        xyz = Vt.Vec3fArray.FromNumpy(np.asarray(positions, dtype=np.float32).reshape(-1, 3))
        points.GetPointsAttr().Set(xyz, at)
        radii = attributes.get("pscale")
        widths = Vt.FloatArray.FromNumpy(
            2.0 * np.asarray(radii if radii is not None else np.zeros(len(xyz)), np.float32)
        )
        points.GetWidthsAttr().Set(widths, at)
        velocity = [attributes.get(f"v{a}") for a in "xyz"]
        if all(v is not None for v in velocity):
            stacked = np.stack(velocity, axis=1).astype(np.float32)
        else:
            stacked = np.zeros((len(xyz), 3), np.float32)
        points.GetVelocitiesAttr().Set(Vt.Vec3fArray.FromNumpy(stacked), at)
        extent = UsdGeom.Points.ComputeExtent(xyz, widths) if len(xyz) else empty_extent
        points.GetExtentAttr().Set(extent, at)

    names: dict[str, str] = {}
    for kind, name in parts:
        if kind == "solid":
            valid = Tf.MakeValidIdentifier(name)
            if valid in names:
                raise SceneError(
                    f"{root}: solids {names[valid]!r} and {name!r} would share the USD prim "
                    f"{valid}; give them names that differ in letters or digits"
                )
            names[valid] = name
    if names:
        UsdGeom.Scope.Define(stage, f"{ROOT}/Solids")
    obstacles = root / OBSTACLES
    if obstacles.is_file():
        sample_mesh(mesh_prim(f"{ROOT}/Obstacles", False), obstacles, None)
    for (kind, name), files in sorted(parts.items()):
        if kind in ("solid", "liquid"):
            where = f"{ROOT}/Solids/{Tf.MakeValidIdentifier(name)}" if name else f"{ROOT}/Liquid"
            mesh = mesh_prim(where, kind == "solid")
            for frame in frames:
                sample_mesh(mesh, files.get(frame), frame)
                visible(mesh, frame in files, frame)
        elif kind in ("droplets", "melt"):
            label = "Droplets" if kind == "droplets" else "ReleasedLiquid"
            points = UsdGeom.Points.Define(stage, f"{ROOT}/{label}")
            for frame in frames:
                sample_points(points, files.get(frame), frame)
                visible(points, frame in files, frame)
        elif kind == "volume":
            label = "Fire" if recorded.get("scene", {}).get("fire") is not None else "Volume"
            volume = UsdVol.Volume.Define(stage, f"{ROOT}/{label}")
            for grid in _grid_names(recorded):
                field = UsdVol.OpenVDBAsset.Define(stage, f"{volume.GetPath()}/{grid}")
                field.CreateFieldNameAttr(grid)
                data_type, grid_class = GRID_KINDS.get(grid, ("float", "fogVolume"))
                field.CreateFieldDataTypeAttr(data_type)
                if grid_class:
                    field.CreateFieldClassAttr(grid_class)
                if data_type == "float3":
                    field.CreateVectorDataRoleHintAttr("Vector")
                file_path = field.CreateFilePathAttr()
                for frame in frames:
                    at = Usd.TimeCode(frame)
                    if frame in files:
                        file_path.Set(Sdf.AssetPath(f"./{files[frame].name}"), at)
                    else:
                        file_path.Set(Sdf.ValueBlock(), at)
                volume.CreateFieldRelationship(grid, field.GetPath())
            for frame in frames:
                visible(volume, frame in files, frame)
    if isinstance(recorded.get("camera"), dict):
        _define_camera(stage, recorded["camera"], recorded.get("scene", {}))
    path = root / STAGE
    with atomic_path(path, suffix=".usdc") as temporary:
        if not stage.GetRootLayer().Export(str(temporary)):
            raise SceneError(f"USD could not write {path}")
    return path


def _define_camera(stage: object, camera: dict, scene: dict) -> None:
    """The scene's camera (``Scene.set_camera``) as ``/Run/Camera``: at its eye,
    looking down its local -z at the target with y up, its vertical field of
    view from a 24-unit vertical aperture and the focal length that gives it,
    its horizontal aperture from the image's aspect (the scene's, or the
    default framing's at 640 pixels across), seeing from 1 cm to 10 km."""
    from pxr import Gf, UsdGeom

    eye = np.array(camera["eye"], dtype=float)
    forward = np.array(camera["target"], dtype=float) - eye
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 1.0, 0.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    aspect = camera.get("aspect")
    if aspect is None:
        from .preview import camera_for

        lower = np.array(scene.get("lower", [0, 0, 0]), dtype=float)
        upper = np.array(scene.get("upper", [1, 1, 1]), dtype=float)
        width = 640
        aspect = camera_for(lower, upper, width)[1] / width
    prim = UsdGeom.Camera.Define(stage, f"{ROOT}/Camera")
    rows = [*right, 0.0, *up, 0.0, *(-forward), 0.0, *eye, 1.0]
    prim.AddTransformOp().Set(Gf.Matrix4d(*[float(v) for v in rows]))
    vertical = 24.0
    half = np.radians(float(camera["vertical_fov"])) / 2
    prim.CreateVerticalApertureAttr(vertical)
    prim.CreateHorizontalApertureAttr(vertical / float(aspect))
    prim.CreateFocalLengthAttr(float(vertical / (2 * np.tan(half))))
    prim.CreateProjectionAttr(UsdGeom.Tokens.perspective)
    prim.CreateClippingRangeAttr(Gf.Vec2f(0.01, 1e4))


def check(path: str | Path) -> list[str]:
    """USD's validators (``usdchecker``'s) on the stage at ``path``: the
    errors they report, empty when it passes."""
    _require_usd()
    from pxr import Usd, UsdValidation

    stage = Usd.Stage.Open(str(path))
    if stage is None:
        return [f"{path} does not open as a USD stage"]
    validators = UsdValidation.ValidationRegistry().GetOrLoadAllValidators()
    errors = UsdValidation.ValidationContext(validators).Validate(stage)
    return [
        f"{e.GetName()}: {e.GetMessage()}"
        for e in errors
        if e.GetType() == UsdValidation.ValidationErrorType.Error
    ]
