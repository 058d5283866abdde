"""The symmetric running step (thesis ch. 7) as a ``PredictionProblem``.

One step from right foot strike (t = 0) to left foot strike (t = T). Support on the right foot is
split evenly into foot strike [0, t₁], mid-support [t₁, t₂] and toe-off [t₂, t_s]; flight is
[t_s, T]. Contact, per sub-phase (positions *and* velocities, so nothing slides):

- strike, mid-support: the rear foot lies flat on its footprint (heel centre x, y, z; ball centre
  y, z; heel medial z: six independent conditions); in mid-support the toes are down too (toe
  centre z).
- toe-off: the rear foot hinges about the ball line (ball centre x, y, z; ball medial x, z).

Ground reaction: applied to the rear foot in strike and mid-support and to the fore foot in
toe-off, with its ZMP inside the sub-phase's region (rear half of the foot / whole foot / ball to
toe), vertical force ≥ 0 and inside a friction cone. From toe-off (t_s, where the force has died)
to the next strike the ground wrench is zero. The end state is the mirror image of the start state
(positions and velocities), shifted forward one step length.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from drake_runner.constraints.balance import FrictionCone, zero_wrench_in_flight, zmp_in_polygon
from drake_runner.constraints.limits import torque_limits
from drake_runner.constraints.selection import Row, selection_constraint
from drake_runner.constraints.symmetry import mirror_symmetry
from drake_runner.costs.effort import TorqueEffort
from drake_runner.costs.impulse import StrikeImpulse
from drake_runner.dynamics.grid_evaluator import GridEvaluator
from drake_runner.dynamics.loads import PointLoad
from drake_runner.dynamics.whole_body import TrackedPoint, WholeBodyDynamics
from drake_runner.gait.running_timing import RunningTiming, running_timing
from drake_runner.gait.contact import FOOT_POINTS, band_rows, held_rows, unheld_clear_rows
from drake_runner.gait.footprint import Footprint
from drake_runner.gait.step import CLEARANCE_GROUP, CONTACT_GROUP, GaitStep, step_variable_bounds
from drake_runner.gait.template import gait_template, running_leg_pattern_deg
from drake_runner.model.human import HumanModel
from drake_runner.motion.bspline import BsplineMotion, phase_knots
from drake_runner.motion.grid import TimeGrid
from drake_runner.problem import PredictionProblem



@dataclass(frozen=True)
class RunningSettings:
    """Everything a running step needs besides the body: SI units throughout."""

    speed_mps: float
    level: float = 0.001
    level2: float = 0.0001
    foot_offset_m: float = 0.01          # D_f: each foot's centre line from the running line
    friction_coefficient: float = 0.8
    clearance_m: float = 1e-3            # ε of thesis Eq 7.24
    flight_wrench_tolerance_bw: float = 0.05  # |ground wrench| in flight between knots, body weights
    contact_sag_m: float = 2e-3          # contacting points may dip this far between knots
    torque_weight: float = 1.0
    impulse_weight: float = 0.5
    impact_fraction: float = 0.1         # Δt of Eq 7.16 as a fraction of support time
    no_slip: str = "strike"              # zero contact-point velocity at "strike" only (Eq 7.30) or at "all" support samples
    num_control_points: int = 12
    points_per_interval: int = 2
    freeze_set: str = "running"
    objective_scale: float = 1e-4


@dataclass
class RunningStep(GaitStep):
    """The built running step (``settings``: ``RunningSettings``, ``timing``: ``RunningTiming``)."""

    motion: ClassVar[str] = "running"

    def support_at(self, t_s: float) -> str | None:
        """The body carrying the ground reaction at time t of the step (None: flight)."""
        return support_body_at(self.timing, t_s)

    def template(self, times_s: np.ndarray) -> np.ndarray:
        """The cold start's kinematic template (num_times × 55): pelvis at the running speed, over
        the stance foot at mid-support, lowest there; legs on the running pattern."""
        timing = self.timing
        times_s = np.asarray(times_s, float)
        mid_support = timing.support_time_s / 2
        standing_z = self.model.standing_positions()[self.model.index("base_z")]
        phase = 2 * np.pi * (times_s - mid_support) / timing.step_time_s
        return gait_template(self.model, times_s, self.problem.evaluator.q_fixed,
                             step_time_s=timing.step_time_s,
                             stance_fraction=timing.support_time_s / (2 * timing.step_time_s),
                             pattern=running_leg_pattern_deg,
                             base_x_m=0.1 + timing.speed_mps * (times_s - mid_support),
                             base_z_m=standing_z - 0.04 + 0.02 * np.cos(phase + np.pi))


def support_body_at(timing: RunningTiming, t_s: float, tol: float = 1e-9) -> str | None:
    """The body that carries the ground reaction at time t of the step: the right rear foot up to
    the end of mid-support, the right fore foot in toe-off, none from toe-off on (flight)."""
    _, t2, toe_off, _ = timing.phase_boundaries_s()
    if t_s < t2 - tol:
        return "r_rearfoot"
    return "r_forefoot" if t_s < toe_off - tol else None


def build_running_step(model: HumanModel, settings: RunningSettings,
                       loads: list[PointLoad] = ()) -> RunningStep:
    timing = running_timing(settings.speed_mps, model.stature_m, settings.level, settings.level2)
    t1, t2, t_s, T = timing.phase_boundaries_s()
    knots = phase_knots([0.0, t1, t2, t_s, T], settings.num_control_points, "the running step")
    motion = BsplineMotion(settings.num_control_points, T, interior_knots_s=knots)
    grid = TimeGrid.from_breakpoints(list(motion.knots_s) + [t1, t2], settings.points_per_interval)
    times = grid.times_s
    tol = 1e-9

    support_bodies = [support_body_at(timing, t) for t in times]
    points = [TrackedPoint(f"{s}_{p}", model.contact_points[f"{s}_{p}"].body_name,
                           model.contact_points[f"{s}_{p}"].p_BC) for s in "rl" for p in FOOT_POINTS]
    dynamics = WholeBodyDynamics(model.plant, list(loads), points)
    active = model.active_indices(settings.freeze_set)
    q_fixed = model.q_neutral(settings.freeze_set)
    evaluator = GridEvaluator(dynamics, motion, grid, active, q_fixed, support_bodies)
    layout = dynamics.layout
    weight_N = model.total_mass_kg * 9.81 + sum(-l.f_W_N[2] for l in loads)

    # Footprints: right foot strikes at x = 0 (heel centre), on its line y = −D_f.
    footprint = Footprint.from_standing(model, "r", heel_center_W=np.array([0.0, -settings.foot_offset_m]))

    knot_samples = {grid.index_of(t) for t in motion.knots_s}   # equalities there (gait.contact)
    contact_rows: dict[int, list[Row]] = {}
    clearance_rows: dict[int, list[Row]] = {}
    for k, t in enumerate(times):
        if t <= t_s + tol:  # right foot in support (at t₂ the flat foot already implies the hinge)
            mode = ("flat_with_toes" if t >= t1 - tol else "flat") if t <= t2 + tol else "ball_hinge"
            if k in knot_samples:
                contact_rows[k] = held_rows(layout, footprint, mode, settings.no_slip == "all" or k == 0)
                clearance_rows[k] = []
            else:
                clearance_rows[k] = band_rows(layout, footprint, mode, settings.contact_sag_m, horizontal=False)
            clearance_rows[k] += unheld_clear_rows(layout, "r", mode, settings.clearance_m)
        else:  # right foot swinging
            clearance_rows[k] = unheld_clear_rows(layout, "r", None, settings.clearance_m)
        if t < T - tol:  # left foot swings until it strikes at T (its strike state is the mirror of t = 0)
            clearance_rows[k] += unheld_clear_rows(layout, "l", None, settings.clearance_m)
    # Initial posture (Eq 7.29): the rear (left) heel has not passed sl/2 − L_shank beyond its last print.
    shank = model.segment_lengths()["r_shank"]
    heel_x0 = -timing.step_length_m + timing.step_length_m / 2 - shank
    clearance_rows[0].append(Row(layout.point_rows("p_WQ", "l_heel_center").start, -np.inf, heel_x0,
                                 "rear heel position (Eq 7.29)"))

    support = grid.indices_in(0.0, t_s, include_end=False)
    regions = {"strike": footprint.region("strike"), "mid": footprint.region("mid"),
               "toe_off": footprint.region("toe_off")}
    polygons = {int(k): regions["strike" if times[k] < t1 - tol else "mid" if times[k] < t2 - tol else "toe_off"]
                for k in support}
    flight = {int(k): 0.0 if k in knot_samples else settings.flight_wrench_tolerance_bw
              for k in grid.indices_in(t_s, T)}

    tau_scale = np.r_[np.zeros(6), np.ones(model.num_positions - 6)]
    constraints = [
        selection_constraint(CONTACT_GROUP, layout.size, contact_rows),
        selection_constraint(CLEARANCE_GROUP, layout.size, clearance_rows),
        zmp_in_polygon(layout, polygons, weight_N),
        FrictionCone(layout, support, settings.friction_coefficient, weight_N),
        zero_wrench_in_flight(layout, flight, weight_N, model.stature_m),
        torque_limits(layout, model, range(grid.num_samples)),
    ]
    goals = [TorqueEffort(tau_scale, settings.torque_weight),
             StrikeImpulse(0, settings.impact_fraction * timing.support_time_s, settings.impulse_weight)]

    shift = np.zeros(model.num_positions)
    shift[0] = timing.step_length_m
    linear = mirror_symmetry(motion, model, active, shift)

    lower, upper, labels = step_variable_bounds(model, active, timing.step_length_m, settings.num_control_points)
    problem = PredictionProblem(evaluator, goals, constraints, linear, lower, upper, labels,
                                settings.objective_scale)
    return RunningStep(problem, model, settings, timing, footprint, list(loads), support_bodies)
