"""What a wedge runs: the variants of one scene over ranges of its parameters.

``--vary flame_speed=0.3,0.5,0.8`` lists values; ``--vary seed=0:4`` is the
whole numbers 0, 1, 2 and 3 (a start, an end it stops before, and an
optional step, as Python's ``range``). The variants are the product of the
ranges, the first varying slowest, or with ``zip`` the ranges taken side by
side (they must be equally long). Every variant is checked by loading the
scene with its values before anything is written, so that a parameter the
scene does not declare, or a value that does not read as its type, is
refused at once.
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass
from pathlib import Path

from ..errors import SceneError
from ..footprint import estimate_memory
from ..params import parse_sets

# Variant folder names keep these characters of their parameters' values.
NAME_CHARACTERS = re.compile(r"[^A-Za-z0-9.+-]+")
LONGEST_NAME = 96
# start:stop or start:stop:step, in whole numbers.
RANGE = re.compile(r"^\s*-?\d+\s*:\s*-?\d+\s*(:\s*-?\d+\s*)?$")
# More variants than this is a typing slip, not a wedge.
MOST_VARIANTS = 10_000


@dataclass(frozen=True)
class Variant:
    """One run of the wedge: its folder's ``name``, the ``values`` given for
    the varied parameters (as on the command line), and the scene's
    ``parameters`` that result (every declared one, typed), its estimated
    peak ``memory`` (bytes) and the ``fingerprint`` of its scene (what its
    run folder's ``scene.json`` records)."""

    name: str
    values: dict[str, str]
    parameters: dict[str, object]
    memory: int
    fingerprint: str

    def label(self) -> str:
        """``name=value`` of the varied parameters, for tables and pictures."""
        return " ".join(f"{k}={self.parameters.get(k, v)}" for k, v in self.values.items())


@dataclass(frozen=True)
class Plan:
    """A wedge: the scene file, the ranges, the values set for every variant
    (``fixed``), the frames to simulate and the variants."""

    scene: Path
    varied: list[tuple[str, list[str]]]
    zipped: bool
    fixed: dict[str, str]
    frames: int
    fps: float
    variants: list[Variant]

    def record(self) -> dict:
        """The plan as ``wedge.json`` records it."""
        return {
            "scene": str(self.scene),
            "vary": [[name, values] for name, values in self.varied],
            "zip": self.zipped,
            "set": self.fixed,
            "frames": self.frames,
            "fps": self.fps,
            "variants": [
                {
                    "name": v.name,
                    "values": v.values,
                    "parameters": v.parameters,
                    "fingerprint": v.fingerprint,
                }
                for v in self.variants
            ],
        }

    def same_wedge(self, recorded: dict) -> bool:
        """Whether ``recorded`` (a ``wedge.json``) is this wedge: the same scene
        file, ranges and fixed values (the frames may differ: a wedge can be
        resumed to run longer)."""
        return (
            recorded.get("scene") == str(self.scene)
            and recorded.get("vary") == [[n, v] for n, v in self.varied]
            and bool(recorded.get("zip")) == self.zipped
            and recorded.get("set") == self.fixed
        )


def _range(name: str, text: str) -> list[str]:
    """``start:stop[:step]`` as the whole numbers of Python's ``range``."""
    parts = text.split(":")
    try:
        numbers = [int(p) for p in parts]
    except ValueError:
        raise SceneError(
            f"--vary {name}={text}: a range is start:stop or start:stop:step in whole "
            "numbers (such as 0:4, which is 0, 1, 2, 3); list other values with commas"
        ) from None
    if len(numbers) not in (2, 3) or (len(numbers) == 3 and numbers[2] == 0):
        raise SceneError(
            f"--vary {name}={text}: a range is start:stop or start:stop:step with a step "
            "that is not 0"
        )
    values = [str(v) for v in range(*numbers)]
    if not values:
        raise SceneError(
            f"--vary {name}={text}: the range is empty (it stops before {numbers[1]}); "
            f"for example {numbers[0]}:{numbers[0] + 3} is {numbers[0]}, {numbers[0] + 1}, "
            f"{numbers[0] + 2}"
        )
    return values


def parse_vary(items: list[str]) -> list[tuple[str, list[str]]]:
    """``["name=a,b,c", "seed=0:4", ...]`` as the values of each name, in order."""
    if not items:
        raise SceneError("a wedge needs at least one --vary name=values, such as --vary seed=0:4")
    out: list[tuple[str, list[str]]] = []
    for item in items:
        name, sep, text = item.partition("=")
        name, text = name.strip(), text.strip()
        if not sep or not name:
            raise SceneError(
                f"--vary {item!r}: give name=values, such as --vary flame_speed=0.3,0.5,0.8"
            )
        if any(name == seen for seen, _ in out):
            raise SceneError(f"--vary {name} is given twice; list all its values in one --vary")
        if not text:
            raise SceneError(f"--vary {name}= gives no values; list them, such as {name}=1,2,3")
        if RANGE.match(text):
            values = _range(name, text)
        elif ":" in text and "," not in text and re.fullmatch(r"[\d\s.:+-]+", text):
            raise SceneError(
                f"--vary {name}={text}: a range is start:stop or start:stop:step in whole "
                "numbers (such as 0:4, which is 0, 1, 2, 3); list other values with commas"
            )
        else:
            values = [v.strip() for v in text.split(",")]
            if any(not v for v in values):
                raise SceneError(f"--vary {name}={text}: a value between the commas is empty")
            if len(set(values)) != len(values):
                raise SceneError(f"--vary {name}={text}: a value is listed twice")
        out.append((name, values))
    return out


def combinations(varied: list[tuple[str, list[str]]], zipped: bool) -> list[dict[str, str]]:
    """The varied values of each variant: the product of the ranges, or with
    ``zipped`` the ranges side by side."""
    names = [name for name, _ in varied]
    if zipped:
        lengths = {name: len(values) for name, values in varied}
        if len(set(lengths.values())) > 1:
            counts = ", ".join(f"{n} has {k}" for n, k in lengths.items())
            raise SceneError(f"--zip takes ranges of one length: {counts} values")
        rows = zip(*(values for _, values in varied), strict=True)
    else:
        rows = itertools.product(*(values for _, values in varied))
    count = 1 if not zipped else 0
    for _, values in varied:
        count = max(count, len(values)) if zipped else count * len(values)
    if count > MOST_VARIANTS:
        raise SceneError(
            f"the ranges make {count} variants, more than {MOST_VARIANTS}; narrow them"
        )
    return [dict(zip(names, row, strict=True)) for row in rows]


def variant_name(index: int, values: dict[str, str]) -> str:
    """A folder name: the variant's number, then its values."""
    parts = [f"{index:03d}"] + [
        f"{NAME_CHARACTERS.sub('_', name)}-{NAME_CHARACTERS.sub('_', value)}"
        for name, value in values.items()
    ]
    return "_".join(parts)[:LONGEST_NAME]


def make_plan(
    scene: Path,
    vary: list[str],
    zipped: bool,
    sets: list[str],
    frames: int,
    fps: float,
) -> Plan:
    """The wedge of ``scene`` over the ``--vary`` ranges, each variant checked
    by loading the scene with its values (and the ``--set`` ones)."""
    from ..scene_file import load_scene
    from ..simulation import fingerprint

    if isinstance(frames, bool) or not isinstance(frames, int) or frames < 1:
        raise ValueError(f"frames must be a positive integer, got {frames!r}")
    varied = parse_vary(vary)
    fixed = parse_sets(sets)
    for name, _ in varied:
        if name in fixed:
            raise SceneError(f"{name} is both --set and --vary; give it once")
    path = scene.resolve()
    variants = []
    for index, values in enumerate(combinations(varied, zipped)):
        given = {**fixed, **values}
        try:
            loaded = load_scene(path, given)
        except SceneError as error:
            label = " ".join(f"{k}={v}" for k, v in values.items())
            raise SceneError(f"variant {index} ({label}): {error}") from None
        spec_json, meshes = loaded.spec_json()
        variants.append(
            Variant(
                variant_name(index, values),
                values,
                loaded.parameters,
                estimate_memory(loaded),
                fingerprint(spec_json, meshes),
            )
        )
    return Plan(path, varied, zipped, fixed, frames, fps, variants)
