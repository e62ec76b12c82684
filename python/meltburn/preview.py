"""Previews of a run: each frame's smoke, fire, liquid and solids rendered to PNG,
and an MP4.

Frames are ray marched by the compiled core (emission-absorption with single
scattering of a directional light and shadows through smoke and obstacles; see
``meltburn-render``). The camera is the scene's (``Scene.set_camera``), or else
looks at the domain from the front, a little to the right and above, framing
the whole box.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import _core
from .errors import SceneError
from .output import atomic_path, read_points, read_pvd, read_vti
from .run_folder import FRAME_FILE, INDEX, OBSTACLES, recorded_run

VIEW_DIRECTION = np.array([0.45, 0.3, 1.0])
# The share of the light it stops that smoke scatters: pale smoke, and the soot
# of a fire, whose fresh particles scatter a fifth to a third of it at 550 nm
# (Bond and Bergstrom 2006, "Light absorption by carbonaceous particles").
SMOKE_ALBEDO = 0.85
SOOT_ALBEDO = 0.25
# A fire is shown as at dusk: the key light at this share of its strength, so
# that the flame lights what is near it and its smoke darkens as it rises
# away from it.
FIRE_KEY_LIGHT = 0.25
FIELD_OF_VIEW = 35.0


def frame_numbers(root: Path) -> list[int]:
    """The frames of the run in ``root`` (those with a volume or a solid), in order."""
    if not root.is_dir():
        raise SceneError(f"{root} is not a folder of meltburn frames")
    frames = set()
    for path in root.iterdir():
        match = FRAME_FILE.match(path.name)
        if match and (
            path.suffix == ".vti" or (path.suffix == ".ply" and path.stem.count("_solid_") == 1)
        ):
            frames.add(int(match.group(1)))
    if not frames:
        raise SceneError(
            f"{root} holds no frame_NNNN.vti or frame_NNNN_solid_*.ply files to preview; "
            "run a scene first"
        )
    return sorted(frames)


# Diffuse colours of solids in previews, linear RGB, taken in turn.
SOLID_COLORS = (
    (0.60, 0.12, 0.10),
    (0.12, 0.30, 0.60),
    (0.55, 0.45, 0.10),
    (0.15, 0.45, 0.20),
    (0.45, 0.20, 0.50),
)
OBSTACLE_COLOR = (0.35, 0.35, 0.35)
# A burning sheet's triangles: alight (a vertex has ignited) and charred (all
# of its vertices burnt through).
ALIGHT_COLOR = (0.85, 0.25, 0.03)
CHARRED_COLOR = (0.04, 0.03, 0.025)


def _burning_parts(
    mesh: object, color: list[float]
) -> list[tuple[np.ndarray, np.ndarray, list[float]]]:
    """A sheet's surface split by how far it has burnt, each part in its
    colour (the vertex attributes ``ignition_time`` and ``burnt`` of a
    burning sheet's PLY); a solid that does not burn as it is."""
    vertices = np.ascontiguousarray(mesh.vertices, dtype=np.float64)
    triangles = np.ascontiguousarray(mesh.faces, dtype=np.int64)
    raw = getattr(mesh, "metadata", {}).get("_ply_raw", {}).get("vertex", {}).get("data")
    names = () if raw is None or raw.dtype.names is None else raw.dtype.names
    if "ignition_time" not in names or "burnt" not in names or not len(triangles):
        return [(vertices, triangles, color)]
    lit = np.asarray(raw["ignition_time"]) >= 0
    burnt = np.asarray(raw["burnt"]) > 0.5
    charred = burnt[triangles].all(axis=1)
    alight = lit[triangles].any(axis=1) & ~charred
    parts = []
    for chosen, part_color in (
        (~alight & ~charred, color),
        (alight, list(ALIGHT_COLOR)),
        (charred, list(CHARRED_COLOR)),
    ):
        if chosen.any():
            parts.append((vertices, np.ascontiguousarray(triangles[chosen]), part_color))
    return parts


def _surfaces(root: Path, frame: int) -> list[tuple[np.ndarray, np.ndarray, list[float]]]:
    """The solids' (and, without a volume, the obstacles') surfaces of a frame."""
    import trimesh

    name = f"frame_{frame:04d}"
    paths = sorted(root.glob(f"{name}_solid_*.ply"))
    colors = [list(SOLID_COLORS[k % len(SOLID_COLORS)]) for k in range(len(paths))]
    obstacles = root / OBSTACLES
    if not obstacles.is_file():  # runs of earlier versions wrote it per frame
        obstacles = root / f"{name}_obstacles.ply"
    if obstacles.is_file() and not (root / f"{name}.vti").is_file():
        paths.append(obstacles)
        colors.append(list(OBSTACLE_COLOR))
    out = []
    for path, color in zip(paths, colors, strict=True):
        mesh = trimesh.load(path, force="mesh", process=False)
        out.extend(part for part in _burning_parts(mesh, color) if len(part[1]))
    return out


def _recorded_domain(root: Path, recorded: dict) -> tuple[np.ndarray, np.ndarray]:
    try:
        scene = recorded["scene"]
        return np.array(scene["lower"], dtype=float), np.array(scene["upper"], dtype=float)
    except (ValueError, KeyError, TypeError) as error:
        raise SceneError(
            f"{root}: frames without volumes need the run's scene.json for the domain ({error})"
        ) from None


def camera_for(lower: np.ndarray, upper: np.ndarray, width: int) -> tuple[dict, int]:
    """Camera parameters framing the box, and the image height for ``width``:
    the image takes the aspect of the box as seen, and the camera backs off until
    every corner fits with a margin."""
    center = (lower + upper) / 2
    direction = VIEW_DIRECTION / np.linalg.norm(VIEW_DIRECTION)
    forward = -direction
    right = np.cross(forward, [0.0, 1.0, 0.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    corners = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)])
    corners = lower + corners * (upper - lower) - center
    across, high, deep = corners @ right, corners @ up, corners @ forward
    aspect = (np.abs(high).max() + 1e-12) / (np.abs(across).max() + 1e-12)
    height = int(np.clip(round(width * aspect / 16) * 16, 16 * 12, 16 * 64))
    half_v = np.radians(FIELD_OF_VIEW) / 2
    half_h = np.arctan(np.tan(half_v) * width / height)
    distance = 1.1 * max(
        (np.abs(across) / np.tan(half_h) - deep).max(), (np.abs(high) / np.tan(half_v) - deep).max()
    )
    camera = {
        "eye": list(center + distance * direction),
        "target": list(center),
        "vertical_fov": FIELD_OF_VIEW,
    }
    return camera, height


def render_frame(root: Path, frame: int, width: int = 640, exposure: float = 0.0) -> np.ndarray:
    """The preview image (height, width, 3) uint8 of frame ``frame`` of the run in
    ``root``: smoke (and a fire's glow, with its blue core: gas glows in the
    colour of a blackbody at its temperature and as brightly, against the
    fire's ``max_temperature``, as Planck's law says, so that products glow
    where they are hot and go dark as they cool, and lighting their smoke, the
    floor and the solids, under a key light dimmed to ``FIRE_KEY_LIGHT``), or
    a liquid's surface with its droplets (from ``frame_NNNN_droplets.ply``),
    and the solids' surfaces (``frame_NNNN_solid_*.ply``). ``exposure``
    brightens (in stops: 1 doubles the light) or darkens the image."""
    volume = root / f"frame_{frame:04d}.vti"
    surfaces = _surfaces(root, frame)
    recorded = recorded_run(root)
    if volume.is_file():
        arrays, origin, dx = read_vti(volume)
    else:
        # Solids in still air: an empty volume over the domain, for the floor
        # and the framing.
        lower, upper = _recorded_domain(root, recorded)
        dx = float((upper - lower).max()) / 64
        shape = tuple(max(1, int(np.ceil(n))) for n in (upper - lower) / dx)
        arrays, origin = {"density": np.zeros(shape, dtype=np.float32)}, tuple(lower)
    liquid = arrays.get("liquid_phi")
    if liquid is not None:
        liquid = np.ascontiguousarray(liquid, dtype=np.float32)
        density = np.zeros_like(liquid)
    else:
        density = np.ascontiguousarray(arrays["density"], dtype=np.float32)
    if density.ndim != 3:
        raise SceneError(f"{volume}: previews are of 3D volumes, this one is {density.ndim}D")
    lower = np.array(origin, dtype=float)
    upper = lower + dx * np.array(density.shape)
    camera, height = camera_for(lower, upper, width)
    chosen = _recorded_camera(recorded)
    if chosen is not None:
        if chosen.get("aspect") is not None:
            height = int(np.clip(round(width * float(chosen["aspect"]) / 16) * 16, 16, 16 * 512))
        camera = {k: chosen[k] for k in ("eye", "target", "vertical_fov")}
    distance = arrays.get("obstacle_distance")
    if distance is not None:
        distance = np.ascontiguousarray(distance, dtype=np.float32)
    droplets = None
    cloud = volume.with_name(f"{volume.stem}_droplets.ply")
    if liquid is not None and cloud.is_file():
        points, attributes = read_points(cloud)
        if len(points):
            radii = np.ascontiguousarray(
                attributes.get("pscale", np.zeros(len(points))), dtype=np.float32
            )
            droplets = (np.ascontiguousarray(points, dtype=np.float64), radii)
    flame = None
    if "flame" in arrays:
        flame = (
            np.ascontiguousarray(arrays["temperature"], dtype=np.float32),
            np.ascontiguousarray(arrays["fuel_phi"], dtype=np.float32)
            if "fuel_phi" in arrays
            else None,
        )
    return _core.render_volume(
        density,
        list(lower),
        dx,
        camera["eye"],
        camera["target"],
        width,
        height,
        obstacle_distance=distance,
        liquid_distance=liquid,
        droplets=droplets,
        flame=flame,
        surfaces=surfaces,
        vertical_fov=camera["vertical_fov"],
        flame_temperature=_recorded_flame_temperature(recorded),
        smoke_albedo=SMOKE_ALBEDO if flame is None else SOOT_ALBEDO,
        key_light=1.0 if flame is None else FIRE_KEY_LIGHT,
        exposure=exposure,
    )


def write_png(path: Path, image: np.ndarray) -> None:
    """Writes an RGB image as PNG, atomically."""
    from PIL import Image

    with atomic_path(path, suffix=".png") as temporary:
        Image.fromarray(image).save(temporary, format="PNG")


def write_mp4(path: Path, images: list[np.ndarray], fps: float) -> None:
    """Writes images as an H.264 MP4 (imageio's bundled ffmpeg), atomically."""
    import imageio.v2 as imageio

    with atomic_path(path, suffix=".mp4") as temporary:
        writer = imageio.get_writer(
            temporary,
            format="FFMPEG",
            mode="I",
            fps=fps,
            codec="libx264",
            quality=8,
            macro_block_size=16,
            ffmpeg_log_level="error",
        )
        try:
            for image in images:
                writer.append_data(image)
        finally:
            writer.close()


def preview(
    root: str | Path, width: int = 640, fps: float | None = None, exposure: float = 0.0
) -> dict[str, Path]:
    """Renders every frame of the run in ``root`` to ``root/preview/frame_NNNN.png``,
    the last one also to ``root/preview.png``, and all to ``root/preview.mp4``.

    ``fps`` defaults to the run's frame rate (24 if it is not recorded).
    ``width`` is 16 to 8192 pixels, ``fps`` more than 0 and at most 1000.
    ``exposure`` (stops, from -10 to 10) brightens or darkens every frame alike.
    """
    if isinstance(width, bool) or not isinstance(width, int) or not 16 <= width <= 8192:
        raise ValueError(f"width must be a whole number of pixels from 16 to 8192, got {width!r}")
    if (
        isinstance(exposure, bool)
        or not isinstance(exposure, int | float)
        or not -10 <= exposure <= 10
    ):
        raise ValueError(f"exposure must be a number of stops from -10 to 10, got {exposure!r}")
    if fps is not None and not (isinstance(fps, int | float) and 0 < fps <= 1000):
        raise ValueError(f"fps must be a frame rate above 0 and at most 1000, got {fps!r}")
    root = Path(root)
    frames = frame_numbers(root)
    if fps is None:
        fps = _recorded_fps(root)
    folder = root / "preview"
    images = []
    for frame in frames:
        image = render_frame(root, frame, width, float(exposure))
        write_png(folder / f"frame_{frame:04d}.png", image)
        images.append(image)
    write_png(root / "preview.png", images[-1])
    write_mp4(root / "preview.mp4", images, fps)
    return {"png": root / "preview.png", "mp4": root / "preview.mp4", "frames": folder}


def _recorded_camera(recorded: dict) -> dict | None:
    """The camera the scene set (``Scene.set_camera``), as the run recorded
    it, or None."""
    camera = recorded.get("camera")
    return camera if isinstance(camera, dict) else None


def _recorded_flame_temperature(recorded: dict) -> float:
    """The temperature that glows brightest: the fire's ``max_temperature``
    as the run recorded it (2000 K where it did not)."""
    try:
        return float(recorded["scene"]["fire"]["max_temperature"])
    except (ValueError, KeyError, TypeError):
        return 2000.0


def _recorded_fps(root: Path) -> float:
    try:
        return float(recorded_run(root)["fps"])
    except (ValueError, KeyError, TypeError):
        pvd = next((p for p in (root / INDEX, root / "smoke.pvd") if p.is_file()), None)
        if pvd is not None:
            times = [t for t, _ in read_pvd(pvd)]
            if len(times) > 1 and times[1] > times[0]:
                return 1.0 / (times[1] - times[0])
        return 24.0
