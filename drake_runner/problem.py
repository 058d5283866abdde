"""The predictive-dynamics problem (Moco's vocabulary): a B-spline motion, goals, path constraints
on the time grid and time-independent linear constraints on the control points, assembled into a
Drake ``MathematicalProgram``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.solvers import MathematicalProgram

from drake_runner.constraints.base import (GridConstraint, Violation, add_grid_constraints,
                                           add_grid_cost, excess_over_bounds)
from drake_runner.constraints.limits import TorqueLimits
from drake_runner.constraints.sample_variables import add_residual_variables, add_torque_variables
from drake_runner.costs.effort import TorqueEffort
from drake_runner.costs.squares import SampleSquaresGoal
from drake_runner.dynamics.grid_evaluator import GridEvaluator


MAX_TORQUE_SCALE = 10.0   # upper bound of the strength study's limit scale


@dataclass(frozen=True)
class LinearConstraint:
    """lower ≤ A·x ≤ upper on the control-point vector x (symmetry, continuity, placement);
    ``labels`` name the rows in violation reports."""

    group: str
    A: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    labels: list[str]


@dataclass
class PredictionProblem:
    evaluator: GridEvaluator
    goals: list = field(default_factory=list)                      # objects with value_and_gradient
    path_constraints: list[GridConstraint] = field(default_factory=list)
    linear_constraints: list[LinearConstraint] = field(default_factory=list)
    x_lower: np.ndarray | None = None                             # bounds on control points
    x_upper: np.ndarray | None = None                             # (joint limits: convex hull)
    bound_labels: list[str] | None = None
    objective_scale: float = 1.0                                  # solver sees goals × this
    _jacobian_patterns: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    @property
    def num_variables(self) -> int:
        return self.evaluator.num_variables

    def build_program(self, with_goals: bool, x0: np.ndarray | None = None, sample_variables: bool = False,
                      torque_scale_weight: float | None = None) -> tuple[MathematicalProgram, np.ndarray]:
        """The program over x, started at ``x0`` if given; ``with_goals=False`` is the seeds' first
        stage (constant objective). ``sample_variables`` (with goals): the joint torques become
        variables bounded by the torque limits, the torque effort a quadratic cost in them, and the
        other sum-of-squares goals' residuals variables with a quadratic cost where the goal asks
        for it (``as_variables``; ``constraints.sample_variables``); x stays the first variables.
        ``torque_scale_weight`` W (with ``sample_variables``): the strength study — every torque
        limit × a variable scale s ∈ [0, ``MAX_TORQUE_SCALE``], started at the scale x0 needs, and
        W·s added to the objective."""
        prog = MathematicalProgram()
        x = prog.NewContinuousVariables(self.num_variables, "P")
        if x0 is not None:
            prog.SetInitialGuess(x, x0)
        if self.x_lower is not None:
            prog.AddBoundingBoxConstraint(self.x_lower, self.x_upper, x)
        for c in self.linear_constraints:
            prog.AddLinearConstraint(c.A, c.lower, c.upper, x).evaluator().set_description(c.group)
        constraints, goals = self.path_constraints, self.goals if with_goals else []
        limits = [c for c in constraints if isinstance(c, TorqueLimits)]   # one family (or none)
        if torque_scale_weight is not None and not (sample_variables and goals and len(limits) == 1):
            raise ValueError("the strength study needs torque variables, goals and one torque-limit family")
        if sample_variables and goals:
            if len(limits) == 1:
                efforts = [g for g in goals if isinstance(g, TorqueEffort)]
                scale = None
                if torque_scale_weight is not None:
                    scale = prog.NewContinuousVariables(1, "torque_scale")[0]
                    prog.AddBoundingBoxConstraint(0.0, MAX_TORQUE_SCALE, scale)
                    prog.AddLinearCost([torque_scale_weight], 0.0, [scale]).evaluator().set_description("torque_scale")
                    if x0 is not None:
                        prog.SetInitialGuess(scale, min(limits[0].required_scale(self.evaluator, x0)[0],
                                                        MAX_TORQUE_SCALE))
                add_torque_variables(prog, self.evaluator, x, limits[0], efforts, self.objective_scale, x0,
                                     self._jacobian_patterns, scale)
                constraints = [c for c in constraints if c is not limits[0]]
                goals = [g for g in goals if not isinstance(g, TorqueEffort)]
            lifted = [g for g in goals if isinstance(g, SampleSquaresGoal) and g.as_variables]
            for goal in lifted:
                add_residual_variables(prog, self.evaluator, x, goal, self.objective_scale, x0,
                                       self._jacobian_patterns)
            goals = [g for g in goals if g not in lifted]
        add_grid_constraints(prog, self.evaluator, x, constraints, self._jacobian_patterns)
        for goal in goals:
            add_grid_cost(prog, self.evaluator, x, _Scaled(goal, self.objective_scale))
        return prog, x

    def torque_limits(self) -> TorqueLimits | None:
        """The joint-torque-limit family (None if the problem has none)."""
        return next((c for c in self.path_constraints if isinstance(c, TorqueLimits)), None)

    def objective_terms(self, x: np.ndarray) -> dict[str, float]:
        """Each goal's value (already weighted, unscaled) at x."""
        return {g.name: g.value_and_gradient(self.evaluator, x, False)[0] for g in self.goals}

    def violations(self, x: np.ndarray, tol: float = 0.0) -> list[Violation]:
        """Worst violation of every constraint group above ``tol``, sorted worst first."""
        found: dict[str, Violation] = {}

        def keep(v: Violation | None):
            if v is not None and v.amount > tol and (v.group not in found or v.amount > found[v.group].amount):
                found[v.group] = v

        for c in self.path_constraints:
            keep(c.worst_violation(self.evaluator, x))
        for c in self.linear_constraints:
            keep(_worst(c.group, c.A @ x, c.lower, c.upper, c.labels))
        if self.x_lower is not None:
            keep(_worst("joint angle limits", x, self.x_lower, self.x_upper, self.bound_labels))
        return sorted(found.values(), key=lambda v: -v.amount)

    def active_constraints(self, x: np.ndarray, tol: float = 1e-4) -> dict[str, int]:
        """Number of inequality rows at a bound (within ``tol``) per group; equalities are not counted."""
        counts: dict[str, int] = {}

        def count(group, c, lo, hi):
            ineq = lo < hi
            n = int(np.sum(ineq & ((np.abs(c - lo) <= tol) | (np.abs(c - hi) <= tol))))
            if n:
                counts[group] = counts.get(group, 0) + n

        for c in self.path_constraints:
            if len(c.samples):
                count(c.group, c.stacked(self.evaluator, x, False)[0], *c.stacked_bounds())
        for c in self.linear_constraints:
            count(c.group, c.A @ x, c.lower, c.upper)
        if self.x_lower is not None:
            count("joint angle limits", x, self.x_lower, self.x_upper)
        return counts


def format_violation_report(violations: list[Violation]) -> str:
    """The infeasibility report a user reads: one line per violated group, worst first."""
    if not violations:
        return "all constraints satisfied"
    lines = [f"{len(violations)} constraint group(s) violated (scaled units: body weights, "
             "body-weight·stature, 100 N·m, m, m/s, rad):"]
    for v in violations:
        where = "time-independent" if v.time_s is None else f"t = {v.time_s:.4f} s"
        lines.append(f"  {v.group:<42s} by {v.amount:10.3e}  at {where:<18s} ({v.label})")
    return "\n".join(lines)


def _worst(group, c, lo, hi, labels) -> Violation | None:
    if not len(c):
        return None
    excess = excess_over_bounds(c, lo, hi)
    i = int(np.argmax(excess))
    return Violation(group, float(excess[i]), None, labels[i] if labels else f"row {i}")


class _Scaled:
    def __init__(self, goal, scale):
        self.goal, self.scale, self.name = goal, scale, goal.name

    def value_and_gradient(self, evaluator, x, with_gradient):
        f, g = self.goal.value_and_gradient(evaluator, x, with_gradient)
        return self.scale * f, (None if g is None else self.scale * g)
