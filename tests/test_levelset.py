"""The level set tools on numpy arrays, and the liquid's particle level set held
to the interface-tracking benchmarks of Enright, Fedkiw, Ferziger and Mitchell
(2002), section 5, with prescribed velocities: the exact answer of each is the
start, so the volume change and the misplaced region measure the method."""

from __future__ import annotations

import numpy as np
import pytest

import meltburn as mb

L = mb.levelset
PI = np.pi


def slotted_disk(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Zalesak's disk: radius 15 at (50, 75), a slot 5 wide reaching 25 up from its
    bottom; the exact signed distance of the difference outside the slot's
    corners' reach (what the level set starts from)."""
    disk = np.hypot(x - 50, y - 75) - 15
    qx = np.abs(x - 50) - 2.5
    qy = np.abs(y - 70) - 15
    slot = np.hypot(np.maximum(qx, 0), np.maximum(qy, 0)) + np.minimum(np.maximum(qx, qy), 0)
    return np.maximum(disk, -slot)


def outcome(surface: mb.ParticleLevelSet, start: np.ndarray, volume: float, dx: float):
    """The relative volume change (droplets counted), and how far from the exact
    surface the result is wrong: the largest distance to the start's surface of
    a cell whose side (inside or outside) differs from the start's, in cells."""
    reference = L.reinitialize(start, dx)
    wrong = (surface.phi < 0) != (reference < 0)
    off = float(np.abs(reference[wrong]).max()) / dx if wrong.any() else 0.0
    return surface.volume() / volume - 1, off


def test_zalesak_disk_keeps_its_area_through_one_revolution():
    # Enright et al. 2002, section 5.1 (after Zalesak 1979): 100 x 100 cells, a
    # rigid rotation about (50, 50) once in 628 steps of 1.
    cells, dx = (100, 100), 1.0
    phi = L.from_function(slotted_disk, cells, dx)
    omega = PI / 314
    velocity = L.faces_from_stream_function(
        lambda x, y: -0.5 * omega * ((x - 50) ** 2 + (y - 50) ** 2), cells, dx
    )
    surface = mb.ParticleLevelSet(phi, dx=dx)
    volume = surface.volume()
    for _ in range(628):
        surface.step(velocity, dt=1.0)
    change, off = outcome(surface, phi, volume, dx)
    print(f"Zalesak's disk, 100^2: area {100 * change:+.2f}%, misplaced up to {off:.2f} cells")
    # Measured: -0.32%, 0.08 cells (-0.48% while escaped air particles near
    # the surface were kept; main before: -3.1% with the semi-Lagrangian level
    # set, -2.7% with WENO5).
    assert abs(change) < 0.01
    assert off < 1.0


def reversed_run(
    phi: np.ndarray, base: list[np.ndarray], dx: float, period: float, steps: int
) -> tuple[float, float]:
    """The liquid's particle level set from ``phi`` through ``steps`` steps of
    ``base`` times cos(pi t / period), which brings it back to its start."""
    dt = period / steps
    surface = mb.ParticleLevelSet(phi, dx=dx)
    volume = surface.volume()
    for k in range(steps):
        reverse = np.float32(np.cos(PI * (k + 0.5) * dt / period))
        surface.step([u * reverse for u in base], dt)
    return outcome(surface, phi, volume, dx)


def single_vortex(n: int, period: float) -> tuple[float, float]:
    # Enright et al. 2002, section 5.2 (after LeVeque 1996): a circle of radius
    # 0.15 at (0.5, 0.75) in the unit square, stretched by the stream function
    # sin^2(pi x) sin^2(pi y) / pi and brought back by cos(pi t / T).
    cells, dx = (n, n), 1.0 / n
    phi = L.from_function(lambda x, y: np.hypot(x - 0.5, y - 0.75) - 0.15, cells, dx)
    base = L.faces_from_stream_function(
        lambda x, y: np.sin(PI * x) ** 2 * np.sin(PI * y) ** 2 / PI, cells, dx
    )
    return reversed_run(phi, base, dx, period, round(period / (0.5 * dx)))


def test_single_vortex_comes_back_with_its_area():
    # At the published resolution and period: 128 x 128, T = 8.
    change, off = single_vortex(128, 8.0)
    print(f"single vortex, 128^2, T = 8: area {100 * change:+.2f}%, misplaced {off:.2f} cells")
    # Measured: -0.75%, misplaced up to 0.16 cells, no droplets (-0.91% while escaped
    # air particles near the surface were kept; main before: -12% in the level set, -3.5%
    # with its droplets).
    assert abs(change) < 0.02
    assert off < 1.0


def deformation(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, ...]:
    """LeVeque's 3D deformation field (Enright et al. 2002, section 5.3), before
    its reversal factor cos(pi t / T)."""
    return (
        2 * np.sin(PI * x) ** 2 * np.sin(2 * PI * y) * np.sin(2 * PI * z),
        -np.sin(2 * PI * x) * np.sin(PI * y) ** 2 * np.sin(2 * PI * z),
        -np.sin(2 * PI * x) * np.sin(2 * PI * y) * np.sin(PI * z) ** 2,
    )


def deformed_sphere(n: int) -> tuple[float, float]:
    # A sphere of radius 0.15 at (0.35, 0.35, 0.35) in the unit cube, T = 3,
    # steps at a CFL number of 0.5 of the largest speed (2).
    cells, dx = (n, n, n), 1.0 / n
    phi = L.from_function(
        lambda x, y, z: np.sqrt((x - 0.35) ** 2 + (y - 0.35) ** 2 + (z - 0.35) ** 2) - 0.15,
        cells,
        dx,
    )
    base = L.faces(deformation, cells, dx)
    return reversed_run(phi, base, dx, 3.0, round(3.0 / (0.25 * dx)))


@pytest.mark.validate
def test_deformed_sphere_comes_back_with_its_volume():
    # At the published resolution: 100^3.
    change, off = deformed_sphere(100)
    print(f"3D deformation, 100^3: volume {100 * change:+.2f}%, misplaced up to {off:.2f} cells")
    # Measured: -2.56%, 0.28 cells (13 min on 2 cores).
    assert abs(change) < 0.05
    assert off < 1.0


def test_a_translated_sphere_keeps_its_volume_in_3d():
    # A sphere of radius 6 cells carried 12 cells diagonally at 32^3: the 3D
    # path of the same code, measured against the exact translate.
    cells, dx = (32, 32, 32), 1.0 / 32
    centre = np.array([0.3, 0.3, 0.3])

    def sphere(c: np.ndarray):
        return lambda x, y, z: np.sqrt((x - c[0]) ** 2 + (y - c[1]) ** 2 + (z - c[2]) ** 2) - 0.1875

    phi = L.from_function(sphere(centre), cells, dx)
    speed = 0.25
    velocity = L.faces(lambda x, y, z: (0 * x + speed, 0 * y + speed, 0 * z + speed), cells, dx)
    surface = mb.ParticleLevelSet(phi, dx=dx)
    volume = surface.volume()
    dt = 0.5 * dx / speed
    steps = 24
    for _ in range(steps):
        surface.step(velocity, dt)
    moved = L.from_function(sphere(centre + speed * steps * dt), cells, dx)
    change, off = outcome(surface, moved, volume, dx)
    assert abs(change) < 0.01
    assert off < 1.0


def test_advect_carries_a_disk_at_the_velocity():
    cells, dx = (64, 64), 1.0 / 64
    phi = L.from_function(lambda x, y: np.hypot(x - 0.3, y - 0.5) - 0.15, cells, dx)
    velocity = L.faces(lambda x, y: (0 * x + 1.0, 0 * y), cells, dx)
    for scheme in L.SCHEMES:
        moved = phi
        for _ in range(40):
            moved = L.advect(moved, velocity, dt=0.5 * dx, dx=dx, scheme=scheme)
        x, _ = L.centres(cells, dx)
        inside = moved < 0
        # 40 half-cells: the centre moves 20 cells, 0.3125 m.
        assert abs(x[inside].mean() - (0.3 + 0.3125)) < 0.5 * dx, scheme


def test_reinitialize_makes_a_distance_and_keeps_the_zero_set():
    cells, dx = (64, 64), 1.0 / 64
    x, y = L.centres(cells, dx)
    radius = np.hypot(x - 0.5, y - 0.5)
    distorted = ((radius - 0.3) * (1 + 2 * (x - 0.5) ** 2) * np.exp(y)).astype(np.float32)
    phi = L.reinitialize(distorted, dx, band=5 * dx)
    exact = np.pi * 0.3**2
    assert abs(L.inside_volume(phi, dx) / exact - 1) < 5e-3
    near = np.abs(radius - 0.3) < 3 * dx
    assert np.abs(phi[near] - (radius[near] - 0.3)).max() < 0.1 * dx
    assert np.abs(phi).max() <= 5 * dx + 1e-6


def test_extrapolate_fills_rings_with_the_mean_of_known_neighbours():
    values = np.zeros((8, 8), dtype=np.float32)
    known = np.zeros((8, 8), dtype=bool)
    values[:, :4] = 2.0
    known[:, :4] = True
    out, mask = L.extrapolate(values, known, layers=2)
    assert mask[:, :6].all() and not mask[:, 6:].any()
    assert np.allclose(out[:, :6], 2.0)
    assert np.all(out[:, 6:] == 0.0)


def test_the_particle_level_set_reports_its_particles_and_steps():
    cells, dx = (32, 32), 1.0 / 32
    phi = L.from_function(lambda x, y: np.hypot(x - 0.5, y - 0.5) - 0.2, cells, dx)
    surface = mb.ParticleLevelSet(phi, dx=dx, particles_per_cell=16)
    particles = surface.particles()
    n = len(particles["radius"])
    assert n > 0 and particles["position"].shape == (n, 2)
    assert set(np.unique(particles["sign"])) == {-1, 1}
    assert (particles["radius"] >= 0.1 * dx - 1e-9).all()
    assert (particles["radius"] <= 0.5 * dx + 1e-9).all()
    still = L.faces(lambda x, y: (0 * x, 0 * y), cells, dx)
    for _ in range(5):
        surface.step(still, dt=0.01)
    assert surface.steps == 5
    assert abs(surface.volume() / (np.pi * 0.04) - 1) < 0.01
    assert len(surface.droplets()["radius"]) == 0


def test_bad_level_set_input_is_refused():
    cells, dx = (16, 16), 1.0 / 16
    phi = L.from_function(lambda x, y: np.hypot(x - 0.5, y - 0.5) - 0.2, cells, dx)
    velocity = L.faces(lambda x, y: (0 * x, 0 * y), cells, dx)
    bad = phi.copy()
    bad[3, 3] = np.nan
    with pytest.raises(ValueError, match="not finite"):
        L.advect(bad, velocity, 0.1, dx)
    with pytest.raises(ValueError, match="scheme"):
        L.advect(phi, velocity, 0.1, dx, scheme="upwind")
    with pytest.raises(ValueError, match="shape"):
        L.advect(phi, [velocity[1], velocity[0]], 0.1, dx)
    with pytest.raises(ValueError, match="dx"):
        L.reinitialize(phi, -1.0)
    with pytest.raises(ValueError, match="dt"):
        mb.ParticleLevelSet(phi, dx=dx).step(velocity, dt=0.0)
    with pytest.raises(ValueError, match="reinitialize_every"):
        mb.ParticleLevelSet(phi, dx=dx, reinitialize_every=0)
    with pytest.raises(ValueError, match="2D or 3D"):
        mb.ParticleLevelSet(np.zeros(8, dtype=np.float32), dx=dx)
