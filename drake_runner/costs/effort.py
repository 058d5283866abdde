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
        values = evaluator.evaluate(x, with_gradient)
        tau = values.y[:, evaluator.dynamics.layout.slices["tau"]]
        w = evaluator.grid.weights_s
        f = self.weight * float(np.sum(w[:, None] * self.c2[None, :] * tau ** 2))
        if not with_gradient:
            return f, None
        dtau = values.dy_dx[:, evaluator.dynamics.layout.slices["tau"], :]
        g = self.weight * 2.0 * np.einsum("k,j,kj,kjx->x", w, self.c2, tau, dtau)
        return f, g
