"""Generate the SDFormat description of the human (``sdf/human.sdf``) from the data in ``models/``.

Frames: every link frame is parallel to the model (world) frame in the neutral pose (x forward, y left,
z up) with its origin at the segment's proximal joint; the pelvis origin (hip-centre midpoint) is the
model origin.  Multi-DOF anatomical joints are chains of revolute joints through massless links named
``<joint>_link``.  Each joint carries ``<limit>`` lower/upper (rad) from the chosen limit set and
``<effort>`` = max |Table 7.5 limit| x torque_scale, so Drake adds one actuator per joint.  Foot contact
points are model ``<frame>`` elements attached to the foot links.  The floating base is NOT in the SDF:
:func:`drake_runner.model.human.build_human` adds it (six 1-DOF joints).

Regenerate the committed file with ``python -m drake_runner.model.sdf_writer``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from drake_runner.errors import InputError
from drake_runner.model.anthropometry import JointDof, ModelData, load_model_data

SDF_PATH = Path(__file__).resolve().parents[2] / "sdf" / "human.sdf"


@dataclass(frozen=True)
class JointGroup:
    """Consecutive DOFs from ``parent`` to ``child``; ``links[k]`` is the body after ``dofs[k]``."""

    parent: str
    child: str
    dofs: tuple[JointDof, ...]
    links: tuple[str, ...]  # intermediate link names then the child segment


def joint_groups(data: ModelData) -> list[JointGroup]:
    groups: list[JointGroup] = []
    current: list[JointDof] = []
    for joint in data.joints + [None]:
        if current and (joint is None or (joint.parent, joint.child) != (current[0].parent, current[0].child)):
            links = tuple(f"{d.name}_link" for d in current[:-1]) + (current[0].child,)
            groups.append(JointGroup(current[0].parent, current[0].child, tuple(current), links))
            current = []
        if joint is not None:
            current.append(joint)
    return groups


def resolve_limits_rad(
    data: ModelData,
    limit_set: str = "running",
    joint_limit_overrides: dict[str, tuple[float, float]] | None = None,
) -> dict[str, tuple[float, float]]:
    """Joint angle limits in rad per Q number: the named set (degrees in the file) plus overrides.

    ``joint_limit_overrides`` maps a Q number ("Q39") or joint name ("r_knee_flexion") to (lower, upper)
    in **radians**.
    """
    if limit_set not in data.limit_sets_deg:
        raise InputError(
            f"limit set '{limit_set}' is not defined in {data.directory / 'limits.toml'}; "
            f"choose one of {sorted(data.limit_sets_deg)}"
        )
    limits = {q: (math.radians(lo), math.radians(hi)) for q, (lo, hi) in data.limit_sets_deg[limit_set].items()}
    by_name = {j.name: j.q for j in data.joints}
    for key, value in (joint_limit_overrides or {}).items():
        q = by_name.get(key, key)
        if q not in limits:
            raise InputError(f"joint_limit_overrides: '{key}' is neither a DOF Q01..Q49 nor a body joint name")
        lo, hi = (float(v) for v in value)
        if not lo <= hi:
            raise InputError(f"joint_limit_overrides: joint '{key}': lower limit {lo} > upper limit {hi}")
        limits[q] = (lo, hi)
    return limits


def _f(x: float) -> str:
    x = float(x)
    if x == 0.0:
        return "0"
    return repr(x)  # shortest text that round-trips exactly


def _v(v) -> str:
    return " ".join(_f(x) for x in v)


def _visual(name: str, seg, data: ModelData) -> list[str]:
    """Simple geometry: boxes for pelvis/thorax/feet, sphere head, cylinders spine, capsules limbs."""
    r = seg.radius_m
    mid = seg.start_m + 0.5 * seg.length_m * seg.direction
    rpy = "0 0 0"
    if abs(seg.direction[1]) > 0.5:
        rpy = f"{_f(math.pi / 2)} 0 0"
    elif abs(seg.direction[0]) > 0.5:
        rpy = f"0 {_f(math.pi / 2)} 0"
    if seg.name in data.foot_boxes:
        center, size = data.foot_boxes[seg.name]
        pose, geom = f"{_v(center)} 0 0 0", f"<box><size>{_v(size)}</size></box>"
    elif seg.name == "pelvis":
        pose, geom = f"{_v(mid)} 0 0 0", f"<box><size>{_v([0.8 * r, 2.0 * r, 1.3 * seg.length_m])}</size></box>"
    elif seg.name == "thorax":
        pose, geom = f"{_v(mid)} 0 0 0", f"<box><size>{_v([1.4 * r, 2.3 * r, seg.length_m])}</size></box>"
    elif seg.name == "head":
        pose, geom = f"{_v(mid)} 0 0 0", f"<sphere><radius>{_f(r)}</radius></sphere>"
    elif seg.name.startswith("spine"):
        pose, geom = f"{_v(mid)} {rpy}", (
            f"<cylinder><radius>{_f(r)}</radius><length>{_f(seg.length_m)}</length></cylinder>"
        )
    else:
        length = max(seg.length_m - 2.0 * r, 1e-3)
        pose, geom = f"{_v(mid)} {rpy}", f"<capsule><radius>{_f(r)}</radius><length>{_f(length)}</length></capsule>"
    rgba = _v(seg.color)
    return [
        f'    <visual name="{name}_visual">',
        f"      <pose>{pose}</pose>",
        f"      <geometry>{geom}</geometry>",
        f"      <material><diffuse>{rgba}</diffuse><ambient>{rgba}</ambient></material>",
        "    </visual>",
    ]


def _link(name: str, p_model: np.ndarray, seg, data: ModelData) -> list[str]:
    lines = [f'  <link name="{name}">', f"    <pose>{_v(p_model)} 0 0 0</pose>"]
    if seg is None:  # massless intermediate link of a multi-DOF joint
        lines += [
            "    <inertial>",
            "      <mass>0</mass>",
            "      <inertia><ixx>0</ixx><iyy>0</iyy><izz>0</izz><ixy>0</ixy><ixz>0</ixz><iyz>0</iyz></inertia>",
            "    </inertial>",
        ]
    else:
        inertia = seg.inertia_com_kgm2
        lines += [
            "    <inertial>",
            f"      <pose>{_v(seg.p_com_m)} 0 0 0</pose>",
            f"      <mass>{_f(seg.mass_kg)}</mass>",
            f"      <inertia><ixx>{_f(inertia[0])}</ixx><iyy>{_f(inertia[1])}</iyy><izz>{_f(inertia[2])}</izz>"
            "<ixy>0</ixy><ixz>0</ixz><iyz>0</iyz></inertia>",
            "    </inertial>",
        ]
        lines += _visual(name, seg, data)
    lines.append("  </link>")
    return lines


def generate_sdf(
    data: ModelData | None = None,
    *,
    limit_set: str = "running",
    torque_scale: float = 1.0,
    joint_limit_overrides: dict[str, tuple[float, float]] | None = None,
) -> str:
    """SDFormat text of the human body (no floating base) for ``data`` (default: ``models/`` as is)."""
    if data is None:
        data = load_model_data()
    if not torque_scale > 0:
        raise InputError(f"torque_scale = {torque_scale!r} must be > 0")
    limits = resolve_limits_rad(data, limit_set, joint_limit_overrides)
    out = [
        '<?xml version="1.0"?>',
        "<!-- GENERATED by drake_runner.model.sdf_writer from models/*.toml: do not edit by hand. -->",
        f"<!-- stature {_f(data.stature_m)} m, body mass {_f(data.total_mass_kg)} kg, limit set '{limit_set}', "
        f"torque scale {_f(torque_scale)}. Frames: x forward, y left, z up; link frames parallel to the model "
        "frame in the neutral pose. -->",
        '<sdf version="1.9">',
        '<model name="human">',
    ]
    segs = data.segments
    out += _link("pelvis", np.zeros(3), segs["pelvis"], data)
    for group in joint_groups(data):
        p = data.p_origin_world_neutral(group.child)
        for k, link in enumerate(group.links):
            out += _link(link, p, segs[link] if link in segs else None, data)
        parents = (group.parent,) + group.links[:-1]
        for dof, parent, child in zip(group.dofs, parents, group.links):
            lo, hi = limits[dof.q]
            effort = max(abs(x) for x in data.torque_limits[dof.q]) * torque_scale
            out += [
                f'  <joint name="{dof.name}" type="revolute">',
                f"    <!-- {dof.q}: {dof.motion}; positive = {dof.positive} -->",
                f"    <parent>{parent}</parent>",
                f"    <child>{child}</child>",
                "    <axis>",
                f"      <xyz>{_v(dof.axis)}</xyz>",
                f"      <limit><lower>{_f(lo)}</lower><upper>{_f(hi)}</upper><effort>{_f(effort)}</effort></limit>",
                "    </axis>",
                "  </joint>",
            ]
    for point in data.foot_points:
        out += [
            f'  <frame name="{point.name}" attached_to="{point.segment}">',
            f'    <pose relative_to="{point.segment}">{_v(point.p_m)} 0 0 0</pose>',
            "  </frame>",
        ]
    out += ["</model>", "</sdf>", ""]
    return "\n".join(out)


def write_sdf(path: str | Path = SDF_PATH) -> Path:
    """Write the default model (``models/`` as is, running limits) to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(generate_sdf())
    return path


if __name__ == "__main__":
    print(f"wrote {write_sdf()}")
