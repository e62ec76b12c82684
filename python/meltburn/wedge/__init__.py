"""Wedges: one scene run over ranges of its parameters, a run folder per
variant, on this machine or on a Ray cluster.

    meltburn wedge SCENE.py --vary flame_speed=0.3,0.5,0.8 --vary seed=0:4 \\
        --frames 48 --out DIR [--zip] [--resume] [--ray ADDRESS]

Everything is checked before anything is written: the ranges, every
variant's parameters (by loading the scene with them), the output folder
and the cluster. Each variant is an ordinary run (``DIR/NAME``: frames,
checkpoints, ``scene.json``), so ``meltburn preview DIR/NAME`` and
``meltburn run ... --resume`` work on it; ``--resume`` on the wedge
continues every variant that has not finished. ``DIR/summary.csv`` has a
row per variant: its parameters, status, frames, wall time and the scene's
headline numbers.
"""

from __future__ import annotations

import contextlib
import logging
from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

from ..errors import SceneError
from . import folder, summary
from .command import Outcome
from .folder import frames_done
from .local import run_local, slots
from .plan import Plan, Variant, make_plan

__all__ = ["Plan", "Variant", "WedgeResult", "make_plan", "run_wedge"]

log = logging.getLogger("meltburn")


@dataclass(frozen=True)
class WedgeResult:
    """What ``run_wedge`` did: the summary's rows and where it wrote them."""

    out: Path
    rows: list[dict[str, object]]
    summary: Path

    @property
    def unfinished(self) -> list[str]:
        """The variants that did not finish (failed, interrupted or not run)."""
        return [str(r["variant"]) for r in self.rows if r["status"] != "done"]


def _check_options(jobs: int | None, threads: int | None, ray_address: str | None) -> None:
    for name, value in (("jobs", jobs), ("threads", threads)):
        if value is not None and (
            isinstance(value, bool) or not isinstance(value, int) or value < 1
        ):
            raise ValueError(f"{name} must be a positive whole number, got {value!r}")
    if jobs is not None and ray_address is not None:
        raise ValueError(
            "jobs is for wedges run here; on a Ray cluster the nodes' cores decide how many "
            "variants run at once (give threads, the cores per variant)"
        )


def _check_vdb(vdb: bool | None) -> None:
    """Refuses ``vdb=True`` where OpenVDB's writer is missing, before any
    variant would fail on it."""
    from ..vdb import openvdb_python

    if vdb and openvdb_python() is None:
        raise SceneError(
            "OpenVDB output was asked for, but no Python with OpenVDB's pyopenvdb module was "
            "found; install it (Debian/Ubuntu: apt install python3-openvdb) or leave out --vdb"
        )


def run_wedge(
    scene: str | Path,
    vary: list[str],
    frames: int,
    out: str | Path,
    fps: float = 24.0,
    zipped: bool = False,
    sets: list[str] | None = None,
    resume: bool = False,
    overwrite: bool = False,
    jobs: int | None = None,
    threads: int | None = None,
    ray_address: str | None = None,
    progress: bool = True,
    vdb: bool | None = None,
) -> WedgeResult:
    """Runs the wedge of ``scene`` over the ``vary`` ranges (``name=a,b,c`` or
    ``name=start:stop[:step]``) to frame ``frames`` into ``out``.

    Locally, ``jobs`` variants at once (default: as many as the cores and,
    by each variant's estimated memory, the available memory allow) with
    ``threads`` threads each (default: the cores shared among them). With
    ``ray_address`` (``HOST:PORT``, ``ray://HOST:PORT`` or ``auto``) each
    variant is a Ray task of ``threads`` cores (default 1); ``out`` must then
    be on storage every node sees. A variant that fails is recorded with its
    error and does not stop the others. Nothing is written until the ranges,
    every variant, the folder and the cluster have been checked.
    """
    from ..scene import check_fps

    fps = check_fps(fps)
    _check_options(jobs, threads, ray_address)
    if isinstance(out, str) and not out.strip():
        raise ValueError("out must name a folder, got an empty path")
    # Absolute: the variants may run with another working folder (on Ray).
    root = Path(out).resolve()
    plan = make_plan(Path(scene), vary, zipped, sets or [], frames, fps)
    _check_vdb(vdb)
    folder.check(root, plan, resume=resume, overwrite=overwrite)
    with contextlib.ExitStack() as stack:
        ray = None
        if ray_address is not None:
            from .cluster import check_fits, session

            ray = stack.enter_context(session(ray_address))
            threads = threads or 1
            check_fits(ray, plan.variants, threads)
        stack.enter_context(folder.lock(root))
        folder.start(root, plan, overwrite=overwrite)
        status = _initial_status(root, plan)
        todo = [v for v in plan.variants if status[v.name]["status"] != "done"]
        share = slots(todo, jobs, threads)
        where = f"on Ray at {ray_address}" if ray is not None else "here"
        log.info("wedge of %d variants (%d to run) %s", len(plan.variants), len(todo), where)
        if ray is None and todo:
            log.info(
                "%d at once, %d threads each (estimated %.0f MiB each)",
                share.jobs,
                share.threads,
                max(v.memory for v in todo) / 2**20,
            )
        bar = tqdm(
            total=plan.frames * len(plan.variants),
            initial=_frames(root, plan),
            unit="frame",
            disable=not progress,
            dynamic_ncols=True,
            desc=root.name,
        )

        def finished(variant: Variant, outcome: Outcome) -> None:
            record = status[variant.name]
            record["status"] = outcome.status
            record["seconds"] = float(record.get("seconds", 0.0)) + outcome.seconds
            record["error"] = outcome.error
            folder.write_status(root, status)
            line = f"{variant.name} ({variant.label()}): {outcome.status}"
            if outcome.status == "done":
                line += f", {outcome.frames} frames in {outcome.seconds:.1f} s"
            elif outcome.status == "failed":
                line += f": {outcome.error}"
            if progress:
                tqdm.write(f"meltburn: {line}")
            else:
                (log.error if outcome.status == "failed" else log.info)("%s", line)

        def advanced() -> None:
            bar.n = _frames(root, plan)
            bar.refresh()

        try:
            if ray is not None:
                from .cluster import run_on_ray

                run_on_ray(ray, root, plan, todo, threads or 1, vdb, finished, advanced)
            else:
                run_local(root, plan, todo, share, vdb, finished, advanced)
        finally:
            bar.close()
            table = summary.rows(root, plan, status)
            path = summary.write(root, table)
    return WedgeResult(root, table, path)


def _initial_status(root: Path, plan: Plan) -> dict[str, dict]:
    """Each variant's record as the wedge starts: done if its run has its
    last frame, else pending, with the wall time spent on it so far."""
    status = folder.read_status(root)
    for variant in plan.variants:
        record = status.setdefault(variant.name, {})
        record.setdefault("seconds", 0.0)
        done = frames_done(root / variant.name) >= plan.frames
        record.update(status="done" if done else "pending", error="")
    folder.write_status(root, status)
    return status


def _frames(root: Path, plan: Plan) -> int:
    """Frames done over all the variants."""
    return sum(min(frames_done(root / v.name), plan.frames) for v in plan.variants)
