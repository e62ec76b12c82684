"""Previews of a run: each frame's smoke, fire or liquid rendered to PNG, and an MP4.

Frames are ray marched by the compiled core (emission-absorption with single
scattering of a directional light and shadows through smoke and obstacles; see
``meltburn-render``). The camera looks at the domain from the front, a little
to the right and above, framing the whole box.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import _core
from .errors import SceneError
from .output import atomic_path, read_points, read_pvd, read_vti
from .run_folder import FRAME_FILE

VIEW_DIRECTION = np.array([0.45, 0.3, 1.0])
FIELD_OF_VIEW = 35.0


def frame_volumes(root: Path) -> list[Path]:
    """The per-frame volume files of the run in ``root``, in frame order."""
    if not root.is_dir():
        raise SceneError(f"{root} is not a folder of meltburn frames")
    volumes = sorted(p for p in root.iterdir() if FRAME_FILE.match(p.name) and p.suffix == ".vti")
    if not volumes:
        raise SceneError(f"{root} holds no frame_NNNN.vti files to preview; run a scene first")
    return volumes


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


def render_frame(volume: Path, width: int = 640) -> np.ndarray:
    """The preview image (height, width, 3) uint8 of one ``.vti`` frame: smoke
    (and a fire's glow, in the colour of a blackbody at the gas's temperature,
    with its blue core), or a liquid's surface with its droplets (from
    ``frame_NNNN_droplets.ply``)."""
    arrays, origin, dx = read_vti(volume)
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
            np.ascontiguousarray(arrays["flame"], dtype=np.float32),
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
        vertical_fov=camera["vertical_fov"],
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


def preview(root: str | Path, width: int = 640, fps: float | None = None) -> dict[str, Path]:
    """Renders every frame of the run in ``root`` to ``root/preview/frame_NNNN.png``,
    the last one also to ``root/preview.png``, and all to ``root/preview.mp4``.

    ``fps`` defaults to the run's frame rate (24 if it is not recorded).
    """
    root = Path(root)
    volumes = frame_volumes(root)
    if fps is None:
        fps = _recorded_fps(root)
    folder = root / "preview"
    images = []
    for volume in volumes:
        image = render_frame(volume, width)
        write_png(folder / f"{volume.stem}.png", image)
        images.append(image)
    write_png(root / "preview.png", images[-1])
    write_mp4(root / "preview.mp4", images, fps)
    return {"png": root / "preview.png", "mp4": root / "preview.mp4", "frames": folder}


def _recorded_fps(root: Path) -> float:
    import json

    try:
        return float(json.loads((root / "scene.json").read_text(encoding="utf-8"))["fps"])
    except (OSError, ValueError, KeyError, TypeError):
        pvd = root / "smoke.pvd"
        if pvd.is_file():
            times = [t for t, _ in read_pvd(pvd)]
            if len(times) > 1 and times[1] > times[0]:
                return 1.0 / (times[1] - times[0])
        return 24.0
