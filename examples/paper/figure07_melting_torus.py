"""The paper's Figure 7: an elastic torus thrown onto the ground bounces and
rolls while it melts at a constant rate; its melt falls as liquid and pools.

At ``scale=1`` this is the paper's size: a room 2 m long on a grid of
242 x 121 x 121 cells, and a torus of about 22K tetrahedra (the paper's
22K): a BCC lattice of 6.5 cm refined once toward its surface.

    meltburn run examples/paper/figure07_melting_torus.py --set scale=0.26 \
        --frames 48 --out out/fig07
    meltburn preview out/fig07

``scale`` shrinks the grid (0.26 is 62 x 31 x 31 cells); the torus keeps
its lattice below ``scale=1`` and is refined above it. The run writes,
beside the frames, ``melt.csv``: per frame the torus's volume, what it has
lost, what its particles carried into the liquid, and the liquid's gain.
"""

import meltburn as mb


def build(scale: float = 1.0) -> mb.Scene:
    """The scene at ``scale`` of the paper's grid."""
    if not scale > 0:
        raise ValueError(f"scale must be positive, got {scale}")
    # A room 2 m long; the torus meets its closed floor and walls, and so
    # does its melt.
    cells = max(round(121 * scale), 8)
    scene = mb.Scene(
        lower=(-0.5, 0.0, -0.5), upper=(1.5, 1.0, 0.5), resolution=(2 * cells, cells, cells)
    )
    # A jelly torus standing like a wheel, thrown forward and spinning
    # backward a little, so it skids before it rolls, melting 3 cm a second
    # all round.
    scene.add_deformable(
        mb.shapes.torus(center=(0.0, 0.6, 0.0), major_radius=0.25, minor_radius=0.1, axis="z"),
        material=mb.Elastic(youngs_modulus=1e6, poisson_ratio=0.3, density=1000),
        spacing=min(0.065 / scale, 0.065),
        levels=1,
        velocity=(1.2, 0.0, 0.0),
        angular_velocity=(0.0, 0.0, 2.0),
        max_step=1 / 48,
        melt=mb.Melt(rate=0.03),
        name="torus",
    )
    # Previews look along the room from in front of it, where it rolls.
    scene.set_camera(eye=(0.85, 0.85, 2.2), target=(0.5, 0.2, 0.0), vertical_fov=30, aspect=0.55)
    return scene


params = mb.params(scale=1.0)
scene = build(params.scale)
