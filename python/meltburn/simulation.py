"""Running a scene: stepping, fields, and runs that write frames and checkpoints."""

from __future__ import annotations

import hashlib
import logging
import math
import numbers
import time as wallclock
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh
from tqdm import tqdm

from . import _core, checkpoint, run_folder
from . import usd as usd_stage
from .errors import SceneError
from .output import (
    read_csv,
    write_csv,
    write_json,
    write_mesh,
    write_points,
    write_pvd,
    write_tetrahedra,
    write_vti,
)
from .scene import Scene, check_fps, frame_time
from .shapes import MeshData
from .solids import SolidView
from .vdb import VdbWriter, openvdb_python

log = logging.getLogger("meltburn")

# Smoke thinner than this is not drawn: the VDB velocity grid leaves it out.
VISIBLE_DENSITY = 1e-4


def fingerprint(spec_json: str, meshes: list[MeshData]) -> str:
    """A hash of everything that determines a run: the scene and its meshes."""
    digest = hashlib.sha256(spec_json.encode())
    for m in meshes:
        digest.update(np.ascontiguousarray(m.vertices, dtype=np.float64).tobytes())
        digest.update(np.ascontiguousarray(m.triangles, dtype=np.int64).tobytes())
    return digest.hexdigest()


@dataclass(frozen=True)
class RunSummary:
    """What ``Simulation.run`` did."""

    out: Path | None
    first_frame: int
    last_frame: int
    steps: int
    seconds: float


def _centred_velocity(fields: dict, dimension: int) -> list[np.ndarray]:
    """The MAC faces' velocity averaged to the cell centres, a component per axis."""
    components = [fields[f"velocity_{axis}"] for axis in "xyz"[:dimension]]
    return [
        0.5 * (np.take(u, range(u.shape[a] - 1), axis=a) + np.take(u, range(1, u.shape[a]), axis=a))
        for a, u in enumerate(components)
    ]


class Simulation:
    """A scene being simulated.

    >>> sim = Simulation(scene)
    >>> sim.step()              # one CFL-limited step; returns the dt taken
    >>> sim.run(frames=48, fps=24, out="out/plume")
    """

    def __init__(self, scene: Scene) -> None:
        if not isinstance(scene, Scene):
            raise TypeError(f"Simulation needs a meltburn.Scene, got {type(scene).__name__}")
        self.scene = scene
        spec_json, meshes = scene.spec_json()
        self._spec = spec_json
        self._fingerprint = fingerprint(spec_json, meshes)
        self._world = _core.World(spec_json, [(m.vertices, m.triangles) for m in meshes])
        if scene.heat_field is not None:
            self._world.set_heat_field(scene.heat_field)
        self.last_step: _core.StepReport | None = None
        self._melt_rows: list[dict[str, float]] = []
        self._burn_rows: list[dict[str, float]] = []
        self._stat_rows: list[dict[str, float]] = []

    @property
    def time(self) -> float:
        """Simulated time, s."""
        return self._world.time

    @property
    def steps(self) -> int:
        """Steps taken."""
        return self._world.steps

    def stable_dt(self) -> float:
        """The step the CFL condition and the scene's ``max_time_step`` allow now, s."""
        return self._world.stable_dt()

    def step(self, dt: float | None = None) -> float:
        """Advances by ``dt`` seconds, or by one CFL-limited step; returns the dt taken.

        ``dt`` may be at most the scene's ``max_time_step`` and 100 times the
        step the CFL condition allows (``stable_dt()``). A step that fails
        (``SolverError``) leaves the simulation as it was before it: retry
        with a shorter ``dt``, or save the state."""
        if dt is not None:
            if isinstance(dt, bool) or not isinstance(dt, numbers.Real):
                raise TypeError(f"dt must be a number of seconds, got {dt!r}")
            if not (math.isfinite(dt) and dt > 0):
                raise ValueError(f"dt must be a positive number of seconds, got {dt!r}")
        self.last_step = self._world.step(dt)
        return self.last_step.dt

    def fields(self) -> dict[str, np.ndarray]:
        """Copies of the fields, as numpy arrays indexed ``[i, j, k]``:
        ``velocity_x``/``_y``/``_z`` on the faces normal to each axis (one more
        entry along it), and per cell ``density``, ``temperature`` (K),
        ``pressure`` (Pa) and the obstacles' ``solid`` mask; for fire also the
        fuel's level set ``fuel_phi`` (m, negative in fuel) and the flame's
        ``emission`` in [0, 1]; for liquids ``liquid_phi`` instead of smoke,
        with ``liquid_temperature`` (K) when the liquid carries one, and
        ``temperature`` (K) when it does or the scene has heat regions: what
        a melting body would feel at each cell (the hottest heat region
        there, else the liquid's temperature in the liquid, else the ambient
        one)."""
        return dict(self._world.fields())

    def state(self) -> dict:
        """Everything needed to continue this simulation exactly."""
        return dict(self._world.state())

    def set_state(self, state: dict) -> None:
        """Continues from a state returned by ``state()`` for the same scene."""
        if not isinstance(state, dict):
            raise TypeError(
                f"state must be a dict as state() returns it, got {type(state).__name__}"
            )
        self._world.set_state(state)

    def liquid_volume(self) -> float:
        """The liquid's volume (area in 2D), droplets included, m^3; 0 without liquid."""
        return self._world.liquid_volume() or 0.0

    def fuel_volume(self) -> float:
        """The fire's unburnt fuel volume (area in 2D), m^3; 0 without fire."""
        return self._world.fuel_volume() or 0.0

    def set_divergence_band(self, band: object | None, rate: object | None = None) -> None:
        """Makes new fuel by divergence (Nguyen, Fedkiw and Jensen 2002): the cells
        where the level set ``band`` (per cell, m, negative inside) is negative
        become fuel, and the pressure solve gives them ``div u = rate`` (per cell
        or one number, 1/s: gas volume made per volume and second), which pushes
        the new fuel outward. Burning solids feed the fire this way. ``None``
        removes the band."""
        if band is None:
            if rate is not None:
                raise ValueError("a rate without a band: give the band level set too")
            self._world.set_divergence_band(None, None)
            return
        if rate is None:
            raise ValueError("the divergence band needs its rate (1/s)")
        band = np.ascontiguousarray(band, dtype=np.float32)
        rate_array = np.ascontiguousarray(np.broadcast_to(np.asarray(rate, np.float32), band.shape))
        self._world.set_divergence_band(band, rate_array)

    def liquid_surface(self) -> trimesh.Trimesh:
        """The liquid's surface as a closed triangle mesh (3D scenes)."""
        vertices, triangles = self._world.liquid_surface()
        return trimesh.Trimesh(vertices, triangles, process=False)

    def droplets(self, melt: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The droplets: positions (n, D), velocities (n, D) and radii (n,); with
        ``melt``, the melt droplets (liquid melted from solids still in flight,
        each a sphere of the volume it carries)."""
        return self._world.droplets(melt)

    def melted(self) -> dict[str, float] | None:
        """What melting has done so far, in m^3: ``solid_volume`` (the melting
        bodies' volume now), ``melted`` (their volume lost), ``released`` (what
        their released particles carried into the liquid) and ``liquid_gained``
        (the liquid's volume less its volume at the start); None when nothing
        melts."""
        return self._world.melt_report()

    def burnt(self) -> dict[str, float] | None:
        """What the burning sheets have burnt so far: ``mass`` (theirs at the
        start, kg), ``burnt_mass`` (kg), ``burnt_area`` (m^2) and ``fuel_made``
        (kg of fuel gas, the mass burnt times the yield; the fire's projection
        makes exactly this gas around the burning vertices). None when no
        sheet burns."""
        return self._world.burn_report()

    def burn_report(self) -> list[dict[str, float]]:
        """``burnt()`` at every frame ``run`` has written, as ``burn.csv``."""
        return list(self._burn_rows)

    def melt_report(self) -> list[dict[str, float]]:
        """The melting bookkeeping at every frame ``run`` has written (and those
        of the run it resumed): ``frame``, ``time`` and the volumes of
        ``melted()``, with ``difference`` = liquid gained - solid melted. The run
        writes the same rows to ``melt.csv``."""
        return list(self._melt_rows)

    def add_droplets(self, positions: object, velocities: object, radii: object) -> None:
        """Adds droplets of liquid (positions and velocities (n, D), radii (n,), SI)."""
        self._world.inject_droplets(
            np.ascontiguousarray(positions, dtype=np.float64),
            np.ascontiguousarray(velocities, dtype=np.float64),
            np.ascontiguousarray(radii, dtype=np.float32),
        )

    @property
    def solids(self) -> list[SolidView]:
        """The solids as they are now: elastic volumes, rigid bodies, then shells."""
        return [SolidView(data) for data in self._world.solids()]

    @property
    def fluid_active(self) -> bool:
        """Whether the fluid is simulated: a gas with no sources beside solids
        stays at rest, and is skipped."""
        return self._world.fluid_active

    def obstacle_mesh(self) -> trimesh.Trimesh | None:
        """One triangle mesh of all obstacles (3D scenes), or None."""
        if self.scene.dimension != 3 or not self.scene.obstacles:
            return None
        return trimesh.util.concatenate([o.to_mesh() for o in self.scene.obstacles])

    def run(
        self,
        frames: int,
        fps: float = 24,
        out: str | Path | None = None,
        resume: bool = False,
        overwrite: bool = False,
        progress: bool = True,
        vdb: bool | None = None,
        usd: bool | None = None,
    ) -> RunSummary:
        """Simulates up to frame ``frames`` at ``fps`` frames per second.

        With ``out``, writes per frame ``frame_NNNN.vti`` (smoke density and
        temperature; for fire also the fuel's level set ``fuel_phi`` and the
        ``flame`` emission in [0, 1]; for liquids the liquid's level set,
        and the felt ``temperature`` where ``fields()`` has one; velocity,
        pressure, obstacles),
        ``obstacles.ply`` (once: they do not move), for liquids ``frame_NNNN_liquid.ply`` (the
        surface) and ``frame_NNNN_droplets.ply`` (points with radius ``pscale``),
        for each solid ``frame_NNNN_solid_NAME.ply`` (its surface; vertex ids
        stay the same from frame to frame, except for a melting body, whose
        surface is remeshed as it recedes: each frame's mesh stands alone,
        matched to the body by NAME, and empty once it has melted away) and
        for elastic volumes
        ``frame_NNNN_solid_NAME.vtu`` (the tetrahedra, with velocities),
        the ParaView index ``fields.pvd``, ``scene.json``, ``stats.csv`` (a row
        per frame: see ``frame_stats``) and a checkpoint in
        ``checkpoint/``; and ``frame_NNNN.vdb`` (density and temperature, and
        for fire ``flame`` and the ``fuel`` level set, for Blender and Houdini)
        when ``vdb`` is True, or by default when OpenVDB's writer is installed
        (see ``meltburn.vdb``); at the end, ``run.usdc``, one USD stage of
        every frame in the folder (see ``meltburn.usd``), when ``usd`` is True
        or by default when ``usd-core`` is installed. A folder holding another
        run is refused unless
        ``resume`` (continue from its last checkpoint, giving the same frames as an
        uninterrupted run) or ``overwrite``. A scene of solids in still air
        writes no volumes. Ctrl-C stops between steps; what was
        written stays consistent and the run can be resumed.
        """
        if isinstance(frames, bool) or not isinstance(frames, int) or frames < 1:
            raise ValueError(f"frames must be a positive integer, got {frames!r}")
        fps = check_fps(fps)
        if usd and not usd_stage.available():
            raise SceneError(
                "a USD stage was asked for, but Pixar's USD Python module is not installed: "
                "pip install usd-core"
            )
        if out is not None and not isinstance(out, str | Path):
            raise TypeError(f"out must be a folder's path (str or Path), got {out!r}")
        if isinstance(out, str) and not out.strip():
            raise ValueError("out must name a folder, got an empty path")
        root = None if out is None else Path(out)
        # A simulation already advanced by hand continues with the next frame.
        first = 1
        while frame_time(first, fps) <= self.time:
            first += 1
        if first > frames and not resume:
            raise ValueError(
                f"frames={frames} asks for nothing: the simulation is already at "
                f"t = {self.time:.6g} s, past frame {first - 1} at {fps:g} frames per second; "
                f"ask for frames beyond {first - 1}"
            )
        if root is not None:
            run_folder.prepare(root, resume=resume, overwrite=overwrite)
            if resume:
                first = self._resume(root, fps)
            write_json(
                root / "scene.json",
                {
                    "meltburn_version": _core.__version__,
                    "fingerprint": self._fingerprint,
                    "fps": fps,
                    "frames": frames,
                    "parameters": self.scene.parameters,
                    "camera": self.scene.camera,
                    "scene": self.scene.spec()[0],
                },
            )
        if root is not None:
            obstacles = self.obstacle_mesh()
            if obstacles is not None:
                # The obstacles do not move: one file serves every frame.
                write_mesh(root / run_folder.OBSTACLES, obstacles)
        vdb_writer = self._vdb_writer(vdb) if root is not None else None
        started = wallclock.perf_counter()
        steps_before = self.steps
        bar = tqdm(
            total=frames,
            initial=first - 1,
            unit="frame",
            disable=not progress,
            dynamic_ncols=True,
            desc=root.name if root is not None else "meltburn",
        )
        frame = first - 1
        try:
            for frame in range(first, frames + 1):
                target = frame_time(frame, fps)
                while self.time < target:
                    self.last_step = self._world.step_toward(target)
                    report = self.last_step
                    status = {"t": f"{report.time:.3f}s", "dt": f"{report.dt:.2e}"}
                    if report.solver != "none":
                        status["cg"] = report.iterations
                    if report.solid_substeps:
                        status["newton"] = report.solid_iterations
                    bar.set_postfix(status, refresh=False)
                fields = self._world.fields() if self.fluid_active else None
                dimension = self.scene.dimension
                centred = None if fields is None else _centred_velocity(fields, dimension)
                self._record_melt(root, frame, fps)
                self._record_stats(root, frame, fps, centred)
                if root is not None:
                    self._write_frame(root, frame, fps, vdb_writer, fields, centred)
                    checkpoint.save(root, frame, self.state(), self._fingerprint, fps)
                bar.update(1)
        except KeyboardInterrupt:
            bar.close()
            done = frame - 1
            where = f" in {root}" if root is not None else ""
            log.warning("interrupted after frame %d%s; continue with --resume", done, where)
            raise
        finally:
            if vdb_writer is not None:
                vdb_writer.close()
        bar.close()
        if root is not None:
            self._write_stage(root, usd)
        return RunSummary(
            out=root,
            first_frame=first,
            last_frame=frames,
            steps=self.steps - steps_before,
            seconds=wallclock.perf_counter() - started,
        )

    @staticmethod
    def _write_stage(root: Path, usd: bool | None) -> None:
        """The run's USD stage: of every frame in the folder (a resumed run's
        included); none, and no stale one, where ``usd`` is False. A stage
        asked for by default that cannot be written is a warning, not the
        run's failure."""
        if usd is False or (usd is None and not usd_stage.available()):
            (root / usd_stage.STAGE).unlink(missing_ok=True)
            return
        try:
            usd_stage.write_stage(root)
        except Exception as error:  # USD raises its own Tf.ErrorException
            if usd:
                raise
            log.warning("the run's USD stage was not written: %s", error)

    def _record_melt(self, root: Path | None, frame: int, fps: float) -> None:
        report = self.melted()
        if report is not None:
            row = {"frame": float(frame), "time": frame_time(frame, fps), **report}
            row["difference"] = report["liquid_gained"] - report["melted"]
            self._melt_rows = [r for r in self._melt_rows if r["frame"] < frame] + [row]
            if root is not None:
                write_csv(root / run_folder.MELT_REPORT, self._melt_rows)
        burnt = self.burnt()
        if burnt is not None:
            row = {"frame": float(frame), "time": frame_time(frame, fps), **burnt}
            self._burn_rows = [r for r in self._burn_rows if r["frame"] < frame] + [row]
            if root is not None:
                write_csv(root / run_folder.BURN_REPORT, self._burn_rows)

    def frame_stats(self) -> list[dict[str, float]]:
        """A row per frame ``run`` has simulated: ``frame``, ``time`` (s),
        ``steps`` (taken since the start), ``max_fluid_speed`` (the fastest
        cell-centred fluid velocity, m/s; 0 without a fluid) and
        ``max_solid_speed`` (the fastest solid vertex, m/s). ``run(out=...)``
        writes the same rows to ``stats.csv``."""
        return list(self._stat_rows)

    def _record_stats(
        self, root: Path | None, frame: int, fps: float, centred: list[np.ndarray] | None
    ) -> None:
        fluid = 0.0
        if centred is not None:
            squared = sum(np.square(c, dtype=np.float64) for c in centred)
            fluid = float(np.sqrt(np.max(squared)))
        solid = 0.0
        for view in self.solids:
            velocities = view.velocities()
            if len(velocities):
                solid = max(solid, float(np.sqrt(np.max(np.sum(velocities**2, axis=1)))))
        row = {
            "frame": float(frame),
            "time": frame_time(frame, fps),
            "steps": float(self.steps),
            "max_fluid_speed": fluid,
            "max_solid_speed": solid,
        }
        self._stat_rows = [r for r in self._stat_rows if r["frame"] < frame] + [row]
        if root is not None:
            write_csv(root / run_folder.STATS, self._stat_rows)

    @staticmethod
    def _rows_until(path: Path, frame: int) -> list[dict[str, float]]:
        """The rows of a per-frame report up to ``frame`` (none if it cannot
        be read: it starts again)."""
        if not path.exists():
            return []
        try:
            rows = read_csv(path)
        except (ValueError, OSError) as error:
            log.warning("%s cannot be read (%s): it starts again", path.name, error)
            rows = []
        return [r for r in rows if r.get("frame", math.inf) <= frame]

    def _resume(self, root: Path, fps: float) -> int:
        recorded = run_folder.recorded_fingerprint(root)
        if recorded is not None and recorded != self._fingerprint:
            raise SceneError(
                f"cannot resume in {root}: its frames were written by a different scene "
                f"(the scene or its meshes changed); use --overwrite to start again"
            )
        frames = checkpoint.complete(root)
        if not frames:
            log.info("no checkpoint in %s: starting from the beginning", root)
            return 1
        frame, state = checkpoint.load(checkpoint.folder(root, frames[-1]), self._fingerprint, fps)
        self.set_state(state)
        self._melt_rows = self._rows_until(root / run_folder.MELT_REPORT, frame)
        self._burn_rows = self._rows_until(root / run_folder.BURN_REPORT, frame)
        self._stat_rows = self._rows_until(root / run_folder.STATS, frame)
        log.info("resuming %s after frame %d (t = %.4f s)", root, frame, self.time)
        return frame + 1

    def _vdb_writer(self, wanted: bool | None) -> VdbWriter | None:
        if wanted is False:
            return None
        if self.scene.dimension != 3:
            if wanted:
                raise ValueError("OpenVDB output is for 3D scenes")
            return None
        python = openvdb_python()
        if python is None:
            if wanted:
                raise SceneError(
                    "OpenVDB output was asked for, but no Python with OpenVDB's pyopenvdb "
                    "module was found; install it (Debian/Ubuntu: apt install python3-openvdb) "
                    "or set MELTBURN_OPENVDB_PYTHON to an interpreter that has it"
                )
            log.info("OpenVDB's writer is not installed: writing .vti volumes only")
            return None
        return VdbWriter(python)

    def _write_frame(
        self,
        root: Path,
        frame: int,
        fps: float,
        vdb_writer: VdbWriter | None,
        fields: dict | None,
        centred: list[np.ndarray] | None,
    ) -> None:
        name = f"frame_{frame:04d}"
        for solid in self.solids:
            write_mesh(root / f"{name}_solid_{solid.name}.ply", solid.surface())
            if solid.kind == "deformable":
                write_tetrahedra(
                    root / f"{name}_solid_{solid.name}.vtu",
                    solid.vertices(),
                    solid.elements(),
                    {"velocity": solid.velocities()},
                )
        if fields is None or centred is None:
            return
        dimension = self.scene.dimension
        centred = list(centred)
        while len(centred) < 3:
            centred.append(np.zeros_like(centred[0]))
        liquid = "liquid_phi" in fields
        fire = "fuel_phi" in fields
        cells = {
            "velocity": np.stack(centred, axis=-1).astype(np.float32),
            "pressure": fields["pressure"].astype(np.float32),
            "solid": fields["solid"].astype(np.uint8),
            "obstacle_distance": fields["obstacle_distance"],
        }
        if liquid:
            cells["liquid_phi"] = fields["liquid_phi"]
            if "temperature" in fields:
                cells["temperature"] = fields["temperature"]
        else:
            cells["density"] = fields["density"]
            cells["temperature"] = fields["temperature"]
        if fire:
            cells["fuel_phi"] = fields["fuel_phi"]
            cells["flame"] = fields["emission"]
        write_vti(root / f"{name}.vti", cells, self.scene.lower, self.scene.dx)
        if vdb_writer is not None:
            if liquid:
                # A level set, in the narrow band the solver keeps (about 5 cells).
                band = 5.0 * self.scene.dx
                grids = {"surface": (np.clip(cells["liquid_phi"], -band, band), band, "level set")}
            else:
                ambient = self.scene.gas.ambient_temperature
                grids = {
                    "density": (cells["density"], 0.0, "fog volume"),
                    "temperature": (cells["temperature"], ambient, "unknown"),
                }
                if fire:
                    band = 5.0 * self.scene.dx
                    grids["flame"] = (cells["flame"], 0.0, "fog volume")
                    grids["fuel"] = (np.clip(cells["fuel_phi"], -band, band), band, "level set")
            # The cell-centred velocity, for motion blur, where there is
            # something to see move (elsewhere the background keeps the
            # grid sparse).
            if liquid:
                seen = cells["liquid_phi"] < 5.0 * self.scene.dx
            else:
                seen = cells["density"] > VISIBLE_DENSITY
                if fire:
                    seen |= cells["flame"] > 0.0
            moving = np.where(seen[..., None], cells["velocity"], np.float32(0.0))
            grids["velocity"] = (moving.astype(np.float32), (0.0, 0.0, 0.0), "velocity")
            vdb_writer.write(root / f"{name}.vdb", grids, self.scene.lower, self.scene.dx)
        if liquid and dimension == 3:
            write_mesh(root / f"{name}_liquid.ply", self.liquid_surface())
        if liquid:
            positions, velocities, radii = self.droplets()
            write_points(
                root / f"{name}_droplets.ply", positions, {"pscale": radii, "v": velocities}
            )
        if self.scene.has_melting:
            positions, velocities, radii = self.droplets(melt=True)
            write_points(root / f"{name}_melt.ply", positions, {"pscale": radii, "v": velocities})
        write_pvd(
            root / run_folder.INDEX,
            [(frame_time(f, fps), f"frame_{f:04d}.vti") for f in range(1, frame + 1)],
        )
