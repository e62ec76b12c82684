"""The type stub of the compiled module agrees with the module: every public
function, class and attribute, and every signature (mypy's stubtest)."""

from __future__ import annotations

import subprocess
import sys


def test_the_stub_matches_the_compiled_module():
    result = subprocess.run(
        # PEP 800 disjoint bases are new; PyO3's classes do not declare them.
        [sys.executable, "-m", "mypy.stubtest", "meltburn._core", "--ignore-disjoint-bases"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stdout + result.stderr
