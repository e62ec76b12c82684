"""The ``meltburn`` command: run scenes, the demo, and previews."""

from __future__ import annotations

import argparse
import logging
import runpy
import signal
import sys
import time
import traceback
from collections.abc import Mapping
from pathlib import Path

from ._core import __version__
from .errors import SceneError, SolverError
from .params import parse_sets, setting, unknown
from .scene import Scene

log = logging.getLogger("meltburn")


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


def _run(args: argparse.Namespace) -> None:
    from .simulation import Simulation

    scene = load_scene(Path(args.scene), parse_sets(args.set))
    summary = Simulation(scene).run(
        frames=args.frames,
        fps=args.fps,
        out=args.out,
        resume=args.resume,
        overwrite=args.overwrite,
        progress=not args.quiet,
        vdb=args.vdb,
    )
    log.info(
        "wrote frames %d-%d to %s (%d steps, %.1f s)",
        summary.first_frame,
        summary.last_frame,
        summary.out,
        summary.steps,
        summary.seconds,
    )


def _preview(args: argparse.Namespace) -> None:
    from .preview import preview

    started = time.perf_counter()
    written = preview(args.dir, width=args.width, fps=args.fps)
    log.info(
        "wrote %s, %s and %s/ in %.1f s",
        written["png"],
        written["mp4"],
        written["frames"],
        time.perf_counter() - started,
    )


def _demo(args: argparse.Namespace) -> None:
    from .demo import plume_scene
    from .preview import preview
    from .simulation import Simulation

    scene = plume_scene(args.resolution)
    log.info("demo: %s", scene)
    summary = Simulation(scene).run(
        frames=args.frames,
        fps=24,
        out=args.out,
        resume=args.resume,
        overwrite=not args.resume,
        progress=not args.quiet,
    )
    log.info("simulated %d steps in %.1f s", summary.steps, summary.seconds)
    written = preview(args.out)
    log.info("wrote %s and %s", written["png"], written["mp4"])


def parser() -> argparse.ArgumentParser:
    """The command-line interface."""
    main = argparse.ArgumentParser(prog="meltburn", description=__doc__)
    main.add_argument("--version", action="version", version=f"meltburn {__version__}")
    commands = main.add_subparsers(dest="command", required=True)

    run = commands.add_parser("run", help="simulate a scene file, writing frames and checkpoints")
    run.add_argument("scene", help="a Python file defining `scene`")
    run.add_argument("--frames", type=int, required=True, help="last frame to simulate")
    run.add_argument("--out", required=True, help="output folder")
    run.add_argument("--fps", type=float, default=24.0, help="frames per second (24)")
    mode = run.add_mutually_exclusive_group()
    mode.add_argument("--resume", action="store_true", help="continue from the last checkpoint")
    mode.add_argument("--overwrite", action="store_true", help="replace an earlier run's output")
    run.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="set a parameter the scene declares with mb.params (repeatable)",
    )
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.add_argument(
        "--vdb",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="write OpenVDB volumes too (default: when OpenVDB's writer is installed)",
    )
    run.set_defaults(handler=_run)

    demo = commands.add_parser("demo", help="run the smoke plume demo and preview it")
    demo.add_argument("--out", default="out/demo", help="output folder (out/demo)")
    demo.add_argument("--frames", type=int, default=48, help="frames at 24 fps (48)")
    demo.add_argument("--resolution", type=int, default=40, help="cells across (40)")
    demo.add_argument("--resume", action="store_true", help="continue an interrupted demo")
    demo.add_argument("--quiet", action="store_true", help="no progress bar")
    demo.set_defaults(handler=_demo)

    view = commands.add_parser("preview", help="render a run's frames to PNG and MP4")
    view.add_argument("dir", help="a run's output folder")
    view.add_argument("--width", type=int, default=640, help="image width in pixels (640)")
    view.add_argument("--fps", type=float, default=None, help="movie frame rate (the run's)")
    view.set_defaults(handler=_preview)
    return main


class Terminated(KeyboardInterrupt):
    """SIGTERM (a render farm's stop), handled as Ctrl-C is: the run stops
    between steps, its files whole and its temporary files removed."""


def _terminate(signum: int, frame: object) -> None:
    raise Terminated()


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``meltburn`` command; returns the exit status."""
    args = parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="meltburn: %(message)s")
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        args.handler(args)
    except Terminated:
        print("meltburn: terminated", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print("meltburn: interrupted", file=sys.stderr)
        return 130
    except SolverError as error:
        print(f"meltburn: solver failed: {error}", file=sys.stderr)
        return 3
    except (SceneError, ValueError, TypeError) as error:
        print(f"meltburn: error: {error}", file=sys.stderr)
        return 2
    finally:
        signal.signal(signal.SIGTERM, previous)
    return 0


if __name__ == "__main__":
    sys.exit(main())
