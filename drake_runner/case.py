"""The case file (TOML) → a validated ``GaitCase``: one prediction of one gait.

A case fully describes one prediction. Every field is checked on load; a bad one is refused
with ONE line naming the file, the field, the value and what is allowed (an ``InputError``)::

    motion = "running"                 # required: a gait of drake_runner.gaits ("running", "walking", ...)
    name = "running_3.0"               # optional (default: the file's stem)
    description = "..."                # optional free text

    [settings]                         # the gait's settings dataclass: its fields, their bounds and
    speed_mps = 3.0                    # units are declared on the fields (e.g. gaits/running.py,
    foot_offset_m = 0.01               # RunningSettings; gaits/walking.py, WalkingSettings)

    [subject]                          # optional; default: the reference subject (1.77 m, 70.49 kg)
    stature_m = 1.77                   # 1.0 … 2.3 m
    body_mass_kg = 70.49               # 20 … 200 kg

    [model]                            # optional
    limit_set = "anatomical"           # a set of models/limits.toml (running, upper_body, walking, anatomical); default: the gait's
    strength = "measured"              # "measured" (default) | "dynamometry" | "thesis" (Table 7.5, the seeds' cases)
    passive = "none"                   # "none" (default) | "anderson_pandy": models/passive_moments.toml
    torque_scale = 1.0                 # > 0 … 10, multiplies every torque limit
    [model.joint_limit_overrides_deg]  # joint name or Q number = [lower, upper] in DEGREES
    r_knee_flexion = [10.0, 71.0]

    [[loads]]                          # any number; each a constant point force on one body
    name = "weapon_r"                  # optional (default "load<i>"), unique
    segment = "r_hand"                 # a body of the model
    point_m = [0.0, 0.0, -0.1]         # application point in the segment's body frame, m
    weight_N = 18.52                   # EITHER a weight ≥ 0 N (force (0, 0, -weight_N)) …
    # force_N = [0.0, 0.0, -18.52]     # … OR a world-frame force vector, N

    [solver]                           # optional; drake_runner.solve.SolveOptions
    name = "snopt"                     # "snopt" | "ipopt"
    feasibility_tolerance = 1e-6       # > 0 … 1
    optimality_tolerance = 1e-4        # > 0 … 1
    max_iterations = 3000              # integer ≥ 0
    stages = ["feasible", "optimal"]   # subset, in order; [] evaluates the template only
    time_limit_s = 600.0               # optional, > 0 s: wall-time limit of each stage (default none)
    polish = true                      # optional (default false): an unconverged IPOPT optimum is
                                       # finished by SNOPT from its last point ("polish" stage)
    derivatives = "analytic"           # optional: "autodiff" (Drake, default) | "analytic" (Pinocchio,
                                       # the analytic extra: 25-40× faster derivatives, same problem)

The settings are checked by the gait's own fields and its ``check`` (the timing model's range:
e.g. Eq 7.1 up to 400 m/min unless the step length is given). ``GaitCase`` is a frozen dataclass:
change a field with ``dataclasses.replace`` (or ``case.with_settings(speed_mps=3.5)``); ``to_dict()``
writes the same schema back (stored in a solution's ``summary.json``) and ``case_from_dict`` reads
it with the same checks.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from drake_runner.dynamics.loads import PointLoad
from drake_runner.errors import FieldError, InputError, show_value
from drake_runner.gait.settings import settings_from_table
from drake_runner.gaits import gait
from drake_runner.solve import SOLVERS, STAGES, SolveOptions
from drake_runner.dynamics.grid_evaluator import DERIVATIVES
from drake_runner.model.human import STRENGTH_SETS
from drake_runner.model.passive import PASSIVE_SETS

REFERENCE_STATURE_M = 1.77
MAX_NAME_LENGTH = 100       # a case's name is its results directory's default name


@dataclass(frozen=True)
class LoadSpec:
    """One external load as written in the case: ``force_N`` in world axes (N), ``point_m`` in the
    body frame of ``segment`` (m)."""

    name: str
    segment: str
    point_m: tuple[float, float, float]
    force_N: tuple[float, float, float]

    def point_load(self) -> PointLoad:
        return PointLoad(self.name, self.segment, np.array(self.force_N), np.array(self.point_m))


@dataclass(frozen=True)
class GaitCase:
    """A validated case (see the module docstring for the file schema): ``settings`` are the
    settings of the gait ``motion`` (``drake_runner.gaits``)."""

    settings: Any
    motion: str = "running"
    name: str = "running"
    description: str = ""
    stature_m: float | None = None
    body_mass_kg: float | None = None
    limit_set: str = "running"
    strength: str = "measured"
    passive: str = "none"
    torque_scale: float = 1.0
    joint_limit_overrides_deg: dict[str, tuple[float, float]] = field(default_factory=dict)
    loads: tuple[LoadSpec, ...] = ()
    solver: SolveOptions = SolveOptions()
    source: str = "<case>"

    def joint_limit_overrides_rad(self) -> dict[str, tuple[float, float]]:
        return {k: (math.radians(lo), math.radians(hi)) for k, (lo, hi) in self.joint_limit_overrides_deg.items()}

    def point_loads(self) -> list[PointLoad]:
        return [spec.point_load() for spec in self.loads]

    def build_model(self, with_scene_graph: bool = False):
        """The human of this case (subject scaling, limit set, torque scale, overrides)."""
        from drake_runner.model.human import build_human

        return build_human(limit_set=self.limit_set, strength=self.strength, passive=self.passive,
                           stature_m=self.stature_m,
                           body_mass_kg=self.body_mass_kg,
                           torque_scale=self.torque_scale,
                           joint_limit_overrides=self.joint_limit_overrides_rad() or None,
                           with_scene_graph=with_scene_graph)

    def build_gait(self, model=None):
        """The prediction problem of this case (``gait.builder.BuiltGait``) for ``model`` (default:
        ``build_model()``)."""
        return gait(self.motion).build(self.build_model() if model is None else model, self.settings,
                                       self.point_loads())

    def with_settings(self, **changes) -> "GaitCase":
        """A copy with some ``settings`` fields changed, re-validated."""
        return case_from_dict(_replace_settings(self.to_dict(), changes), self.source)

    def with_field(self, name: str, value) -> "GaitCase":
        """A copy with one field changed, re-validated: ``name`` is a ``[settings]`` field
        (``speed_mps``) or ``SECTION.FIELD`` with SECTION one of ``FIELD_SECTIONS``
        (``model.torque_scale``, ``subject.body_mass_kg``)."""
        section, _, key = name.rpartition(".")
        section = section or "settings"
        if section not in FIELD_SECTIONS:
            raise InputError(f"{name}: the section must be one of {', '.join(FIELD_SECTIONS)} "
                             f"(a bare name is a [settings] field)")
        data = self.to_dict()
        data[section] = {**data.get(section, {}), key: value}
        return case_from_dict(data, self.source)

    def to_dict(self) -> dict[str, Any]:
        """The case in the file schema (JSON/TOML-ready)."""
        out: dict[str, Any] = {"motion": self.motion, "name": self.name, "description": self.description,
                               "settings": {k: list(v) if isinstance(v, tuple) else v    # a subset: a list
                                            for k, v in dataclasses.asdict(self.settings).items()
                                            if v is not None and v != math.inf}}   # None, inf: the defaults
        subject = {k: v for k, v in (("stature_m", self.stature_m), ("body_mass_kg", self.body_mass_kg))
                   if v is not None}
        if subject:
            out["subject"] = subject
        out["model"] = {"limit_set": self.limit_set, "strength": self.strength, "torque_scale": self.torque_scale,
                        "joint_limit_overrides_deg": {k: list(v) for k, v in self.joint_limit_overrides_deg.items()}}
        if self.passive != "none":
            out["model"]["passive"] = self.passive
        out["loads"] = [{"name": s.name, "segment": s.segment, "point_m": list(s.point_m),
                         "force_N": list(s.force_N)} for s in self.loads]
        out["solver"] = {"name": self.solver.solver, "feasibility_tolerance": self.solver.feasibility_tolerance,
                         "optimality_tolerance": self.solver.optimality_tolerance,
                         "max_iterations": self.solver.max_iterations, "stages": list(self.solver.stages)}
        if math.isfinite(self.solver.time_limit_s):
            out["solver"]["time_limit_s"] = self.solver.time_limit_s
        if self.solver.polish:
            out["solver"]["polish"] = True
        if self.solver.derivatives != SolveOptions.derivatives:
            out["solver"]["derivatives"] = self.solver.derivatives
        return out


FIELD_SECTIONS = ("settings", "subject", "model")   # sections whose scalar fields ``with_field`` changes


def _replace_settings(data: dict, changes: dict) -> dict:
    data = dict(data)
    data["settings"] = {**data["settings"], **changes}
    return data


# -- validation ----------------------------------------------------------------------------------

class _Checker:
    """Field checks that raise one-line ``InputError``s prefixed with the source file."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, field_name: str, value, allowed: str):
        raise InputError(f"{self.source}: {field_name} = {show_value(value)}: {allowed}")

    def keys(self, table, section: str, allowed: tuple[str, ...], required: tuple[str, ...] = ()):
        where = f"[{section}]" if section else "the top level"
        if not isinstance(table, dict):
            self.fail(section, table, "must be a table")
        for key in table:
            if key not in allowed:
                name = f"{section}.{key}" if section else key
                raise InputError(f"{self.source}: unknown key '{name}': allowed keys in {where} are "
                                 f"{', '.join(allowed)}")
        for key in required:
            if key not in table:
                name = f"{section}.{key}" if section else key
                raise InputError(f"{self.source}: missing key '{name}': required in {where}")

    def number(self, name, value, lo=-math.inf, hi=math.inf, lo_open=False, hi_open=False, unit="",
               allowed: str | None = None, allow_inf: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(name, value, f"must be a number{f' ({unit})' if unit else ''}")
        v = float(value)
        ok = (math.isfinite(v) or (allow_inf and v == math.inf)) and (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
        if not ok:
            if allowed is None:
                left = "" if lo == -math.inf else f"{_g(lo)} {'<' if lo_open else '≤'} "
                right = "" if hi == math.inf else f" {'<' if hi_open else '≤'} {_g(hi)}"
                allowed = f"allowed {left}{name.split('.')[-1]}{right}{f' {unit}' if unit else ''}"
            self.fail(name, value, allowed)
        return v

    def integer(self, name, value, lo: int) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(name, value, "must be an integer")
        if value < lo:
            self.fail(name, value, f"allowed integer ≥ {lo}")
        return int(value)

    def string(self, name, value, choices: tuple[str, ...] | None = None) -> str:
        if not isinstance(value, str):
            self.fail(name, value, "must be a string")
        if choices is not None and value not in choices:
            self.fail(name, value, f"allowed values are {', '.join(repr(c) for c in choices)}")
        return value

    def file_name(self, name, value) -> str:
        """A name that becomes a file or directory name (results/<name>): one path component."""
        value = self.string(name, value)
        if (not value or len(value) > MAX_NAME_LENGTH or value.startswith(".") or value != value.strip()
                or any(ch in value for ch in '/\\:\0') or not value.isprintable()):
            self.fail(name, value, f"must be a file name of 1 to {MAX_NAME_LENGTH} printable characters, "
                                   "without '/', '\\' or ':', not starting with '.', no leading or trailing space")
        return value

    def vector3(self, name, value, unit: str) -> tuple[float, float, float]:
        if (not isinstance(value, list) or len(value) != 3
                or any(isinstance(c, bool) or not isinstance(c, (int, float)) for c in value)
                or not all(math.isfinite(float(c)) for c in value)):
            self.fail(name, value, f"must be a list of 3 finite numbers [x, y, z] in {unit}")
        return tuple(float(c) for c in value)


def _g(x: float) -> str:
    return f"{x:g}"


_TOP_KEYS = ("motion", "name", "description", "settings", "subject", "model", "loads", "solver")
_LOAD_KEYS = ("name", "segment", "point_m", "weight_N", "force_N")
_SOLVER_KEYS = ("name", "feasibility_tolerance", "optimality_tolerance", "max_iterations", "stages", "time_limit_s",
                "polish", "derivatives")


def load_case(path: str | Path) -> GaitCase:
    """Read and validate a running case file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as error:
        raise InputError(f"{path}: not a text case file (byte {error.start} is not UTF-8); a case file is "
                         "TOML text") from None
    except OSError as error:
        raise InputError(f"{path}: cannot read the case file ({error.strerror})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise InputError(f"{path}: not valid TOML: {error}") from None
    data.setdefault("name", path.stem)
    return case_from_dict(data, str(path))


def case_from_dict(data: dict, source: str = "<case>") -> GaitCase:
    """Validate a case given as a dict in the file schema (``source`` names it in errors)."""
    from drake_runner.model.anthropometry import load_model_data

    c = _Checker(source)
    c.keys(data, "", _TOP_KEYS, required=("motion", "settings"))
    try:
        entry = gait(c.string("motion", data["motion"]))
    except FieldError as error:
        raise error.located(source) from None
    motion = entry.name
    name = c.file_name("name", data.get("name", motion))
    description = c.string("description", data.get("description", ""))
    model_data = load_model_data()

    # [subject]
    subject = data.get("subject", {})
    c.keys(subject, "subject", ("stature_m", "body_mass_kg"))
    stature = subject.get("stature_m")
    if stature is not None:
        stature = c.number("subject.stature_m", stature, 1.0, 2.3, unit="m")
    mass = subject.get("body_mass_kg")
    if mass is not None:
        mass = c.number("subject.body_mass_kg", mass, 20.0, 200.0, unit="kg")

    # [settings]: the gait's fields, then its checks across them (timing range, ...)
    raw = data["settings"]
    try:
        settings = settings_from_table(entry.settings, raw, tuple(sorted(model_data.freeze_sets)))
        settings.check(stature or model_data.stature_m)
    except FieldError as error:
        where = raw.get(error.field, error.value) if isinstance(raw, dict) else error.value
        raise error.located(source, "settings", where) from None
    except InputError as error:
        raise InputError(f"{source}: {error}") from None

    # [model]
    model = data.get("model", {})
    c.keys(model, "model", ("limit_set", "strength", "passive", "torque_scale", "joint_limit_overrides_deg"))
    limit_set = c.string("model.limit_set", model.get("limit_set", entry.limit_set),
                         tuple(model_data.limit_sets_deg))
    strength = c.string("model.strength", model.get("strength", "measured"), STRENGTH_SETS)
    passive = c.string("model.passive", model.get("passive", "none"), PASSIVE_SETS)
    if passive != "none" and strength == "thesis":
        c.fail("model.passive", passive, "needs a measured model.strength (strength = 'thesis' has no muscle-tendon "
                                         "actuators)")
    torque_scale = c.number("model.torque_scale", model.get("torque_scale", 1.0), 0.0, 10.0, lo_open=True)
    overrides_raw = model.get("joint_limit_overrides_deg", {})
    if not isinstance(overrides_raw, dict):
        c.fail("model.joint_limit_overrides_deg", overrides_raw, "must be a table of joint = [lower, upper] (deg)")
    joint_names = [j.name for j in model_data.joints]
    known = set(joint_names) | {j.q for j in model_data.joints}
    overrides = {}
    for joint, value in overrides_raw.items():
        fname = f"model.joint_limit_overrides_deg.{joint}"
        if joint not in known:
            raise InputError(f"{source}: unknown joint '{joint}' in model.joint_limit_overrides_deg: allowed are "
                             f"the body joints (e.g. r_knee_flexion) or Q01..Q{len(joint_names):02d}; see "
                             "`drake-runner model`")
        if (not isinstance(value, list) or len(value) != 2
                or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value)):
            c.fail(fname, value, "must be [lower, upper] in degrees")
        lo, hi = (float(v) for v in value)
        if not (math.isfinite(lo) and math.isfinite(hi) and -360.0 <= lo < hi <= 360.0):
            c.fail(fname, value, "allowed -360 ≤ lower < upper ≤ 360 deg")
        overrides[joint] = (lo, hi)

    # [[loads]]
    loads_raw = data.get("loads", [])
    if not isinstance(loads_raw, list):
        c.fail("loads", loads_raw, "must be an array of tables ([[loads]])")
    segments = tuple(model_data.segments)
    loads: list[LoadSpec] = []
    for i, load in enumerate(loads_raw):
        where = f"loads[{i}]"
        c.keys(load, where, _LOAD_KEYS, required=("segment", "point_m"))
        lname = c.string(f"{where}.name", load.get("name", f"load{i}"))
        if any(s.name == lname for s in loads):
            c.fail(f"{where}.name", lname, "load names must be unique")
        segment = c.string(f"{where}.segment", load["segment"])
        if segment not in segments:
            c.fail(f"{where}.segment", segment, f"allowed segments are {', '.join(segments)}")
        point = c.vector3(f"{where}.point_m", load["point_m"], "m (body frame)")
        if ("weight_N" in load) == ("force_N" in load):
            raise InputError(f"{source}: {where}: give exactly one of weight_N (a weight ≥ 0 N, acting "
                             "downwards) or force_N ([x, y, z] N, world frame)")
        if "weight_N" in load:
            w = c.number(f"{where}.weight_N", load["weight_N"], 0.0, 5000.0, unit="N",
                         allowed="allowed 0 ≤ weight_N ≤ 5000 N (a weight; use force_N for other directions)")
            force = (0.0, 0.0, -w if w else 0.0)
        else:
            force = c.vector3(f"{where}.force_N", load["force_N"], "N (world frame)")
        loads.append(LoadSpec(lname, segment, point, force))

    # [solver]
    solver = data.get("solver", {})
    c.keys(solver, "solver", _SOLVER_KEYS)
    defaults = SolveOptions()
    # measured strength: its limits need the lifted form, so IPOPT unless a case says
    solver_name = c.string("solver.name", solver.get("name", defaults.solver if strength == "thesis" else "ipopt"),
                           SOLVERS)
    if strength != "thesis" and solver_name != "ipopt":
        c.fail("solver.name", solver_name, f"model.strength = {strength!r} (limits that depend on angle, velocity and "
                                           "tendon stretch) needs 'ipopt'")
    feas = c.number("solver.feasibility_tolerance", solver.get("feasibility_tolerance", defaults.feasibility_tolerance),
                    0.0, 1.0, lo_open=True)
    opt = c.number("solver.optimality_tolerance", solver.get("optimality_tolerance", defaults.optimality_tolerance),
                   0.0, 1.0, lo_open=True)
    iters = c.integer("solver.max_iterations", solver.get("max_iterations", defaults.max_iterations), 0)
    stages = solver.get("stages", list(defaults.stages))
    if not isinstance(stages, list) or any(s not in STAGES for s in stages) \
            or len(set(stages)) != len(stages):
        c.fail("solver.stages", stages, "allowed: a list of distinct 'feasible', 'optimal' (in solve order)")
    time_limit = c.number("solver.time_limit_s", solver.get("time_limit_s", defaults.time_limit_s), 0.0,
                          lo_open=True, allow_inf=True, allowed="allowed time_limit_s > 0 s (wall time per stage)")
    polish = solver.get("polish", defaults.polish)
    if not isinstance(polish, bool):
        c.fail("solver.polish", polish, "allowed: true or false")
    derivatives = c.string("solver.derivatives", solver.get("derivatives", defaults.derivatives), DERIVATIVES)
    options = SolveOptions(solver=solver_name, feasibility_tolerance=feas, optimality_tolerance=opt,
                           max_iterations=iters, stages=tuple(stages), time_limit_s=time_limit, polish=polish,
                           derivatives=derivatives)

    return GaitCase(settings=settings, motion=motion, name=name, description=description, stature_m=stature,
                       body_mass_kg=mass, limit_set=limit_set, strength=strength, passive=passive,
                       torque_scale=torque_scale, joint_limit_overrides_deg=overrides, loads=tuple(loads),
                       solver=options, source=source)
