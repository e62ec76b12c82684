"""Pressure solves at 64^3, 128^3 and 256^3: iterations, seconds and peak memory.

Runs the Rust example `poisson_benchmark` (crates/bench/examples) once per
case in a fresh process, so that each peak resident memory is that case's alone
(measured by GNU time). Cases: a smoke domain (open top, a ball and a slab) and a
free-surface liquid (a tank 60% full with a sloshing surface over a ball), in
grid units (dx = dt = 1) with velocities of about a cell per step. Stopping:
`relative` (max-norm residual 1e-6 of the right-hand side) and `absolute` (max
divergence left 1e-3, the criterion of Mantaflow's default CG solver).

    python benches/pressure.py [64 128 256]
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BINARY = ROOT / "target" / "release" / "examples" / "poisson_benchmark"


def run(n: int, case: str, solver: str, stop: str) -> dict:
    out = subprocess.run(
        ["/usr/bin/time", "-f", "%M", str(BINARY), str(n), case, solver, stop],
        capture_output=True,
        text=True,
        check=True,
    )
    result = json.loads(out.stdout.strip().splitlines()[-1])
    result["peak_mib"] = int(out.stderr.strip().splitlines()[-1]) / 1024
    return result


def main(sizes: list[int]) -> None:
    subprocess.run(
        [
            "cargo",
            "build",
            "--release",
            "-p",
            "meltburn-bench",
            "--example",
            "poisson_benchmark",
        ],
        cwd=ROOT,
        check=True,
    )
    cases = []
    for n in sizes:
        for case in ("smoke", "liquid"):
            cases.append((n, case, "mgpcg", "relative"))
            cases.append((n, case, "mgpcg", "absolute"))
            if n <= 128:
                cases.append((n, case, "pcg", "relative"))
    print(
        "| grid | case | solver | stop | iterations | setup (s) | solve (s) "
        "| max div before | max div after | peak RSS (MiB) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for n, case, solver, stop in cases:
        r = run(n, case, solver, stop)
        print(
            f"| {n}^3 | {case} | {r['solver']} | {stop} | {r['iterations']} | {r['setup_s']:.2f} | "
            f"{r['solve_s']:.3f} | {r['divergence_before']:.2e} | {r['divergence_after']:.2e} | "
            f"{r['peak_mib']:.0f} |",
            flush=True,
        )


if __name__ == "__main__":
    main([int(a) for a in sys.argv[1:]] or [64, 128, 256])
