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

    mesh = trimesh.load(path, force="mesh", process=False)
    vertices = np.asarray(mesh.vertices, dtype=np.float64).reshape(-1, 3)
    triangles = np.asarray(mesh.faces, dtype=np.int64).reshape(-1, 3)
    raw = getattr(mesh, "metadata", {}).get("_ply_raw", {}).get("vertex", {}).get("data")
    attributes: dict[str, np.ndarray] = {}
    if raw is not None and raw.dtype.names is not None:
        for name in raw.dtype.names:
            if name not in ("x", "y", "z") and len(raw[name]) == len(vertices):
                attributes[name] = np.asarray(raw[name], dtype=np.float32)
    return vertices, triangles, attributes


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

    def sample_mesh(mesh: object, file: Path, time: float | None) -> None:
        vertices, triangles, attributes = _mesh_data(file)
        at = Usd.TimeCode.Default() if time is None else Usd.TimeCode(time)
        points = Vt.Vec3fArray.FromNumpy(vertices.astype(np.float32))
        mesh.GetPointsAttr().Set(points, at)
        mesh.GetFaceVertexCountsAttr().Set(Vt.IntArray([3] * len(triangles)), at)
        mesh.GetFaceVertexIndicesAttr().Set(Vt.IntArray(triangles.ravel().tolist()), at)
        mesh.GetExtentAttr().Set(UsdGeom.PointBased.ComputeExtent(points), at)
        primvars = UsdGeom.PrimvarsAPI(mesh)
        for name, values in attributes.items():
            primvar = primvars.CreatePrimvar(
                Tf.MakeValidIdentifier(name),
                Sdf.ValueTypeNames.FloatArray,
                UsdGeom.Tokens.vertex,
            )
            primvar.Set(Vt.FloatArray.FromNumpy(values), at)

    if any(kind == "solid" for kind, _ in parts):
        UsdGeom.Scope.Define(stage, f"{ROOT}/Solids")
    obstacles = root / OBSTACLES
    if obstacles.is_file():
        sample_mesh(mesh_prim(f"{ROOT}/Obstacles", False), obstacles, None)
    for (kind, name), files in sorted(parts.items()):
        if kind == "solid":
            path = f"{ROOT}/Solids/{Tf.MakeValidIdentifier(name)}"
            mesh = mesh_prim(path, True)
            for frame in frames:
                if frame in files:
                    sample_mesh(mesh, files[frame], frame)
                mesh.GetVisibilityAttr().Set(
                    UsdGeom.Tokens.inherited if frame in files else UsdGeom.Tokens.invisible,
                    Usd.TimeCode(frame),
                )
        elif kind == "liquid":
            mesh = mesh_prim(f"{ROOT}/Liquid", False)
            for frame, file in sorted(files.items()):
                sample_mesh(mesh, file, frame)
        elif kind in ("droplets", "melt"):
            label = "Droplets" if kind == "droplets" else "ReleasedLiquid"
            points = UsdGeom.Points.Define(stage, f"{ROOT}/{label}")
            for frame, file in sorted(files.items()):
                positions, attributes = read_points(file)
                at = Usd.TimeCode(frame)
                xyz = Vt.Vec3fArray.FromNumpy(
                    np.asarray(positions, dtype=np.float32).reshape(-1, 3)
                )
                points.GetPointsAttr().Set(xyz, at)
                radii = np.asarray(attributes.get("pscale", np.zeros(len(xyz))), np.float32)
                points.GetWidthsAttr().Set(Vt.FloatArray.FromNumpy(2.0 * radii), at)
                velocity = [attributes.get(f"v{a}") for a in "xyz"]
                if all(v is not None for v in velocity):
                    stacked = np.stack(velocity, axis=1).astype(np.float32)
                    points.GetVelocitiesAttr().Set(Vt.Vec3fArray.FromNumpy(stacked), at)
                if len(xyz):
                    extent = UsdGeom.Points.ComputeExtent(xyz, points.GetWidthsAttr().Get(at))
                else:
                    extent = Vt.Vec3fArray([Gf.Vec3f(0.0), Gf.Vec3f(0.0)])
                points.GetExtentAttr().Set(extent, at)
        elif kind == "volume":
            label = "Fire" if recorded.get("scene", {}).get("fire") is not None else "Volume"
            volume = UsdVol.Volume.Define(stage, f"{ROOT}/{label}")
            for grid in _grid_names(recorded):
                field = UsdVol.OpenVDBAsset.Define(stage, f"{volume.GetPath()}/{grid}")
                field.CreateFieldNameAttr(grid)
                file_path = field.CreateFilePathAttr()
                for frame, file in sorted(files.items()):
                    file_path.Set(Sdf.AssetPath(f"./{file.name}"), Usd.TimeCode(frame))
                volume.CreateFieldRelationship(grid, field.GetPath())
    path = root / STAGE
    with atomic_path(path, suffix=".usdc") as temporary:
        stage.GetRootLayer().Export(str(temporary))
    return path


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
