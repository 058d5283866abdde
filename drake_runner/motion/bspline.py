"""Joint trajectories as clamped B-splines whose control points are the decision variables.

Every active coordinate q_i(t), t ∈ [0, T] seconds, shares one knot vector: q_i(t) = Σ_j P[i, j] b_j(t).
q, q̇ and q̈ are linear in the control points P, so evaluating them on a fixed time grid reduces to
three basis matrices (values, first and second time derivatives) computed once with Drake's
``BsplineBasis`` / ``BsplineTrajectory``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.math import BsplineBasis
from pydrake.trajectories import BsplineTrajectory

from drake_runner.errors import InputError


@dataclass(frozen=True)
class BasisMatrices:
    """Basis values at sample times: row k holds b_j(t_k), ḃ_j(t_k) [1/s], b̈_j(t_k) [1/s²]."""

    value: np.ndarray  # (num_times, num_control_points)
    d1: np.ndarray
    d2: np.ndarray


class BsplineMotion:
    """A clamped B-spline of ``order`` (4 = cubic) with ``num_control_points`` over [0, duration_s].

    ``interior_knots_s`` (optional) places the interior knots at given times (e.g. toe-off and
    phase boundaries); otherwise they are uniform. The clamped ends make q(0) = P[:, 0] and
    q(T) = P[:, -1], and q̇(0), q̇(T) linear in the first/last two control points.
    """

    def __init__(self, num_control_points: int, duration_s: float, order: int = 4,
                 interior_knots_s: list[float] | None = None):
        if duration_s <= 0:
            raise InputError(f"duration_s = {duration_s}: must be > 0 s")
        if num_control_points < order:
            raise InputError(
                f"num_control_points = {num_control_points}: must be >= spline order {order}")
        num_interior = num_control_points - order
        if interior_knots_s is None:
            interior = list(np.linspace(0.0, duration_s, num_interior + 2)[1:-1])
        else:
            interior = sorted(float(t) for t in interior_knots_s)
            if len(interior) != num_interior:
                raise InputError(
                    f"interior_knots_s has {len(interior)} knots: {num_control_points} control points "
                    f"of order {order} need exactly {num_interior}")
            if interior and (interior[0] <= 0.0 or interior[-1] >= duration_s):
                raise InputError(f"interior_knots_s = {interior}: must lie strictly inside (0, {duration_s})")
        knots = [0.0] * order + interior + [duration_s] * order
        self.order = order
        self.duration_s = float(duration_s)
        self.num_control_points = num_control_points
        self.basis = BsplineBasis(order, knots)
        unit = [np.eye(num_control_points)[:, [j]] for j in range(num_control_points)]
        self._curves = [BsplineTrajectory(self.basis, unit)]
        self._curves.append(self._curves[0].MakeDerivative(1))
        self._curves.append(self._curves[1].MakeDerivative(1))

    @property
    def knots_s(self) -> np.ndarray:
        """Distinct knot times, seconds, including 0 and T."""
        return np.unique(np.asarray(self.basis.knots()))

    def basis_matrices(self, times_s: np.ndarray) -> BasisMatrices:
        """Basis values and time derivatives at ``times_s`` (each within [0, T])."""
        times_s = np.asarray(times_s, dtype=float)
        rows = [[curve.value(float(t))[:, 0] for t in times_s] for curve in self._curves]
        return BasisMatrices(*(np.array(r).reshape(len(times_s), self.num_control_points) for r in rows))

    def evaluate(self, control_points: np.ndarray, times_s: np.ndarray) -> tuple[np.ndarray, ...]:
        """q, q̇, q̈ at ``times_s`` for ``control_points`` of shape (num_dofs, num_control_points);
        each result has shape (num_times, num_dofs)."""
        b = self.basis_matrices(times_s)
        P = np.asarray(control_points)
        return b.value @ P.T, b.d1 @ P.T, b.d2 @ P.T

    def fit(self, times_s: np.ndarray, values: np.ndarray) -> np.ndarray:
        """Least-squares control points (num_dofs, num_control_points) reproducing ``values``
        (num_times, num_dofs) at ``times_s``; used to turn kinematic templates into initial guesses."""
        b = self.basis_matrices(times_s).value
        P, *_ = np.linalg.lstsq(b, np.asarray(values, dtype=float), rcond=None)
        return P.T


def phase_knots(boundaries_s: list[float], num_control_points: int, what: str = "the step") -> list[float]:
    """Interior knots of a cubic spline over [boundaries_s[0], boundaries_s[-1]] with every phase
    boundary as a knot, so each phase has its own polynomial pieces; the num_control_points − 3
    spans are shared out by duration (at least one per phase, each further one to the phase with
    the longest pieces)."""
    durations = np.diff(np.asarray(boundaries_s, float))
    n_phases = len(durations)
    n_spans = num_control_points - 3
    if n_spans < n_phases:
        raise InputError(f"num_control_points = {num_control_points}: {what} needs at least "
                         f"{n_phases + 3} (one cubic span per phase)")
    spans = np.ones(n_phases, dtype=int)
    for _ in range(n_spans - n_phases):
        spans[np.argmax(durations / spans)] += 1
    knots = []
    for a, b, n in zip(boundaries_s[:-1], boundaries_s[1:], spans):
        knots += list(np.linspace(a, b, n + 1)[1:])
    # rounded as ``TimeGrid`` rounds its breakpoints, so a sample at a knot is exactly on it (at a
    # multiple knot the spline's right-hand side is then the one evaluated)
    return [float(t) for t in np.round(knots[:-1], 12)]
