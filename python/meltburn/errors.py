"""The exceptions meltburn raises besides ``ValueError`` and ``TypeError``.

``SceneError`` (a ``ValueError``): the scene, its output folder or a checkpoint is
unusable; the message names the value and what to do. ``SolverError`` (a
``RuntimeError``): a solve did not converge or the simulation became unstable.
"""

from ._core import SceneError, SolverError

__all__ = ["SceneError", "SolverError"]
