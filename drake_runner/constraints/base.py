"""The grid-constraint base class and its Drake ``MathematicalProgram`` adapter."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff

from drake_runner.dynamics.grid_evaluator import GridEvaluator


@dataclass(frozen=True)
class Violation:
    """The worst violation of one constraint group: ``amount`` in the group's scaled units,
    where it happens (``time_s`` or None for time-independent constraints, and ``label``)."""

    group: str
    amount: float
    time_s: float | None
    label: str


class GridConstraint(ABC):
    """Rows c_k(y_k) at samples k with lower ≤ c ≤ upper; y_k is the packed dynamics vector."""

    group: str  # e.g. "contact position", "zero wrench in flight"

    def __init__(self, group: str, samples: np.ndarray):
        self.group = group
        self.samples = np.asarray(samples, dtype=int)

    @abstractmethod
    def value(self, k: int, y: np.ndarray) -> np.ndarray: ...

    @abstractmethod
    def dvalue_dy(self, k: int, y: np.ndarray) -> np.ndarray: ...

    @abstractmethod
    def bounds(self, k: int) -> tuple[np.ndarray, np.ndarray]: ...

    @abstractmethod
    def labels(self, k: int) -> list[str]: ...

    # Stacked over samples -------------------------------------------------------------------
    def stacked_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = zip(*(self.bounds(k) for k in self.samples)) if len(self.samples) else ([], [])
        return np.concatenate(lo) if lo else np.zeros(0), np.concatenate(hi) if hi else np.zeros(0)

    def stacked(self, evaluator: GridEvaluator, x: np.ndarray, with_jacobian: bool):
        values = evaluator.evaluate(x, with_jacobian)
        c = [self.value(k, values.y[k]) for k in self.samples]
        c = np.concatenate(c) if c else np.zeros(0)
        if not with_jacobian:
            return c, None
        J = [self.dvalue_dy(k, values.y[k]) @ values.dy_dx[k] for k in self.samples]
        return c, (np.vstack(J) if J else np.zeros((0, evaluator.num_variables)))

    def worst_violation(self, evaluator: GridEvaluator, x: np.ndarray) -> Violation | None:
        c, _ = self.stacked(evaluator, x, False)
        if not len(c):
            return None
        lo, hi = self.stacked_bounds()
        excess = np.maximum(lo - c, c - hi)
        i = int(np.argmax(excess))
        offsets = np.cumsum([0] + [len(self.labels(k)) for k in self.samples])
        j = int(np.searchsorted(offsets, i, side="right") - 1)
        k = self.samples[j]
        return Violation(self.group, float(max(excess[i], 0.0)),
                         float(evaluator.grid.times_s[k]), self.labels(k)[i - offsets[j]])


class LinearGridConstraint(GridConstraint):
    """c_k = scale · (A_k · y_k + b_k): selections and linear combinations of dynamics channels
    (contact point coordinates, base residual, torques, centre-of-pressure edge conditions)."""

    def __init__(self, group: str, samples, A: dict[int, np.ndarray], b: dict[int, np.ndarray],
                 lower: dict[int, np.ndarray], upper: dict[int, np.ndarray],
                 labels: dict[int, list[str]], scale: float = 1.0):
        super().__init__(group, samples)
        self._A, self._b, self._lo, self._hi, self._labels = A, b, lower, upper, labels
        self.scale = scale

    def value(self, k, y):
        return self.scale * (self._A[k] @ y + self._b[k])

    def dvalue_dy(self, k, y):
        return self.scale * self._A[k]

    def bounds(self, k):
        return self.scale * self._lo[k], self.scale * self._hi[k]

    def labels(self, k):
        return self._labels[k]


def _drake_function(fn):
    """Wrap fn(x, with_jacobian) -> (value, jacobian) as a function Drake calls with float or
    AutoDiffXd arrays."""
    def wrapped(x):
        if x.dtype != object:
            return fn(x, False)[0]
        xv = ExtractValue(x).reshape(-1)
        dx = ExtractGradient(x)
        value, jac = fn(xv, True)
        grad = jac if dx.shape == (len(xv), len(xv)) and np.array_equal(dx, np.eye(len(xv))) else jac @ dx
        return InitializeAutoDiff(np.atleast_1d(value), np.atleast_2d(grad)).reshape(-1)
    return wrapped


def add_grid_constraint(prog, evaluator: GridEvaluator, x_vars, constraint: GridConstraint):
    """Add ``constraint`` to ``prog`` over the control-point variables; returns the binding."""
    lo, hi = constraint.stacked_bounds()
    fn = _drake_function(lambda x, jac: constraint.stacked(evaluator, x, jac))
    return prog.AddConstraint(fn, lo, hi, x_vars, description=constraint.group)


def add_grid_cost(prog, evaluator: GridEvaluator, x_vars, cost):
    """Add a cost object with ``value_and_gradient(evaluator, x, with_gradient)``."""
    def fn(x, jac):
        v, g = cost.value_and_gradient(evaluator, x, jac)
        return np.array([v]), (None if g is None else g.reshape(1, -1))
    wrapped = _drake_function(fn)
    return prog.AddCost(lambda x: wrapped(x)[0], x_vars, description=cost.name)
