"""Ground-reaction yaw moment: the moment about the vertical axis at the ZMP (thesis Eq 10.2d).

The dynamics report the resultant ground wrench about the world origin O, expressed in world axes
W: force F = ``grf_force_W`` (N) and moment M_O = ``grf_moment_O_W`` (N·m). At the ZMP Z the
horizontal moment components vanish by definition, so M_Z = (0, 0, M_z). The scalar product of
moment and force is the same about every point (M_Z·F = (M_O − p_OZ × F)·F = M_O·F, since
(p × F)·F = 0), hence M_z·F_z = M_O·F and

    M_z = (M_O · F) / F_z                                   [N·m, about world z through the ZMP]

whatever the height of the ground. (Check with Z = (z_x, z_y, 0), z_x = −M_Oy/F_z,
z_y = M_Ox/F_z: M_Zz = M_Oz − (z_x F_y − z_y F_x) = (M_Ox F_x + M_Oy F_y + M_Oz F_z)/F_z.)

Safe denominator. Near toe-off F_z → 0 and the ZMP, hence M_z, is undefined. The division uses
the smooth, strictly positive soft maximum

    s(F_z) = (F_z + √(F_z² + ε²)) / 2,      ε = ``fz_floor_bw`` · W   (W = body weight, N)

which equals F_z up to O(ε²/F_z) for F_z ≫ ε, tends to ε/2 at F_z = 0 and to 0⁺ (never 0) for a
pulling ground; so the goal is C∞ everywhere and only down-weights the moment where the foot
barely loads the ground.

Goal (units chosen here): the moment normalised by body weight × stature, m_z = M_z / (W·L)
(dimensionless), integrated by the trapezoidal rule over the intervals of the time grid whose both
ends are in ``samples`` (the support samples):

    f_Y = w_Y · Σ_k w_k m_z(t_k)²                           [s · w_Y]

with w_k the trapezoid weights of those intervals (seconds). The thesis uses w_Y = 1e5 on its own
(unstated) normalisation. Here a yaw moment of 6 N·m on a 70 kg, 1.77 m runner (W·L ≈ 1.2 kN·m) is
m_z ≈ 5e-3; over a 0.2 s support w_Y = 1e5 then gives f_Y ≈ 0.5. The default w_Y is 1: choose the
weight in the study against the other goals.
"""

from __future__ import annotations

import numpy as np

from drake_runner.costs.squares import SampleSquaresGoal
from drake_runner.dynamics.grid_evaluator import GridEvaluator
from drake_runner.motion.grid import TimeGrid


def safe_vertical_force(fz_N, eps_N: float):
    """s(F_z) = (F_z + √(F_z² + ε²))/2 (N) and its derivative ds/dF_z (dimensionless)."""
    root = np.sqrt(fz_N * fz_N + eps_N * eps_N)
    return 0.5 * (fz_N + root), 0.5 * (1.0 + fz_N / root)


def yaw_moment_at_zmp(F_W_N: np.ndarray, M_O_W_Nm: np.ndarray, eps_N: float = 0.0) -> float:
    """M_z = (M_O·F)/s(F_z) in N·m; ``eps_N = 0`` gives the exact (M_O·F)/F_z for F_z > 0."""
    F, M = np.asarray(F_W_N, float), np.asarray(M_O_W_Nm, float)
    s = F[2] if eps_N == 0.0 else safe_vertical_force(F[2], eps_N)[0]
    return float(M @ F) / s


def subset_trapezoid_weights(grid: TimeGrid, samples) -> np.ndarray:
    """Trapezoid weights (s), one per entry of ``samples``, for ∫ over the intervals between
    consecutive base samples of the grid whose both ends are in ``samples`` (a lone sample, and
    an output sample, get weight 0)."""
    samples = np.asarray(samples, dtype=int)
    where = {int(k): i for i, k in enumerate(samples)}
    w = np.zeros(len(samples))
    base = grid.base_samples
    for k, k_next in zip(base[:-1], base[1:]):
        i, j = where.get(int(k)), where.get(int(k_next))
        if i is not None and j is not None:
            dt = grid.times_s[k_next] - grid.times_s[k]
            w[i] += dt / 2
            w[j] += dt / 2
    return w


class YawMomentGoal(SampleSquaresGoal):
    """f_Y = w_Y Σ_k w_k (M_z(t_k) / (W L))² over the support ``samples`` (see module docstring)."""

    name = "yaw_moment_squared"

    def __init__(self, evaluator: GridEvaluator, samples, body_weight_N: float, stature_m: float,
                 weight: float = 1.0, fz_floor_bw: float = 0.05):
        self.samples = np.asarray(samples, dtype=int)
        self.weights_s = subset_trapezoid_weights(evaluator.grid, self.samples)
        self.scale = 1.0 / (body_weight_N * stature_m)    # 1/(N·m)
        self.eps_N = fz_floor_bw * body_weight_N
        self.weight = weight
        layout = evaluator.dynamics.layout
        self.F, self.M = layout.slices["grf_force_W"], layout.slices["grf_moment_O_W"]
        self._wrench_rows = np.r_[self.F.start:self.F.stop, self.M.start:self.M.stop]

    def moment(self, y: np.ndarray) -> tuple[float, np.ndarray]:
        """Normalised m_z at one packed sample y and ∂m_z/∂y on the six wrench rows (F then M_O)."""
        F, M = y[self.F], y[self.M]
        N = float(M @ F)
        s, ds = safe_vertical_force(F[2], self.eps_N)
        m = self.scale * N / s
        dF = self.scale * M / s
        dF[2] -= self.scale * N * ds / (s * s)
        return m, np.concatenate([dF, self.scale * F / s])

    def terms(self, evaluator: GridEvaluator) -> list[tuple[int, float]]:
        return [(int(k), self.weight * w) for k, w in zip(self.samples, self.weights_s) if w != 0.0]

    def residual_size(self, evaluator: GridEvaluator) -> int:
        return 1

    def residual(self, evaluator: GridEvaluator, y, dy):
        m, dm = self.moment(y)
        if dy is None:
            return np.array([m]), None
        return np.array([m]), (dm @ dy[self._wrench_rows])[None, :]
