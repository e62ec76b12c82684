"""The ``meltburn`` command: run scenes and wedges, the demo, previews and USD stages."""

from __future__ import annotations

import argparse
import logging
import signal
import sys
import time
from pathlib import Path

from ._core import __version__
from .errors import SceneError, SolverError
from .lifeline import bind_to_parent
from .params import parse_sets
from .scene_file import load_scene

__all__ = ["load_scene", "main", "parser"]

log = logging.getLogger("meltburn")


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
        usd=args.usd,
    )
    log.info(
        "wrote frames %d-%d to %s (%d steps, %.1f s)",
        summary.first_frame,
        summary.last_frame,
        summary.out,
        summary.steps,
        summary.seconds,
    )


def _wedge(args: argparse.Namespace) -> int:
    from .wedge import run_wedge
    from .wedge.summary import format_table

    result = run_wedge(
        args.scene,
        args.vary,
        frames=args.frames,
        out=args.out,
        fps=args.fps,
        zipped=args.zip,
        sets=args.set,
        resume=args.resume,
        overwrite=args.overwrite,
        jobs=args.jobs,
        threads=args.threads,
        ray_address=args.ray,
        progress=not args.quiet,
        vdb=args.vdb,
    )
    print(format_table(result.rows))
    log.info("wrote %s", result.summary)
    if result.unfinished:
        log.error(
            "%d of %d variants did not finish: %s (see %s/logs/; --resume runs them again)",
            len(result.unfinished),
            len(result.rows),
            ", ".join(result.unfinished),
            result.out,
        )
        return 1
    return 0


def _preview(args: argparse.Namespace) -> None:
    from .preview import preview
    from .wedge.contact_sheet import contact_sheet
    from .wedge.folder import is_wedge

    started = time.perf_counter()
    if is_wedge(Path(args.dir)):
        sheet = contact_sheet(Path(args.dir), width=args.width, exposure=args.exposure)
        log.info("wrote %s in %.1f s", sheet, time.perf_counter() - started)
        return
    written = preview(args.dir, width=args.width, fps=args.fps, exposure=args.exposure)
    log.info(
        "wrote %s, %s and %s/ in %.1f s",
        written["png"],
        written["mp4"],
        written["frames"],
        time.perf_counter() - started,
    )


def _usd(args: argparse.Namespace) -> int:
    from .usd import check, write_stage

    started = time.perf_counter()
    path = write_stage(Path(args.dir))
    errors = check(path)
    for error in errors:
        print(f"meltburn: {path}: {error}", file=sys.stderr)
    log.info(
        "wrote %s in %.1f s (%s)",
        path,
        time.perf_counter() - started,
        f"{len(errors)} validation errors" if errors else "USD's validators pass",
    )
    return 2 if errors else 0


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
    run.add_argument(
        "--usd",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="write run.usdc, a USD stage of every frame, at the end (default: when usd-core "
        "is installed)",
    )
    run.set_defaults(handler=_run)

    wedge = commands.add_parser(
        "wedge",
        help="run a scene over ranges of its parameters, a run folder per variant",
        description="Runs the variants of a scene (the product of the --vary ranges, or with "
        "--zip the ranges side by side), each an ordinary run in OUT/VARIANT, and writes "
        "OUT/summary.csv.",
    )
    wedge.add_argument("scene", help="a Python file defining `scene` and its mb.params")
    wedge.add_argument(
        "--vary",
        action="append",
        default=[],
        required=True,
        metavar="NAME=VALUES",
        help="a parameter's values: a,b,c or start:stop[:step] in whole numbers (repeatable)",
    )
    wedge.add_argument("--zip", action="store_true", help="take the ranges side by side")
    wedge.add_argument("--frames", type=int, required=True, help="last frame to simulate")
    wedge.add_argument("--out", required=True, help="the wedge's output folder")
    wedge.add_argument("--fps", type=float, default=24.0, help="frames per second (24)")
    wedge_mode = wedge.add_mutually_exclusive_group()
    wedge_mode.add_argument(
        "--resume", action="store_true", help="continue every variant that has not finished"
    )
    wedge_mode.add_argument("--overwrite", action="store_true", help="replace an earlier wedge")
    wedge.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="set a parameter for every variant (repeatable)",
    )
    wedge.add_argument(
        "--jobs",
        type=int,
        default=None,
        help="variants at once (default: as cores and memory allow)",
    )
    wedge.add_argument(
        "--threads",
        type=int,
        default=None,
        help="threads per variant (default: the cores shared out here, 1 on Ray)",
    )
    wedge.add_argument(
        "--ray",
        default=None,
        metavar="ADDRESS",
        help="run on the Ray cluster at HOST:PORT, ray://HOST:PORT or auto "
        "(OUT must be on storage every node sees)",
    )
    wedge.add_argument("--quiet", action="store_true", help="no progress bar")
    wedge.add_argument(
        "--vdb",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="write OpenVDB volumes too (default: when OpenVDB's writer is installed)",
    )
    wedge.set_defaults(handler=_wedge)

    demo = commands.add_parser("demo", help="run the smoke plume demo and preview it")
    demo.add_argument("--out", default="out/demo", help="output folder (out/demo)")
    demo.add_argument("--frames", type=int, default=48, help="frames at 24 fps (48)")
    demo.add_argument("--resolution", type=int, default=40, help="cells across (40)")
    demo.add_argument("--resume", action="store_true", help="continue an interrupted demo")
    demo.add_argument("--quiet", action="store_true", help="no progress bar")
    demo.set_defaults(handler=_demo)

    view = commands.add_parser(
        "preview", help="render a run's frames to PNG and MP4, or a wedge's contact sheet"
    )
    view.add_argument("dir", help="a run's output folder, or a wedge's")
    view.add_argument("--width", type=int, default=640, help="image width in pixels (640)")
    view.add_argument("--fps", type=float, default=None, help="movie frame rate (the run's)")
    view.add_argument(
        "--exposure",
        type=float,
        default=0.0,
        help="brighten (or, below 0, darken) the images by this many stops (0)",
    )
    view.set_defaults(handler=_preview)

    stage = commands.add_parser(
        "usd", help="write a run's USD stage (run.usdc) for Blender, Houdini and usdview"
    )
    stage.add_argument("dir", help="a run's output folder")
    stage.set_defaults(handler=_usd)
    return main


class Terminated(KeyboardInterrupt):
    """SIGTERM (a render farm's stop), handled as Ctrl-C is: the run stops
    between steps, its files whole and its temporary files removed."""


def _terminate(signum: int, frame: object) -> None:
    raise Terminated()


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``meltburn`` command; returns the exit status."""
    bind_to_parent()
    args = parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="meltburn: %(message)s")
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        status = args.handler(args)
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
    except OSError as error:
        # A folder or file that cannot be read or written.
        where = f"{error.filename}: " if error.filename else ""
        print(f"meltburn: error: {where}{error.strerror or error}", file=sys.stderr)
        return 2
    finally:
        signal.signal(signal.SIGTERM, previous)
    return status if isinstance(status, int) else 0


if __name__ == "__main__":
    sys.exit(main())
