"""The contact and strength laws at every saved output sample (``trajectory.csv``, 250 Hz), not only
at the optimiser's grid: no ground wrench while no foot supports, a pushing ground, the friction
cone, the centre of pressure in its support region and the torques within the body's strength.

Computed from the saved solution and its case's gait (which body supports when, the regions): the
check a user would write after reading the CSV. Velocities and torque rates are central differences
of the saved samples (the samples next to a foot strike, where the torques jump, are skipped for the
strength; a strike at the stride's last sample is one at its first).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drake_runner.gait.schedule import phase_index
from drake_runner.model.human import NUM_BASE
from drake_runner.results.physics_checks import distance_outside_polygon_m

# What "within tolerance" means at an output sample, in body weights (BW), BW·m or as a fraction of
# the strength; issue 15: no ground force without a foot in support beyond 0.01 BW. The strength's
# 0.2 %: the central-difference velocities misread the spline's at its knots, where the accelerations
# jump — `run_4.0`, whose optimiser holds |a| ≤ 1 at every output sample, reads 1.0011 there.
TOLERANCES = {"flight_wrench_bw": 0.01, "pull_bw": 1e-3, "friction_excess_bw": 1e-3,
              "zmp_moment_outside_bw_m": 2e-3, "strength_excess": 2e-3}


@dataclass(frozen=True)
class OutputChecks:
    """Worst values over the output samples. ``flight_wrench_bw``: max |GRF| in flight;
    ``pull_bw``: max −F_z in support (≤ 0: the ground only pushes); ``friction_excess_bw``: max
    (|F_xy| − μ F_z)₊; ``zmp_moment_outside_bw_m``: max distance of the ZMP outside its region ×
    F_z (the moment the foot would have to supply; first step, the second is its mirror image);
    ``strength_excess``: max |τ|/τ_max − 1 (thesis limits) or |a| − 1 (muscle-tendon activation)."""

    num_samples: int
    flight_wrench_bw: float
    pull_bw: float
    friction_excess_bw: float
    zmp_moment_outside_bw_m: float
    strength_excess: float

    def failures(self, tolerances: dict[str, float] = TOLERANCES) -> dict[str, float]:
        """The checks beyond their tolerance: name → value."""
        return {name: getattr(self, name) for name, tol in tolerances.items() if getattr(self, name) > tol}


def output_checks(study, solution) -> OutputChecks:
    """The checks of ``solution`` (a ``GaitSolution``) against the gait and model of ``study``."""
    gait, model = study.gait, study.model
    spec = gait.spec
    weight_N = float(solution.summary["body_weight_N"])
    duration_s = spec.boundaries_s()[-1]
    t = np.asarray(solution.t_s, float)
    F = np.asarray(solution.grf_N, float)
    boundaries = spec.boundaries_s()
    phases = [spec.phases[phase_index(boundaries, _within(tk, duration_s))] for tk in t]
    in_flight = np.array([p.support is None for p in phases])
    support = ~in_flight
    flight = float(np.linalg.norm(F[in_flight], axis=1).max(initial=0.0)) / weight_N
    pull = float((-F[support, 2]).max(initial=-np.inf)) / weight_N
    mu = float(study.case.settings.friction_coefficient)
    friction = np.linalg.norm(F[support, :2], axis=1) - mu * np.maximum(F[support, 2], 0.0)
    zmp = 0.0
    for k in np.flatnonzero(support & (t < duration_s - 1e-9) & np.isfinite(solution.zmp_m[:, 0])):
        outside_m = distance_outside_polygon_m(solution.zmp_m[k], phases[k].zmp_region_W)
        zmp = max(zmp, outside_m * max(F[k, 2], 0.0) / weight_N)
    return OutputChecks(len(t), flight, pull, max(float(friction.max(initial=0.0)) / weight_N, 0.0), zmp,
                        _strength_excess(model, t, solution, _strike_samples(t, phases)))


def _within(t_s: float, duration_s: float) -> float:
    """t within the problem's duration (a step's solution repeats mirrored over the stride)."""
    local = t_s % duration_s
    return duration_s if local > duration_s - 1e-9 and t_s > 0 else local


def _strike_samples(t: np.ndarray, phases) -> set[int]:
    """Samples where a foot lands (its contact mode changes from swinging), and their neighbours; the
    stride is periodic, so a landing at its last sample is one at its first too (the same instant),
    whose one-sided differences would otherwise read the velocity across it."""
    n = len(t)
    landings = {k for k in range(1, n) if any(
        a.mode is None and b.mode is not None for a, b in
        zip(sorted(phases[k - 1].feet, key=lambda f: f.side), sorted(phases[k].feet, key=lambda f: f.side)))}
    if n - 1 in landings:
        landings.add(0)
    return {j for k in landings for j in (k - 1, k, k + 1) if 0 <= j < n}


def _strength_excess(model, t: np.ndarray, solution, strikes: set[int]) -> float:
    tau = np.asarray(solution.tau, float)
    if model.actuators is None:
        lo, hi = model.tau_lower[NUM_BASE:], model.tau_upper[NUM_BASE:]
        ratio = np.where(tau >= 0, tau / np.where(hi > 0, hi, np.inf), tau / np.where(lo < 0, -lo, np.inf))
        return float(np.abs(ratio).max()) - 1.0
    q = np.asarray(solution.q, float)[:, NUM_BASE:]
    qd, taud = np.gradient(q, t, axis=0), np.gradient(tau, t, axis=0)
    keep = np.array([k not in strikes for k in range(len(t))])
    a = model.actuators.activation(q[keep], qd[keep], tau[keep], taud[keep])
    return float(np.abs(a).max()) - 1.0
