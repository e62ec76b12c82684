"""Shared helpers of the Python tests."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import meltburn as mb

HERE = Path(__file__).resolve().parent
SCENES = HERE / "scenes"
SHARED_DATA = HERE.parent.parent / "shared" / "data"


def small_scene(**options: object) -> mb.Scene:
    """A 3D plume past a ball at 12 x 24 x 12 cells."""
    scene = mb.Scene(lower=(0, 0, 0), upper=(0.5, 1.0, 0.5), resolution=(12, 24, 12), **options)
    scene.add_obstacle(mb.shapes.sphere((0.22, 0.45, 0.25), 0.09))
    scene.add_smoke_source(mb.shapes.box((0.18, 0.0, 0.18), (0.32, 0.08, 0.32)), temperature=650.0)
    return scene


def meltburn_command(*args: str, **kwargs: object) -> subprocess.CompletedProcess:
    """Runs the ``meltburn`` command of this environment."""
    return subprocess.run(
        [sys.executable, "-m", "meltburn", *args],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
        **kwargs,
    )


@pytest.fixture
def shared_mesh():
    """Path to a mesh in the shared test data, or skip when it is absent."""

    def find(name: str) -> Path:
        path = SHARED_DATA / name
        if not path.is_file():
            pytest.skip(f"{path} is absent (the shared test data is not beside this checkout)")
        return path

    return find
