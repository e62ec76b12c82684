"""Scene files: a Python file that defines ``scene``, with the parameters
it declares (``mb.params``) set from the command line."""

from __future__ import annotations

import runpy
import traceback
from collections.abc import Mapping
from pathlib import Path

from .errors import SceneError
from .params import setting, unknown
from .scene import Scene


def load_scene(path: Path, given: Mapping[str, str] | None = None) -> Scene:
    """The scene defined by the Python file ``path``: its module-level ``scene``
    (a ``meltburn.Scene``, or a function returning one), with the parameters
    it declares (``mb.params``) set from ``given`` (``--set name=value``)."""
    if path.is_dir():
        raise SceneError(f"scene file {path} is a folder; give the scene's .py file")
    if not path.is_file():
        raise SceneError(f"scene file {path} does not exist")
    try:
        with setting(given or {}) as declared:
            namespace = runpy.run_path(str(path), run_name="__meltburn_scene__")
            scene = namespace.get("scene")
            if callable(scene):
                scene = scene()
    except SyntaxError as error:
        where = f"{error.filename or path}:{error.lineno}"
        raise SceneError(f"{where}: syntax error: {error.msg}") from None
    except (ValueError, TypeError) as error:
        # meltburn's own refusals name the value already.
        raise SceneError(f"{_where(error, path)}: {error}") from None
    except Exception as error:
        raise SceneError(f"{_where(error, path)}: {type(error).__name__}: {error}") from None
    if not isinstance(scene, Scene):
        raise SceneError(
            f"{path} must define `scene`, a meltburn.Scene (or a function returning one); "
            f"found {type(scene).__name__}"
        )
    if given and not declared.calls:
        raise SceneError(
            f"--set {', '.join(given)}: {path} declares no parameters "
            "(a scene declares them with params = mb.params(name=default, ...))"
        )
    unknown(declared)
    scene.parameters = dict(declared.declared)
    return scene


def _where(error: BaseException, path: Path) -> str:
    """``file:line`` of the innermost line of the scene file ``path`` that
    ``error`` passed through (the file itself where none did)."""
    frames = traceback.extract_tb(error.__traceback__)
    mine = [f for f in frames if Path(f.filename).resolve() == path.resolve()]
    return f"{path}:{mine[-1].lineno}" if mine else str(path)
