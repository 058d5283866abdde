"""Joint torque limits at every grid sample (thesis Eq 7.19, Table 7.5). Joint angle limits are
bounds on the control points (exact by the B-spline convex-hull property; see ``problem``)."""

from __future__ import annotations

import numpy as np

from drake_runner.constraints.base import LinearGridConstraint
from drake_runner.constraints.selection import Row, selection_constraint
from drake_runner.dynamics.grid_evaluator import GridEvaluator
from drake_runner.dynamics.whole_body import SampleLayout

TORQUE_SCALE_NM = 100.0  # rows are in units of 100 N·m for the solver
TORQUE_LIMITS_GROUP = "joint torque limits"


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
        inf if a torque has the sign of a zero limit."""
        worst = (0.0, "", 0.0)
        for k in map(int, self.samples):
            value = self.sample_rows(evaluator, k, np.asarray(x, float)[evaluator.sample_variables(k)], False)[0]
            lo, hi = self.bounds(k)
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = np.where(value > 0, value / hi, np.where(value < 0, value / lo, 0.0))
            i = int(np.argmax(ratio))
            if ratio[i] > worst[0]:
                worst = (float(ratio[i]), self.labels(k)[i], float(evaluator.grid.times_s[k]))
        return worst


def torque_limits(layout: SampleLayout, model, samples) -> TorqueLimits:
    """τ_lower ≤ τ(t_k) ≤ τ_upper for every body joint with a finite, non-zero limit."""
    tau = layout.slices["tau"]
    joints = [j for j in range(len(model.tau_lower))
              if model.tau_upper[j] > model.tau_lower[j] and np.isfinite(model.tau_upper[j])]
    rows = {int(k): [Row(tau.start + j, model.tau_lower[j], model.tau_upper[j],
                         f"{model.joint_names[j]} torque") for j in joints] for k in samples}
    return TorqueLimits(rows, layout.size)
