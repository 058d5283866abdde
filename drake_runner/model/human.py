"""The 55-DOF human as a Drake ``MultibodyPlant``: :func:`build_human` and :class:`HumanModel`.

Generalized coordinates (q̇ = v, nq = nv = 55), Drake order, asserted at build time:

- ``q[0:6]``  = ``base_x, base_y, base_z`` (m, prismatic along world x, y, z), then ``base_yaw`` (about z),
  ``base_pitch`` (about the new y), ``base_roll`` (about the new x) -- pelvis orientation
  R_WP = Rz(yaw) Ry(pitch) Rx(roll), pelvis origin (hip-centre midpoint) at (x, y, z).
- ``q[6:55]`` = body DOFs in thesis order Q01..Q49 (``q[5 + n]`` is thesis Qn): spine Q01-Q12, right arm
  Q13-Q21, left arm Q22-Q30, neck Q31-Q35, right leg Q36-Q42, left leg Q43-Q49.  Names in
  ``models/joints.toml`` and :attr:`HumanModel.position_names`.

The floating base is the thesis's "virtual branch": six 1-DOF joints through massless links (not an
``RpyFloatingJoint``, whose velocities are not RPY rates), so every velocity is the time derivative of a
coordinate and joint limits/B-splines apply to q and v alike.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.systems.framework import DiagramBuilder

from drake_runner.constants import GRAVITY_M_S2
from drake_runner.dynamics.virtual_base import add_virtual_base
from drake_runner.dynamics.whole_body import BASE_JOINT_NAMES
from drake_runner.errors import InputError
from drake_runner.model.actuators import JointActuators, tendon_stiffness
from drake_runner.model.passive import PASSIVE_SETS, passive_moments
from drake_runner.model.anthropometry import ModelData, load_model_data
from drake_runner.model.strength import CALIBRATIONS, Subject, measured_strength
from drake_runner.model.mirror import mirror_map
from drake_runner.model.scaling import scale_model_data
from drake_runner.model.sdf_writer import SDF_PATH, generate_sdf, resolve_limits_rad

NUM_BASE = 6
BASE_JOINTS = BASE_JOINT_NAMES
STRENGTH_SETS = ("thesis",) + CALIBRATIONS   # "thesis": Table 7.5; the others: drake_runner.model.strength


@dataclass(frozen=True)
class ContactPoint:
    """A foot contact point: ``p_BC`` (m, shape (3,)) in the frame of Drake body ``body_name``."""

    name: str  # e.g. "r_heel_center", "l_ball_medial", "r_toe_lateral"
    body_name: str  # e.g. "r_rearfoot", "l_forefoot"
    p_BC: np.ndarray


@dataclass
class HumanModel:
    """A finalized 55-DOF plant plus the data it came from.  Arrays are in Drake position order."""

    plant: MultibodyPlant
    scene_graph: object | None
    builder: DiagramBuilder | None
    data: ModelData
    limit_set: str
    torque_scale: float
    position_names: list[str]
    joint_names: list[str]
    q_lower: np.ndarray
    q_upper: np.ndarray
    tau_lower: np.ndarray
    tau_upper: np.ndarray
    total_mass_kg: float
    stature_m: float
    mirror_permutation: np.ndarray
    mirror_sign: np.ndarray
    contact_points: dict[str, ContactPoint]
    thesis_index: dict[str, int]  # "Q01".."Q49" -> coordinate index (= 5 + n)
    strength: str = "thesis"      # the strength set: "thesis" (constant limits, Table 7.5) or a measured one
    actuators: JointActuators | None = None   # torque generators of a measured strength set (None: thesis)
    diagram: object | None = None
    _index: dict[str, int] = field(default_factory=dict, repr=False)

    # -- indices -------------------------------------------------------------------------------
    @property
    def num_positions(self) -> int:
        return self.plant.num_positions()

    def index(self, name: str) -> int:
        """Coordinate index of a joint name ("r_knee_flexion", "base_z") or thesis number ("Q39")."""
        if name in self.thesis_index:
            return self.thesis_index[name]
        try:
            return self._index[name]
        except KeyError:
            raise InputError(f"'{name}' is not a coordinate of the human model") from None

    def _freeze(self, freeze_set: str) -> tuple[str, ...]:
        if freeze_set not in self.data.freeze_sets:
            raise InputError(
                f"freeze set '{freeze_set}' is not defined in {self.data.directory / 'freeze_sets.toml'}; "
                f"choose one of {sorted(self.data.freeze_sets)}"
            )
        return self.data.freeze_sets[freeze_set]

    def frozen_indices(self, freeze_set: str) -> np.ndarray:
        """Sorted coordinate indices welded for ``freeze_set`` ("running", "upper_body", "walking", "none")."""
        return np.array(sorted(self.thesis_index[q] for q in self._freeze(freeze_set)), dtype=int)

    def active_indices(self, freeze_set: str) -> np.ndarray:
        """Sorted coordinate indices left free by ``freeze_set`` (base included): 33 for "running"."""
        frozen = set(self.frozen_indices(freeze_set).tolist())
        return np.array([i for i in range(self.num_positions) if i not in frozen], dtype=int)

    # -- poses ---------------------------------------------------------------------------------
    def standing_positions(self) -> np.ndarray:
        """Neutral standing pose, (55,): all body joints 0 (upright, arms hanging, feet flat), base at the
        origin facing +x with ``base_z`` such that every sole point is at z = 0."""
        q = np.zeros(self.num_positions)
        context = self.plant.CreateDefaultContext()
        self.plant.SetPositions(context, q)
        z = [self.p_WC(context, c)[2] for c in self.contact_points.values()]
        q[2] = -min(z)
        return q

    def q_neutral(self, freeze_set: str | None = None) -> np.ndarray:
        """Standing pose with each DOF frozen by ``freeze_set`` at the midpoint of its limit range (e.g.
        elbows at -90.5 deg for running), averaged with its mirror partner's so the frozen pose is its
        own mirror image (a mirror-symmetric step needs that: Table AI's spine tilt range is not
        centred on 0); other body DOFs 0 clipped into their limits.  ``freeze_set`` defaults to the
        model's limit set name when such a freeze set exists, else "running"."""
        if freeze_set is None:
            freeze_set = self.limit_set if self.limit_set in self.data.freeze_sets else "running"
        q = self.standing_positions()
        body = slice(NUM_BASE, None)
        q[body] = np.clip(q[body], self.q_lower[body], self.q_upper[body])
        frozen = self.frozen_indices(freeze_set)
        q[frozen] = 0.5 * (self.q_lower[frozen] + self.q_upper[frozen])
        q[frozen] = np.clip(0.5 * (q + self.mirror(q))[frozen], self.q_lower[frozen], self.q_upper[frozen])
        return q

    def mirror(self, q: np.ndarray) -> np.ndarray:
        """Sagittal mirror image (y -> -y) of coordinates ``q`` (55,) or velocities: ``sign * q[perm]``."""
        q = np.asarray(q)
        return self.mirror_sign * q[..., self.mirror_permutation]

    # -- geometry ------------------------------------------------------------------------------
    def body_for_segment(self, name: str):
        """Drake body of segment ``name`` ("pelvis", "r_thigh", "r_rearfoot", "thorax", "head", ...)."""
        if name not in self.data.segments:
            raise InputError(f"'{name}' is not a segment; segments: {list(self.data.segments)}")
        return self.plant.GetBodyByName(name)

    def segment_lengths(self) -> dict[str, float]:
        """Segment lengths, m (Table I links, scaled to this subject)."""
        return {name: seg.length_m for name, seg in self.data.segments.items()}

    def segment_masses(self) -> dict[str, float]:
        return {name: seg.mass_kg for name, seg in self.data.segments.items()}

    def p_WC(self, context, point: ContactPoint | str) -> np.ndarray:
        """World position (m, (3,)) of a contact point for the positions in ``context``."""
        if isinstance(point, str):
            point = self.contact_points[point]
        body = self.plant.GetBodyByName(point.body_name)
        return self.plant.CalcPointsPositions(
            context, body.body_frame(), point.p_BC.reshape(3, 1), self.plant.world_frame()
        ).ravel()

    def trunk_lean_rad(self, context) -> float:
        """Forward lean of the thorax in the world for the positions in ``context``, rad: the angle
        of the thorax's long (z) axis from vertical in the vertical plane of the pelvis's heading
        (its x axis projected on the ground), + forward. Zero standing; the spine's bend joints and
        the pelvis's pitch both add to it."""
        R_WT = self.plant.GetBodyByName("thorax").body_frame().CalcRotationMatrixInWorld(context).matrix()
        R_WP = self.plant.GetBodyByName("pelvis").body_frame().CalcRotationMatrixInWorld(context).matrix()
        heading_W = np.array([R_WP[0, 0], R_WP[1, 0], 0.0])
        heading_W /= np.linalg.norm(heading_W)
        z_T = R_WT[:, 2]
        return float(np.arctan2(z_T @ heading_W, z_T[2]))

    # -- viewing -------------------------------------------------------------------------------
    def build_diagram(self, meshcat=None):
        """Build (once) the diagram of a model made with ``with_scene_graph=True``; with ``meshcat``, a
        ``MeshcatVisualizer`` is connected.  Returns the diagram."""
        if self.diagram is not None:
            return self.diagram
        if self.builder is None:
            raise InputError("build_diagram needs a model built with with_scene_graph=True")
        if meshcat is not None:
            from pydrake.geometry import MeshcatVisualizer

            MeshcatVisualizer.AddToBuilder(self.builder, self.scene_graph, meshcat)
        self.diagram = self.builder.Build()
        self.builder = None
        return self.diagram


def build_human(
    *,
    limit_set: str = "running",
    stature_m: float | None = None,
    body_mass_kg: float | None = None,
    torque_scale: float = 1.0,
    joint_limit_overrides: dict[str, tuple[float, float]] | None = None,
    with_scene_graph: bool = False,
    data: ModelData | None = None,
    strength: str = "thesis",
    passive: str = "none",
) -> HumanModel:
    """Build the finalized 55-DOF human.

    limit_set: "running" (thesis Table 7.3), "upper_body" (Table 10.1) or "walking" (paper Table AI).
    stature_m, body_mass_kg: scale the reference subject (1.77 m, 70.49 kg) geometrically.
    torque_scale: multiplies every torque limit (SDF effort and tau_lower/upper; a measured set's strength).
    strength: "thesis" (the constant limits of Table 7.5, tau_lower/upper) or a set of
        ``STRENGTH_SETS`` measured in people (``models/strength_measured.toml``, scaled to this
        subject's mass and stature) acting through the tendons of ``models/tendons.toml``: the
        model's ``actuators``; tau_lower/upper are then their isometric capacity standing.
    passive: "none" or "anderson_pandy": the passive joint moments of ``models/passive_moments.toml`` in
        parallel with the actuators (``drake_runner.model.passive``; needs a measured strength set).
    joint_limit_overrides: {"Q39" or "r_knee_flexion": (lower, upper)} in rad, after the limit set.
    with_scene_graph: also create a SceneGraph (for Meshcat); call ``model.build_diagram(meshcat)``.
    data: model data to use instead of ``models/`` (e.g. from ``load_model_data(other_dir)``).
    """
    base_data = data if data is not None else load_model_data()
    scaled = scale_model_data(base_data, stature_m=stature_m, body_mass_kg=body_mass_kg)
    default = (
        data is None
        and scaled is base_data
        and limit_set == "running"
        and torque_scale == 1.0
        and not joint_limit_overrides
        and SDF_PATH.exists()
    )
    sdf_text = (
        SDF_PATH.read_text()
        if default
        else generate_sdf(
            scaled, limit_set=limit_set, torque_scale=torque_scale, joint_limit_overrides=joint_limit_overrides
        )
    )
    builder = scene_graph = None
    if with_scene_graph:
        builder = DiagramBuilder()
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    else:
        plant = MultibodyPlant(0.0)
    (instance,) = Parser(plant).AddModelsFromString(sdf_text, "sdf")
    add_virtual_base(plant, plant.GetBodyByName("pelvis", instance), instance)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -GRAVITY_M_S2])
    plant.Finalize()

    names = list(plant.GetPositionNames(add_model_instance_prefix=False, always_add_suffix=False))
    vnames = list(plant.GetVelocityNames(add_model_instance_prefix=False, always_add_suffix=False))
    expected = list(BASE_JOINTS) + [j.name for j in scaled.joints]
    if names != expected or vnames != expected or plant.num_positions() != 55 or plant.num_velocities() != 55:
        raise RuntimeError(f"unexpected Drake coordinate order: {names}")

    limits = resolve_limits_rad(scaled, limit_set, joint_limit_overrides)
    thesis_index = {j.q: NUM_BASE + k for k, j in enumerate(scaled.joints)}
    tau_lower = np.zeros(55)
    tau_upper = np.zeros(55)
    for q, i in thesis_index.items():
        lo, hi = scaled.torque_limits[q]
        tau_lower[i], tau_upper[i] = lo * torque_scale, hi * torque_scale
    if passive not in PASSIVE_SETS:
        raise InputError(f"passive = {passive!r}: allowed values are {', '.join(map(repr, PASSIVE_SETS))}")
    if passive != "none" and strength == "thesis":
        raise InputError(f"passive = {passive!r} needs a measured strength set (strength = 'thesis' has no "
                         f"muscle-tendon actuators)")
    actuators = None
    if strength != "thesis":
        if strength not in CALIBRATIONS:
            raise InputError(f"strength = {strength!r}: allowed values are {', '.join(map(repr, STRENGTH_SETS))}")
        model_strength = measured_strength(Subject(float(scaled.total_mass_kg), float(scaled.stature_m)), strength)
        actuators = JointActuators(model_strength, *tendon_stiffness(model_strength.dof_names), strength,
                                   passive_moments(passive, model_strength.dof_names))
        if torque_scale != 1.0:
            actuators = actuators.scaled(np.full(actuators.num_dofs, torque_scale))
    q_lower = np.array(plant.GetPositionLowerLimits(), dtype=float)
    q_upper = np.array(plant.GetPositionUpperLimits(), dtype=float)
    for q, i in thesis_index.items():
        assert abs(q_lower[i] - limits[q][0]) < 1e-9 and abs(q_upper[i] - limits[q][1]) < 1e-9

    index = {n: i for i, n in enumerate(names)}
    perm, sign = mirror_map(names)

    contact_points = {
        p.name: ContactPoint(p.name, p.segment, np.array(p.p_m, dtype=float)) for p in scaled.foot_points
    }
    context = plant.CreateDefaultContext()
    total_mass = float(plant.CalcTotalMass(context))
    if actuators is not None:   # the nominal limits: the isometric capacity in the standing posture
        q0 = plant.GetDefaultPositions()[NUM_BASE:]
        zero = np.zeros_like(q0)
        cap = actuators.capacity(q0, zero, zero, zero)
        tau_lower[NUM_BASE:], tau_upper[NUM_BASE:] = cap.lower, cap.upper
    assert abs(total_mass - scaled.total_mass_kg) < 1e-9 * max(1.0, total_mass)
    return HumanModel(
        plant=plant,
        scene_graph=scene_graph,
        builder=builder,
        data=scaled,
        limit_set=limit_set,
        torque_scale=torque_scale,
        position_names=names,
        joint_names=names.copy(),
        q_lower=q_lower,
        q_upper=q_upper,
        tau_lower=tau_lower,
        tau_upper=tau_upper,
        total_mass_kg=total_mass,
        stature_m=float(scaled.stature_m),
        mirror_permutation=perm,
        mirror_sign=sign,
        contact_points=contact_points,
        thesis_index=thesis_index,
        strength=strength,
        actuators=actuators,
        _index=index,
    )
