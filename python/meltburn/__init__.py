"""meltburn: solids that melt and burn into liquids and gases.

A scene is built in Python and simulated by a compiled Rust core::

    import meltburn as mb

    scene = mb.Scene(lower=(0, 0, 0), upper=(1, 2, 1), resolution=(32, 64, 32))
    scene.add_obstacle(mb.shapes.sphere((0.5, 1.0, 0.5), radius=0.15))
    scene.add_smoke_source(mb.shapes.box((0.4, 0, 0.4), (0.6, 0.1, 0.6)), temperature=600)
    mb.Simulation(scene).run(frames=48, fps=24, out="out/plume")

then ``meltburn preview out/plume`` renders the frames to PNG and MP4.
"""

from . import levelset, mesh, pressure, shapes
from ._core import __version__
from .errors import SceneError, SolverError
from .levelset import ParticleLevelSet
from .params import Params, params
from .scene import Fire, Gas, Liquid, Scene
from .simulation import RunSummary, Simulation
from .solids import Burn, Cloth, Elastic, Melt, Rigid

__all__ = [
    "Burn",
    "Cloth",
    "Elastic",
    "Fire",
    "Gas",
    "Liquid",
    "Melt",
    "Params",
    "ParticleLevelSet",
    "Rigid",
    "RunSummary",
    "Scene",
    "SceneError",
    "Simulation",
    "SolverError",
    "__version__",
    "levelset",
    "mesh",
    "params",
    "pressure",
    "shapes",
]
