"""Running a wedge's variants on a Ray cluster (https://www.ray.io): each
variant is one Ray task that declares the cores and memory it needs and
runs ``meltburn run --resume`` on whichever node Ray gives it, writing to
the wedge's folder, which every node must see (shared storage). When a
worker or its node is lost, Ray runs the task again, and the new run
continues from the variant's last checkpoint."""

from __future__ import annotations

import contextlib
import logging
import socket
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from types import ModuleType

from ..errors import SceneError
from .command import Outcome, run_arguments, run_to_end
from .folder import LOGS, frames_done
from .plan import Plan, Variant

log = logging.getLogger("meltburn")

INSTALL_RAY = (
    "running a wedge on a Ray cluster needs Ray, which is not installed: "
    "pip install 'meltburn[ray]' (or pip install ray) on this machine and on every node"
)
# How often Ray runs a variant again after losing its worker.
RETRIES = 3
POLL_SECONDS = 0.5
CONNECT_SECONDS = 10.0


def import_ray() -> ModuleType:
    """The ``ray`` module, or a SceneError that says how to install it."""
    try:
        import ray
    except ImportError:
        raise SceneError(INSTALL_RAY) from None
    return ray


def _probe(address: str) -> None:
    """Refuses an address where nothing listens, before Ray tries it for
    minutes."""
    where = address.removeprefix("ray://")
    host, sep, port = where.rpartition(":")
    if not sep or not host or not port.isdigit():
        raise SceneError(
            f"--ray {address}: give the head node as HOST:PORT (such as 10.0.0.5:6379), "
            "ray://HOST:PORT for Ray Client, or auto for the cluster this machine belongs to"
        )
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=CONNECT_SECONDS):
            pass
    except OSError as error:
        raise SceneError(
            f"--ray {address}: cannot reach a Ray cluster there ({error.strerror or error}); "
            "start one with `ray start --head` or check the address and port"
        ) from None


@contextlib.contextmanager
def session(address: str) -> Iterator[ModuleType]:
    """This process connected to the Ray cluster at ``address`` (``auto``:
    the one this machine belongs to), as ``ray``, disconnected at the end."""
    ray = import_ray()
    if address != "auto":
        _probe(address)
    try:
        ray.init(
            address=address,
            log_to_driver=False,
            logging_level=logging.WARNING,
            namespace="meltburn",
        )
    except Exception as error:  # Ray raises ConnectionError, RuntimeError and its own
        raise SceneError(f"--ray {address}: cannot connect to the Ray cluster: {error}") from None
    try:
        yield ray
    finally:
        ray.shutdown()


def check_fits(ray: ModuleType, variants: list[Variant], threads: int) -> None:
    """Refuses variants no node of the cluster could ever run (Ray would
    wait for such a node forever)."""
    nodes = [n.get("Resources", {}) for n in ray.nodes() if n.get("Alive")]
    largest = max((v.memory for v in variants), default=0)
    if not any(n.get("CPU", 0) >= threads and n.get("memory", 0) >= largest for n in nodes):
        offered = ", ".join(
            f"{n.get('CPU', 0):g} cores and {n.get('memory', 0) / 2**30:.1f} GiB" for n in nodes
        )
        raise SceneError(
            f"no node of the Ray cluster can run a variant that needs {threads} cores and "
            f"{largest / 2**30:.2f} GiB (estimated); its nodes offer {offered or 'nothing'}"
        )


def run_on_ray(
    ray: ModuleType,
    root: Path,
    plan: Plan,
    todo: list[Variant],
    threads: int,
    vdb: bool | None,
    finished: Callable[[Variant, Outcome], None],
    progress: Callable[[], None],
) -> None:
    """Runs ``todo`` as Ray tasks, calling ``finished`` as each ends (with
    the outcome its node saw) and ``progress()`` as they advance (read from
    the shared folder). Ctrl-C cancels the tasks, whose variants can be
    resumed."""
    task = ray.remote(run_to_end)
    waiting: dict[object, Variant] = {}
    try:
        for variant in todo:
            reference = task.options(
                num_cpus=threads,
                memory=variant.memory,
                max_retries=RETRIES,
                retry_exceptions=False,
                name=f"meltburn {variant.name}",
            ).remote(
                run_arguments(plan, variant, root / variant.name, vdb),
                threads,
                str(root / LOGS / f"{variant.name}.log"),
                plan.frames,
            )
            waiting[reference] = variant
        while waiting:
            ready, _ = ray.wait(list(waiting), num_returns=1, timeout=POLL_SECONDS)
            for reference in ready:
                variant = waiting.pop(reference)
                try:
                    outcome = ray.get(reference)
                except Exception as error:  # lost more often than RETRIES, or raised
                    outcome = Outcome(
                        "failed", 0.0, frames_done(root / variant.name), f"on the cluster: {error}"
                    )
                finished(variant, outcome)
            progress()
    except KeyboardInterrupt:
        for reference, variant in waiting.items():
            ray.cancel(reference, force=True)
            stopped = Outcome(
                "interrupted",
                0.0,
                frames_done(root / variant.name),
                "stopped before its last frame",
            )
            finished(variant, stopped)
        # Give the cancelled workers' runs time to be killed with them.
        time.sleep(1.0)
        raise
