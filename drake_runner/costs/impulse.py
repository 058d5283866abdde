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
        idx = evaluator.sample_variables(self.k)
        y, _ = evaluator.sample(self.k, np.asarray(x, float)[idx], False)
        return y[evaluator.dynamics.layout.slices["grf_force_W"]] * self.dt

    def value_and_gradient(self, evaluator: GridEvaluator, x, with_gradient: bool):
        x = np.asarray(x, dtype=float)
        idx = evaluator.sample_variables(self.k)
        y, dy = evaluator.sample(self.k, x[idx], with_gradient)
        F = evaluator.dynamics.layout.slices["grf_force_W"]
        impulse = y[F] * self.dt
        f = self.weight * float(impulse @ impulse)
        if not with_gradient:
            return f, None
        g = np.zeros(len(x))
        g[idx] = self.weight * 2.0 * self.dt * impulse @ dy[F]
        return f, g
