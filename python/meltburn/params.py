"""Scene parameters: a scene file declares them with their defaults,

    params = mb.params(scale=1.0, flame_speed=0.5, seed=0)

and ``meltburn run SCENE.py --set flame_speed=0.8`` sets them. A value given
on the command line takes the type of the default (a bool from ``true`` /
``false``, an int, a float or a string); a name the scene does not declare,
or a value that does not read as its type, is refused naming the parameter
and the ones that exist. Outside ``meltburn run`` the defaults hold.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field

from .errors import SceneError

# The names a parameter may not take: the parameters' own methods.
RESERVED = ("get", "items", "keys", "values")
TRUE = ("true", "yes", "on", "1")
FALSE = ("false", "no", "off", "0")


@dataclass
class _Setting:
    """What ``--set`` gave while a scene file runs, and what it declared."""

    given: dict[str, str]
    declared: dict[str, object] = field(default_factory=dict)
    calls: int = 0


_active: list[_Setting] = []


class Params(Mapping[str, object]):
    """A scene's parameters: read as attributes (``params.flame_speed``) or
    as a mapping."""

    def __init__(self, values: dict[str, object]) -> None:
        self._values = dict(values)

    def __getattr__(self, name: str) -> object:
        if name.startswith("_"):
            # Python's own protocols (copying, pickling) ask for these.
            raise AttributeError(name)
        try:
            return self._values[name]
        except KeyError:
            raise AttributeError(
                f"the scene has no parameter {name!r}; it has {', '.join(self._values)}"
            ) from None

    def __getitem__(self, name: str) -> object:
        return self._values[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def __repr__(self) -> str:
        inside = ", ".join(f"{k}={v!r}" for k, v in self._values.items())
        return f"params({inside})"


def _read(name: str, text: str, default: object) -> object:
    """``text`` as a value of the default's type."""
    kind = {bool: "a bool", int: "an int", float: "a float"}.get(type(default), "a string")
    try:
        if isinstance(default, bool):
            lowered = text.strip().lower()
            if lowered in TRUE:
                return True
            if lowered in FALSE:
                return False
            raise ValueError(text)
        if isinstance(default, int):
            return int(text)
        if isinstance(default, float):
            value = float(text)
            if not math.isfinite(value):
                raise ValueError(text)
            return value
    except ValueError:
        raise SceneError(
            f"--set {name}={text}: {name} is {kind} (its default is {default!r}); "
            f"{text!r} does not read as one"
        ) from None
    return text


def params(**defaults: object) -> Params:
    """Declares the scene's parameters with their defaults (bools, ints,
    floats or strings) and returns their values: the defaults, with what
    ``meltburn run --set name=value`` gave."""
    for name, value in defaults.items():
        if name in RESERVED or name.startswith("_"):
            raise ValueError(
                f"a parameter cannot be called {name!r}: the parameters' own methods "
                f"({', '.join(RESERVED)}) and names starting with _ are taken"
            )
        if not isinstance(value, bool | int | float | str):
            raise TypeError(
                f"parameter {name}'s default must be a bool, int, float or string, "
                f"got {type(value).__name__}"
            )
        if isinstance(value, float) and not math.isfinite(value):
            raise ValueError(f"parameter {name}'s default must be finite, got {value}")
    values: dict[str, object] = dict(defaults)
    if _active:
        # Names no call declares are refused once the whole file has run
        # (`unknown`): a scene may declare its parameters in several calls.
        setting = _active[-1]
        setting.calls += 1
        for name, text in setting.given.items():
            if name in defaults:
                values[name] = _read(name, text, defaults[name])
        setting.declared.update(values)
    return Params(values)


def unknown(state: _Setting) -> None:
    """Refuses what ``--set`` gave that the scene file did not declare."""
    for name in state.given:
        if name not in state.declared:
            known = ", ".join(state.declared) or "none"
            raise SceneError(
                f"--set {name}: the scene has no parameter {name!r}; its parameters: {known}"
            )


@contextlib.contextmanager
def setting(given: Mapping[str, str]) -> Iterator[_Setting]:
    """While a scene file runs: the values ``--set`` gave, and (after) what
    the file declared."""
    state = _Setting(dict(given))
    _active.append(state)
    try:
        yield state
    finally:
        _active.pop()


def parse_sets(items: list[str]) -> dict[str, str]:
    """``["name=value", ...]`` from the command line as a mapping; refuses
    an item without ``=``, an empty name, or a name given twice."""
    out: dict[str, str] = {}
    for item in items:
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise SceneError(f"--set {item!r}: give name=value, such as --set scale=0.5")
        if name in out:
            raise SceneError(f"--set {name} is given twice")
        out[name] = value.strip()
    return out
