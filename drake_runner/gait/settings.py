"""Settings fields that carry their own bounds and units, and the one check that reads them.

A gait's settings are a frozen dataclass whose fields are declared with ``number``, ``integer``,
``flag``, ``choice``, ``subset`` (a list of distinct choices, read as a tuple) or ``freeze_set``::

    speed_mps: float = number(lo=0.0, lo_open=True, unit="m/s")       # required (no default)
    level: float = number(0.001, lo=-0.001, hi=0.001)
    num_control_points: int = integer(12, minimum=7)

``settings_from_table`` checks a ``[settings]`` table against them (unknown and missing keys, each
value's type and range) and builds the dataclass; a bad value is a ``FieldError`` naming the field,
the value and what is allowed. Checks across fields belong to the settings class's ``check``
method (and to the timing model it calls), which raises ``FieldError`` too.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import MISSING, dataclass
from typing import Any

from drake_runner.errors import FieldError, InputError

KINDS = ("number", "integer", "flag", "choice", "subset", "freeze_set")
# Bounds on a problem's size: the example cases use 6-12 control points per DOF and 2-3 grid points
# per interval; beyond these the problem no longer fits a workstation's memory or a day's solve.
MAX_CONTROL_POINTS = 40
MAX_POINTS_PER_INTERVAL = 10


@dataclass(frozen=True)
class FieldCheck:
    """What a settings field accepts (``kind`` one of ``KINDS``); numbers in SI units (``unit``)."""

    kind: str
    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    hi_open: bool = False
    unit: str = ""
    allow_inf: bool = False           # a number that may be +inf (e.g. a straight path's radius)
    choices: tuple[str, ...] = ()

    def allowed(self, name: str) -> str:
        """The range of a number as an error message states it: "allowed 0 < speed_mps ≤ 3 m/s",
        "allowed yaw_weight ≥ 0"."""
        unit = f" {self.unit}" if self.unit else ""
        if self.hi == math.inf and self.lo > -math.inf:
            return f"allowed {name} {'>' if self.lo_open else '≥'} {self.lo:g}{unit}"
        left = "" if self.lo == -math.inf else f"{self.lo:g} {'<' if self.lo_open else '≤'} "
        right = "" if self.hi == math.inf else f" {'<' if self.hi_open else '≤'} {self.hi:g}"
        return f"allowed {left}{name}{right}{unit}"

    def value(self, name: str, value, freeze_sets: tuple[str, ...] = ()):
        """The checked value (a float for numbers) or a ``FieldError``."""
        if self.kind == "number":
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise FieldError(name, value, f"must be a number{f' ({self.unit})' if self.unit else ''}")
            v = float(value)
            inside = ((v > self.lo if self.lo_open else v >= self.lo)
                      and (v < self.hi if self.hi_open else v <= self.hi))
            if not ((math.isfinite(v) or (self.allow_inf and v == math.inf)) and inside):
                raise FieldError(name, value, self.allowed(name))
            return v
        if self.kind == "integer":
            if isinstance(value, bool) or not isinstance(value, int):
                raise FieldError(name, value, "must be an integer")
            if not self.lo <= value <= self.hi:
                raise FieldError(name, value, f"allowed integer {self.lo:g} ≤ {name} ≤ {self.hi:g}"
                                 if self.hi < math.inf else f"allowed integer ≥ {self.lo:g}")
            return int(value)
        if self.kind == "flag":
            if not isinstance(value, bool):
                raise FieldError(name, value, "must be true or false")
            return value
        choices = freeze_sets if self.kind == "freeze_set" else self.choices
        allowed = f"allowed values are {', '.join(repr(c) for c in choices)}"
        if self.kind == "subset":
            if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
                raise FieldError(name, value, f"must be a list of names (possibly empty): {allowed}")
            unknown = [v for v in value if v not in choices]
            if unknown or len(set(value)) != len(value):
                raise FieldError(name, value, f"{allowed}, each at most once")
            return tuple(value)
        if not isinstance(value, str):
            raise FieldError(name, value, "must be a string")
        if value not in choices:
            raise FieldError(name, value, allowed)
        return value


def _field(default, check: FieldCheck):
    return dataclasses.field(default=default, metadata={"check": check})


def number(default=MISSING, *, lo: float = -math.inf, hi: float = math.inf, lo_open: bool = False,
           hi_open: bool = False, unit: str = "", allow_inf: bool = False):
    """A real field in SI units (``unit`` names it in messages); default None: "not given"."""
    return _field(default, FieldCheck("number", lo, hi, lo_open, hi_open, unit, allow_inf))


def integer(default=MISSING, *, minimum: int, maximum: float = math.inf):
    """An integer field in [minimum, maximum] (a size: the bound keeps the problem within memory)."""
    return _field(default, FieldCheck("integer", lo=minimum, hi=maximum))


def flag(default=MISSING):
    return _field(default, FieldCheck("flag"))


def choice(default=MISSING, *, choices: tuple[str, ...]):
    return _field(default, FieldCheck("choice", choices=tuple(choices)))


def subset(default=(), *, choices: tuple[str, ...]):
    """A list of distinct names from ``choices`` (a TOML array), read as a tuple; default none."""
    return _field(tuple(default), FieldCheck("subset", choices=tuple(choices)))


def freeze_set(default=MISSING):
    """The name of a freeze set of ``models/freeze_sets.toml`` (which coordinates stay fixed)."""
    return _field(default, FieldCheck("freeze_set"))


def field_checks(settings_class) -> dict[str, FieldCheck]:
    """Every field's check, in declaration order (a field without one is a programming error)."""
    checks = {}
    for f in dataclasses.fields(settings_class):
        if "check" not in f.metadata:
            raise TypeError(f"{settings_class.__name__}.{f.name} declares no bounds (use number, integer, ...)")
        checks[f.name] = f.metadata["check"]
    return checks


def settings_from_table(settings_class, table, freeze_sets: tuple[str, ...] = ()) -> Any:
    """The settings of ``table`` (a [settings] dict): unknown keys and missing required ones are an
    ``InputError`` naming them (without the file), bad values a ``FieldError``."""
    checks = field_checks(settings_class)
    if not isinstance(table, dict):
        raise FieldError("settings", table, "must be a table")
    for key in table:
        if key not in checks:
            raise InputError(f"unknown key 'settings.{key}': allowed keys in [settings] are {', '.join(checks)}")
    for f in dataclasses.fields(settings_class):
        if f.default is MISSING and f.name not in table:
            raise InputError(f"missing key 'settings.{f.name}': required in [settings]")
    values = {key: checks[key].value(key, value, freeze_sets) for key, value in table.items()}
    return settings_class(**values)
