"""Goals that are weighted sums of squares of per-sample outputs, f = Σ_(k, w) w·|r_k(y_k)|², with
y_k the dynamics vector at grid sample k: the torque effort, the strike impulse and the yaw moment.

Each goal states its terms (sample, weight) and its residual r_k(y_k); this one class turns them into
the value and gradient, and ``constraints.sample_variables`` turns them into variables v_k = r_k(x)
with a quadratic cost Σ w·|v_k|² (IPOPT's transcription).
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from drake_runner.dynamics.grid_evaluator import GridEvaluator


class SampleSquaresGoal(ABC):
    """f = Σ_(k, w) w·|r_k|²; subclasses give ``name``, ``terms``, ``residual_size`` and ``residual``."""

    name = "sum of squares"
    # Whether IPOPT's transcription gives the residuals variables (``constraints.sample_variables``):
    # worth it for a goal over many samples, whose AutoDiff pass every line-search trial would pay.
    as_variables = True

    @abstractmethod
    def terms(self, evaluator: GridEvaluator) -> list[tuple[int, float]]:
        """(grid sample k, weight w) of every term; the weight carries the goal's units (often s)."""

    @abstractmethod
    def residual_size(self, evaluator: GridEvaluator) -> int:
        """Number of entries of each r_k."""

    @abstractmethod
    def residual(self, evaluator: GridEvaluator, y: np.ndarray, dy: np.ndarray | None):
        """r_k at the packed sample y, and ∂r_k/∂x_k = (∂r/∂y)·dy when dy is given (else None)."""

    def value_and_gradient(self, evaluator: GridEvaluator, x, with_gradient: bool):
        x = np.asarray(x, dtype=float)
        f, g = 0.0, np.zeros(len(x)) if with_gradient else None
        for k, w in self.terms(evaluator):
            idx = evaluator.sample_variables(k)
            y, dy = evaluator.sample(k, x[idx], with_gradient)
            r, dr = self.residual(evaluator, y, dy)
            f += w * float(r @ r)
            if with_gradient:
                g[idx] += 2.0 * w * (r @ dr)
        return f, g
