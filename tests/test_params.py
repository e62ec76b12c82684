"""Scene parameters: ``params = mb.params(name=default, ...)`` in a scene
file, set by ``meltburn run SCENE.py --set name=value``."""

from __future__ import annotations

import json

import pytest

import meltburn as mb
from meltburn.cli import load_scene, main

SCENE = """
import meltburn as mb
params = mb.params(cells=8, temperature=500.0, lit=True, name="plume")
scene = mb.Scene(lower=(0, 0, 0), upper=(1, 1, 1), resolution=params.cells)
if params.lit:
    scene.add_smoke_source(mb.shapes.sphere((0.5, 0.2, 0.5), 0.1), density=1.0,
                           temperature=params.temperature)
"""


@pytest.fixture
def scene_file(tmp_path):
    path = tmp_path / "scene.py"
    path.write_text(SCENE)
    return path


def test_outside_a_run_the_defaults_hold():
    p = mb.params(scale=1.0, seed=0, label="a")
    assert (p.scale, p.seed, p.label) == (1.0, 0, "a")
    assert dict(p) == {"scale": 1.0, "seed": 0, "label": "a"}
    with pytest.raises(AttributeError, match=r"no parameter 'speed'; it has scale, seed, label"):
        _ = p.speed


def test_set_gives_each_parameter_its_default_s_type(scene_file):
    scene = load_scene(scene_file, {"cells": "12", "temperature": "650", "lit": "no"})
    assert scene.resolution == (12, 12, 12)
    assert scene.parameters == {
        "cells": 12,
        "temperature": 650.0,
        "lit": False,
        "name": "plume",
    }
    assert not scene.smoke_sources
    assert load_scene(scene_file).parameters["cells"] == 8


def test_the_run_folder_records_the_parameters(scene_file, tmp_path):
    out = tmp_path / "out"
    args = ["run", str(scene_file), "--frames", "1", "--out", str(out), "--quiet"]
    assert main([*args, "--set", "cells=10", "--set", "temperature=700"]) == 0
    recorded = json.loads((out / "scene.json").read_text())
    assert recorded["parameters"]["cells"] == 10
    assert recorded["parameters"]["temperature"] == 700.0
    assert recorded["scene"]["resolution"] == [10, 10, 10]


@pytest.mark.parametrize(
    ("given", "message"),
    [
        ({"cell": "12"}, r"no parameter 'cell'; its parameters: cells, temperature, lit, name"),
        ({"cells": "twelve"}, r"cells is an int \(its default is 8\); 'twelve'"),
        ({"cells": "1.5"}, r"cells is an int"),
        ({"temperature": "hot"}, r"temperature is a float"),
        ({"temperature": "nan"}, r"temperature is a float"),
        ({"lit": "maybe"}, r"lit is a bool"),
    ],
)
def test_a_wrong_name_or_type_is_refused_naming_it(scene_file, given, message):
    with pytest.raises(mb.SceneError, match=message):
        load_scene(scene_file, given)


def test_set_on_a_scene_without_parameters_is_refused(tmp_path):
    path = tmp_path / "plain.py"
    path.write_text(
        "import meltburn as mb\nscene = mb.Scene(lower=(0, 0, 0), upper=(1, 1, 1), resolution=8)\n"
    )
    with pytest.raises(mb.SceneError, match="declares no parameters"):
        load_scene(path, {"cells": "12"})


@pytest.mark.parametrize("item", ["cells", "=3", ""])
def test_a_malformed_set_is_refused(scene_file, tmp_path, item, capsys):
    out = tmp_path / "out"
    code = main(["run", str(scene_file), "--frames", "1", "--out", str(out), "--set", item])
    assert code != 0
    assert "give name=value" in capsys.readouterr().err
    assert not out.exists()


def test_a_default_must_be_a_plain_value():
    with pytest.raises(TypeError, match="bool, int, float or string"):
        mb.params(shape=[1, 2])


def test_parameters_may_be_declared_in_several_calls(tmp_path):
    path = tmp_path / "two.py"
    path.write_text(
        "import meltburn as mb\n"
        "grid = mb.params(cells=8)\n"
        "heat = mb.params(temperature=400.0)\n"
        "scene = mb.Scene(lower=(0, 0, 0), upper=(1, 1, 1), resolution=grid.cells)\n"
    )
    scene = load_scene(path, {"temperature": "450", "cells": "10"})
    assert scene.parameters == {"cells": 10, "temperature": 450.0}
    with pytest.raises(mb.SceneError, match="its parameters: cells, temperature"):
        load_scene(path, {"speed": "1"})


def test_parameters_copy_and_keep_their_own_names():
    import copy
    import pickle

    p = mb.params(scale=0.5)
    assert copy.deepcopy(p).scale == 0.5
    assert pickle.loads(pickle.dumps(p)).scale == 0.5
    with pytest.raises(ValueError, match="cannot be called 'values'"):
        mb.params(values=1)
