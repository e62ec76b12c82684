"""A table of bad input over the whole Python API and the CLI: each case must
raise the stated exception, at once, with a message that names the value at
fault (its parameter's name, or the value itself)."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
from collections.abc import Callable

import numpy as np
import pytest

import meltburn as mb
from meltburn import shapes

BOX = shapes.box((0.4, 0.4, 0.4), (0.6, 0.6, 0.6))


def scene(**kwargs) -> mb.Scene:
    return mb.Scene((0, 0, 0), (1, 1, 1), kwargs.pop("resolution", 8), **kwargs)


def smoke_sim() -> mb.Simulation:
    s = scene()
    s.add_smoke_source(shapes.box((0.4, 0, 0.4), (0.6, 0.2, 0.6)), temperature=600)
    return mb.Simulation(s)


def liquid_sim() -> mb.Simulation:
    s = scene(walls="closed")
    s.add_liquid(shapes.box((0, 0, 0), (1, 0.5, 1)))
    return mb.Simulation(s)


def material_mesh() -> mb.mesh.MaterialMesh:
    return mb.mesh.red_green(shapes.sphere((0, 0, 0), 0.5), spacing=0.25, levels=1)


Case = tuple[str, Callable[[], object], type[BaseException], str]

# The values that no numeric parameter takes, and what the message says of each.
_NOT_NUMBERS: list[tuple[str, object, type[BaseException]]] = [
    ("nan", math.nan, ValueError),
    ("inf", math.inf, ValueError),
    ("text", "1.0", TypeError),
    ("bool", True, ValueError),
]


def _parameter_cases() -> list[Case]:
    """Every numeric field of every material and fluid, given each value that
    is not a number: the message names the field."""
    cases: list[Case] = []
    for cls in (mb.Gas, mb.Liquid, mb.Fire, mb.Elastic, mb.Cloth, mb.Rigid):
        for field in dataclasses.fields(cls):
            if not str(field.type).startswith(("float", "int")):
                continue
            for label, value, error in _NOT_NUMBERS:
                cases.append(
                    (
                        f"{cls.__name__}.{field.name}={label}",
                        lambda cls=cls, name=field.name, value=value: cls(**{name: value}),
                        error,
                        field.name,
                    )
                )
    return cases


def _range_cases() -> list[Case]:
    """Numbers out of each parameter's range."""
    out_of_range = [
        (mb.Gas, "ambient_temperature", -1.0),
        (mb.Gas, "thermal_expansion", -1e-3),
        (mb.Gas, "thermal_expansion", 1e30),
        (mb.Gas, "smoke_weight", -1.0),
        (mb.Gas, "vorticity", -1.0),
        (mb.Gas, "density", 0.0),
        (mb.Gas, "tolerance", 0.0),
        (mb.Gas, "max_iterations", -1),
        (mb.Gas, "max_iterations", 10**30),
        (mb.Liquid, "density", -1000.0),
        (mb.Liquid, "particles_per_cell", 0),
        (mb.Liquid, "particles_per_cell", 10**9),
        (mb.Liquid, "reinitialize_every", 0),
        (mb.Liquid, "seed", -1),
        (mb.Fire, "flame_speed", -0.5),
        (mb.Fire, "fuel_density", 0.0),
        (mb.Fire, "burnt_density", -1.0),
        (mb.Fire, "max_temperature", -5.0),
        (mb.Fire, "cooling", -1.0),
        (mb.Fire, "reinitialize_every", 0),
        (mb.Elastic, "youngs_modulus", 0.0),
        (mb.Elastic, "poisson_ratio", 0.5),
        (mb.Elastic, "poisson_ratio", -1.5),
        (mb.Elastic, "density", -1.0),
        (mb.Elastic, "mass_damping", -1.0),
        (mb.Cloth, "youngs_modulus", -1.0),
        (mb.Cloth, "thickness", 0.0),
        (mb.Cloth, "density", 0.0),
        (mb.Cloth, "bending_stiffness", -1.0),
        (mb.Cloth, "compression", -0.5),
        (mb.Rigid, "density", -1.0),
        (mb.Rigid, "restitution", 1.5),
        (mb.Rigid, "friction", -0.1),
    ]
    return [
        (
            f"{cls.__name__}.{name}={value!r}",
            lambda cls=cls, name=name, value=value: cls(**{name: value}),
            ValueError,
            name,
        )
        for cls, name, value in out_of_range
    ]


def _choice_cases() -> list[Case]:
    return [
        ("Gas.advection", lambda: mb.Gas(advection="upwind"), ValueError, "upwind"),
        ("Gas.solver", lambda: mb.Gas(solver="jacobi"), ValueError, "jacobi"),
        ("Liquid.advection", lambda: mb.Liquid(advection="rk9"), ValueError, "rk9"),
        ("Liquid.level_set", lambda: mb.Liquid(level_set="eno9"), ValueError, "eno9"),
    ]


def _scene_cases() -> list[Case]:
    return [
        ("lower=nan", lambda: mb.Scene((math.nan, 0, 0), (1, 1, 1), 8), ValueError, "lower"),
        ("upper<lower", lambda: mb.Scene((0, 0, 0), (1, -1, 1), 8), ValueError, "upper"),
        ("upper 2D for 3D", lambda: mb.Scene((0, 0, 0), (1, 1), 8), ValueError, "upper"),
        ("lower 4D", lambda: mb.Scene((0, 0, 0, 0), (1, 1, 1, 1), 8), ValueError, "lower"),
        ("lower text", lambda: mb.Scene("abc", (1, 1, 1), 8), TypeError, "lower"),
        ("resolution=2.5", lambda: scene(resolution=2.5), ValueError, "2.5"),
        ("resolution=0", lambda: scene(resolution=0), ValueError, "resolution"),
        ("resolution=-8", lambda: scene(resolution=-8), ValueError, "resolution"),
        ("resolution=(8, 8)", lambda: scene(resolution=(8, 8)), ValueError, "resolution"),
        ("resolution=(8, 8, 0)", lambda: scene(resolution=(8, 8, 0)), ValueError, "resolution"),
        ("resolution=(8, 8, 2.5)", lambda: scene(resolution=(8, 8, 2.5)), ValueError, "2.5"),
        ("resolution='8'", lambda: scene(resolution="8"), ValueError, "'8'"),
        ("resolution=True", lambda: scene(resolution=True), ValueError, "True"),
        ("resolution=4096", lambda: mb.Simulation(scene(resolution=4096)), mb.SceneError, "memory"),
        ("walls='half'", lambda: scene(walls="half"), ValueError, "half"),
        ("walls side", lambda: scene(walls={"w+": "open"}), ValueError, "w+"),
        ("walls kind", lambda: scene(walls={"x+": "porous"}), ValueError, "porous"),
        ("gravity=()", lambda: scene(gravity=()), ValueError, "gravity"),
        ("gravity=nan", lambda: scene(gravity=(0, math.nan, 0)), ValueError, "gravity"),
        ("cfl=0", lambda: scene(cfl=0), ValueError, "cfl"),
        ("cfl=nan", lambda: scene(cfl=math.nan), ValueError, "cfl"),
        ("max_time_step=-1", lambda: scene(max_time_step=-1), ValueError, "max_time_step"),
        (
            "max_steps_per_frame=0",
            lambda: scene(max_steps_per_frame=0),
            ValueError,
            "max_steps_per_frame",
        ),
        (
            "max_steps_per_frame=2.5",
            lambda: scene(max_steps_per_frame=2.5),
            ValueError,
            "max_steps_per_frame",
        ),
        ("wall_friction=-1", lambda: scene(wall_friction=-1), ValueError, "wall_friction"),
        ("gas type", lambda: scene(gas="air"), TypeError, "gas"),
        ("liquid type", lambda: scene(liquid=1000), TypeError, "liquid"),
        ("fire type", lambda: scene(fire={}), TypeError, "fire"),
    ]


def _shape_cases() -> list[Case]:
    return [
        ("sphere radius<0", lambda: shapes.sphere((0, 0, 0), -1), ValueError, "radius"),
        ("sphere radius nan", lambda: shapes.sphere((0, 0, 0), math.nan), ValueError, "radius"),
        ("sphere centre nan", lambda: shapes.sphere((0, math.nan, 0), 1), ValueError, "center"),
        ("sphere centre 4D", lambda: shapes.sphere((0, 0, 0, 0), 1), ValueError, "center"),
        ("box inverted", lambda: shapes.box((1, 1, 1), (0, 0, 0)), ValueError, "upper"),
        ("box mixed", lambda: shapes.box((0, 0), (1, 1, 1)), ValueError, "upper"),
        ("cylinder height", lambda: shapes.cylinder((0, 0, 0), 1, height=0), ValueError, "height"),
        ("cylinder axis", lambda: shapes.cylinder((0, 0, 0), 1, 1, axis="w"), ValueError, "'w'"),
        ("torus minor>major", lambda: shapes.torus((0, 0, 0), 0.1, 0.2), ValueError, "minor"),
        ("torus nan", lambda: shapes.torus((0, 0, 0), math.nan, 0.1), ValueError, "major"),
        ("capsule radius", lambda: shapes.capsule((0, 0, 0), (1, 0, 0), 0), ValueError, "radius"),
        ("polygon 2 points", lambda: shapes.polygon([(0, 0), (1, 1)]), ValueError, "polygon"),
        (
            "polygon nan",
            lambda: shapes.polygon([(0, 0), (1, math.nan), (1, 0)]),
            ValueError,
            "polygon",
        ),
        ("union of text", lambda: shapes.union("sphere"), TypeError, "'sphere'"),
        ("union of nothing", lambda: shapes.union(), ValueError, "union"),
        (
            "union 2D and 3D",
            lambda: shapes.union(BOX, shapes.disk((0, 0), 1)),
            ValueError,
            "2D and 3D",
        ),
        ("difference of number", lambda: shapes.difference(BOX, 3), TypeError, "3"),
        ("mesh missing", lambda: shapes.mesh("/no/such/mesh.obj"), ValueError, "/no/such/mesh.obj"),
        ("mesh folder", lambda: shapes.mesh("/tmp"), ValueError, "is a folder"),
        ("mesh of number", lambda: shapes.mesh(42), TypeError, "mesh"),
        ("mesh triangles", lambda: shapes.mesh((np.eye(3), [[0, 1]])), ValueError, "triangles"),
        ("mesh scale", lambda: shapes.mesh((np.eye(3), [[0, 1, 2]]), scale=0), ValueError, "scale"),
        ("surface index", lambda: shapes.surface((np.eye(3), [[0, 1, 7]])), ValueError, "7"),
        (
            "surface float faces",
            lambda: shapes.surface((np.eye(3), [[0.0, 1.5, 2.0]])),
            ValueError,
            "triangles",
        ),
        (
            "surface nan",
            lambda: shapes.surface((np.full((3, 3), np.nan), [[0, 1, 2]])),
            ValueError,
            "surface vertices",
        ),
        (
            "sheet spacing",
            lambda: shapes.sheet((0, 0, 0), (1, 1), spacing=0),
            ValueError,
            "spacing",
        ),
        (
            "sheet normal",
            lambda: shapes.sheet((0, 0, 0), (1, 1), 0.1, normal="q"),
            ValueError,
            "'q'",
        ),
    ]


def _part_cases() -> list[Case]:
    def add(method: str, *args, **kwargs) -> Callable[[], object]:
        return lambda: getattr(scene(), method)(*args, **kwargs)

    outside = shapes.sphere((5, 5, 5), 0.1)
    sheet = shapes.sheet((0.5, 0.5, 0.5), (0.4, 0.4), spacing=0.05)
    return [
        (
            "obstacle outside",
            lambda: mb.Simulation(_with(add_obstacle=outside)),
            mb.SceneError,
            "obstacles[0]",
        ),
        ("obstacle 2D in 3D", add("add_obstacle", shapes.disk((0, 0), 1)), ValueError, "is 2D"),
        ("obstacle text", add("add_obstacle", "ball"), TypeError, "'ball'"),
        (
            "smoke temperature nan",
            add("add_smoke_source", BOX, temperature=math.nan),
            ValueError,
            "temperature",
        ),
        ("smoke density<0", add("add_smoke_source", BOX, density=-1), ValueError, "density"),
        (
            "smoke velocity 2D",
            add("add_smoke_source", BOX, velocity=(0, 1)),
            ValueError,
            "velocity",
        ),
        ("fuel rate<0", add("add_fuel_source", BOX, rate=-1), ValueError, "rate"),
        ("fuel rate nan", add("add_fuel_source", BOX, rate=math.nan), ValueError, "rate"),
        (
            "liquid source velocity",
            add("add_liquid_source", BOX, velocity=(0, math.inf, 0)),
            ValueError,
            "velocity",
        ),
        (
            "rigid material type",
            add("add_rigid", BOX, material=mb.Elastic()),
            TypeError,
            "material",
        ),
        (
            "rigid velocity nan",
            add("add_rigid", BOX, velocity=(math.nan, 0, 0)),
            ValueError,
            "velocity",
        ),
        ("rigid max_step 0", add("add_rigid", BOX, max_step=0), ValueError, "max_step"),
        ("rigid coupling", add("add_rigid", BOX, coupling="both"), ValueError, "both"),
        ("rigid name", add("add_rigid", BOX, name="a b"), ValueError, "a b"),
        ("deformable spacing 0", add("add_deformable", BOX, spacing=0), ValueError, "spacing"),
        ("deformable levels -1", add("add_deformable", BOX, levels=-1), ValueError, "levels"),
        (
            "deformable material",
            add("add_deformable", BOX, material=mb.Rigid()),
            TypeError,
            "material",
        ),
        (
            "deformable pinned nowhere",
            lambda: mb.Simulation(
                _with(add_deformable=BOX, pinned=shapes.sphere((0.9,) * 3, 0.01))
            ),
            mb.SceneError,
            "pinned",
        ),
        ("shell of shape", add("add_shell", BOX), TypeError, "surface"),
        ("shell pinned index", add("add_shell", sheet, pinned=[10**6]), ValueError, "1000000"),
        (
            "shell newton 0",
            add("add_shell", sheet, newton_iterations=0),
            ValueError,
            "newton_iterations",
        ),
        ("shell material", add("add_shell", sheet, material=mb.Rigid()), TypeError, "material"),
        ("duplicate names", lambda: _twice("add_rigid", BOX, name="cube"), ValueError, "cube"),
    ]


def _with(**parts: object) -> mb.Scene:
    s = scene()
    pinned = parts.pop("pinned", None)
    for method, shape in parts.items():
        if method == "add_deformable":
            s.add_deformable(shape, spacing=0.1, pinned=pinned)
        else:
            getattr(s, method)(shape)
    return s


def _twice(method: str, shape: object, **kwargs: object) -> None:
    s = scene()
    getattr(s, method)(shape, **kwargs)
    getattr(s, method)(shape, **kwargs)


def _simulation_cases() -> list[Case]:
    return [
        ("Simulation of dict", lambda: mb.Simulation({}), TypeError, "Scene"),
        ("step dt=0", lambda: smoke_sim().step(0), ValueError, "dt"),
        ("step dt=-1", lambda: smoke_sim().step(-1), ValueError, "dt"),
        ("step dt=nan", lambda: smoke_sim().step(math.nan), ValueError, "dt"),
        ("step dt='0.1'", lambda: smoke_sim().step("0.1"), TypeError, "'0.1'"),
        ("step dt=1e3", lambda: smoke_sim().step(1e3), mb.SceneError, "max_time_step"),
        ("step dt=1e300", lambda: smoke_sim().step(1e300), mb.SceneError, "1.000e300"),
        ("run frames=0", lambda: smoke_sim().run(frames=0), ValueError, "frames"),
        ("run frames=2.5", lambda: smoke_sim().run(frames=2.5), ValueError, "2.5"),
        ("run fps=0", lambda: smoke_sim().run(frames=1, fps=0), ValueError, "fps"),
        ("run fps=nan", lambda: smoke_sim().run(frames=1, fps=math.nan), ValueError, "fps"),
        ("run out=''", lambda: smoke_sim().run(frames=1, out=""), ValueError, "out"),
        ("run out=123", lambda: smoke_sim().run(frames=1, out=123), TypeError, "123"),
        ("run past frames", _run_past, ValueError, "frames=1"),
        ("set_state {}", lambda: smoke_sim().set_state({}), ValueError, "time"),
        ("set_state list", lambda: smoke_sim().set_state([1, 2]), TypeError, "state"),
        ("set_state time nan", lambda: _state_with(time=math.nan), ValueError, "time"),
        ("set_state time<0", lambda: _state_with(time=-1.0), ValueError, "time"),
        ("set_state density nan", lambda: _state_with(density=np.nan), ValueError, "density"),
        (
            "set_state density shape",
            lambda: _state_with(density_shape=(2, 2, 2)),
            ValueError,
            "density",
        ),
        (
            "droplet nan",
            lambda: liquid_sim().add_droplets([[np.nan, 0.5, 0.5]], [[0, 0, 0]], [0.01]),
            ValueError,
            "droplet",
        ),
        (
            "droplet radius 1e30",
            lambda: liquid_sim().add_droplets([[0.5, 0.8, 0.5]], [[0, 0, 0]], [1e30]),
            ValueError,
            "radius",
        ),
        (
            "droplet radius 0",
            lambda: liquid_sim().add_droplets([[0.5, 0.8, 0.5]], [[0, 0, 0]], [0.0]),
            ValueError,
            "radius",
        ),
        (
            "droplet outside",
            lambda: liquid_sim().add_droplets([[5, 0.8, 0.5]], [[0, 0, 0]], [0.01]),
            ValueError,
            "domain",
        ),
        (
            "droplet counts",
            lambda: liquid_sim().add_droplets([[0.5, 0.8, 0.5]], [], [0.01]),
            ValueError,
            "velocities",
        ),
        (
            "droplets in smoke",
            lambda: smoke_sim().add_droplets([[0.5, 0.8, 0.5]], [[0, 0, 0]], [0.01]),
            ValueError,
            "liquid",
        ),
        (
            "divergence band shape",
            lambda: smoke_sim().set_divergence_band(np.zeros((2, 2))),
            ValueError,
            "band",
        ),
    ]


def _run_past() -> None:
    sim = smoke_sim()
    for _ in range(30):
        sim.step()
    sim.run(frames=1, progress=False)


def _state_with(
    time: float | None = None,
    density: float | None = None,
    density_shape: tuple[int, ...] | None = None,
) -> None:
    sim = smoke_sim()
    state = sim.state()
    if time is not None:
        state["time"] = time
    if density is not None:
        state["density"] = np.full_like(state["density"], density)
    if density_shape is not None:
        state["density"] = np.zeros(density_shape, dtype=state["density"].dtype)
    sim.set_state(state)


def _mesh_cases() -> list[Case]:
    return [
        (
            "bcc huge",
            lambda: mb.mesh.bcc_lattice((0, 0, 0), (10**5,) * 3, 1e-3),
            ValueError,
            "memory",
        ),
        (
            "bcc cells 0",
            lambda: mb.mesh.bcc_lattice((0, 0, 0), (0, 2, 2), 0.1),
            ValueError,
            "cells",
        ),
        (
            "bcc cells 2.5",
            lambda: mb.mesh.bcc_lattice((0, 0, 0), (2.5, 2, 2), 0.1),
            ValueError,
            "2.5",
        ),
        (
            "bcc spacing nan",
            lambda: mb.mesh.bcc_lattice((0, 0, 0), (2, 2, 2), math.nan),
            ValueError,
            "spacing",
        ),
        ("bcs lower 3D", lambda: mb.mesh.bcs_lattice((0, 0, 0), (2, 2), 0.1), ValueError, "lower"),
        (
            "red_green levels 21",
            lambda: mb.mesh.red_green(BOX, 0.1, levels=21),
            ValueError,
            "levels",
        ),
        ("red_green band<0", lambda: mb.mesh.red_green(BOX, 0.1, band=-1), ValueError, "band"),
        ("red_green text", lambda: mb.mesh.red_green("box", 0.1), ValueError, "'box'"),
        ("red_green spacing 0", lambda: mb.mesh.red_green(BOX, 0), ValueError, "spacing"),
        ("erode speed<0", lambda: material_mesh().erode(-1.0, 0.1), ValueError, "speed"),
        ("erode dt 0", lambda: material_mesh().erode(1.0, 0), ValueError, "dt"),
        ("erode speeds count", lambda: material_mesh().erode(np.ones(3), 0.1), ValueError, "speed"),
        (
            "seed per_cell 1e12",
            lambda: material_mesh().seed_particles(0.1, per_cell=1e12),
            ValueError,
            "per_cell",
        ),
        (
            "seed per_cell 0",
            lambda: material_mesh().seed_particles(0.1, per_cell=0),
            ValueError,
            "per_cell",
        ),
        (
            "seed fluid_dx nan",
            lambda: material_mesh().seed_particles(math.nan),
            ValueError,
            "fluid_dx",
        ),
    ]


def _levelset_cases() -> list[Case]:
    phi = mb.levelset.from_function(lambda x, y: np.hypot(x - 0.5, y - 0.5) - 0.2, (20, 20), 0.05)
    return [
        ("reinitialize 1D", lambda: mb.levelset.reinitialize(np.zeros(5), 0.1), ValueError, "phi"),
        ("reinitialize dx 0", lambda: mb.levelset.reinitialize(phi, 0), ValueError, "dx"),
        (
            "reinitialize nan",
            lambda: mb.levelset.reinitialize(np.full((8, 8), np.nan), 0.1),
            ValueError,
            "phi",
        ),
        (
            "advect scheme",
            lambda: mb.levelset.advect(phi, _faces(phi), 0.1, 0.05, scheme="eno9"),
            ValueError,
            "eno9",
        ),
        (
            "advect faces shape",
            lambda: mb.levelset.advect(phi, [np.zeros((3, 3))] * 2, 0.1, 0.05),
            ValueError,
            "velocity",
        ),
        (
            "advect dt nan",
            lambda: mb.levelset.advect(phi, _faces(phi), math.nan, 0.05),
            ValueError,
            "dt",
        ),
        ("pls band 0", lambda: mb.ParticleLevelSet(phi, 0.05, band=0), ValueError, "band"),
        (
            "pls particles 0",
            lambda: mb.ParticleLevelSet(phi, 0.05, particles_per_cell=0),
            ValueError,
            "particles_per_cell",
        ),
        ("pressure dx", lambda: mb.pressure.solve(_faces(phi), dx=0), ValueError, "dx"),
        (
            "pressure solver",
            lambda: mb.pressure.solve(_faces(phi), dx=0.1, solver="lu"),
            ValueError,
            "lu",
        ),
        (
            "pls particles 1e9",
            lambda: mb.ParticleLevelSet(phi, 0.05, particles_per_cell=10**9),
            ValueError,
            "particles_per_cell",
        ),
        ("pls step dt 1e9", _pls_step_too_long, ValueError, "dt"),
        (
            "advect dt 1e9",
            lambda: mb.levelset.advect(phi, [f + 1 for f in _faces(phi)], 1e9, 0.05),
            ValueError,
            "dt",
        ),
        (
            "pressure max_iterations 1e12",
            lambda: mb.pressure.solve(_faces(phi), dx=0.1, max_iterations=10**12),
            ValueError,
            "max_iterations",
        ),
        (
            "Gas max_iterations 1e9",
            lambda: mb.Gas(max_iterations=10**9),
            ValueError,
            "max_iterations",
        ),
        (
            "from_function huge",
            lambda: mb.levelset.from_function(lambda x, y, z: x, (10**5,) * 3, 0.01),
            ValueError,
            "100000x100000x100000",
        ),
        (
            "from_function cells",
            lambda: mb.levelset.from_function(lambda x, y: x, (10, 2.5), 0.01),
            ValueError,
            "2.5",
        ),
        ("faces dx", lambda: mb.levelset.faces(lambda x, y: (x, y), (8, 8), -1), ValueError, "dx"),
    ]


def _pls_step_too_long() -> None:
    phi = mb.levelset.from_function(lambda x, y: np.hypot(x - 0.5, y - 0.5) - 0.2, (20, 20), 0.05)
    faces = [f.astype(np.float32) + 1 for f in _faces(phi)]
    mb.ParticleLevelSet(phi, 0.05).step(faces, 1e9)


def _faces(phi: np.ndarray) -> list[np.ndarray]:
    nx, ny = phi.shape
    return [np.zeros((nx + 1, ny)), np.zeros((nx, ny + 1))]


CASES: list[Case] = (
    _parameter_cases()
    + _range_cases()
    + _choice_cases()
    + _scene_cases()
    + _shape_cases()
    + _part_cases()
    + _simulation_cases()
    + _mesh_cases()
    + _levelset_cases()
)


def test_the_table_is_at_least_150_cases():
    assert len(CASES) >= 150


@pytest.mark.parametrize(
    ("call", "error", "named"), [c[1:] for c in CASES], ids=[c[0] for c in CASES]
)
def test_bad_input_raises_an_exception_that_names_it(call, error, named):
    with pytest.raises(error) as raised:
        call()
    assert named in str(raised.value), f"{raised.value!r} does not name {named!r}"


CLI_CASES = [
    (["run", "{scene}", "--frames", "0", "--out", "{out}"], "frames"),
    (["run", "{scene}", "--frames", "2", "--fps", "nan", "--out", "{out}"], "fps"),
    (["run", "{scene}", "--frames", "2", "--out", ""], "out"),
    (["run", "/no/such/scene.py", "--frames", "2", "--out", "{out}"], "/no/such/scene.py"),
    (["preview", "{out}", "--width", "-64"], "-64"),
    (["preview", "{out}", "--fps", "0"], "fps"),
    (["preview", "/no/such/folder"], "/no/such/folder"),
]


@pytest.mark.parametrize(("arguments", "named"), CLI_CASES)
def test_the_command_refuses_bad_arguments_by_name_without_a_traceback(tmp_path, arguments, named):
    scene_file = tmp_path / "scene.py"
    scene_file.write_text(
        "import meltburn as mb\nscene = mb.Scene((0, 0, 0), (1, 1, 1), 8)\n"
        "scene.add_smoke_source(mb.shapes.box((0.4, 0, 0.4), (0.6, 0.2, 0.6)))\n"
    )
    out = tmp_path / "out"
    argv = [a.format(scene=scene_file, out=out) for a in arguments]
    result = subprocess.run(
        [sys.executable, "-m", "meltburn", *argv], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 2, result.stderr
    assert named in result.stderr and "Traceback" not in result.stderr, result.stderr
