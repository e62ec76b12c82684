"""The compiled core of meltburn (Rust, through PyO3)."""

from typing import Any, Self, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "MaterialMesh",
    "ParticleLevelSet",
    "SceneError",
    "SolverError",
    "StepReport",
    "World",
    "__version__",
    "check_parameters",
    "lattice",
    "levelset_advect",
    "levelset_extrapolate",
    "levelset_inside_measure",
    "levelset_reinitialize",
    "project",
    "render_volume",
]

__version__: str

class SceneError(ValueError):
    """The scene is invalid: the message names the offending value."""

class SolverError(RuntimeError):
    """A solver failed: it did not converge, or the simulation became unstable."""

@final
class StepReport:
    """What one step did."""

    dt: float
    time: float
    solver: str
    iterations: int
    coupling_iterations: int
    residual: float
    relative_residual: float
    divergence_before: float
    divergence_after: float
    max_speed: float
    particles: int
    droplets: int
    seconds: float
    projection_seconds: float
    coupling_seconds: float
    state_seconds: float
    melt_seconds: float
    burn_seconds: float
    solid_iterations: int
    solid_substeps: int
    solid_seconds: float

def check_parameters(owner: str, part: str, json: str) -> None:
    """Checks a part of a scene description (``"gas"``, ``"liquid"``,
    ``"fire"``, ``"elastic"``, ``"cloth"``, ``"rigid"``, ``"smoke_source"``,
    ``"fuel_source"``, the ``"domain"``, or the options of ``"time_step"``, ``"deformable"``,
    ``"rigid_body"`` or ``"shell"``) by the core's rules; ValueError names the
    first parameter out of range, after ``owner``."""

@final
class World:
    """A scene being simulated."""

    def __new__(
        cls,
        spec: str,
        meshes: list[tuple[npt.NDArray[np.float64], npt.NDArray[np.int64]]] = ...,
    ) -> Self: ...
    @property
    def dimension(self) -> int: ...
    @property
    def time(self) -> float: ...
    @property
    def steps(self) -> int: ...
    @property
    def dx(self) -> float: ...
    @property
    def resolution(self) -> list[int]: ...
    def stable_dt(self) -> float: ...
    def step(self, dt: float | None = None) -> StepReport: ...
    def step_toward(self, target: float) -> StepReport: ...
    def fields(self) -> dict[str, npt.NDArray[Any]]: ...
    def state(self) -> dict[str, Any]: ...
    def set_state(self, state: dict[str, Any]) -> None: ...
    @property
    def fluid(self) -> str: ...
    def melt_report(self) -> dict[str, float] | None: ...
    def burn_report(self) -> dict[str, float] | None: ...
    def liquid_volume(self) -> float | None: ...
    def liquid_surface(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int64]]: ...
    def droplets(
        self, melt: bool = False
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float32]]: ...
    def inject_droplets(
        self,
        positions: npt.NDArray[np.float64],
        velocities: npt.NDArray[np.float64],
        radii: npt.NDArray[np.float32],
    ) -> None: ...
    def fuel_volume(self) -> float | None: ...
    def set_divergence_band(
        self,
        band: npt.NDArray[np.float32] | None = None,
        rate: npt.NDArray[np.float32] | None = None,
    ) -> None: ...
    def set_heat_field(self, values: npt.NDArray[np.float32]) -> None: ...
    def spec_json(self) -> str: ...
    def solids(self) -> list[dict[str, Any]]: ...
    @property
    def fluid_active(self) -> bool: ...

def render_volume(
    density: npt.NDArray[np.float32],
    lower: list[float],
    dx: float,
    eye: list[float],
    target: list[float],
    width: int,
    height: int,
    obstacle_distance: npt.NDArray[np.float32] | None = None,
    liquid_distance: npt.NDArray[np.float32] | None = None,
    droplets: tuple[npt.NDArray[np.float64], npt.NDArray[np.float32]] | None = None,
    flame: tuple[npt.NDArray[np.float32], npt.NDArray[np.float32] | None] | None = None,
    surfaces: list[tuple[npt.NDArray[np.float64], npt.NDArray[np.int64], list[float]]] = ...,
    vertical_fov: float = 35.0,
    extinction: float = 15.0,
    to_light: list[float] = ...,
    flame_temperature: float = 2000.0,
    exposure: float = 0.0,
    smoke_albedo: float = 0.85,
    key_light: float = 1.0,
) -> npt.NDArray[np.uint8]: ...
def project(
    velocity: list[npt.NDArray[np.float32]],
    dx: float,
    dt: float,
    walls: list[tuple[str, str]],
    solid: npt.NDArray[np.bool_] | None = None,
    liquid: npt.NDArray[np.float32] | None = None,
    density: float | list[npt.NDArray[np.float32]] | None = None,
    divergence: npt.NDArray[np.float32] | None = None,
    solid_velocity: list[npt.NDArray[np.float32]] | None = None,
    front: dict[str, Any] | None = None,
    solver: str = "mgpcg",
    tolerance: float = 1e-6,
    max_iterations: int = 5000,
) -> tuple[tuple[npt.NDArray[np.float32], ...], npt.NDArray[np.float64], dict[str, Any]]: ...

@final
class MaterialMesh:
    def __new__(
        cls,
        shape: str,
        dimension: int,
        spacing: float,
        levels: int,
        band: float,
        prescore: str | None = None,
        meshes: list[tuple[npt.NDArray[np.float64], npt.NDArray[np.int64]]] = ...,
    ) -> Self: ...
    @property
    def dimension(self) -> int: ...
    def lattice(self) -> dict[str, Any]: ...
    def vertices(self) -> npt.NDArray[np.float64]: ...
    def phi(self) -> npt.NDArray[np.float64]: ...
    def prescore(self) -> npt.NDArray[np.float64] | None: ...
    def elements(self, include_outside: bool = False) -> npt.NDArray[np.int64]: ...
    def levels(self, include_outside: bool = False) -> npt.NDArray[np.uint8]: ...
    def green(self, include_outside: bool = False) -> npt.NDArray[np.bool_]: ...
    def surface(self) -> dict[str, npt.NDArray[Any]]: ...
    def measure(self) -> float: ...
    def components(self) -> tuple[npt.NDArray[np.int64], int]: ...
    def quality(self) -> dict[str, Any]: ...
    def tree(self) -> dict[str, npt.NDArray[Any]]: ...
    def erode(self, speed: float | npt.NDArray[np.float64], dt: float) -> dict[str, Any]: ...
    def seed_particles(self, per_cell: float, fluid_dx: float, depth: float, seed: int) -> None: ...
    def particles(self) -> dict[str, npt.NDArray[np.float64]]: ...

def lattice(
    origin: list[float], spacing: float, cells: list[int]
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int64]]: ...
def levelset_advect(
    phi: np.ndarray,
    velocity: list[np.ndarray],
    dt: float,
    dx: float,
    scheme: str = ...,
    lower: list[float] | None = ...,
) -> np.ndarray: ...
def levelset_reinitialize(
    phi: np.ndarray, dx: float, band: float | None = ..., keep: float = ...
) -> np.ndarray: ...
def levelset_extrapolate(
    values: np.ndarray, known: np.ndarray, layers: int
) -> tuple[np.ndarray, np.ndarray]: ...
def levelset_inside_measure(phi: np.ndarray, dx: float) -> float: ...

@final
class ParticleLevelSet:
    """The liquid's particle level set, driven by a prescribed velocity."""

    def __new__(
        cls,
        phi: np.ndarray,
        dx: float,
        lower: list[float] | None = ...,
        scheme: str = ...,
        reinitialize_every: int = ...,
        particles_per_cell: int | None = ...,
        band: float = ...,
        seed: int = ...,
    ) -> Self: ...
    def step(self, velocity: list[np.ndarray], dt: float) -> None: ...
    @property
    def phi(self) -> np.ndarray: ...
    @property
    def steps(self) -> int: ...
    def volume(self) -> float: ...
    def inside_volume(self) -> float: ...
    def particles(self) -> dict[str, np.ndarray]: ...
    def droplets(self) -> dict[str, np.ndarray]: ...
