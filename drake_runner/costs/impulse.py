"""Foot-strike impulse I = R·Δt (thesis Eq 7.16), the ground reaction at the strike sample times
a short impact duration; its squared norm is a performance measure (Eq 7.17c)."""

from __future__ import annotations

import numpy as np

from drake_runner.dynamics.grid_evaluator import GridEvaluator


class StrikeImpulse:
    """f_I = Σ_strikes |R(t_strike)·Δt|², units of (N·s)²."""

    name = "impulse_squared"

    def __init__(self, strike_samples: list[int], impact_duration_s: float, weight: float = 1.0):
        self.samples = [int(k) for k in strike_samples]
        self.dt = impact_duration_s
        self.weight = weight

    def impulse(self, evaluator: GridEvaluator, x, k: int | None = None) -> np.ndarray:
        """I = R·Δt at strike sample ``k`` (default: the first), world frame, N·s."""
        k = self.samples[0] if k is None else k
        idx = evaluator.sample_variables(k)
        y, _ = evaluator.sample(k, np.asarray(x, float)[idx], False)
        return y[evaluator.dynamics.layout.slices["grf_force_W"]] * self.dt

    def value_and_gradient(self, evaluator: GridEvaluator, x, with_gradient: bool):
        x = np.asarray(x, dtype=float)
        F = evaluator.dynamics.layout.slices["grf_force_W"]
        f, g = 0.0, np.zeros(len(x)) if with_gradient else None
        for k in self.samples:
            idx = evaluator.sample_variables(k)
            y, dy = evaluator.sample(k, x[idx], with_gradient)
            impulse = y[F] * self.dt
            f += self.weight * float(impulse @ impulse)
            if with_gradient:
                g[idx] += self.weight * 2.0 * self.dt * impulse @ dy[F]
        return f, g
