"""Solids: their materials, their surfaces, and what a simulation shows of them.

Elastic volumes (``Scene.add_deformable``) are meshed with tetrahedra in
material space, the body-centred cubic lattice the melting of Losasso et al.
(2006) erodes, and advance by backward Euler with Newton's method. Rigid bodies
(``Scene.add_rigid``) take their mass and inertia from a closed surface and
meet the ground, obstacles and each other by impulses with Coulomb friction
and shock propagation (Guendelman, Bridson and Fedkiw 2003). Cloth and shells
(``Scene.add_shell``) are triangle sheets with membrane and bending stiffness,
pinned vertices, and continuous self-collision.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import trimesh

from . import _core
from ._validate import as_points, check_parameters, finite

if TYPE_CHECKING:
    from .shapes import Shape


@dataclass(frozen=True)
class Elastic:
    """An isotropic elastic material for volumes: the corotated model, which
    stays stable through inversion (Irving, Teran and Fedkiw 2004).

    ``youngs_modulus`` (Pa) and ``poisson_ratio`` (in (-1, 0.5)) set its
    stiffness; ``density`` (kg/m^3) its mass. Rayleigh damping:
    ``mass_damping`` (1/s) slows all motion, ``stiffness_damping`` (s) damps
    vibration in proportion to its frequency.
    """

    youngs_modulus: float = 1e5
    poisson_ratio: float = 0.3
    density: float = 1000.0
    mass_damping: float = 0.0
    stiffness_damping: float = 0.0

    def __post_init__(self) -> None:
        check_parameters(self, "elastic")


@dataclass(frozen=True)
class Melt:
    """How a solid melts into liquid (Losasso et al. 2006, section V): its
    surface moves inward at a constant ``rate`` (m/s), or at ``coefficient *
    (T - melt_temperature)`` (m/s, with ``coefficient`` in m/(s K)) where the
    temperature ``T`` it feels is above ``melt_temperature`` (K). Give
    either ``rate``, or ``melt_temperature`` and ``coefficient``.

    The temperature is that of the hottest of the scene's heat regions
    (``Scene.add_heat``) where the surface is inside one, else the liquid's
    own where the surface is under a liquid given a temperature
    (``Scene.add_liquid(temperature=)``), else the gas's ambient
    temperature. What melts becomes liquid, volume for volume.
    """

    rate: float | None = None
    melt_temperature: float | None = None
    coefficient: float | None = None

    def __post_init__(self) -> None:
        check_parameters(self, "melt")


@dataclass(frozen=True)
class Burn:
    """How a shell burns (Losasso et al. 2006, section VII): each node's
    temperature relaxes toward the air's around it at ``heating`` (1/s,
    ``dT/dt = heating (T_air - T)``), it ignites at ``ignition_temperature``
    (K, above the scene's ambient), and ``burn_time`` seconds later the
    material there is gone. ``fuel_yield`` (in (0, 1]) is the mass of fuel
    gas made per mass of sheet burnt. Only nodes inside ``prescore`` (a
    shape), where given, can burn.

    ``char_fraction`` (in (0, 1]) is the share of its mass the material
    keeps as char until it burns through, for a sheet meshed in material
    space (``add_shell(spacing=...)``). At 1, the default and the paper's
    model, a node keeps its mass until it burns through and its fuel comes
    out where the sheet erodes. Below 1 the sheet thins as it burns, along
    the trapezoid in the reaction coordinate of the authors' fuel source,
    and gives that mass as fuel while it burns (cellulose leaves a few to a
    few tens of percent as char): flames then rise from the whole burning
    region. Char much lighter than the air beside it is flung about by the
    gas (its forces are one step behind the fluid); a sheet held in a strong
    fire, such as the falling sheet of Figure 1, keeps the default.

    The air's temperature at a node is that of the hottest heat region
    holding it (``Scene.add_heat``: a hot shape lights what it touches),
    else the gas's or the fire's there, else the ambient temperature.
    """

    ignition_temperature: float = 500.0
    heating: float = 2.0
    burn_time: float = 1.5
    fuel_yield: float = 1.0
    prescore: Shape | None = None
    char_fraction: float = 1.0

    def __post_init__(self) -> None:
        from .shapes import Shape  # shapes build on this module's Surface

        if self.prescore is not None and not isinstance(self.prescore, Shape):
            raise TypeError(
                f"Burn prescore must be a meltburn shape (mb.shapes.*), got {self.prescore!r}"
            )
        numbers = {
            name: finite(f"Burn {name}", getattr(self, name))
            for name in (
                "ignition_temperature",
                "heating",
                "burn_time",
                "fuel_yield",
                "char_fraction",
            )
        }
        for name, value in numbers.items():
            if isinstance(getattr(self, name), bool):
                raise ValueError(f"Burn {name} must be a number, got {value!r}")
        _core.check_parameters("Burn", "burn", json.dumps(numbers))

    def spec(self, meshes: list) -> dict:
        """Its part of the scene description."""
        return {
            "ignition_temperature": self.ignition_temperature,
            "heating": self.heating,
            "burn_time": self.burn_time,
            "fuel_yield": self.fuel_yield,
            "char_fraction": self.char_fraction,
            "prescore": None if self.prescore is None else self.prescore.spec(meshes),
        }


@dataclass(frozen=True)
class Rigid:
    """A rigid body's material: ``density`` (kg/m^3), ``restitution`` (the
    share of the approach speed it leaves a collision with, in [0, 1]) and
    Coulomb ``friction`` (against other bodies, the geometric mean of both)."""

    density: float = 1000.0
    restitution: float = 0.0
    friction: float = 0.5

    def __post_init__(self) -> None:
        check_parameters(self, "rigid")


@dataclass(frozen=True)
class Cloth:
    """A thin sheet's material: a St. Venant-Kirchhoff membrane of
    ``thickness`` (m) made of a material of ``youngs_modulus`` (Pa),
    ``poisson_ratio`` and ``density`` (kg/m^3), which bends like a plate of
    that thickness unless ``bending_stiffness`` (N m) says otherwise (discrete
    shells, Grinspun et al. 2003). Damping as for ``Elastic``.

    Under compression a thin sheet wrinkles instead of shortening; the
    membrane keeps the fraction ``compression`` of its energy of compression
    (0: a fabric that wrinkles freely, tension field theory; 1: a plate's
    full membrane, for shells that resist compression in their plane).

    The defaults are a light woven fabric: 0.15 kg/m^2, stretching stiffness
    2.5 kN/m, one hundredth of it in compression.
    """

    youngs_modulus: float = 5e6
    poisson_ratio: float = 0.3
    thickness: float = 5e-4
    density: float = 300.0
    bending_stiffness: float | None = None
    mass_damping: float = 0.1
    stiffness_damping: float = 0.0
    compression: float = 0.01

    def __post_init__(self) -> None:
        check_parameters(self, "cloth")


@dataclass(frozen=True)
class SheetChart:
    """Where a rectangular sheet's material plane rests: material point
    ``(u, v)`` at ``corner + u * axes[0] + v * axes[1]``, for ``u`` up to
    ``size[0]`` and ``v`` up to ``size[1]``, bent to a cylinder of
    ``radius`` about its middle line if given; ``spacing`` is its triangles'."""

    corner: tuple[float, float, float]
    axes: tuple[tuple[float, float, float], tuple[float, float, float]]
    size: tuple[float, float]
    spacing: float
    radius: float | None = None


@dataclass(frozen=True)
class Surface:
    """A triangle mesh that need not be closed: the rest shape of a sheet."""

    vertices: np.ndarray = field(repr=False)
    triangles: np.ndarray = field(repr=False)
    name: str = "surface"
    # A flat rectangle's place in space, for meshing it in material space:
    # the corner where material point (0, 0) rests, its two unit axes, its
    # width and depth along them and the spacing it was made with (None:
    # not a flat rectangle).
    chart: SheetChart | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "vertices", as_points("surface vertices", self.vertices))
        triangles = np.ascontiguousarray(self.triangles, dtype=np.int64)
        if triangles.ndim != 2 or triangles.shape[1] != 3 or len(triangles) == 0:
            raise ValueError(
                f"surface triangles must have shape (m, 3) with m > 0, got {triangles.shape}"
            )
        if triangles.min() < 0 or triangles.max() >= len(self.vertices):
            raise ValueError(
                f"surface triangles refer to vertices 0..{int(triangles.max())}, "
                f"but there are {len(self.vertices)} vertices"
            )
        object.__setattr__(self, "triangles", triangles)

    def to_mesh(self) -> trimesh.Trimesh:
        """The surface as a trimesh."""
        return trimesh.Trimesh(self.vertices, self.triangles, process=False)


class SolidView:
    """A solid of a running simulation, as it is now (``Simulation.solids``)."""

    def __init__(self, data: dict) -> None:
        self._data = data

    @property
    def name(self) -> str:
        """Its name, as given to the scene (or made from its kind and order)."""
        return self._data["name"]

    @property
    def kind(self) -> str:
        """``"deformable"``, ``"rigid"`` or ``"shell"``."""
        return self._data["kind"]

    def vertices(self) -> np.ndarray:
        """Positions of the simulation mesh's vertices (n, 3), m."""
        return self._data["vertices"]

    def velocities(self) -> np.ndarray:
        """Their velocities (n, 3), m/s."""
        return self._data["velocities"]

    def elements(self) -> np.ndarray:
        """Tetrahedra (m, 4) over ``vertices()``; empty for rigid bodies and sheets."""
        return self._data["elements"]

    def surface(self) -> trimesh.Trimesh:
        """The surface, its vertex ids stable while the topology does not change
        (for an elastic volume, the embedded boundary of its material). A
        burning sheet's carries its :meth:`burning` as vertex attributes
        (written into its PLY frames, for a renderer to char it)."""
        mesh = trimesh.Trimesh(
            self._data["surface_vertices"], self._data["surface_triangles"], process=False
        )
        for name, values in (self.burning() or {}).items():
            mesh.vertex_attributes[name] = values.astype(np.float32)
        return mesh

    def burning(self) -> dict[str, np.ndarray] | None:
        """A burning sheet's state per vertex (``None`` for a solid that does
        not burn): ``temperature`` (K), ``reaction`` (seconds since it
        ignited, 0 before), ``ignition_time`` (s, -1 before it ignites) and
        ``burnt`` (1 where the material is gone, else 0)."""
        rows = self._data.get("burning")
        if rows is None:
            return None
        burn_time = self._data.get("burn_time")
        reaction = rows[:, 1]
        return {
            "temperature": rows[:, 0],
            "reaction": reaction,
            "ignition_time": rows[:, 2],
            "burnt": (reaction > burn_time).astype(np.float64)
            if burn_time is not None
            else np.zeros(len(rows)),
        }

    def volume(self) -> float:
        """The volume its surface encloses, m^3 (0 for a sheet)."""
        return float(self._data["volume"])

    def mass(self) -> float:
        """Its mass, kg."""
        return float(self._data["mass"])

    def momentum(self) -> np.ndarray:
        """Its linear momentum (3,), kg m/s."""
        return np.asarray(self._data["momentum"], dtype=np.float64)

    def kinetic_energy(self) -> float:
        """Its kinetic energy, J (a rigid body's spin included)."""
        return float(self._data["kinetic_energy"])

    def __repr__(self) -> str:
        return (
            f"SolidView({self.kind} {self.name!r}, {len(self.vertices())} vertices, "
            f"{len(self._data['surface_triangles'])} surface triangles)"
        )


__all__ = ["Burn", "Cloth", "Elastic", "Rigid", "SolidView", "Surface"]
