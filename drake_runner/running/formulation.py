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

import numpy as np

from drake_runner.constraints.balance import FrictionCone, zero_wrench_in_flight, zmp_in_polygon
from drake_runner.constraints.limits import torque_limits
from drake_runner.constraints.selection import Row, selection_constraint
from drake_runner.constraints.symmetry import mirror_symmetry
from drake_runner.costs.effort import TorqueEffort
from drake_runner.costs.impulse import StrikeImpulse
from drake_runner.costs.tracking import ReferenceTracking
from drake_runner.dynamics.grid_evaluator import GridEvaluator
from drake_runner.errors import InputError
from drake_runner.dynamics.loads import PointLoad
from drake_runner.dynamics.whole_body import TrackedPoint, WholeBodyDynamics
from drake_runner.gait.running_timing import RunningTiming, running_timing
from drake_runner.gait.footprint import Footprint
from drake_runner.model.human import HumanModel
from drake_runner.motion.bspline import BsplineMotion
from drake_runner.motion.grid import TimeGrid
from drake_runner.problem import PredictionProblem

XYZ = "xyz"
FOOT_POINTS = [f"{part}_{side}" for part in ("heel", "ball", "toe") for side in ("center", "medial", "lateral")]
# Base coordinates' search box (the joint tables do not bound the pelvis): x, y, z in m, angles in rad.
BASE_RANGE = {"base_y": (-0.3, 0.3), "base_z": (0.5, 1.4), "base_yaw": (-0.8, 0.8),
              "base_pitch": (-0.8, 0.8), "base_roll": (-0.6, 0.6)}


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
class RunningStep:
    """The built problem and what is needed to interpret its solution."""

    problem: PredictionProblem
    model: HumanModel
    settings: RunningSettings
    timing: RunningTiming
    footprint_right: Footprint
    loads: list[PointLoad]
    support_bodies: list[str | None]
    strike_sample: int
    kinematic_groups: tuple[str, ...] = ("foot contact (placement and no slip)",
                                         "ground penetration and clearance")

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


def support_body_at(timing: RunningTiming, t_s: float, tol: float = 1e-9) -> str | None:
    """The body that carries the ground reaction at time t of the step: the right rear foot up to
    the end of mid-support, the right fore foot in toe-off, none from toe-off on (flight)."""
    _, t2, toe_off, _ = timing.phase_boundaries_s()
    if t_s < t2 - tol:
        return "r_rearfoot"
    return "r_forefoot" if t_s < toe_off - tol else None


def _knots(timing: RunningTiming, num_control_points: int) -> list[float]:
    """Interior knots with every phase boundary (end of strike, end of mid-support, toe-off) as a
    knot, so each sub-phase has its own polynomial pieces; the spans are shared out by duration
    (at least one per phase)."""
    t1, t2, t_s, T = timing.phase_boundaries_s()
    bounds = [0.0, t1, t2, t_s, T]
    n_spans = num_control_points - 3
    if n_spans < 4:
        raise InputError(f"num_control_points = {num_control_points}: the running step needs at least 7 "
                         "(one cubic span per phase)")
    durations = np.diff(bounds)
    spans = np.ones(4, dtype=int)
    for _ in range(n_spans - 4):  # give each further span to the phase with the longest pieces
        spans[np.argmax(durations / spans)] += 1
    knots = []
    for a, b, n in zip(bounds[:-1], bounds[1:], spans):
        knots += list(np.linspace(a, b, n + 1)[1:])
    return knots[:-1]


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


def build_running_step(model: HumanModel, settings: RunningSettings,
                       loads: list[PointLoad] = ()) -> RunningStep:
    timing = running_timing(settings.speed_mps, model.stature_m, settings.level, settings.level2)
    t1, t2, t_s, T = timing.phase_boundaries_s()
    motion = BsplineMotion(settings.num_control_points, T, interior_knots_s=_knots(timing, settings.num_control_points))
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

    def pos(point, axis, value, label, k, kind="p_WQ"):
        return Row(layout.point_rows(kind, point).start + XYZ.index(axis), value, value, label)

    # Equalities (contact placement, zero flight wrench) hold at the knots: between knots a
    # spline-valued condition has little more freedom than its knot values, so equality rows there
    # would be (nearly) linearly dependent (measured: singular values down to 1e-14). Between
    # knots the flight wrench is held within a band and the foot points above ground.
    knot_samples = {grid.index_of(t) for t in motion.knots_s}
    contact_rows: dict[int, list[Row]] = {}
    clearance_rows: dict[int, list[Row]] = {}
    for k, t in enumerate(times):
        if t <= t_s + tol:  # right foot in support
            if t <= t2 + tol:
                spec = [("r_heel_center", "x"), ("r_heel_center", "y"), ("r_heel_center", "z"),
                        ("r_ball_center", "y"), ("r_ball_center", "z"), ("r_heel_medial", "z")]
                if t >= t1 - tol:
                    spec.append(("r_toe_center", "z"))
            else:  # toe-off after t₂ (at t₂ the flat foot already implies the hinge: no duplicates)
                spec = [("r_ball_center", "x"), ("r_ball_center", "y"), ("r_ball_center", "z"),
                        ("r_ball_medial", "x"), ("r_ball_medial", "z")]
            rows = []
            for point, axis in spec:
                target = footprint.p_W[point.split("_", 1)[1]][XYZ.index(axis)]
                rows.append(pos(point, axis, target, f"{point} {axis} on footprint", k))
                if settings.no_slip == "all" or k == 0:
                    rows.append(pos(point, axis, 0.0, f"{point} v{axis} = 0 (no slip)", k, "v_WQ"))
            if k in knot_samples:
                contact_rows[k] = rows
            held = {p for p, a in spec if a == "z"}
            clearance_rows[k] = [] if k in knot_samples else [
                Row(layout.point_rows("p_WQ", p).start + 2, -settings.contact_sag_m, np.inf,
                    f"{p} near ground between knots") for p in sorted(held)]
            clearance_rows[k] += [Row(layout.point_rows("p_WQ", f"r_{p}").start + 2, 0.0, np.inf,
                                      f"r_{p} above ground") for p in FOOT_POINTS if f"r_{p}" not in held]
        else:  # right foot swinging
            clearance_rows[k] = [Row(layout.point_rows("p_WQ", f"r_{p}").start + 2, settings.clearance_m,
                                     np.inf, f"r_{p} clears ground") for p in FOOT_POINTS]
        if t < T - tol:  # left foot swings until it strikes at T (its strike state is the mirror of t = 0)
            clearance_rows[k] += [Row(layout.point_rows("p_WQ", f"l_{p}").start + 2, settings.clearance_m,
                                      np.inf, f"l_{p} clears ground") for p in FOOT_POINTS]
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
        selection_constraint("foot contact (placement and no slip)", layout.size, contact_rows),
        selection_constraint("ground penetration and clearance", layout.size, clearance_rows),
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

    lower = model.q_lower[active].copy()
    upper = model.q_upper[active].copy()
    for i, idx in enumerate(active):
        name = model.joint_names[idx]
        if name == "base_x":
            lower[i], upper[i] = -2.0 * timing.step_length_m, 2.0 * timing.step_length_m
        elif name in BASE_RANGE:
            lower[i], upper[i] = BASE_RANGE[name]
    lower, upper = _mirror_consistent(model, active, lower, upper)
    m = settings.num_control_points
    labels = [f"{model.joint_names[idx]} control point {j}" for idx in active for j in range(m)]
    problem = PredictionProblem(evaluator, goals, constraints, linear, np.repeat(lower, m),
                                np.repeat(upper, m), labels, settings.objective_scale)
    return RunningStep(problem, model, settings, timing, footprint, list(loads), support_bodies, 0)
