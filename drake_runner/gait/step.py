"""What every one-step gait formulation (running, walking) shares: the built problem with what
is needed to interpret it (``GaitStep``), the variable bounds of a mirror-symmetric step, and the
kinematic warm-up problem of the cold start."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from drake_runner.costs.tracking import ReferenceTracking
from drake_runner.dynamics.grid_evaluator import GridEvaluator
from drake_runner.dynamics.loads import PointLoad
from drake_runner.dynamics.whole_body import Support, WholeBodyDynamics
from drake_runner.gait.footprint import Footprint
from drake_runner.model.human import HumanModel
from drake_runner.problem import PredictionProblem

# Base coordinates' search box (the joint tables do not bound the pelvis): x, y, z in m, angles in rad.
BASE_RANGE = {"base_y": (-0.3, 0.3), "base_z": (0.5, 1.4), "base_yaw": (-0.8, 0.8),
              "base_pitch": (-0.8, 0.8), "base_roll": (-0.6, 0.6)}
CONTACT_GROUP = "foot contact (placement and no slip)"
CLEARANCE_GROUP = "ground penetration and clearance"


@dataclass
class GaitStep(ABC):
    """A built one-step problem (right foot strike at t = 0, the step's mirror image follows) and
    what is needed to interpret its solution. Subclasses give ``support_at`` and ``template``."""

    problem: PredictionProblem
    model: HumanModel
    settings: Any
    timing: Any
    footprint_right: Footprint
    loads: list[PointLoad]
    support_bodies: list[Support]
    motion: ClassVar[str] = "gait"
    covers_stride: ClassVar[bool] = False     # True: the problem spans a whole stride, not one step
    kinematic_groups: ClassVar[tuple[str, ...]] = (CONTACT_GROUP, CLEARANCE_GROUP)

    @abstractmethod
    def support_at(self, t_s: float) -> Support:
        """What carries the ground reaction at time t of the step."""

    @abstractmethod
    def template(self, times_s: np.ndarray) -> np.ndarray:
        """The cold start's kinematic template (num_times × 55)."""

    def kinematic_problem(self, q_reference: np.ndarray, acceleration_weight_s4: float = 1e-5) -> PredictionProblem:
        """The cold start's warm-up: the same spline, contact and clearance at the knots,
        symmetry and joint limits, no dynamics, nearest to ``q_reference`` (num_samples ×
        num_active at the grid times). Only knot samples: the warm-up must be quick and robust
        (the between-knot inequalities made it stall for some grids); the dynamic stage then
        imposes everything."""
        full = self.problem.evaluator
        dynamics = WholeBodyDynamics(self.model.plant, self.loads, full.dynamics.points, with_dynamics=False)
        evaluator = GridEvaluator(dynamics, full.motion, full.grid, full.active, full.q_fixed,
                                  self.support_bodies)
        knots = [full.grid.index_of(t) for t in full.motion.knots_s]
        kinematic = [c.restricted_to(knots) for c in self.problem.path_constraints
                     if c.group in self.kinematic_groups]
        goal = ReferenceTracking(evaluator, q_reference, acceleration_weight_s4=acceleration_weight_s4)
        return PredictionProblem(evaluator, [goal], kinematic,
                                 self.problem.linear_constraints, self.problem.x_lower,
                                 self.problem.x_upper, self.problem.bound_labels, objective_scale=1.0)


def _mirror_consistent(model: HumanModel, active, lower, upper):
    """Joint bounds whose mirror image is within bounds too: the next step is the mirror of this
    one, so a coordinate's range is intersected with its mirror partner's (sign-flipped for roll-
    and yaw-like coordinates). Table 7.3 is not exactly symmetric (spine tilt Q04: −2.0024° to
    2.0425°), and without this the mirrored step would leave the table's range."""
    position = {int(i): a for a, i in enumerate(active)}
    lo, hi = lower.copy(), upper.copy()
    for a, i in enumerate(active):
        b = position[int(model.mirror_permutation[i])]
        if model.mirror_sign[i] > 0:
            lo[a], hi[a] = max(lo[a], lower[b]), min(hi[a], upper[b])
        else:
            lo[a], hi[a] = max(lo[a], -upper[b]), min(hi[a], -lower[b])
    return lo, hi


def step_variable_bounds(model: HumanModel, active, step_length_m: float, num_control_points: int):
    """(x_lower, x_upper, labels) of the control points: the joint limits (exact on the spline by
    the convex-hull property), the base's search box (base_x within two step lengths), made
    mirror-consistent."""
    lower = model.q_lower[active].copy()
    upper = model.q_upper[active].copy()
    for i, idx in enumerate(active):
        name = model.joint_names[idx]
        if name == "base_x":
            lower[i], upper[i] = -2.0 * step_length_m, 2.0 * step_length_m
        elif name in BASE_RANGE:
            lower[i], upper[i] = BASE_RANGE[name]
    lower, upper = _mirror_consistent(model, active, lower, upper)
    m = num_control_points
    labels = [f"{model.joint_names[idx]} control point {j}" for idx in active for j in range(m)]
    return np.repeat(lower, m), np.repeat(upper, m), labels
