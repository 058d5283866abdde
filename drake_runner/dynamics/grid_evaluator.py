"""Whole-body dynamics at every grid sample as a function of the B-spline control points.

The decision vector x holds the control points of the active coordinates, row-major:
x[i·m + j] = P[i, j] (coordinate i of ``active_indices``, control point j). Frozen coordinates stay
at ``q_fixed`` with zero velocity and acceleration. At sample k the state is q = B₀[k]·Pᵀ,
v = B₁[k]·Pᵀ, v̇ = B₂[k]·Pᵀ; derivatives come from AutoDiffXd seeded only along the 3·n_active
directions (q, v, v̇ of active coordinates), and the chain rule through the basis rows gives
∂y/∂x. The result of the last x is cached, so every constraint family and cost shares one
dynamics evaluation per solver iterate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff

from drake_runner.dynamics.whole_body import WholeBodyDynamics
from drake_runner.motion.bspline import BsplineMotion
from drake_runner.motion.grid import TimeGrid


@dataclass
class GridValues:
    """Per-sample results: ``y[k]`` is the packed vector of ``WholeBodyDynamics.layout``;
    ``dy_dx[k]`` its Jacobian (layout.size × num_decision_variables), present when requested."""

    y: np.ndarray
    dy_dx: np.ndarray | None


class GridEvaluator:
    def __init__(self, dynamics: WholeBodyDynamics, motion: BsplineMotion, grid: TimeGrid,
                 active_indices: np.ndarray, q_fixed: np.ndarray, support_bodies: list[str | None]):
        if len(support_bodies) != grid.num_samples:
            raise ValueError("support_bodies needs one entry per grid sample")
        self.dynamics = dynamics
        self.motion = motion
        self.grid = grid
        self.active = np.asarray(active_indices, dtype=int)
        self.q_fixed = np.asarray(q_fixed, dtype=float)
        self.support_bodies = list(support_bodies)
        self.basis = motion.basis_matrices(grid.times_s)
        self.num_active = len(self.active)
        self.num_control_points = motion.num_control_points
        self.num_variables = self.num_active * self.num_control_points
        nq = len(self.q_fixed)
        na = self.num_active
        self._seed = [np.zeros((nq, 3 * na)) for _ in range(3)]
        for s in range(3):
            self._seed[s][self.active, s * na + np.arange(na)] = 1.0
        self._cache_x: np.ndarray | None = None
        self._cache: GridValues | None = None
        self.num_evaluations = 0

    def control_points(self, x: np.ndarray) -> np.ndarray:
        return np.asarray(x, dtype=float).reshape(self.num_active, self.num_control_points)

    def states(self, x: np.ndarray, times_s: np.ndarray | None = None):
        """Full-model q, v, v̇ (each num_times × nq) at ``times_s`` (default: the grid)."""
        P = self.control_points(x)
        b = self.basis if times_s is None else self.motion.basis_matrices(times_s)
        n = len(b.value)
        out = []
        for s, B in enumerate((b.value, b.d1, b.d2)):
            full = np.tile(self.q_fixed if s == 0 else np.zeros_like(self.q_fixed), (n, 1))
            full[:, self.active] = B @ P.T
            out.append(full)
        return tuple(out)

    def evaluate(self, x: np.ndarray, with_jacobian: bool) -> GridValues:
        x = np.asarray(x, dtype=float)
        cached = self._cache
        if cached is not None and np.array_equal(x, self._cache_x) and (
                cached.dy_dx is not None or not with_jacobian):
            return cached
        self.num_evaluations += 1
        q, v, vd = self.states(x)
        ns, layout = self.grid.num_samples, self.dynamics.layout
        y = np.empty((ns, layout.size))
        dy_dx = np.empty((ns, layout.size, self.num_variables)) if with_jacobian else None
        na, m = self.num_active, self.num_control_points
        for k in range(ns):
            body = self.support_bodies[k]
            if not with_jacobian:
                y[k] = self.dynamics.evaluate(q[k], v[k], vd[k], body)
                continue
            args = [InitializeAutoDiff(z, seed).reshape(-1) for z, seed in zip((q[k], v[k], vd[k]), self._seed)]
            out = self.dynamics.evaluate(*args, body)
            y[k] = ExtractValue(out).reshape(-1)
            G = ExtractGradient(out)                       # (size, 3·na)
            J = (G[:, 0:na, None] * self.basis.value[k][None, None, :]
                 + G[:, na:2 * na, None] * self.basis.d1[k][None, None, :]
                 + G[:, 2 * na:, None] * self.basis.d2[k][None, None, :])
            dy_dx[k] = J.reshape(layout.size, na * m)
        self._cache_x, self._cache = x.copy(), GridValues(y, dy_dx)
        return self._cache
