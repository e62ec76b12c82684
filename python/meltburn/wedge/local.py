"""Running a wedge's variants on this machine: as many at once as its cores
and memory allow, each in its own process with its share of the cores."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from .command import Attempt, Outcome, run_arguments, start
from .folder import LOGS, frames_done
from .plan import Plan, Variant

POLL_SECONDS = 0.25
# How long stopped variants get to finish their step and exit.
STOP_GRACE_SECONDS = 60.0
# The share of the available memory the running variants may take together.
MEMORY_SHARE = 0.9


def cores() -> int:
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def available_memory() -> int:
    """Bytes of memory available to new processes (``MemAvailable``)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as meminfo:
            for line in meminfo:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return 1 << 34


@dataclass(frozen=True)
class Slots:
    """How the variants share the machine: at most ``jobs`` at once, each
    with ``threads`` threads, within ``memory`` bytes together."""

    jobs: int
    threads: int
    memory: int


def slots(variants: list[Variant], jobs: int | None, threads: int | None) -> Slots:
    """The sharing for ``variants``: by default one variant per core, as many
    as fit the available memory by their estimates, and the cores divided
    among those; never more threads than cores unless both are given."""
    count = cores()
    memory = int(MEMORY_SHARE * available_memory())
    if jobs is None:
        largest = max((v.memory for v in variants), default=1)
        fit = max(1, memory // max(largest, 1))
        by_cores = max(1, count // (threads or 1))
        jobs = int(max(1, min(by_cores, fit, len(variants))))
    if threads is None:
        threads = max(1, count // max(1, min(jobs, len(variants) or 1)))
    return Slots(jobs, threads, memory)


@dataclass
class _Running:
    variant: Variant
    attempt: Attempt


Finished = Callable[[Variant, Outcome], None]


def run_local(
    root: Path,
    plan: Plan,
    todo: list[Variant],
    share: Slots,
    vdb: bool | None,
    finished: Finished,
    progress: Callable[[], None],
) -> None:
    """Runs ``todo``, calling ``finished(variant, outcome)`` as each ends and
    ``progress()`` as they advance. A variant that fails does not stop the
    others. Ctrl-C or SIGTERM stops every running variant between steps
    (they can be resumed) and is raised again once they have stopped."""
    pending = list(todo)
    running: dict[str, _Running] = {}

    def launch(variant: Variant) -> None:
        arguments = run_arguments(plan, variant, root / variant.name, vdb)
        attempt = start(arguments, share.threads, root / LOGS / f"{variant.name}.log")
        running[variant.name] = _Running(variant, attempt)

    def fits(variant: Variant) -> bool:
        if not running:
            return True
        taken = sum(r.variant.memory for r in running.values())
        return len(running) < share.jobs and taken + variant.memory <= share.memory

    def collect(job: _Running, code: int, stopped: bool) -> None:
        del running[job.variant.name]
        frames = frames_done(root / job.variant.name)
        finished(job.variant, job.attempt.outcome(code, frames, plan.frames, stopped))

    try:
        while pending or running:
            while pending and fits(pending[0]):
                launch(pending.pop(0))
            time.sleep(POLL_SECONDS)
            for job in list(running.values()):
                code = job.attempt.process.poll()
                if code is not None:
                    collect(job, code, stopped=False)
            progress()
    except KeyboardInterrupt:
        _stop(list(running.values()), collect)
        raise


def _stop(jobs: list[_Running], collect: Callable[[_Running, int, bool], None]) -> None:
    """Stops the running variants between steps (SIGTERM, as a farm does),
    killing any still running after the grace time. One that ended by
    itself meanwhile keeps its own outcome."""
    ended = {id(job): job.attempt.process.poll() for job in jobs}
    for job in jobs:
        if ended[id(job)] is None:
            job.attempt.process.send_signal(signal.SIGTERM)
    deadline = time.perf_counter() + STOP_GRACE_SECONDS
    for job in jobs:
        try:
            code = job.attempt.process.wait(timeout=max(0.0, deadline - time.perf_counter()))
        except subprocess.TimeoutExpired:
            job.attempt.process.kill()
            code = job.attempt.process.wait()
        collect(job, code, ended[id(job)] is None)
