"""OpenVDB output, checked with OpenVDB's own tools."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

import meltburn as mb
from conftest import small_scene
from meltburn.output import read_vti
from meltburn.vdb import openvdb_python

needs_openvdb = pytest.mark.skipif(
    openvdb_python() is None,
    reason="OpenVDB's Python module is not installed (apt install python3-openvdb)",
)

# Reads every grid back with OpenVDB and saves it densely, with its voxel (0,0,0)'s position.
READ_BACK = """
import sys, numpy as np, pyopenvdb as vdb
for grid in vdb.readAll(sys.argv[1])[0]:
    shape = tuple(int(n) for n in sys.argv[2:5])
    vector = isinstance(grid, vdb.Vec3SGrid)
    values = np.zeros(shape + (3,) if vector else shape, np.float32)
    values[...] = grid.background
    grid.copyToArray(values, ijk=(0, 0, 0))
    np.save(sys.argv[5] + "_" + grid.name + ".npy", values)
    print(grid.name, *grid.transform.indexToWorld((0, 0, 0)))
"""


@needs_openvdb
def test_vdb_frames_round_trip_through_openvdb(tmp_path):
    sim = mb.Simulation(small_scene())
    sim.run(frames=2, out=tmp_path, progress=False, vdb=True)
    fields = sim.fields()
    shape = fields["density"].shape
    result = subprocess.run(
        [
            openvdb_python(),
            "-c",
            READ_BACK,
            str(tmp_path / "frame_0002.vdb"),
            *map(str, shape),
            str(tmp_path / "back"),
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    dx = 0.5 / 12
    origins = {
        line.split()[0]: [float(v) for v in line.split()[1:]] for line in result.stdout.splitlines()
    }
    assert set(origins) == {"density", "temperature", "velocity"}
    # The velocity grid is the frame's cell-centred velocity, for motion blur.
    arrays, _, _ = read_vti(tmp_path / "frame_0002.vti")
    seen = (fields["density"] > 1e-4)[..., None]
    fields = {**fields, "velocity": np.where(seen, arrays["velocity"], np.float32(0.0))}
    assert np.abs(fields["velocity"]).max() > 0.01
    for name, origin in origins.items():
        # Voxel (0, 0, 0) sits at the centre of cell (0, 0, 0).
        assert origin == pytest.approx([dx / 2] * 3)
        np.testing.assert_array_equal(np.load(tmp_path / f"back_{name}.npy"), fields[name])
    assert fields["density"].max() > 0.5


@needs_openvdb
@pytest.mark.skipif(shutil.which("vdb_print") is None, reason="vdb_print is not installed")
def test_vdb_print_lists_the_grids(tmp_path):
    mb.Simulation(small_scene()).run(frames=1, out=tmp_path, progress=False, vdb=True)
    listing = subprocess.run(
        ["vdb_print", "-l", str(tmp_path / "frame_0001.vdb")],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert "Name: density" in listing and "Name: temperature" in listing
    assert "Name: velocity" in listing and "vec3s" in listing
    assert "Background value: 293.15" in listing


def test_asking_for_vdb_without_openvdb_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setattr("meltburn.simulation.openvdb_python", lambda: None)
    with pytest.raises(mb.SceneError, match="apt install python3-openvdb"):
        mb.Simulation(small_scene()).run(frames=1, out=tmp_path, progress=False, vdb=True)
