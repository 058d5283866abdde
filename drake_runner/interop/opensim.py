"""A solved stride for OpenSim: the model, its motion and its external loads (``export --opensim``).

Everything is read from the Drake plant that ``build_human`` makes for the results' case (the
same model data, scaling and limit set), so the OpenSim model cannot drift from the one that was
solved:

- ``model.osim``: one body per segment (mass, centre of mass, inertia about it, a simple shape
  from the plant's illustration geometry, the Plug-in Gait markers of ``models/markers.toml``);
  one ``CustomJoint`` per anatomical joint whose rotation axes are the plant's chain of revolute
  joints in order (OpenSim composes a CustomJoint's rotations body-fixed, like the chain), named
  with our coordinate names and ranges; the virtual base is the ``ground_pelvis`` joint (translations
  ``base_x, base_y, base_z`` along our world axes, then ``base_yaw, base_pitch, base_roll``).
  OpenSim's ground is y-up (x forward, y up, z right); our world (x forward, y left, z up) is the
  frame ``world`` on the ground, turned −90° about x, so the base coordinates keep their meaning.
- ``coordinates.mot``: the stride's coordinates (``drake_runner.results.exports.mot_text``: degrees,
  translations in metres).
- ``external_loads.mot`` + ``external_loads.xml``: one ``ExternalForce`` per foot segment that
  carries ground reaction (``drake_runner.interop.loads``: force at the centre of pressure, free
  moment as torque; force, point and torque in ground axes) and one per carried load (force in
  ground axes at its point fixed in the body). Columns: ``ground_<body>_force_v{x,y,z}``,
  ``ground_<body>_force_p{x,y,z}``, ``ground_<body>_torque_{x,y,z}``, ``load_<name>_force_v{x,y,z}``,
  ``load_<name>_point_p{x,y,z}``.
- ``inverse_dynamics.xml``: an ``InverseDynamicsTool`` setup of those files, no filtering, output
  ``inverse_dynamics.sto``; its file names are relative to DIR, so run it there
  (``opensim-cmd run-tool inverse_dynamics.xml``, or ``opensim.InverseDynamicsTool(...).run()``).

No OpenSim installation is needed to write the files (plain XML and text).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.tree import BodyIndex, PrismaticJoint, RevoluteJoint

from drake_runner.errors import InputError
from drake_runner.files import check_writable, directory_replaced_when_complete
from drake_runner.results.exports import mot_text
from drake_runner.interop.loads import StrideLoads, stride_loads, study_of
from drake_runner.interop.markers import Marker, load_markers

R_GW = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])   # our world's axes in OpenSim's ground
DOCUMENT_VERSION = "40600"                                              # OpenSim 4.6 files
FILES = {"model": "model.osim", "coordinates": "coordinates.mot", "loads_data": "external_loads.mot",
         "loads": "external_loads.xml", "setup": "inverse_dynamics.xml"}
ID_OUTPUT = "inverse_dynamics.sto"
OPENSIM_OUTPUTS = (ID_OUTPUT, "opensim.log")     # what running the setup in DIR adds to it
UNBOUNDED_RANGE = {"translational": (-100.0, 100.0), "rotational": (-2 * math.pi, 2 * math.pi)}
DEFAULT_COLOR = (0.7, 0.7, 0.7)


@dataclass(frozen=True)
class ChainJoint:
    """One OpenSim joint made of a chain of plant joints between two segments (or the ground):
    the parent-side frame F (pose ``X_PF`` in the parent body, or in our world for the base), the
    child-side frame M (pose ``X_CM`` in the child body), then ``translations`` and ``rotations``,
    each (coordinate, unit axis in F (translations) or in the frame turned so far (rotations),
    lower, upper)."""

    name: str
    parent: str            # "ground" for the base
    child: str
    X_PF: RigidTransform
    X_CM: RigidTransform
    translations: list[tuple[str, np.ndarray, float, float]]
    rotations: list[tuple[str, np.ndarray, float, float]]


def _segments(plant) -> list:
    """The plant's bodies that carry mass (the segments), parents first."""
    bodies = [plant.get_body(BodyIndex(i)) for i in range(1, plant.num_bodies())]
    return [body for body in bodies if body.default_mass() > 0]


def chain_joints(plant) -> list[ChainJoint]:
    """The plant's joints grouped into one chain per segment, from the segment up to the previous
    segment (or the world) through the massless links in between."""
    joint_to = {plant.get_joint(j).child_body().index(): plant.get_joint(j) for j in plant.GetJointIndices()}
    world = plant.world_body().index()
    out = []
    for segment in _segments(plant):
        chain, body = [], segment
        while True:
            joint = joint_to[body.index()]
            chain.insert(0, joint)
            body = joint.parent_body()
            if body.index() == world or body.default_mass() > 0:
                break
        for before, after in zip(chain, chain[1:]):
            X_MF = before.frame_on_child().GetFixedPoseInBodyFrame().inverse() @ \
                after.frame_on_parent().GetFixedPoseInBodyFrame()
            if not X_MF.IsNearlyIdentity(1e-12):
                raise ValueError(f"joints {before.name()} and {after.name()} are not at one point with one "
                                 "orientation: not one OpenSim CustomJoint")
        translations, rotations = [], []
        for joint in chain:
            lo, hi = float(joint.position_lower_limits()[0]), float(joint.position_upper_limits()[0])
            if isinstance(joint, PrismaticJoint):
                if rotations:
                    raise ValueError(f"{joint.name()}: a translation after a rotation is not a CustomJoint")
                translations.append((joint.name(), np.array(joint.translation_axis()), lo, hi))
            elif isinstance(joint, RevoluteJoint):
                rotations.append((joint.name(), np.array(joint.revolute_axis()), lo, hi))
            else:
                raise ValueError(f"{joint.name()}: {type(joint).__name__} has no OpenSim equivalent here")
        if len(translations) > 3 or len(rotations) > 3:
            raise ValueError(f"{segment.name()}: more than three translations or rotations in one joint")
        parent = body.name() if body.index() != world else "ground"
        out.append(ChainJoint(f"{parent}_{segment.name()}", parent, segment.name(),
                              chain[0].frame_on_parent().GetFixedPoseInBodyFrame(),
                              chain[-1].frame_on_child().GetFixedPoseInBodyFrame(), translations, rotations))
    return out


# -- XML helpers -----------------------------------------------------------------------------------
def _num(x: float) -> str:
    return repr(float(x)) if x != 0 else "0"


def _vec(v) -> str:
    return " ".join(_num(x) for x in v)


def _sub(parent: ET.Element, tag: str, text: str | None = None, **attrs) -> ET.Element:
    element = ET.SubElement(parent, tag, attrs)
    if text is not None:
        element.text = text
    return element


def xyz_body_fixed(R: np.ndarray) -> np.ndarray:
    """OpenSim's frame orientation: angles (a, b, c) with R = Rx(a)·Ry(b)·Rz(c), rad."""
    b = math.asin(max(-1.0, min(1.0, R[0, 2])))
    return np.array([math.atan2(-R[1, 2], R[2, 2]), b, math.atan2(-R[0, 1], R[0, 0])])


def _offset_frame(parent: ET.Element, name: str, socket_parent: str, X: RigidTransform) -> ET.Element:
    frame = _sub(parent, "PhysicalOffsetFrame", name=name)
    _sub(frame, "socket_parent", socket_parent)
    _sub(frame, "translation", _vec(X.translation()))
    _sub(frame, "orientation", _vec(xyz_body_fixed(X.rotation().matrix())))
    return frame


def _completed_axes(axes: list[np.ndarray]) -> list[np.ndarray]:
    """``axes`` followed by unit axes that make three independent ones (OpenSim needs three
    rotation and three translation axes in every CustomJoint; the extra ones do not move)."""
    out = [np.asarray(a, float) for a in axes]
    for candidate in np.eye(3):
        if len(out) == 3:
            break
        if np.linalg.matrix_rank(np.array(out + [candidate]), tol=1e-9) == len(out) + 1:
            out.append(candidate)
    return out


def _coordinate(parent: ET.Element, name: str, lo: float, hi: float, kind: str) -> None:
    bounded = math.isfinite(lo) and math.isfinite(hi)
    lo, hi = (lo, hi) if bounded else UNBOUNDED_RANGE[kind]
    c = _sub(parent, "Coordinate", name=name)
    _sub(c, "default_value", _num(min(max(0.0, lo), hi)))
    _sub(c, "range", f"{_num(lo)} {_num(hi)}")
    _sub(c, "clamped", "true" if bounded else "false")
    _sub(c, "locked", "false")


def _custom_joint(parent: ET.Element, joint: ChainJoint) -> None:
    j = _sub(parent, "CustomJoint", name=joint.name)
    parent_frame = "world" if joint.parent == "ground" else f"{joint.parent}_offset"
    _sub(j, "socket_parent_frame", parent_frame)
    _sub(j, "socket_child_frame", f"{joint.child}_offset")
    coordinates = _sub(j, "coordinates")
    for name, _, lo, hi in joint.rotations:
        _coordinate(coordinates, name, lo, hi, "rotational")
    for name, _, lo, hi in joint.translations:
        _coordinate(coordinates, name, lo, hi, "translational")
    frames = _sub(j, "frames")
    if joint.parent == "ground":
        X_GF = RigidTransform(RotationMatrix(R_GW)) @ joint.X_PF
        _offset_frame(frames, parent_frame, "/ground", X_GF)
    else:
        _offset_frame(frames, parent_frame, f"/bodyset/{joint.parent}", joint.X_PF)
    _offset_frame(frames, f"{joint.child}_offset", f"/bodyset/{joint.child}", joint.X_CM)
    transform = _sub(j, "SpatialTransform")
    for kind, used in (("rotation", joint.rotations), ("translation", joint.translations)):
        axes = _completed_axes([axis for _, axis, _, _ in used])
        for i, axis in enumerate(axes):
            t = _sub(transform, "TransformAxis", name=f"{kind}{i + 1}")
            _sub(t, "coordinates", used[i][0] if i < len(used) else "")
            _sub(t, "axis", _vec(axis))
            if i < len(used):
                _sub(_sub(t, "LinearFunction", name="function"), "coefficients", "1 0")
            else:
                _sub(_sub(t, "Constant", name="function"), "value", "0")


def _geometry(parent: ET.Element, name: str, shape, color) -> None:
    kind = type(shape).__name__
    if kind == "Box":
        element = _sub(parent, "Brick", name=name)
        _sub(element, "half_lengths", _vec(0.5 * np.array(shape.size())))
    elif kind == "Sphere":
        element = _sub(parent, "Sphere", name=name)
        _sub(element, "radius", _num(shape.radius()))
    else:   # Cylinder and Capsule (long axis z): the ellipsoid that spans them
        r, half = shape.radius(), 0.5 * shape.length() + (shape.radius() if kind == "Capsule" else 0.0)
        element = _sub(parent, "Ellipsoid", name=name)
        _sub(element, "radii", _vec([r, r, half]))
    _sub(element, "socket_frame", "..")
    _sub(_sub(element, "Appearance"), "color", _vec(np.round(color, 4)))


def _body(parent: ET.Element, body, scene_graph) -> None:
    plant = body.GetParentPlant()
    p_BoBcm = body.default_com()
    I_Bcm = body.default_spatial_inertia().Shift(p_BoBcm).CalcRotationalInertia().CopyToFullMatrix3()
    b = _sub(parent, "Body", name=body.name())
    if scene_graph is not None:
        from pydrake.geometry import Rgba, Role

        inspector = scene_graph.model_inspector()
        components = _sub(b, "components")
        for i, g in enumerate(inspector.GetGeometries(plant.GetBodyFrameIdOrThrow(body.index()), Role.kIllustration)):
            color = inspector.GetIllustrationProperties(g).GetPropertyOrDefault("phong", "diffuse", Rgba(*DEFAULT_COLOR))
            frame = _offset_frame(components, f"{body.name()}_visual{i}", "..", inspector.GetPoseInFrame(g))
            _geometry(_sub(frame, "attached_geometry"), f"{body.name()}_shape{i}", inspector.GetShape(g),
                      (color.r(), color.g(), color.b()))
    _sub(b, "mass", _num(body.default_mass()))
    _sub(b, "mass_center", _vec(p_BoBcm))
    _sub(b, "inertia", _vec([I_Bcm[0, 0], I_Bcm[1, 1], I_Bcm[2, 2], I_Bcm[0, 1], I_Bcm[0, 2], I_Bcm[1, 2]]))


def _document(root_tag: str, name: str | None = None) -> tuple[ET.Element, ET.Element]:
    document = ET.Element("OpenSimDocument", Version=DOCUMENT_VERSION)
    root = _sub(document, root_tag, **({"name": name} if name else {}))
    return document, root


def _text(document: ET.Element) -> str:
    ET.indent(document, space="\t")
    return '<?xml version="1.0" encoding="UTF-8" ?>\n' + ET.tostring(document, encoding="unicode") + "\n"


def model_text(model, name: str, markers: list[Marker] = (), scene_graph=None) -> str:
    """The ``.osim`` text of ``model`` (a ``HumanModel``): bodies and joints from its plant,
    ``markers`` on their segments, shapes from ``scene_graph`` when given."""
    plant = model.plant
    document, m = _document("Model", name)
    _sub(m, "credits", "drake_runner: the 55-DOF human of models/*.toml, exported from its Drake plant")
    _sub(m, "length_units", "meters")
    _sub(m, "force_units", "N")
    _sub(m, "gravity", _vec(R_GW @ np.asarray(plant.gravity_field().gravity_vector())))
    _sub(m, "Ground", name="ground")
    bodies = _sub(_sub(m, "BodySet", name="bodyset"), "objects")
    for body in _segments(plant):
        _body(bodies, body, scene_graph)
    joints = _sub(_sub(m, "JointSet", name="jointset"), "objects")
    for joint in chain_joints(plant):
        _custom_joint(joints, joint)
    if markers:
        objects = _sub(_sub(m, "MarkerSet", name="markerset"), "objects")
        for marker in markers:
            k = _sub(objects, "Marker", name=marker.name)
            _sub(k, "socket_parent_frame", f"/bodyset/{marker.segment}")
            _sub(k, "location", _vec(marker.p_B_m))
            _sub(k, "fixed", "true")
    return _text(document)


# -- external loads --------------------------------------------------------------------------------
def _load_columns(loads: StrideLoads) -> tuple[list[str], list[np.ndarray], list[dict]]:
    """(column names, column blocks (N×3 each), one ExternalForce description per load)."""
    names, blocks, forces = [], [], []
    for c in loads.contacts:
        stem = f"ground_{c.body}"
        names += [f"{stem}_force_v{a}" for a in "xyz"] + [f"{stem}_force_p{a}" for a in "xyz"] + \
                 [f"{stem}_torque_{a}" for a in "xyz"]
        blocks += [c.f_W_N @ R_GW.T, c.p_W_m @ R_GW.T, c.tau_W_Nm @ R_GW.T]
        forces.append({"name": f"{c.body}_ground_reaction", "applied_to_body": c.body,
                       "force_expressed_in_body": "ground", "point_expressed_in_body": "ground",
                       "force_identifier": f"{stem}_force_v", "point_identifier": f"{stem}_force_p",
                       "torque_identifier": f"{stem}_torque_"})
    for load in loads.carried:
        stem = f"load_{load.name}"
        names += [f"{stem}_force_v{a}" for a in "xyz"] + [f"{stem}_point_p{a}" for a in "xyz"]
        blocks += [load.f_W_N @ R_GW.T, np.tile(load.p_B_m, (len(load.f_W_N), 1))]
        forces.append({"name": load.name, "applied_to_body": load.body, "force_expressed_in_body": "ground",
                       "point_expressed_in_body": load.body, "force_identifier": f"{stem}_force_v",
                       "point_identifier": f"{stem}_point_p"})
    for force in forces:    # OpenSim finds a load's columns by name prefix: each must find exactly three
        for key in ("force_identifier", "point_identifier", "torque_identifier"):
            if key in force and sum(n.startswith(force[key]) for n in names) != 3:
                raise InputError(f"load '{force['name']}': its name makes OpenSim column names that another "
                                 "load's begin with; rename the loads in the case")
    return names, blocks, forces


def external_loads_mot_text(loads: StrideLoads, name: str = "external_loads") -> str:
    """The external loads' data file (newtons, metres, N·m, ground axes; ``inDegrees=no``)."""
    names, blocks, _ = _load_columns(loads)
    table = np.column_stack([loads.t_s] + blocks)
    lines = [name, "version=1", f"nRows={table.shape[0]}", f"nColumns={table.shape[1]}", "inDegrees=no",
             "endheader", "\t".join(["time"] + names)]
    lines += ["\t".join(f"{v:.12g}" for v in row) for row in table]
    return "\n".join(lines) + "\n"


def external_loads_xml_text(loads: StrideLoads, datafile: str = FILES["loads_data"]) -> str:
    """The ``ExternalLoads`` file that applies ``datafile``'s columns to the bodies."""
    _, _, forces = _load_columns(loads)
    document, root = _document("ExternalLoads", "external_loads")
    objects = _sub(root, "objects")
    for force in forces:
        f = _sub(objects, "ExternalForce", name=force["name"])
        for key in ("applied_to_body", "force_expressed_in_body", "point_expressed_in_body",
                    "force_identifier", "point_identifier", "torque_identifier"):
            if key in force:
                _sub(f, key, force[key])
    _sub(root, "groups")
    _sub(root, "datafile", datafile)
    return _text(document)


def inverse_dynamics_setup_text(name: str = "inverse_dynamics") -> str:
    """An ``InverseDynamicsTool`` setup of the exported files, without filtering, over every
    sample (no ``time_range``: OpenSim's default is the whole motion; one written from the
    samples' own times can drop the last sample, which the motion file rounds)."""
    document, root = _document("InverseDynamicsTool", name)
    _sub(root, "results_directory", ".")
    _sub(root, "model_file", FILES["model"])
    _sub(root, "forces_to_exclude")
    _sub(root, "external_loads_file", FILES["loads"])
    _sub(root, "coordinates_file", FILES["coordinates"])
    _sub(root, "lowpass_cutoff_frequency_for_coordinates", "-1")
    _sub(root, "output_gen_force_file", ID_OUTPUT)
    return _text(document)


# -- the export ------------------------------------------------------------------------------------
def check_directory_target(path: Path, force: bool) -> None:
    """Refuse an existing ``path`` unless ``force``; even then only a directory holding nothing but
    these exports and OpenSim's outputs of them (or nothing) is replaced."""
    if not path.exists() and not path.is_symlink():
        return check_writable(path)
    if not force:
        raise InputError(f"{path}: already exists; choose another directory or pass --force to replace it")
    if not path.is_dir() or path.is_symlink():
        raise InputError(f"{path}: exists and is not a directory; refusing to replace it")
    others = sorted(p.name for p in path.iterdir() if p.name not in {*FILES.values(), *OPENSIM_OUTPUTS})
    if others:
        raise InputError(f"{path}: holds other files ({', '.join(others[:3])}); refusing to replace it even "
                         "with --force")
    check_writable(path)


def opensim_files(solution) -> dict[str, str]:
    """The exported files' names and texts for ``solution`` (a ``GaitSolution`` with its case)."""
    study = study_of(solution)
    model = study.case.build_model(with_scene_graph=True)    # the case's plant, with its shapes
    name = str(solution.summary.get("name", "drake_runner"))
    loads = stride_loads(solution, study)
    return {
        FILES["model"]: model_text(model, name, load_markers(model), model.scene_graph),
        FILES["coordinates"]: mot_text(solution, name),
        FILES["loads_data"]: external_loads_mot_text(loads, f"{name} external loads"),
        FILES["loads"]: external_loads_xml_text(loads),
        FILES["setup"]: inverse_dynamics_setup_text(f"{name} inverse dynamics"),
    }


def write_opensim(solution, directory: str | Path, *, force: bool = False) -> Path:
    """Write the OpenSim files of ``solution`` into ``directory``, atomically: they are written
    into a hidden directory beside it, which replaces it only when complete."""
    target = Path(directory)
    check_directory_target(target, force)
    files = opensim_files(solution)
    with directory_replaced_when_complete(target) as tmp:
        for file_name, text in files.items():
            (tmp / file_name).write_text(text, encoding="utf-8")
    return target
