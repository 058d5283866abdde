"""Dynamic effort: the weighted integral of squared joint torques (thesis Eq 7.17a-b, walking
paper Eq 26 with weights 1/τ_limit), by the trapezoidal rule on the time grid."""

from __future__ import annotations

import numpy as np

from drake_runner.dynamics.grid_evaluator import GridEvaluator


class TorqueEffort:
    """f_τ = Σ_k w_k Σ_j (c_j τ_j(t_k))², units of (c·N·m)²·s; c_j = 0 excludes coordinate j."""

    name = "torque_squared"

    def __init__(self, coordinate_weights: np.ndarray, weight: float = 1.0):
        self.c2 = np.asarray(coordinate_weights, float) ** 2
        self.weight = weight

    def value_and_gradient(self, evaluator: GridEvaluator, x, with_gradient: bool):
        x = np.asarray(x, dtype=float)
        rows = evaluator.dynamics.layout.slices["tau"]
        f, g = 0.0, np.zeros(len(x)) if with_gradient else None
        for k, w in enumerate(evaluator.grid.weights_s):
            idx = evaluator.sample_variables(k)
            y, dy = evaluator.sample(k, x[idx], with_gradient)
            weighted = self.c2 * y[rows]
            f += w * float(weighted @ y[rows])
            if with_gradient:
                g[idx] += 2.0 * w * (weighted @ dy[rows])
        return self.weight * f, (None if g is None else self.weight * g)
