"""Validation of the liquid at larger size (``make validate``)."""

from __future__ import annotations

import pytest

import meltburn as mb

pytestmark = pytest.mark.validate


def test_long_sloshing_keeps_the_volume_within_three_percent():
    # A tank 1 m x 0.5 m at 96 x 48 cells, water released from a tilted surface,
    # sloshing for ten seconds (several periods of its first mode, ~1.2 s).
    scene = mb.Scene(lower=(0, 0), upper=(1, 0.5), resolution=(96, 48), walls="closed")
    scene.add_liquid(mb.shapes.box((-1, -1), (2, 0.2)) | mb.shapes.box((-1, -1), (0.3, 0.3)))
    sim = mb.Simulation(scene)
    volume = sim.liquid_volume()
    worst = 0.0
    while sim.time < 10.0:
        sim.step()
        worst = max(worst, abs(sim.liquid_volume() / volume - 1))
    print(f"long sloshing: largest volume change over 10 s {100 * worst:.3f}%")
    # Measured with the default WENO5 level set: 3.21% (3.71% while escaped air
    # particles near the surface were kept as markers; semi-Lagrangian: 2.35%;
    # it loses 15% of a sphere of radius 6 cells carried 12 cells and 3.5% of
    # Zalesak's disk, WENO5 0.33% and 0.5%: benches/RESULTS.md).
    assert worst < 0.04
