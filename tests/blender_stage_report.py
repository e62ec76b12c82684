"""What Blender makes of a run's USD stage, as JSON on the last line of stdout.

Run by ``tests/test_usd_blender.py`` in a Python that has Blender's ``bpy``
module with USD (``pip install "bpy>=4.2,<4.3"``: Blender 4.2 LTS; Debian's
Blender is built without USD):

    python tests/blender_stage_report.py RUN/run.usdc 1,2,3

It imports the stage with Blender's own USD importer (volumes included), then
at each frame given reports what the evaluated scene holds: each mesh's vertex
and face counts and its per-vertex float attributes' ranges, each point
cloud's count, each volume's file and grids, and the camera.
"""

from __future__ import annotations

import json
import sys

import bpy


def _mesh(evaluated: object) -> dict[str, object]:
    mesh = evaluated.data  # type: ignore[attr-defined]
    ranges = {}
    for attribute in mesh.attributes:
        if attribute.domain != "POINT" or attribute.data_type != "FLOAT":
            continue
        if attribute.name.startswith("."):
            continue
        values = [d.value for d in attribute.data]
        ranges[attribute.name] = [min(values), max(values)] if values else []
    return {
        "kind": "mesh",
        "vertices": len(mesh.vertices),
        "faces": len(mesh.polygons),
        "triangles": all(len(p.vertices) == 3 for p in mesh.polygons),
        "attributes": ranges,
    }


def _volume(evaluated: object) -> dict[str, object]:
    grids = evaluated.data.grids  # type: ignore[attr-defined]
    grids.load()
    return {
        "kind": "volume",
        "file": grids.frame_filepath,
        "loaded": grids.is_loaded,
        "error": grids.error_message,
        "grids": sorted(g.name for g in grids),
    }


def main(stage: str, frames: list[int]) -> dict[str, object]:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    result = bpy.ops.wm.usd_import(filepath=stage, import_volumes=True, read_mesh_attributes=True)
    scene = bpy.context.scene
    report: dict[str, object] = {
        "import": sorted(result),
        "blender": bpy.app.version_string,
        "fps": scene.render.fps / scene.render.fps_base,
        "frame_range": [scene.frame_start, scene.frame_end],
        "frames": {},
    }
    for frame in frames:
        scene.frame_set(frame)
        graph = bpy.context.evaluated_depsgraph_get()
        seen: dict[str, object] = {}
        for obj in bpy.data.objects:
            evaluated = obj.evaluated_get(graph)
            if obj.type == "MESH":
                seen[obj.name] = _mesh(evaluated)
            elif obj.type == "POINTCLOUD":
                seen[obj.name] = {"kind": "points", "count": len(evaluated.data.points)}
            elif obj.type == "VOLUME":
                seen[obj.name] = _volume(evaluated)
            elif obj.type == "CAMERA":
                seen[obj.name] = {"kind": "camera", "at": list(obj.matrix_world.translation)}
        report["frames"][str(frame)] = seen  # type: ignore[index]
    return report


if __name__ == "__main__":
    found = main(sys.argv[1], [int(f) for f in sys.argv[2].split(",")])
    print(json.dumps(found))
