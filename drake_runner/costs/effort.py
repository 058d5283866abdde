"""Dynamic effort: the weighted integral of squared joint torques (thesis Eq 7.17a-b, walking
paper Eq 26 with weights 1/τ_limit), by the trapezoidal rule on the time grid."""

from __future__ import annotations

import numpy as np

from drake_runner.costs.squares import SampleSquaresGoal
from drake_runner.dynamics.grid_evaluator import GridEvaluator


class TorqueEffort(SampleSquaresGoal):
    """f_τ = weight · Σ_k w_k Σ_j (c_j τ_j(t_k))², units of (c·N·m)²·s; c_j = 0 excludes coordinate
    j; w_k are the grid's trapezoid weights (s)."""

    name = "torque_squared"

    def __init__(self, coordinate_weights: np.ndarray, weight: float = 1.0):
        self.c = np.abs(np.asarray(coordinate_weights, float))
        self.c2 = self.c ** 2
        self.weight = weight

    def terms(self, evaluator: GridEvaluator) -> list[tuple[int, float]]:
        return [(k, self.weight * w) for k, w in enumerate(evaluator.grid.weights_s) if w > 0.0]

    def residual_size(self, evaluator: GridEvaluator) -> int:
        return len(self.c)

    def residual(self, evaluator: GridEvaluator, y, dy):
        rows = evaluator.dynamics.layout.slices["tau"]
        return self.c * y[rows], (None if dy is None else self.c[:, None] * dy[rows])
