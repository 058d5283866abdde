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


def excess_over_bounds(c: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """How far each value lies outside [lower, upper] (0 inside); a NaN value counts as +inf, so a
    broken evaluation can never pass for a satisfied constraint."""
    excess = np.maximum(np.maximum(lower - c, c - upper), 0.0)
    return np.where(np.isnan(c), np.inf, excess)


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

    def sample_rows(self, evaluator: GridEvaluator, k: int, x_k: np.ndarray, with_jacobian: bool):
        """Rows at sample k from x_k = x[evaluator.sample_variables(k)], and their Jacobian."""
        y, dy = evaluator.sample(k, x_k, with_jacobian)
        return self.value(k, y), (self.dvalue_dy(k, y) @ dy if with_jacobian else None)

    def stacked(self, evaluator: GridEvaluator, x: np.ndarray, with_jacobian: bool):
        """All rows at the full x; the Jacobian is dense over x (for reports and tests)."""
        x = np.asarray(x, dtype=float)
        rows, jac = [], []
        for k in self.samples:
            idx = evaluator.sample_variables(k)
            c, J = self.sample_rows(evaluator, int(k), x[idx], with_jacobian)
            rows.append(c)
            if with_jacobian:
                full = np.zeros((len(c), evaluator.num_variables))
                full[:, idx] = J
                jac.append(full)
        c = np.concatenate(rows) if rows else np.zeros(0)
        if not with_jacobian:
            return c, None
        return c, (np.vstack(jac) if jac else np.zeros((0, evaluator.num_variables)))

    def worst_violation(self, evaluator: GridEvaluator, x: np.ndarray) -> Violation | None:
        c, _ = self.stacked(evaluator, x, False)
        if not len(c):
            return None
        lo, hi = self.stacked_bounds()
        excess = excess_over_bounds(c, lo, hi)
        i = int(np.argmax(excess))
        offsets = np.cumsum([0] + [len(self.labels(k)) for k in self.samples])
        j = int(np.searchsorted(offsets, i, side="right") - 1)
        k = self.samples[j]
        return Violation(self.group, float(excess[i]),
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
        self._columns: dict[int, np.ndarray] = {}

    def value(self, k, y):
        return self.scale * (self._A[k] @ y + self._b[k])

    def dvalue_dy(self, k, y):
        return self.scale * self._A[k]

    def sample_rows(self, evaluator: GridEvaluator, k: int, x_k: np.ndarray, with_jacobian: bool):
        """As the base class, but the Jacobian uses only the channels the rows read (A is sparse:
        mostly selections), not a dense rows × layout product."""
        y, dy = evaluator.sample(k, x_k, with_jacobian)
        if not with_jacobian:
            return self.value(k, y), None
        cols = self._columns.get(k)
        if cols is None:
            cols = self._columns[k] = np.flatnonzero(np.any(self._A[k] != 0, axis=0))
        return self.value(k, y), self.scale * (self._A[k][:, cols] @ dy[cols])

    def bounds(self, k):
        return self.scale * self._lo[k], self.scale * self._hi[k]

    def labels(self, k):
        return self._labels[k]

    def restricted_to(self, samples) -> "LinearGridConstraint":
        """The same rows at the given subset of this constraint's samples only."""
        keep = sorted(set(map(int, samples)) & set(map(int, self.samples)))
        pick = lambda d: {k: d[k] for k in keep}
        return LinearGridConstraint(self.group, keep, pick(self._A), pick(self._b), pick(self._lo),
                                    pick(self._hi), pick(self._labels), self.scale)


def _is_identity(m: np.ndarray) -> bool:
    n = m.shape[0]
    return m.shape == (n, n) and np.count_nonzero(m) == n and bool(np.all(np.diagonal(m) == 1.0))


def _drake_function(fn):
    """Wrap fn(x, with_jacobian) -> (value, jacobian) as a function Drake calls with float or
    AutoDiffXd arrays."""
    def wrapped(x):
        if x.dtype != object:
            return fn(x, False)[0]
        xv = ExtractValue(x).reshape(-1)
        dx = ExtractGradient(x)
        value, jac = fn(xv, True)
        grad = jac if _is_identity(dx) else jac @ dx
        return InitializeAutoDiff(np.atleast_1d(value), np.atleast_2d(grad)).reshape(-1)
    return wrapped


PATTERN_PROBES = 3        # random points at which a sample's Jacobian structure is probed
PATTERN_PROBE_SCALE = 0.5  # standard deviation of the probe control points (rad or m)


def jacobian_pattern(rows, num_active: int, num_columns: int, seed: int) -> np.ndarray:
    """Which entries of a sample's Jacobian can be non-zero: (num_rows × num_columns) bool.

    ``rows(x_k, True)`` gives the rows and Jacobian over x_k (``num_active`` coordinates × their
    control points, row-major). A row depends on a coordinate if any of its columns is non-zero at
    any of ``PATTERN_PROBES`` random points (the rows are smooth, without branches, so a structural
    dependence cannot vanish at random points); the pattern then holds all of that coordinate's
    columns. Rows of one foot's points, or of a swing leg's joint torques, do not depend on the
    other limbs: in the running step half of the dense entries are structurally zero."""
    rng = np.random.default_rng(seed)
    per = num_columns // num_active
    depends = None
    for _ in range(PATTERN_PROBES):
        _, J = rows(PATTERN_PROBE_SCALE * rng.standard_normal(num_columns), True)
        d = np.any(J.reshape(len(J), num_active, per) != 0, axis=2)
        depends = d if depends is None else depends | d
    return np.repeat(depends, per, axis=1)


def add_grid_constraints(prog, evaluator: GridEvaluator, x_vars, constraints: list[GridConstraint],
                         patterns: dict[tuple, list] | None = None) -> list:
    """Add path constraints to ``prog``: one binding per grid sample holding the rows of every
    family at that sample, over only the control points the sample depends on (the B-spline's
    local support), with the Jacobian's structural sparsity declared (``jacobian_pattern``), so
    the solver factorises only the entries that exist and pays one Python call per sample.
    ``patterns`` caches them as (row, column) pairs, by sample and constraint objects, between
    programs built from one problem."""
    patterns = {} if patterns is None else patterns
    bindings = []
    for k in range(evaluator.grid.num_samples):
        families = [c for c in constraints if k in set(map(int, c.samples))]
        if not families:
            continue

        def rows(x_k, jac, k=k, families=families):
            parts = [c.sample_rows(evaluator, k, x_k, jac) for c in families]
            values = np.concatenate([p[0] for p in parts])
            return values, (np.vstack([p[1] for p in parts]) if jac else None)

        lo = np.concatenate([c.bounds(k)[0] for c in families])
        hi = np.concatenate([c.bounds(k)[1] for c in families])
        groups = ", ".join(c.group for c in families)
        variables = evaluator.sample_variables(k)
        key = (k, tuple(id(c) for c in families))
        if key not in patterns:
            pattern = jacobian_pattern(rows, evaluator.num_active, len(variables), seed=k)
            patterns[key] = list(zip(*map(np.ndarray.tolist, np.nonzero(pattern))))
        binding = prog.AddConstraint(_drake_function(rows), lo, hi, x_vars[variables],
                                     description=f"t={evaluator.grid.times_s[k]:.4f}s: {groups}")
        binding.evaluator().SetGradientSparsityPattern(patterns[key])
        bindings.append(binding)
    return bindings


def add_grid_cost(prog, evaluator: GridEvaluator, x_vars, cost):
    """Add a cost object with ``value_and_gradient(evaluator, x, with_gradient)``."""
    def fn(x, jac):
        v, g = cost.value_and_gradient(evaluator, x, jac)
        return np.array([v]), (None if g is None else g.reshape(1, -1))
    wrapped = _drake_function(fn)
    return prog.AddCost(lambda x: wrapped(x)[0], x_vars, description=cost.name)
