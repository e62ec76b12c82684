"""Building red-green BCC meshes of about 100K and 1M tetrahedra, and one erosion
step with remeshing on them (Losasso et al. 2006, sections IV and V).

The solid is a ball meshed on a BCC lattice of 0.1 m cubes, refined three times
within one element spacing inside its boundary; "tetrahedra" counts the
elements holding material (the simulated mesh), "all" also those of the
refined lattice outside. "Build" is the lattice, the refinement, the closure and
the matched octree; "erode" is one step at 1 cm/s for 0.1 s: motion in the
normal direction and reinitialisation on the octree, copy back, red-green
remeshing, a new octree, and the release of the seeded particles passed. Each
size runs in its own process, so the peak resident memory is that size's.
Times are medians of three.

    .venv/bin/python benches/material.py [RADIUS ...]     (default 0.182 0.53)
"""

from __future__ import annotations

import json
import platform
import resource
import statistics
import subprocess
import sys
import time

import meltburn as mb


def measure(radius: float) -> dict[str, float]:
    ball = mb.shapes.sphere((0.0, 0.0, 0.0), radius)

    def build() -> tuple[mb.mesh.MaterialMesh, float]:
        start = time.perf_counter()
        mesh = mb.mesh.red_green(ball, spacing=0.1, levels=3, band=1.0)
        return mesh, time.perf_counter() - start

    # One mesh in memory at a time.
    builds = [build()[1], build()[1]]
    mesh, last = build()
    builds.append(last)
    mesh.seed_particles(fluid_dx=0.1 / 8, per_cell=1.0)
    particles = len(mesh.particles()["radii"])
    erosions = []
    for _ in range(3):
        start = time.perf_counter()
        mesh.erode(0.01, 0.1)
        erosions.append(time.perf_counter() - start)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return {
        "radius": radius,
        "tetrahedra": len(mesh.elements()),
        "all": len(mesh.elements(include_outside=True)),
        "vertices": len(mesh.vertices()),
        "tree_nodes": len(mesh.tree()["nodes"]),
        "particles": particles,
        "build_s": statistics.median(builds),
        "erode_s": statistics.median(erosions),
        "peak_rss_mib": peak,
    }


def main() -> None:
    if len(sys.argv) > 1 and sys.argv[1] == "--one":
        print(json.dumps(measure(float(sys.argv[2]))))
        return
    radii = [float(r) for r in sys.argv[1:]] or [0.182, 0.53]
    print(f"# {platform.processor() or platform.machine()}, meltburn {mb.__version__}")
    print(
        "| ball radius (m) | tetrahedra | all elements | vertices | octree nodes | particles "
        "| build (s) | erode + remesh (s) | peak RSS (MiB) |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for radius in radii:
        run = subprocess.run(
            [sys.executable, __file__, "--one", str(radius)],
            capture_output=True,
            text=True,
            check=True,
        )
        r = json.loads(run.stdout.strip().splitlines()[-1])
        print(
            f"| {r['radius']} | {r['tetrahedra']:,} | {r['all']:,} | {r['vertices']:,} "
            f"| {r['tree_nodes']:,} | {r['particles']:,} | {r['build_s']:.2f} "
            f"| {r['erode_s']:.2f} | {r['peak_rss_mib']:.0f} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
