"""Load and validate the human-model data files in ``models/`` (TOML, read with :mod:`tomllib`).

The files (see ``models/README.md``):

- ``anthropometry.toml`` -- segments: parent, joint origin, length, mass, COM, radii of gyration;
- ``joints.toml``        -- the 49 body DOFs Q01..Q49: name, parent/child segment, axis;
- ``limits.toml``        -- joint angle limit sets (degrees): ``running``, ``upper_body``, ``walking``;
- ``torque_limits.toml`` -- joint torque limits (N m);
- ``freeze_sets.toml``   -- DOFs welded for a task;
- ``foot.toml``          -- foot contact points and foot boxes.

Bilateral segments and foot points are written for the right side; :func:`load_model_data` adds the
left side as the mirror image in the sagittal plane (y -> -y).  Any bad value raises
:class:`drake_runner.errors.InputError` naming the file, the entry and the field.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from drake_runner.errors import InputError

MODELS_DIR = Path(__file__).resolve().parents[2] / "models"

FILES = {
    "anthropometry": "anthropometry.toml",
    "joints": "joints.toml",
    "limits": "limits.toml",
    "torque": "torque_limits.toml",
    "freeze": "freeze_sets.toml",
    "foot": "foot.toml",
}

MIRROR_Y = np.diag([1.0, -1.0, 1.0])


@dataclass(frozen=True)
class Segment:
    """One rigid body segment; vectors in its own frame (neutral pose: x forward, y left, z up)."""

    name: str
    parent: str  # "" for the root (pelvis)
    origin_m: np.ndarray  # proximal joint centre in the parent frame, (3,)
    length_m: float
    mass_kg: float
    direction: np.ndarray  # unit long axis, (3,)
    start_m: np.ndarray  # where the length starts, (3,)
    com_fraction: float
    gyration: np.ndarray  # radii of gyration about x, y, z through the COM / length_m, (3,)
    radius_m: float
    color: tuple[float, float, float, float]
    table_i: tuple[str, ...]

    @property
    def p_com_m(self) -> np.ndarray:
        """COM position in the segment frame, m, (3,)."""
        return self.start_m + self.com_fraction * self.length_m * self.direction

    @property
    def p_end_m(self) -> np.ndarray:
        """Distal end of the segment length in the segment frame, m, (3,)."""
        return self.start_m + self.length_m * self.direction

    @property
    def inertia_com_kgm2(self) -> np.ndarray:
        """Principal moments (Ixx, Iyy, Izz) about the COM in segment axes, kg m^2, (3,)."""
        return self.mass_kg * (self.gyration * self.length_m) ** 2


@dataclass(frozen=True)
class JointDof:
    """One revolute body DOF (thesis numbering ``q`` = "Q01".."Q49")."""

    q: str
    name: str
    parent: str
    child: str
    axis: np.ndarray  # unit, in the joint frame (= parent orientation), (3,)
    positive: str
    motion: str


@dataclass(frozen=True)
class FootPoint:
    name: str  # e.g. "r_heel_center"
    segment: str  # e.g. "r_rearfoot"
    p_m: np.ndarray  # in the segment frame, (3,)


@dataclass(frozen=True)
class ModelData:
    """Everything in ``models/``, validated, left side expanded, angles still in degrees."""

    stature_m: float
    body_mass_kg: float
    segments: dict[str, Segment]  # parents before children
    joints: list[JointDof]  # thesis order Q01..Q49
    limit_sets_deg: dict[str, dict[str, tuple[float, float]]]  # set -> Q -> (lower, upper)
    limit_sources: dict[str, str]
    torque_limits: dict[str, tuple[float, float]]  # Q -> (lower, upper), N m
    freeze_sets: dict[str, tuple[str, ...]]  # set -> frozen Q numbers
    foot_points: list[FootPoint]
    foot_boxes: dict[str, tuple[np.ndarray, np.ndarray]]  # segment -> (center, size)
    directory: Path = field(default=MODELS_DIR)

    @property
    def total_mass_kg(self) -> float:
        return float(sum(s.mass_kg for s in self.segments.values()))

    def joint_by_q(self, q: str) -> JointDof:
        for joint in self.joints:
            if joint.q == q:
                return joint
        raise KeyError(q)

    def p_origin_world_neutral(self, segment: str) -> np.ndarray:
        """Origin of ``segment`` relative to the pelvis origin in the neutral pose, m, (3,)."""
        p = np.zeros(3)
        name = segment
        while name:
            seg = self.segments[name]
            p = p + seg.origin_m
            name = seg.parent
        return p


def _mirror_name(name: str) -> str:
    if name.startswith("r_"):
        return "l_" + name[2:]
    if name.startswith("l_"):
        return "r_" + name[2:]
    return name


def _load_toml(path: Path) -> dict:
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except FileNotFoundError:
        raise InputError(f"{path}: file not found") from None
    except tomllib.TOMLDecodeError as error:
        raise InputError(f"{path}: not valid TOML: {error}") from None


def _vector(path: Path, where: str, key: str, value, *, unit: bool = False) -> np.ndarray:
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{path}: {where}: field '{key}' = {value!r} is not a list of 3 numbers") from None
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise InputError(f"{path}: {where}: field '{key}' = {value!r} must be 3 finite numbers")
    if unit:
        n = np.linalg.norm(v)
        if abs(n - 1.0) > 1e-9:
            raise InputError(f"{path}: {where}: field '{key}' = {value!r} must be a unit vector (norm {n:.6g})")
    return v


def _number(path: Path, where: str, key: str, value, *, positive=False, nonneg=False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"{path}: {where}: field '{key}' = {value!r} must be a finite number")
    if positive and value <= 0:
        raise InputError(f"{path}: {where}: field '{key}' = {value!r} must be > 0")
    if nonneg and value < 0:
        raise InputError(f"{path}: {where}: field '{key}' = {value!r} must be >= 0")
    return float(value)


def _require(path: Path, where: str, table: dict, key: str):
    if key not in table:
        raise InputError(f"{path}: {where}: missing field '{key}'")
    return table[key]


def _load_segments(path: Path) -> tuple[float, float, dict[str, Segment]]:
    doc = _load_toml(path)
    subject = _require(path, "[subject]", doc, "subject")
    stature = _number(path, "[subject]", "stature_m", _require(path, "[subject]", subject, "stature_m"), positive=True)
    body_mass = _number(
        path, "[subject]", "body_mass_kg", _require(path, "[subject]", subject, "body_mass_kg"), positive=True
    )
    raw = _require(path, "file", doc, "segments")
    segments: dict[str, Segment] = {}
    for name, entry in raw.items():
        where = f"segment '{name}'"
        parent = str(_require(path, where, entry, "parent"))
        bilateral = bool(entry.get("bilateral", False))
        if bilateral and not name.startswith("r_"):
            raise InputError(f"{path}: {where}: field 'bilateral' needs a right-side name starting 'r_'")
        gyr = _vector(path, where, "gyration", _require(path, where, entry, "gyration"))
        if np.any(gyr < 0):
            raise InputError(f"{path}: {where}: field 'gyration' = {list(gyr)} must be >= 0")
        g2 = gyr**2
        if any(g2[i] > g2[(i + 1) % 3] + g2[(i + 2) % 3] + 1e-12 for i in range(3)):
            raise InputError(
                f"{path}: {where}: field 'gyration' = {list(gyr)} violates the triangle inequality of "
                "principal moments (not a physical rigid body)"
            )
        color = entry.get("color", [0.7, 0.7, 0.7, 1.0])
        seg = Segment(
            name=name,
            parent=parent,
            origin_m=_vector(path, where, "origin_m", _require(path, where, entry, "origin_m")),
            length_m=_number(path, where, "length_m", _require(path, where, entry, "length_m"), positive=True),
            mass_kg=_number(path, where, "mass_kg", _require(path, where, entry, "mass_kg"), positive=True),
            direction=_vector(path, where, "direction", _require(path, where, entry, "direction"), unit=True),
            start_m=_vector(path, where, "start_m", entry.get("start_m", [0.0, 0.0, 0.0])),
            com_fraction=_number(path, where, "com_fraction", _require(path, where, entry, "com_fraction")),
            gyration=gyr,
            radius_m=_number(path, where, "radius_m", entry.get("radius_m", 0.04), positive=True),
            color=tuple(float(c) for c in color),
            table_i=tuple(entry.get("table_i", ())),
        )
        if not 0.0 <= seg.com_fraction <= 1.0:
            raise InputError(f"{path}: {where}: field 'com_fraction' = {seg.com_fraction} must be in [0, 1]")
        segments[name] = seg
        if bilateral:
            left = replace(
                seg,
                name=_mirror_name(name),
                parent=_mirror_name(parent),
                origin_m=MIRROR_Y @ seg.origin_m,
                direction=MIRROR_Y @ seg.direction,
                start_m=MIRROR_Y @ seg.start_m,
            )
            segments[left.name] = left
    roots = [s.name for s in segments.values() if not s.parent]
    if roots != ["pelvis"]:
        raise InputError(f"{path}: field 'parent': exactly one root segment 'pelvis' (parent \"\") expected, got {roots}")
    for seg in segments.values():
        if seg.parent and seg.parent not in segments:
            raise InputError(f"{path}: segment '{seg.name}': field 'parent' = '{seg.parent}' is not a known segment")
    # order parents before children (and detect cycles)
    ordered: dict[str, Segment] = {}
    pending = list(segments.values())
    while pending:
        progressed = False
        for seg in list(pending):
            if not seg.parent or seg.parent in ordered:
                ordered[seg.name] = seg
                pending.remove(seg)
                progressed = True
        if not progressed:
            raise InputError(f"{path}: field 'parent': cycle among segments {[s.name for s in pending]}")
    return stature, body_mass, ordered


def _load_joints(path: Path, segments: dict[str, Segment]) -> list[JointDof]:
    doc = _load_toml(path)
    joints = []
    seen_q, seen_name = set(), set()
    for i, entry in enumerate(_require(path, "file", doc, "joint")):
        where = f"joint #{i + 1} ({entry.get('q', '?')} '{entry.get('name', '?')}')"
        q = str(_require(path, where, entry, "q"))
        name = str(_require(path, where, entry, "name"))
        if q != f"Q{i + 1:02d}":
            raise InputError(f"{path}: {where}: field 'q' = '{q}' out of order (expected Q{i + 1:02d})")
        if name in seen_name or name.startswith("base_"):
            raise InputError(f"{path}: {where}: field 'name' = '{name}' is duplicated or reserved")
        seen_q.add(q)
        seen_name.add(name)
        parent = str(_require(path, where, entry, "parent"))
        child = str(_require(path, where, entry, "child"))
        for key, seg in (("parent", parent), ("child", child)):
            if seg not in segments:
                raise InputError(f"{path}: {where}: field '{key}' = '{seg}' is not a known segment")
        if segments[child].parent != parent:
            raise InputError(
                f"{path}: {where}: field 'parent' = '{parent}' but segment '{child}' has parent "
                f"'{segments[child].parent}' in anthropometry.toml"
            )
        joints.append(
            JointDof(
                q=q,
                name=name,
                parent=parent,
                child=child,
                axis=_vector(path, where, "axis", _require(path, where, entry, "axis"), unit=True),
                positive=str(entry.get("positive", "")),
                motion=str(entry.get("motion", "")),
            )
        )
    if len(joints) != 49:
        raise InputError(f"{path}: field 'joint': 49 body DOFs expected, got {len(joints)}")
    covered = {j.child for j in joints}
    missing = [s for s in segments if s != "pelvis" and s not in covered]
    if missing:
        raise InputError(f"{path}: segments {missing} have no joint to their parent")
    # the DOFs of one anatomical joint must be consecutive
    groups = [(j.parent, j.child) for j in joints]
    for k in range(1, len(groups)):
        if groups[k] != groups[k - 1] and groups[k] in groups[:k]:
            raise InputError(f"{path}: joint {joints[k].q} '{joints[k].name}': DOFs of one joint must be consecutive")
    return joints


def _limit_pair(path: Path, where: str, key: str, value) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2:
        raise InputError(f"{path}: {where}: field '{key}' = {value!r} must be [lower, upper]")
    lo = _number(path, where, f"{key} lower", value[0])
    hi = _number(path, where, f"{key} upper", value[1])
    if lo > hi:
        raise InputError(f"{path}: {where}: field '{key}': lower limit {lo} > upper limit {hi}")
    return lo, hi


def _load_limits(path: Path, joint_qs: list[str]) -> tuple[dict, dict]:
    doc = _load_toml(path)
    sets: dict[str, dict[str, tuple[float, float]]] = {}
    sources: dict[str, str] = {}
    pending = dict(doc)
    while pending:
        progressed = False
        for set_name, table in list(pending.items()):
            base = table.get("base")
            if base is not None and base not in sets:
                if base not in doc:
                    raise InputError(f"{path}: limit set '{set_name}': field 'base' = '{base}' is not a limit set")
                continue
            values = dict(sets[base]) if base else {}
            for key, value in table.items():
                if key in ("base", "source"):
                    continue
                if key not in joint_qs:
                    raise InputError(f"{path}: limit set '{set_name}': field '{key}' is not a DOF Q01..Q49")
                values[key] = _limit_pair(path, f"limit set '{set_name}', joint {key}", key, value)
            missing = [q for q in joint_qs if q not in values]
            if missing:
                raise InputError(f"{path}: limit set '{set_name}': no limits for {missing}")
            sets[set_name] = values
            sources[set_name] = str(table.get("source", ""))
            del pending[set_name]
            progressed = True
        if not progressed:
            raise InputError(f"{path}: field 'base': cycle among limit sets {list(pending)}")
    return sets, sources


def _load_torques(path: Path, joint_qs: list[str]) -> dict[str, tuple[float, float]]:
    table = _require(path, "file", _load_toml(path), "torque")
    out = {}
    for q in joint_qs:
        out[q] = _limit_pair(path, f"torque limits, joint {q}", q, _require(path, f"joint {q}", table, q))
        if out[q][0] > 0 or out[q][1] < 0:
            raise InputError(f"{path}: torque limits, joint {q}: field '{q}' = {out[q]} must contain 0")
    extra = [k for k in table if k not in joint_qs and k != "source"]
    if extra:
        raise InputError(f"{path}: torque limits: fields {extra} are not DOFs Q01..Q49")
    return out


def _load_freeze(path: Path, joint_qs: list[str]) -> dict[str, tuple[str, ...]]:
    doc = _load_toml(path)
    out = {}
    for set_name, table in doc.items():
        frozen = _require(path, f"freeze set '{set_name}'", table, "frozen")
        for q in frozen:
            if q not in joint_qs:
                raise InputError(f"{path}: freeze set '{set_name}': field 'frozen' entry '{q}' is not a DOF Q01..Q49")
        if len(set(frozen)) != len(frozen):
            raise InputError(f"{path}: freeze set '{set_name}': field 'frozen' has duplicates")
        out[set_name] = tuple(sorted(frozen))
    return out


def _load_foot(path: Path, segments: dict[str, Segment]):
    doc = _load_toml(path)
    points = []
    for name, entry in _require(path, "file", doc, "points").items():
        where = f"foot point '{name}'"
        seg = "r_" + str(_require(path, where, entry, "segment"))
        if seg not in segments:
            raise InputError(f"{path}: {where}: field 'segment' = '{entry['segment']}' is not a foot segment")
        p = _vector(path, where, "p_m", _require(path, where, entry, "p_m"))
        points.append(FootPoint(f"r_{name}", seg, p))
    points += [FootPoint(_mirror_name(p.name), _mirror_name(p.segment), MIRROR_Y @ p.p_m) for p in list(points)]
    boxes = {}
    for name, entry in doc.get("visual", {}).items():
        where = f"foot visual '{name}'"
        c = _vector(path, where, "center_m", _require(path, where, entry, "center_m"))
        s = _vector(path, where, "size_m", _require(path, where, entry, "size_m"))
        boxes["r_" + name] = (c, s)
        boxes["l_" + name] = (MIRROR_Y @ c, s)
    return points, boxes


def load_model_data(directory: str | Path | None = None) -> ModelData:
    """Read and validate the data files in ``directory`` (default: the repository's ``models/``)."""
    d = Path(directory) if directory is not None else MODELS_DIR
    stature, body_mass, segments = _load_segments(d / FILES["anthropometry"])
    joints = _load_joints(d / FILES["joints"], segments)
    qs = [j.q for j in joints]
    limit_sets, sources = _load_limits(d / FILES["limits"], qs)
    if "running" not in limit_sets:
        raise InputError(f"{d / FILES['limits']}: limit set 'running' (the default) is missing")
    torques = _load_torques(d / FILES["torque"], qs)
    freeze = _load_freeze(d / FILES["freeze"], qs)
    points, boxes = _load_foot(d / FILES["foot"], segments)
    data = ModelData(
        stature_m=stature,
        body_mass_kg=body_mass,
        segments=segments,
        joints=joints,
        limit_sets_deg=limit_sets,
        limit_sources=sources,
        torque_limits=torques,
        freeze_sets=freeze,
        foot_points=points,
        foot_boxes=boxes,
        directory=d,
    )
    if abs(data.total_mass_kg - body_mass) > 1e-6:
        raise InputError(
            f"{d / FILES['anthropometry']}: [subject]: field 'body_mass_kg' = {body_mass} differs from the "
            f"sum of segment masses {data.total_mass_kg:.6f}"
        )
    return data
