"""The scene: a domain of gas, fire or liquid, and what is in it."""

from __future__ import annotations

import hashlib
import json
import math
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass

import numpy as np

from . import _core
from ._validate import check_options, check_parameters, finite, part_spec, positive, vector, whole
from .errors import SceneError
from .shapes import Box, Mesh, MeshData, Shape, Sphere
from .solids import Burn, Cloth, Elastic, Melt, Rigid, Surface

_NAME = re.compile(r"^[A-Za-z0-9_-]+$")

PRESSURE_SOLVERS = ("mgpcg", "pcg", "cholesky")
_SIDES = ("x-", "x+", "y-", "y+", "z-", "z+")


@dataclass(frozen=True)
class Gas:
    """The gas that fills the domain (air by default) and how it is solved.

    Buoyancy per unit mass is ``g * (smoke_weight * density - thermal_expansion *
    (T - ambient_temperature))`` (Boussinesq; ``thermal_expansion`` defaults to the
    ideal gas's ``1 / ambient_temperature``). ``vorticity`` is the strength of
    vorticity confinement (Fedkiw, Stam and Jensen 2001), which restores the small
    swirls that numerical dissipation removes.
    """

    ambient_temperature: float = 293.15
    thermal_expansion: float | None = None
    smoke_weight: float = 0.0
    vorticity: float = 0.1
    density: float = 1.2
    advection: str = "maccormack"
    solver: str = "mgpcg"
    tolerance: float = 1e-6
    max_iterations: int = 5000

    def __post_init__(self) -> None:
        check_parameters(self, "gas")


@dataclass(frozen=True)
class Liquid:
    """The liquid (water by default) and how it is solved.

    The liquid is tracked by a particle level set (Enright, Fedkiw, Ferziger and
    Mitchell 2002): a level set on the grid plus marker particles on both sides
    of the surface, ``particles_per_cell`` of them in each cell near it (``None``:
    16 in 2D, 64 in 3D). Liquid that breaks away as spray becomes droplets that
    fly under gravity and rejoin where they land. The level set is transported
    by ``level_set`` (``"weno5"``, the default, or ``"semi-lagrangian"``: on
    Zalesak's disk 0.5% of the area lost against 3.6%, benches/RESULTS.md) and
    reinitialised every ``reinitialize_every`` steps; ``seed`` fixes the
    particles' random placement. With ``volume_control`` (the default) the
    liquid keeps the volume it is given: the error of each step feeds back into
    the next projection as a small uniform divergence (Kim et al. 2007), so a
    splash that thins sheets below the grid neither gains nor loses water
    (a ball dropped in a box at 24 x 36 x 24: within 4.4% throughout and 1%
    at rest, against swings of 15% and a final +7% without; benches/RESULTS.md).
    """

    density: float = 1000.0
    advection: str = "maccormack"
    level_set: str = "weno5"
    particles_per_cell: int | None = None
    reinitialize_every: int = 5
    seed: int = 1
    volume_control: bool = True

    def __post_init__(self) -> None:
        check_parameters(self, "liquid")


@dataclass(frozen=True)
class Fire:
    """Burning gaseous fuel: the blue-core model of Nguyen, Fedkiw and Jensen (2002).

    A level set separates fuel from hot products; its front burns into the fuel
    at ``flame_speed`` (m/s), slowed where it bulges by ``markstein_length`` (m,
    0 to ignore the front's shape). Burning turns fuel of ``fuel_density`` into
    products of ``burnt_density`` (kg/m^3, lower), so the gas expands across the
    front. Products leave the front at ``max_temperature`` (K), carry smoke of
    ``smoke_yield`` and cool radiatively at ``cooling`` (K/s, the rate at the
    flame's temperature). Fuel is at ``fuel_temperature``. The defaults are the
    paper's typical flame.
    """

    flame_speed: float = 0.5
    markstein_length: float = 0.0
    fuel_density: float = 1.0
    burnt_density: float = 0.2
    fuel_temperature: float = 298.0
    max_temperature: float = 2000.0
    cooling: float = 3000.0
    smoke_yield: float = 0.2
    reinitialize_every: int = 2

    def __post_init__(self) -> None:
        check_parameters(self, "fire")


@dataclass(frozen=True)
class FuelSource:
    """An object that injects gaseous fuel through its surface at ``rate`` (m/s,
    the speed of the fuel leaving it), along its outward normal or, given a
    ``direction``, in that direction through the part of its surface facing
    it (a nozzle)."""

    shape: Shape
    rate: float
    direction: tuple[float, ...] | None = None


@dataclass(frozen=True)
class LiquidSource:
    """A region kept full of liquid flowing at ``velocity`` (m/s), at
    ``temperature`` (K; ``None``: the ambient temperature)."""

    shape: Shape
    velocity: tuple[float, ...]
    temperature: float | None = None


@dataclass(frozen=True)
class DeformableBody:
    """An elastic volume in a scene (``Scene.add_deformable``)."""

    shape: Shape
    material: Elastic
    spacing: float
    levels: int
    velocity: tuple[float, ...]
    angular_velocity: tuple[float, ...]
    max_step: float
    name: str
    coupling: str = "two-way"
    pinned_region: Shape | None = None
    melt: Melt | None = None


@dataclass(frozen=True)
class Heat:
    """A region held at a fixed temperature (``Scene.add_heat``)."""

    shape: Shape
    temperature: float


@dataclass(frozen=True)
class RigidBody:
    """A rigid body in a scene (``Scene.add_rigid``)."""

    shape: Shape
    material: Rigid
    velocity: tuple[float, ...]
    angular_velocity: tuple[float, ...]
    max_step: float
    name: str
    coupling: str = "two-way"
    melt: Melt | None = None
    spacing: float | None = None
    levels: int = 0


@dataclass(frozen=True)
class ShellBody:
    """Cloth or a thin shell in a scene (``Scene.add_shell``)."""

    surface: Surface
    material: Cloth
    pinned: tuple[int, ...]
    pinned_region: Shape | None
    velocity: tuple[float, ...]
    self_collision: bool
    max_step: float
    newton_iterations: int | None
    name: str
    coupling: str = "two-way"
    burn: Burn | None = None
    # The material-space lattice's square and refinement levels (None: the
    # surface's own triangles, which never change).
    spacing: float | None = None
    levels: int = 0


@dataclass(frozen=True)
class SmokeSource:
    """A region that holds smoke at ``density`` and heat at ``temperature`` (K),
    and optionally blows at ``velocity`` (m/s)."""

    shape: Shape
    density: float
    temperature: float
    velocity: tuple[float, ...] | None = None


COUPLINGS = ("two-way", "one-way", "none")


def _sheet_space(shell: ShellBody) -> dict:
    """The material space of a sheet of ``mb.shapes.sheet`` meshed on a lattice."""
    chart = shell.surface.chart
    assert chart is not None and shell.spacing is not None
    return {
        "origin": list(chart.corner),
        "axes": [list(a) for a in chart.axes],
        "size": list(chart.size),
        "spacing": shell.spacing,
        "levels": shell.levels,
        "radius": chart.radius,
    }


def _no_burning_volume(what: str, burn: object) -> None:
    """Refuses ``burn`` on a volume: only shells burn, as in Losasso et al. 2006."""
    if burn is not None:
        raise SceneError(
            f"{what} cannot burn: only shells burn (as in Losasso et al. 2006, whose "
            "burning solids are thin sheets); give burn= to add_shell, or melt= for a "
            "volume that turns to liquid"
        )


def _coupling(coupling: str) -> str:
    """``coupling`` if it names a mode, else a ValueError that lists them."""
    if coupling not in COUPLINGS:
        raise ValueError(
            f"coupling={coupling!r} is not a coupling mode: use one of {', '.join(COUPLINGS)}"
        )
    return coupling


def _walls(walls: str | Mapping[str, str], dimension: int) -> list[list[str]]:
    """Per axis ``[lower, upper]`` wall kinds from ``"closed"``, ``"open"`` or a
    mapping of sides (``"y+": "open"``) over closed walls."""
    if isinstance(walls, str):
        if walls not in ("closed", "open"):
            raise ValueError(f"walls must be 'closed', 'open' or a mapping of sides, got {walls!r}")
        return [[walls, walls] for _ in range(dimension)]
    sides = {side: "closed" for side in _SIDES[: 2 * dimension]}
    for side, kind in dict(walls).items():
        if side not in sides:
            raise ValueError(f"walls: unknown side {side!r}; the sides are {list(sides)}")
        if kind not in ("closed", "open"):
            raise ValueError(f"walls[{side!r}] must be 'closed' or 'open', got {kind!r}")
        sides[side] = kind
    return [[sides[f"{axis}-"], sides[f"{axis}+"]] for axis in "xyz"[:dimension]]


def _resolution(
    resolution: int | Sequence[int], lower: tuple[float, ...], upper: tuple[float, ...]
) -> tuple[int, ...]:
    """Cells along each axis: ``resolution`` per axis, or along the longest
    side when one number, checked with the domain by the core's rules."""
    extents = [b - a for a, b in zip(lower, upper, strict=True)]
    if isinstance(resolution, bool) or isinstance(resolution, float | str | bytes):
        raise ValueError(
            f"resolution must be a whole number of cells or one per axis, got {resolution!r}"
        )
    if not isinstance(resolution, int | np.integer):
        if not isinstance(resolution, Sequence):
            raise ValueError(
                f"resolution must be a whole number of cells or one per axis, got {resolution!r}"
            )
        cells = tuple(whole(f"resolution[{axis}]", n) for axis, n in enumerate(resolution))
    elif resolution <= 0:
        raise ValueError(f"resolution must be positive, got {resolution}")
    elif min(extents) <= 0:
        cells = (int(resolution),) * len(extents)  # the domain's check names the axis
    else:
        dx = max(extents) / int(resolution)
        cells = tuple(max(1, round(e / dx)) for e in extents)
        for axis, (n, e) in enumerate(zip(cells, extents, strict=True)):
            if abs(n * dx - e) > 1e-6 * e:
                raise ValueError(
                    f"resolution {resolution} along the longest side gives cells of {dx:.6g} m, "
                    f"which do not tile axis {axis} (extent {e:.6g} m); choose a domain whose "
                    f"sides are whole multiples of the cell size, or give the resolution per axis"
                )
    check_options("domain", lower=lower, upper=upper, resolution=cells)
    return cells


class Scene:
    """A rectangular domain of gas, with obstacles and sources in it.

    >>> scene = Scene(lower=(0, 0, 0), upper=(1, 2, 1), resolution=(32, 64, 32))
    >>> scene.add_obstacle(shapes.sphere((0.5, 1.0, 0.5), 0.15))
    >>> scene.add_smoke_source(shapes.box((0.4, 0, 0.4), (0.6, 0.1, 0.6)), temperature=600)

    Units are SI: metres, seconds, kelvin; y is up. ``resolution`` is the number of
    cubic cells along each axis, or along the longest side when one number is
    given. ``walls`` is ``"closed"``, ``"open"``, or a mapping from sides
    (``"x-"``, ``"x+"``, ``"y-"``, ...) to ``"open"``/``"closed"``; unnamed sides
    are closed. By default the top (``"y+"``) is open so hot gas can leave. An
    open side is at the ambient pressure, and what flows in through it is still
    air at the ambient temperature, without smoke.

    Every solid is coupled two ways with the fluid unless it says otherwise
    (``coupling=`` of ``add_rigid``, ``add_deformable``, ``add_shell``): it
    moves the fluid and the fluid's pressure moves it (Losasso et al. 2006,
    section VIII). ``coupling_correction`` leaves out of a solid's velocity in
    the coupled solve what the last coupling forces gave it, so that a body
    as dense as the fluid stays at rest in it; turn it off only to see what it
    corrects.

    A step is at most ``max_time_step`` seconds and the CFL condition's
    (``cfl`` cells of the fastest flow); a frame that would need more than
    ``max_steps_per_frame`` steps stops the run with ``SolverError`` instead
    of running on.
    """

    def __init__(
        self,
        lower: Sequence[float],
        upper: Sequence[float],
        resolution: int | Sequence[int],
        walls: str | Mapping[str, str] | None = None,
        gas: Gas | None = None,
        liquid: Liquid | None = None,
        fire: Fire | None = None,
        gravity: Sequence[float] | None = None,
        cfl: float = 1.0,
        max_time_step: float = 0.05,
        max_steps_per_frame: int = 10_000,
        wall_friction: float = 0.5,
        coupling_correction: bool = True,
    ) -> None:
        self.lower = vector("lower", lower)
        self.dimension = len(self.lower)
        self.upper = vector("upper", upper, self.dimension)
        self.resolution = _resolution(resolution, self.lower, self.upper)
        self.walls = _walls({"y+": "open"} if walls is None else walls, self.dimension)
        for name, value, kind in (
            ("gas", gas, Gas),
            ("liquid", liquid, Liquid),
            ("fire", fire, Fire),
        ):
            if value is not None and not isinstance(value, kind):
                raise TypeError(f"{name} must be a meltburn.{kind.__name__}, got {value!r}")
        self.gas = gas if gas is not None else Gas()
        self.liquid = liquid if liquid is not None else Liquid()
        self.fire = fire if fire is not None else Fire()
        default_gravity = (0.0, -9.81, 0.0)[: self.dimension]
        self.gravity = vector(
            "gravity", default_gravity if gravity is None else gravity, self.dimension
        )
        self.cfl = finite("cfl", cfl)
        self.max_time_step = finite("max_time_step", max_time_step)
        self.max_steps_per_frame = whole("max_steps_per_frame", max_steps_per_frame)
        self.wall_friction = finite("wall_friction", wall_friction)
        self.coupling_correction = bool(coupling_correction)
        # The scene file's parameters (``mb.params``) as ``meltburn run`` set
        # them, for the run folder's scene.json.
        self.parameters: dict[str, object] = {}
        # Where previews look from (``set_camera``); None frames the domain.
        self.camera: dict[str, object] | None = None
        check_options(
            "time_step",
            cfl=self.cfl,
            max_time_step=self.max_time_step,
            max_steps_per_frame=self.max_steps_per_frame,
            wall_friction=self.wall_friction,
        )
        self.obstacles: list[Shape] = []
        self.smoke_sources: list[SmokeSource] = []
        self.liquids: list[Shape] = []
        # Each liquid's temperature at the start, K (None: the ambient one).
        self.liquid_temperatures: list[float | None] = []
        self.liquid_sources: list[LiquidSource] = []
        self.fuels: list[Shape] = []
        self.ignitions: list[Shape] = []
        self.fuel_sources: list[FuelSource] = []
        self.deformables: list[DeformableBody] = []
        self.rigids: list[RigidBody] = []
        self.shells: list[ShellBody] = []
        # Per burning shell (by its index), where and when it is lit.
        self.shell_ignitions: list[tuple[int, Shape | tuple[float, ...], float]] = []
        self.heats: list[Heat] = []
        # The hottest of the temperatures the heat functions gave each cell.
        self.heat_field: np.ndarray | None = None

    @property
    def dx(self) -> float:
        """Side of a cell, m."""
        return (self.upper[0] - self.lower[0]) / self.resolution[0]

    def _check_shape(self, what: str, shape: Shape) -> Shape:
        if not isinstance(shape, Shape):
            raise TypeError(f"{what} must be a meltburn shape (mb.shapes.*), got {shape!r}")
        if shape.dimension != self.dimension:
            raise ValueError(f"{what} is {shape.dimension}D but the scene is {self.dimension}D")
        return shape

    def add_obstacle(self, shape: Shape) -> Shape:
        """Adds a static solid the gas flows around; returns it."""
        self.obstacles.append(self._check_shape("obstacle", shape))
        return shape

    def _no_liquid_with_gas(self) -> None:
        if self.smoke_sources:
            raise SceneError("a scene cannot hold both liquid and smoke sources yet")
        if self.has_fire:
            raise SceneError("a scene cannot hold both liquid and fire yet")

    def _no_fire_with_liquid(self) -> None:
        if self.has_liquid:
            raise SceneError("a scene cannot hold both liquid and fire yet")

    def add_liquid(self, shape: Shape, temperature: float | None = None) -> Shape:
        """Fills ``shape`` with liquid at rest at the start; returns it.

        With a ``temperature`` (K) here or on a source, the liquid carries a
        temperature: advected with it, neither diffused nor exchanged with
        the solids, so hot water stays hot. Melting bodies feel it where they
        are in the liquid. Liquid given none is at the gas's
        ``ambient_temperature``."""
        self._check_shape("liquid", shape)
        self._no_liquid_with_gas()
        if temperature is not None:
            temperature = positive("liquid temperature", temperature, " K")
        self.liquids.append(shape)
        self.liquid_temperatures.append(temperature)
        return shape

    def add_liquid_source(
        self, shape: Shape, velocity: Sequence[float], temperature: float | None = None
    ) -> LiquidSource:
        """Adds a region kept full of liquid flowing at ``velocity`` (m/s), at
        ``temperature`` (K; as for ``add_liquid``); returns it."""
        self._check_shape("liquid source", shape)
        self._no_liquid_with_gas()
        if temperature is not None:
            temperature = positive("liquid source temperature", temperature, " K")
        source = LiquidSource(
            shape, vector("liquid source velocity", velocity, self.dimension), temperature
        )
        self.liquid_sources.append(source)
        return source

    @property
    def liquid_has_temperature(self) -> bool:
        """Whether the liquid carries a temperature: a liquid or a source
        was given one."""
        return any(t is not None for t in self.liquid_temperatures) or any(
            s.temperature is not None for s in self.liquid_sources
        )

    @property
    def has_liquid(self) -> bool:
        """Whether the fluid is a liquid: the scene has liquid, liquid sources
        or melting solids (which make liquid)."""
        return bool(self.liquids or self.liquid_sources or self.has_melting)

    @property
    def has_melting(self) -> bool:
        """Whether a solid of the scene melts."""
        return any(b.melt is not None for b in [*self.deformables, *self.rigids])

    def add_heat(
        self,
        shape: Shape | Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray],
        temperature: float | None = None,
    ) -> Heat | np.ndarray:
        """Holds the region ``shape`` at ``temperature`` (K): a hot plate, a warm
        band. Melting solids feel the hottest region their surface is in, else
        the liquid's temperature under water, else the gas's ambient
        temperature. Returns it.

        Or ``shape`` is a function of position, ``f(x, y, z)``: called once
        with the cell centres' coordinates (arrays of the grid's shape,
        indexed ``[i, j, k]``), it returns the temperature (K) of every cell,
        an array of that shape. Where that is above the gas's ambient
        temperature it holds, as a region does (between cell centres it is
        interpolated); elsewhere the liquid or the air decides. Several
        functions combine by the hottest. Returns the temperatures."""
        if callable(shape) and not isinstance(shape, Shape):
            if temperature is not None:
                raise ValueError(
                    "a heat function gives the temperature itself: pass no temperature"
                )
            return self._add_heat_function(shape)
        if temperature is None:
            raise ValueError("a heat region needs a temperature (K)")
        self._check_shape("heat", shape)
        heat = Heat(shape, positive("heat temperature", temperature, " K"))
        self.heats.append(heat)
        return heat

    def _add_heat_function(
        self, function: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]
    ) -> np.ndarray:
        if self.dimension != 3:
            raise SceneError("a heat function needs a 3D scene: only 3D solids melt")
        axes = [
            self.lower[a] + (np.arange(n) + 0.5) * self.dx for a, n in enumerate(self.resolution)
        ]
        x, y, z = np.meshgrid(*axes, indexing="ij")
        name = getattr(function, "__name__", "heat function")
        try:
            values = np.asarray(function(x, y, z), dtype=np.float64)
        except (TypeError, ValueError) as error:
            raise ValueError(f"the heat function {name} failed on the grid: {error}") from error
        if values.shape != x.shape:
            raise ValueError(
                f"the heat function {name} returned shape {values.shape}; it must return "
                f"one temperature per cell, shape {x.shape}"
            )
        bad = ~(np.isfinite(values) & (values > 0))
        if bad.any():
            i, j, k = np.argwhere(bad)[0]
            raise ValueError(
                f"the heat function {name} must return positive temperatures in K; it "
                f"returned {values[i, j, k]} at cell ({i}, {j}, {k})"
            )
        field = values.astype(np.float32)
        self.heat_field = field if self.heat_field is None else np.maximum(self.heat_field, field)
        return values

    def set_camera(
        self,
        eye: Sequence[float],
        target: Sequence[float],
        vertical_fov: float = 35.0,
        aspect: float | None = None,
    ) -> None:
        """Where ``meltburn preview`` looks from: a camera at ``eye`` looking at
        ``target`` (m, y up), with ``vertical_fov`` degrees across the image's
        height and images ``aspect`` times as high as wide (by default, the
        domain's shape as the default framing sees it).
        It changes no physics: a run resumed with another camera is the same
        run. Without it, previews frame the whole domain from the front, a
        little to the right and above."""
        if self.dimension != 3:
            raise ValueError("a camera looks at a 3D scene; this one is 2D")
        eye_at = vector("camera eye", eye, 3)
        target_at = vector("camera target", target, 3)
        if math.dist(eye_at, target_at) < 1e-9:
            raise ValueError(f"the camera's eye and target must differ: both are at {eye_at}")
        sight = np.subtract(target_at, eye_at)
        if np.linalg.norm(np.cross(sight, [0.0, 1.0, 0.0])) < 1e-6 * np.linalg.norm(sight):
            raise ValueError(
                "the camera looks straight up or down, so which way is up in its images "
                "is undefined: move the eye or the target sideways a little"
            )
        fov = finite("camera vertical_fov", vertical_fov)
        if not 1.0 <= fov <= 170.0:
            raise ValueError(f"camera vertical_fov must be from 1 to 170 degrees, got {fov}")
        if aspect is not None and not 0.1 <= finite("camera aspect", aspect) <= 10.0:
            raise ValueError(
                f"camera aspect (height over width) must be from 0.1 to 10, got {aspect}"
            )
        self.camera = {
            "eye": list(eye_at),
            "target": list(target_at),
            "vertical_fov": fov,
            "aspect": None if aspect is None else float(aspect),
        }

    def add_fuel(self, shape: Shape) -> Shape:
        """Fills ``shape`` with gaseous fuel at the start; returns it. Its surface
        is the flame front: it burns inward at the fire's flame speed."""
        self._check_shape("fuel", shape)
        self._no_fire_with_liquid()
        self.fuels.append(shape)
        return shape

    def add_ignition(
        self,
        at: Shape | Sequence[float],
        shell: ShellBody | None = None,
        time: float = 0.0,
    ) -> Shape | tuple[float, ...]:
        """Lights a fire; returns where.

        Without ``shell``: burns the fuel inside the shape ``at`` at the start,
        so a flame front also starts there and burns outward.

        With ``shell`` (a sheet ``add_shell(burn=...)`` returned): lights its
        vertices inside the shape ``at``, or the vertex nearest the point
        ``at``, at ``time`` (s), whatever their temperature. From then on they
        burn like vertices the air lit."""
        if shell is None:
            if not isinstance(at, Shape):
                raise TypeError(
                    f"a fire's ignition is a meltburn shape (mb.shapes.*), got {at!r}; a "
                    "point lights a burning shell (pass shell=)"
                )
            shape = self._check_shape("ignition", at)
            if finite("ignition time", time) != 0.0:
                raise ValueError(
                    f"a fire's fuel is lit at the start: time must be 0, got {time} "
                    "(a later ignition is for a burning shell: pass shell=)"
                )
            self._no_fire_with_liquid()
            self.ignitions.append(shape)
            return shape
        index = next((k for k, s in enumerate(self.shells) if s is shell), None)
        if index is None:
            raise SceneError("add_ignition needs a shell of this scene, as add_shell returned it")
        if shell.burn is None:
            raise SceneError(
                f"shell {shell.name!r} does not burn: give it burn=mb.Burn(...) to light it"
            )
        place: Shape | tuple[float, ...]
        if isinstance(at, Shape):
            place = self._check_shape("ignition region", at)
        else:
            place = tuple(vector("ignition point", at, 3))
        time = finite("ignition time", time)
        if time < 0:
            raise ValueError(f"ignition time must be at least 0 s, got {time}")
        self.shell_ignitions.append((index, place, time))
        return place

    def add_fuel_source(
        self, shape: Shape, rate: float, direction: Sequence[float] | None = None
    ) -> FuelSource:
        """Adds an object that injects gaseous fuel through its surface at ``rate``
        (m/s, the speed of the fuel leaving it); the fuel burns as it leaves, at
        the fire's flame speed. It leaves along the surface's outward normal, or,
        given a ``direction`` (a nozzle's, such as ``(0, 1, 0)``), in that
        direction through the part of the surface that faces it, the rest of
        the surface a wall. Returns the source."""
        self._check_shape("fuel source", shape)
        self._no_fire_with_liquid()
        rate = finite("fuel source rate", rate)
        if direction is not None:
            direction = vector("fuel source direction", direction, self.dimension)
        values = {"rate": rate, **({} if direction is None else {"direction": direction})}
        _core.check_parameters("", "fuel_source", json.dumps(values))
        source = FuelSource(shape, rate, direction)
        self.fuel_sources.append(source)
        return source

    @property
    def has_fire(self) -> bool:
        """Whether the fluid burns (the scene has fuel, ignitions, fuel sources
        or a burning shell)."""
        burning = any(s.burn is not None for s in self.shells)
        return bool(self.fuels or self.ignitions or self.fuel_sources or burning)

    def add_smoke_source(
        self,
        shape: Shape,
        density: float = 1.0,
        temperature: float = 600.0,
        velocity: Sequence[float] | None = None,
    ) -> SmokeSource:
        """Adds a region that emits smoke of ``density`` at ``temperature`` (K),
        optionally blowing at ``velocity`` (m/s); returns it."""
        if self.has_liquid:
            raise SceneError("a scene cannot hold both liquid and smoke sources yet")
        values = {
            "density": finite("smoke source density", density),
            "temperature": finite("smoke source temperature", temperature),
        }
        _core.check_parameters("", "smoke_source", json.dumps(values))
        source = SmokeSource(
            self._check_shape("smoke source", shape),
            values["density"],
            values["temperature"],
            None if velocity is None else vector("smoke source velocity", velocity, self.dimension),
        )
        self.smoke_sources.append(source)
        return source

    @property
    def has_solids(self) -> bool:
        """Whether the scene holds deformable, rigid or shell solids."""
        return bool(self.deformables or self.rigids or self.shells)

    def _solid_name(self, kind: str, name: str | None) -> str:
        if self.dimension != 3:
            raise SceneError(f"{kind} solids live in 3D scenes; this one is {self.dimension}D")
        taken = {b.name for b in [*self.deformables, *self.rigids, *self.shells]}
        if name is None:
            count = sum(1 for t in taken if t.startswith(kind))
            name = f"{kind}{count}"
            while name in taken:
                count += 1
                name = f"{kind}{count}"
        if not isinstance(name, str) or not _NAME.match(name):
            raise ValueError(
                f"solid name {name!r} must be letters, digits, '_' and '-' (it names files)"
            )
        if name in taken:
            raise ValueError(f"a solid named {name!r} is already in the scene")
        return name

    def add_deformable(
        self,
        shape: Shape,
        material: Elastic | None = None,
        spacing: float | None = None,
        levels: int = 0,
        velocity: Sequence[float] = (0.0, 0.0, 0.0),
        angular_velocity: Sequence[float] = (0.0, 0.0, 0.0),
        max_step: float = 1.0 / 96.0,
        name: str | None = None,
        coupling: str = "two-way",
        pinned: Shape | None = None,
        melt: Melt | None = None,
        burn: Burn | None = None,
    ) -> DeformableBody:
        """Adds an elastic volume filling ``shape`` at rest; returns it.

        It is meshed in material space: a body-centred cubic lattice of cubes of
        side ``spacing`` (default: the grid's cell), red refined ``levels`` times
        toward its surface, the elements holding material simulated. It starts
        moving at ``velocity`` (m/s), spinning at ``angular_velocity`` (rad/s)
        about its centre of mass, and its backward Euler solver takes steps of
        at most ``max_step`` seconds. ``coupling`` is ``"two-way"`` (it moves
        the fluid with its rigid motion, and the fluid's pressure moves,
        squeezes and dents it), ``"one-way"`` (it moves
        the fluid and feels nothing of it) or ``"none"``. ``pinned`` is a shape
        whose mesh vertices are held where they are (a clamped end). ``melt``
        (a ``meltburn.Melt``) makes it melt into liquid: the scene's fluid is
        then a liquid, which may start empty.
        """
        _no_burning_volume("an elastic volume", burn)
        self._check_shape("deformable shape", shape)
        region = None if pinned is None else self._check_shape("pinned region", pinned)
        coupling = _coupling(coupling)
        name = self._solid_name("deformable", name)
        material = Elastic() if material is None else material
        if not isinstance(material, Elastic):
            raise TypeError(f"a deformable's material is a meltburn.Elastic, got {material!r}")
        if melt is not None:
            if not isinstance(melt, Melt):
                raise TypeError(f"melt is a meltburn.Melt, got {melt!r}")
            if region is not None:
                raise SceneError(
                    "a melting body cannot be pinned yet (its pinned vertices would melt "
                    "away): hold it with an obstacle instead"
                )
            self._no_liquid_with_gas()
        options = {
            "spacing": finite("spacing", self.dx if spacing is None else spacing),
            "levels": whole("levels", levels),
            "max_step": finite("max_step", max_step),
        }
        check_options("deformable", **options)
        body = DeformableBody(
            shape,
            material,
            options["spacing"],
            options["levels"],
            vector("velocity", velocity, 3),
            vector("angular_velocity", angular_velocity, 3),
            options["max_step"],
            name,
            coupling,
            region,
            melt,
        )
        self.deformables.append(body)
        return body

    def add_rigid(
        self,
        shape: Shape,
        material: Rigid | None = None,
        velocity: Sequence[float] = (0.0, 0.0, 0.0),
        angular_velocity: Sequence[float] = (0.0, 0.0, 0.0),
        max_step: float = 1.0 / 240.0,
        name: str | None = None,
        coupling: str = "two-way",
        melt: Melt | None = None,
        spacing: float | None = None,
        levels: int = 0,
        burn: Burn | None = None,
    ) -> RigidBody:
        """Adds a rigid body filling ``shape`` (its surface from ``shape.to_mesh()``,
        which must be closed), moving at ``velocity`` (m/s) and spinning at
        ``angular_velocity`` (rad/s); returns it. The rigid bodies of a scene step
        together, at most ``max_step`` seconds at a time (the smallest asked).
        ``coupling`` is ``"two-way"``, ``"one-way"`` or ``"none"``, as for
        ``add_deformable``; its density is its material's.

        ``melt`` (a ``meltburn.Melt``) makes it melt into liquid, as an elastic
        volume does: it carries a material mesh, a body-centred cubic lattice of
        cubes of side ``spacing`` (default: the grid's cell) red refined
        ``levels`` times toward its surface, whose embedded surface is the
        body's surface from the start. Its dynamics stay rigid; after each
        erosion its mass, centre of mass and inertia are those of what is left,
        every remaining point keeping its motion.
        """
        self._check_shape("rigid shape", shape)
        coupling = _coupling(coupling)
        name = self._solid_name("rigid", name)
        material = Rigid() if material is None else material
        _no_burning_volume("a rigid body", burn)
        if not isinstance(material, Rigid):
            raise TypeError(f"a rigid body's material is a meltburn.Rigid, got {material!r}")
        max_step = finite("max_step", max_step)
        check_options("rigid_body", max_step=max_step)
        lattice: dict = {}
        if melt is not None:
            if not isinstance(melt, Melt):
                raise TypeError(f"melt is a meltburn.Melt, got {melt!r}")
            self._no_liquid_with_gas()
            lattice = {
                "spacing": finite("spacing", self.dx if spacing is None else spacing),
                "levels": whole("levels", levels),
            }
            check_options("deformable", **lattice)
        body = RigidBody(
            shape,
            material,
            vector("velocity", velocity, 3),
            vector("angular_velocity", angular_velocity, 3),
            max_step,
            name,
            coupling,
            melt,
            **lattice,
        )
        self.rigids.append(body)
        return body

    def add_shell(
        self,
        surface: Surface,
        material: Cloth | None = None,
        pinned: Sequence[int] | Shape | None = None,
        velocity: Sequence[float] = (0.0, 0.0, 0.0),
        self_collision: bool = True,
        max_step: float = 1.0 / 120.0,
        newton_iterations: int | None = 2,
        name: str | None = None,
        coupling: str = "two-way",
        burn: Burn | None = None,
        spacing: float | None = None,
        levels: int | None = None,
    ) -> ShellBody:
        """Adds a sheet of cloth, or a shell when its rest shape is curved, with the
        triangles of ``surface`` (``mb.shapes.sheet`` or ``mb.shapes.surface``);
        returns it. ``pinned`` holds vertices where they are: their indices, or a
        shape holding them. It starts moving at ``velocity`` (m/s), collides with
        itself unless ``self_collision`` is False, and its solver takes steps of at
        most ``max_step`` seconds.

        Each step is stopped after at most ``newton_iterations`` Newton
        iterations (1 to 100; two by default): the truncated backward Euler
        of production cloth solvers (Baraff and Witkin 1998). With
        ``newton_iterations=None`` each step is solved to a thousandth of an
        element instead, four to five times slower on a sheet folding over
        an obstacle. The capped drape folds differently: over a ball it
        lies 1.9 cm from the converged one on average, where halving the
        converged step moves it 1.4 cm (``benches/RESULTS.md`` measures
        both; ``make validate`` holds it under 2.5 cm). A capped step starts from
        where each vertex would fly freely, stopped where its way meets an
        obstacle, and puts a vertex it leaves inside an obstacle back where
        it came in; a converged step is held out by the contact's penalty.
        No Newton step carries a vertex through an obstacle, and the sheet
        does not pass through itself. ``coupling`` is ``"two-way"``,
        ``"one-way"`` or ``"none"``, as for ``add_deformable``: unless it is
        ``"none"`` the sheet closes the faces of the fluid it crosses and
        nothing the flow carries passes it; ``"two-way"``, the pressure
        difference across it pushes it (Guendelman et al. 2005). In a liquid
        a sheet is coupled ``"one-way"`` for now: it holds the liquid back
        and moves it. ``burn`` (a ``meltburn.Burn``) makes it heat up in the
        air around it, ignite and burn: each vertex's temperature, reaction
        coordinate, ignition time and whether it is burnt through come with
        ``Simulation.solids`` and as vertex attributes of its frames.

        Given ``spacing`` or ``levels``, a sheet of ``mb.shapes.sheet`` (flat,
        or bent to a cylinder by its ``radius``) is
        meshed in material space instead, like ``add_deformable``: a lattice
        of squares of side ``spacing`` (default: the sheet's own spacing),
        each cut into four triangles about its centre, red refined up to
        ``levels`` times toward where it burns. Burning then takes its
        material away: a vertex burnt through (its reaction coordinate past
        ``burn_time``) leaves the sheet, the triangles there go, the sheet
        tears, and what comes loose falls. The material that goes is the
        fuel it makes, times the yield. It is held by a shape (``pinned``),
        whose vertices stay held as the mesh refines."""
        coupling = _coupling(coupling)
        lattice = spacing is not None or levels is not None
        if lattice:
            if not isinstance(surface, Surface) or surface.chart is None:
                raise SceneError(
                    "only a sheet of mb.shapes.sheet is meshed in material space: "
                    "leave spacing and levels out for another surface"
                )
            if spacing is None:
                spacing = surface.chart.spacing
            spacing = positive("shell spacing", spacing, " (metres)")
            levels = 0 if levels is None else whole("levels", levels)
            if not 0 <= levels <= 8:
                raise ValueError(f"levels must be from 0 to 8, got {levels}")
            if pinned is not None and not isinstance(pinned, Shape):
                raise SceneError(
                    "a sheet meshed in material space is held by a shape (pinned=shape), "
                    "not by vertex indices: its vertices change as it burns"
                )
        if burn is not None:
            if not isinstance(burn, Burn):
                raise TypeError(f"a shell's burn is a meltburn.Burn, got {burn!r}")
            self._no_fire_with_liquid()
        if not isinstance(surface, Surface):
            raise TypeError(
                "a shell's surface is a meltburn.solids.Surface (mb.shapes.sheet or "
                f"mb.shapes.surface), got {type(surface).__name__}"
            )
        name = self._solid_name("shell", name)
        material = Cloth() if material is None else material
        if not isinstance(material, Cloth):
            raise TypeError(f"a shell's material is a meltburn.Cloth, got {material!r}")
        region = None
        indices: tuple[int, ...] = ()
        if isinstance(pinned, Shape):
            region = self._check_shape("pinned region", pinned)
        elif pinned is not None:
            array = np.asarray(pinned)
            if array.size and (array.ndim != 1 or not np.issubdtype(array.dtype, np.integer)):
                raise ValueError("pinned must be vertex indices (integers) or a shape")
            indices = tuple(int(v) for v in array)
            bad = [v for v in indices if not 0 <= v < len(surface.vertices)]
            if bad:
                raise ValueError(
                    f"pinned vertex {bad[0]} does not exist: the surface has "
                    f"{len(surface.vertices)} vertices"
                )
        max_step = finite("max_step", max_step)
        if newton_iterations is not None:
            newton_iterations = whole("newton_iterations", newton_iterations)
        check_options("shell", max_step=max_step, newton_iterations=newton_iterations)
        body = ShellBody(
            surface,
            material,
            indices,
            region,
            vector("velocity", velocity, 3),
            bool(self_collision),
            max_step,
            newton_iterations,
            name,
            coupling,
            burn,
            spacing if lattice else None,
            int(levels or 0),
        )
        self.shells.append(body)
        return body

    def _burn_spec(self, index: int, burn: Burn, meshes: list[MeshData]) -> dict:
        """Shell ``index``'s burning, with its ignitions."""
        spec = burn.spec(meshes)
        lit = [
            {"shape": place.spec(meshes), "time": time}
            if isinstance(place, Shape)
            else {"point": list(place), "time": time}
            for k, place, time in self.shell_ignitions
            if k == index
        ]
        if lit:
            spec["ignitions"] = lit
        return spec

    def _solid_specs(self, meshes: list[MeshData]) -> dict:
        def mesh_index(data: MeshData) -> int:
            meshes.append(data)
            return len(meshes) - 1

        def as_collider(shape: Shape) -> dict:
            if isinstance(shape, Sphere | Box | Mesh):
                return shape.spec(meshes)
            mesh = shape.to_mesh()
            index = mesh_index(MeshData(np.asarray(mesh.vertices), np.asarray(mesh.faces)))
            return {"type": "mesh", "mesh": index, "name": type(shape).__name__.lower()}

        def rigid_mesh(shape: Shape, name: str) -> int:
            mesh = shape.to_mesh()
            return mesh_index(MeshData(np.asarray(mesh.vertices), np.asarray(mesh.faces), name))

        solids = {
            "deformables": [
                {
                    "shape": d.shape.spec(meshes),
                    "material": asdict(d.material),
                    "spacing": d.spacing,
                    "levels": d.levels,
                    "velocity": list(d.velocity),
                    "angular_velocity": list(d.angular_velocity),
                    "max_step": d.max_step,
                    "name": d.name,
                    "coupling": d.coupling,
                    "pinned_region": None
                    if d.pinned_region is None
                    else d.pinned_region.spec(meshes),
                }
                # Only melting bodies say so: the descriptions (and the
                # fingerprints) of other scenes stay as they were.
                | ({} if d.melt is None else {"melt": asdict(d.melt)})
                for d in self.deformables
            ],
            "rigids": [
                {
                    "mesh": rigid_mesh(r.shape, r.name),
                    "density": r.material.density,
                    "restitution": r.material.restitution,
                    "friction": r.material.friction,
                    "velocity": list(r.velocity),
                    "angular_velocity": list(r.angular_velocity),
                    "max_step": r.max_step,
                    "name": r.name,
                    "coupling": r.coupling,
                }
                # As for elastic volumes: only melting bodies say so.
                | (
                    {}
                    if r.melt is None
                    else {"melt": asdict(r.melt), "spacing": r.spacing, "levels": r.levels}
                )
                for r in self.rigids
            ],
            "shells": [
                {
                    "mesh": mesh_index(MeshData(s.surface.vertices, s.surface.triangles, s.name)),
                    "material": asdict(s.material),
                    "pinned": list(s.pinned),
                    "pinned_region": None
                    if s.pinned_region is None
                    else s.pinned_region.spec(meshes),
                    "velocity": list(s.velocity),
                    "self_collision": s.self_collision,
                    "max_step": s.max_step,
                    "newton_iterations": s.newton_iterations,
                    "name": s.name,
                    "coupling": s.coupling,
                }
                # Only burning sheets say so, as melting bodies do.
                | ({} if s.burn is None else {"burn": self._burn_spec(k, s.burn, meshes)})
                | ({} if s.spacing is None else {"material_space": _sheet_space(s)})
                for k, s in enumerate(self.shells)
            ],
            "solid_obstacles": [as_collider(o) for o in self.obstacles],
            "wall_friction": self.wall_friction,
            "coupling_correction": self.coupling_correction,
        }
        if self.heats:
            solids["heats"] = [
                {"shape": h.shape.spec(meshes), "temperature": h.temperature} for h in self.heats
            ]
        if self.heat_field is not None:
            # The values go to the core beside the description
            # (``Simulation``); their digest keeps the scene's fingerprint honest.
            solids["heat_field"] = hashlib.sha256(self.heat_field.tobytes()).hexdigest()
        return solids

    def spec(self) -> tuple[dict, list[MeshData]]:
        """The description the core reads, and the meshes it refers to."""
        meshes: list[MeshData] = []
        gas = part_spec(self.gas)
        spec = {
            "lower": list(self.lower),
            "upper": list(self.upper),
            "resolution": list(self.resolution),
            "gravity": list(self.gravity),
            "walls": self.walls,
            "gas": gas,
            "cfl": self.cfl,
            "max_time_step": self.max_time_step,
            "max_steps_per_frame": self.max_steps_per_frame,
            "obstacles": [o.spec(meshes) for o in self.obstacles],
            "smoke_sources": [
                {
                    "shape": s.shape.spec(meshes),
                    "density": s.density,
                    "temperature": s.temperature,
                    "velocity": None if s.velocity is None else list(s.velocity),
                }
                for s in self.smoke_sources
            ],
            "liquids": [shape.spec(meshes) for shape in self.liquids],
            "liquid_sources": [
                {"shape": s.shape.spec(meshes), "velocity": list(s.velocity)}
                # Only sources with a temperature say so (other scenes'
                # descriptions stay as they were).
                | ({} if s.temperature is None else {"temperature": s.temperature})
                for s in self.liquid_sources
            ],
        }
        if any(t is not None for t in self.liquid_temperatures):
            ambient = self.gas.ambient_temperature
            spec["liquid_temperatures"] = [
                ambient if t is None else t for t in self.liquid_temperatures
            ]
        if self.has_fire:
            spec["fire"] = part_spec(self.fire)
            spec["fuels"] = [shape.spec(meshes) for shape in self.fuels]
            spec["ignitions"] = [shape.spec(meshes) for shape in self.ignitions]
            spec["fuel_sources"] = [
                {
                    "shape": s.shape.spec(meshes),
                    "rate": s.rate,
                    **({} if s.direction is None else {"direction": list(s.direction)}),
                }
                for s in self.fuel_sources
            ]
        if self.has_liquid:
            spec["liquid"] = part_spec(self.liquid)
        if self.has_solids:
            spec.update(self._solid_specs(meshes))
        return spec, meshes

    def spec_json(self) -> tuple[str, list[MeshData]]:
        """The description as JSON, and the meshes."""
        spec, meshes = self.spec()
        return json.dumps(spec, allow_nan=False, sort_keys=True), meshes

    def __repr__(self) -> str:
        return (
            f"Scene(lower={self.lower}, upper={self.upper}, resolution={self.resolution}, "
            f"{len(self.obstacles)} obstacles, {len(self.smoke_sources)} smoke sources, "
            f"{len(self.liquids)} liquids, {len(self.liquid_sources)} liquid sources, "
            f"{len(self.fuels)} fuels, {len(self.fuel_sources)} fuel sources, "
            f"{len(self.deformables)} deformables, {len(self.rigids)} rigid bodies, "
            f"{len(self.shells)} shells)"
        )


def frame_time(frame: int, fps: float) -> float:
    """Time of ``frame`` (1 is the first written), s."""
    return frame / fps


def check_fps(fps: float) -> float:
    """Frames per second, validated."""
    value = positive("fps", fps)
    if not math.isfinite(value):
        raise ValueError(f"fps must be finite, got {fps}")
    return value


__all__ = [
    "DeformableBody",
    "Fire",
    "FuelSource",
    "Gas",
    "Liquid",
    "LiquidSource",
    "RigidBody",
    "Scene",
    "ShellBody",
    "SmokeSource",
]
