"""Foot-strike impulse I = R·Δt (thesis Eq 7.16), the ground reaction at the strike sample times
a short impact duration; its squared norm is a performance measure (Eq 7.17c)."""

from __future__ import annotations

import numpy as np

from drake_runner.dynamics.grid_evaluator import GridEvaluator


class StrikeImpulse:
    """f_I = |R(t_strike)·Δt|², units of (N·s)²."""

    name = "impulse_squared"

    def __init__(self, strike_sample: int, impact_duration_s: float, weight: float = 1.0):
        self.k = strike_sample
        self.dt = impact_duration_s
        self.weight = weight

    def impulse(self, evaluator: GridEvaluator, x) -> np.ndarray:
        """I = R·Δt at the strike sample, world frame, N·s."""
        y = evaluator.evaluate(x, False).y[self.k]
        return y[evaluator.dynamics.layout.slices["grf_force_W"]] * self.dt

    def value_and_gradient(self, evaluator: GridEvaluator, x, with_gradient: bool):
        values = evaluator.evaluate(x, with_gradient)
        F = evaluator.dynamics.layout.slices["grf_force_W"]
        impulse = values.y[self.k, F] * self.dt
        f = self.weight * float(impulse @ impulse)
        if not with_gradient:
            return f, None
        return f, self.weight * 2.0 * self.dt * impulse @ values.dy_dx[self.k, F, :]
