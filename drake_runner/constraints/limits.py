"""Joint torque limits at every grid sample (thesis Eq 7.19, Table 7.5). Joint angle limits are
bounds on the control points (exact by the B-spline convex-hull property; see ``problem``)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from drake_runner.constraints.base import LinearGridConstraint
from drake_runner.constraints.selection import Row, selection_constraint
from drake_runner.dynamics.grid_evaluator import GridEvaluator
from drake_runner.dynamics.whole_body import SampleLayout

TORQUE_SCALE_NM = 100.0  # rows are in units of 100 N·m for the solver
TORQUE_LIMITS_GROUP = "joint torque limits"
GroupsOf = Callable[[np.ndarray], np.ndarray]   # dynamics-vector channels → each one's group (−1: none)


class TorqueLimits(LinearGridConstraint):
    """Selection rows τ_lower/100 ≤ y_k[channels[k]]/100 ≤ τ_upper/100: ``channels[k]`` are the
    indices into the dynamics vector y of the limited torques at sample k, in row order (what
    ``sample_variables`` needs to turn the rows into bounds on torque variables)."""

    def __init__(self, rows: dict[int, list[Row]], layout_size: int):
        c = selection_constraint(TORQUE_LIMITS_GROUP, layout_size, rows, scale=1.0 / TORQUE_SCALE_NM)
        super().__init__(c.group, c.samples, c._A, c._b, c._lo, c._hi, c._labels, c.scale)
        self.channels = {k: np.array([r.index for r in rows[k]], dtype=int) for k in c.samples}

    def required_scale(self, evaluator: GridEvaluator, x: np.ndarray) -> tuple[float, str, float]:
        """The smallest factor s on every limit with s·τ_lower ≤ τ(t_k) ≤ s·τ_upper at all samples
        (the torque / limit ratio of the most loaded joint), that joint's label and its time (s);
        inf if a torque has the sign of a zero limit. The one-group case of ``required_scales``."""
        return self.required_scales(evaluator, x, lambda channels: np.zeros(len(channels), dtype=int), 1)[0]

    def required_scales(self, evaluator: GridEvaluator, x: np.ndarray, groups_of: GroupsOf,
                        num_groups: int) -> list[tuple[float, str, float]]:
        """Per group g: the smallest factor s_g on the limits of its torques (``groups_of(channels)``:
        each row's group, −1 none) that x satisfies, the torque that needs it and its time (s)."""
        worst = [(0.0, "", 0.0)] * num_groups
        for k in map(int, self.samples):
            value = self.sample_rows(evaluator, k, np.asarray(x, float)[evaluator.sample_variables(k)], False)[0]
            lo, hi = self.bounds(k)
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = np.where(value > 0, value / hi, np.where(value < 0, value / lo, 0.0))
            worst = worst_by_group(worst, ratio, groups_of(self.channels[k]), self.labels(k),
                                   float(evaluator.grid.times_s[k]))
        return worst


def worst_by_group(worst: list[tuple[float, str, float]], ratio: np.ndarray, groups: np.ndarray, labels: list[str],
                   time_s: float) -> list[tuple[float, str, float]]:
    """``worst`` (per group: the largest ratio so far, its label and time) updated with one sample's
    ``ratio`` per row (``groups``: each row's group, −1 none)."""
    worst = list(worst)
    for g in range(len(worst)):
        rows = np.flatnonzero(groups == g)
        if len(rows):
            i = rows[int(np.argmax(ratio[rows]))]
            if ratio[i] > worst[g][0]:
                worst[g] = (float(ratio[i]), labels[i], time_s)
    return worst


def torque_limits(layout: SampleLayout, model, samples) -> TorqueLimits:
    """τ_lower ≤ τ(t_k) ≤ τ_upper for every body joint with a finite, non-zero limit."""
    tau = layout.slices["tau"]
    joints = [j for j in range(len(model.tau_lower))
              if model.tau_upper[j] > model.tau_lower[j] and np.isfinite(model.tau_upper[j])]
    rows = {int(k): [Row(tau.start + j, model.tau_lower[j], model.tau_upper[j],
                         f"{model.joint_names[j]} torque") for j in joints] for k in samples}
    return TorqueLimits(rows, layout.size)
