"""The joint torques on the grid as the output of muscle-tendon torque generators
(``model.actuators``): the activation a_k = τ_m,k / T(θ_k, θ̇_k, τ_m,k, τ̇_k) of every body DOF at each
of its grid samples (``Actuation.samples``), τ_m = τ − τ_p(θ, θ̇) the share of the torque τ that the
passive tissue does not carry (τ_p = 0 without it; τ̇ stays the rate of τ), and the strength limits
|a_k| ≤ 1 (−T₋ ≤ τ_m ≤ T₊: the measured, angle- and velocity-dependent torque limits).

The torque rate τ̇ (the tendon's stretch rate) is the finite difference of the torques at those
samples: central over consecutive ones, τ̇_k = (τ_{k+1} − τ_{k−1}) / (t_{k+1} − t_{k−1}), and
one-sided at the ends of the grid and beside a strike (where the ground reaction, hence the
torque, steps). So sample k's activation depends on its own state (q, q̇: the control points x_k)
and on the torques of at most three samples (its ``stencil``). The IPOPT transcription gives the
torques variables and evaluates the activations from them (no dynamics: cheap rows and costs);
the plain form and the reports take the torques from the dynamics at x.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drake_runner.constraints.base import Violation, excess_over_bounds
from drake_runner.constraints.limits import GroupsOf, worst_by_group
from drake_runner.dynamics.grid_evaluator import GridEvaluator

STRENGTH_GROUP = "joint strength (measured torque limits)"
NUM_BASE = 6
BOX_FACTOR = 1.5           # the torque variables' box: ± this × a DOF's largest isometric capacity
BOX_ANGLES = 41            # angles at which that capacity is sampled over the DOF's range


def rate_stencils(times_s: np.ndarray, breaks: set[int]) -> list[tuple[np.ndarray, np.ndarray]]:
    """For each sample k: (samples j, weights c) with τ̇_k ≈ Σ c·τ_j (1/s). A break b (a strike)
    separates b − 1 and b: neither difference crosses it."""
    n = len(times_s)
    out = []
    for k in range(n):
        lo = k - 1 if k > 0 and k not in breaks else k
        hi = k + 1 if k + 1 < n and (k + 1) not in breaks else k
        if lo == hi:          # an isolated sample (between two breaks): no rate
            out.append((np.array([k]), np.array([0.0])))
            continue
        dt = times_s[hi] - times_s[lo]
        out.append((np.array([lo, hi]), np.array([-1.0, 1.0]) / dt))
    return out


def peak_isometric_capacity(actuators, q_lower: np.ndarray, q_upper: np.ndarray) -> np.ndarray:
    """Each body DOF's largest isometric capacity over [q_lower, q_upper], the stronger torque sign
    (N·m): the DOF's strength at its strongest angle, independent of the motion."""
    angles = np.linspace(q_lower, q_upper, BOX_ANGLES)
    zero = np.zeros_like(angles)
    cap = actuators.capacity(angles, zero, zero, zero)
    return np.maximum(cap.upper, -cap.lower).max(axis=0)


@dataclass
class Actuation:
    """The body's torque generators on one problem's grid (see the module docstring), at its
    ``samples`` (grid indices, increasing: the base samples, or every sample when the strength
    holds at the output samples too)."""

    actuators: object                    # model.actuators.JointActuators
    evaluator: GridEvaluator
    samples: np.ndarray
    stencils: dict[int, tuple[np.ndarray, np.ndarray]]   # grid sample → (grid samples j, weights c)
    peak_capacity_Nm: np.ndarray         # per body DOF: ``peak_isometric_capacity`` over its angle range

    @property
    def torque_box_Nm(self) -> np.ndarray:
        """Per body DOF, the bound of its torque variable that its strength limits lie inside with room
        to spare: ± ``BOX_FACTOR`` × its peak isometric capacity (N·m). It keeps an iterate's torques,
        hence its tendon stretch, where the strength surfaces are defined."""
        return BOX_FACTOR * self.peak_capacity_Nm

    def __post_init__(self):
        ev = self.evaluator
        nb = self.actuators.num_dofs
        self.tau_channels = ev.dynamics.layout.slices["tau"].start + NUM_BASE + np.arange(nb)
        active = {int(i): a for a, i in enumerate(ev.active)}
        self.active_of_dof = np.array([active.get(NUM_BASE + j, -1) for j in range(nb)])
        self.q_fixed = ev.q_fixed[NUM_BASE:]

    @staticmethod
    def on(actuators, evaluator: GridEvaluator, samples, strike_samples, q_lower: np.ndarray,
           q_upper: np.ndarray) -> "Actuation":
        """The generators at the grid's ``samples`` (a strike sample among them a break of the rate
        stencils); ``q_lower``, ``q_upper``: the body DOFs' angle limits (rad), which size the
        torque box and the peak capacities."""
        samples = np.asarray(samples, dtype=int)
        position = {int(k): i for i, k in enumerate(samples)}
        breaks = {position[int(k)] for k in strike_samples if int(k) in position}
        stencils = {int(k): (samples[j], c) for k, (j, c)
                    in zip(samples, rate_stencils(evaluator.grid.times_s[samples], breaks))}
        return Actuation(actuators, evaluator, samples, stencils,
                         peak_isometric_capacity(actuators, q_lower, q_upper))

    def window(self, k: int) -> np.ndarray:
        """The grid samples whose torques sample k's activation reads: k and its stencil, sorted."""
        return np.unique(np.r_[k, self.stencils[k][0]])

    def state(self, k: int, x_k: np.ndarray):
        """Body-DOF angles and velocities at sample k (49 each, rad, rad/s), the basis rows b₀, b₁/λ
        of ∂/∂x_k of each (frozen DOFs: constant, zero rows), and the time scale λ (1 without one)."""
        ev = self.evaluator
        cols = ev._sample_cols[k]
        nc = len(cols)
        lam = ev.time_scale(x_k)
        P = np.asarray(x_k, float)[:ev.num_active * nc].reshape(ev.num_active, nc)
        b0, b1 = ev.basis.value[k, cols], ev.basis.d1[k, cols] / lam
        q, qd = self.q_fixed.copy(), np.zeros_like(self.q_fixed)
        moving = self.active_of_dof >= 0
        q[moving] = P[self.active_of_dof[moving]] @ b0
        qd[moving] = P[self.active_of_dof[moving]] @ b1
        return q, qd, b0, b1, lam

    def activation(self, k: int, x_k: np.ndarray, tau_window: np.ndarray, jac: bool):
        """a_k (49) from x_k and the torques (N·m) of ``window(k)`` (rows in its order); with
        ``jac`` also ∂a/∂x_k (49 × len(x_k)) and ∂a/∂τ_window (49 × 49·len(window)). With a time
        scale λ the rates θ̇ and τ̇ are the nominal ones ÷ λ (the last column of ∂a/∂x_k)."""
        window = self.window(k)
        where = {int(j): i for i, j in enumerate(window)}
        tau = tau_window[where[k]]
        q, qd, b0, b1, lam = self.state(k, x_k)
        samples, weights = self.stencils[k]
        weights = weights / lam
        taud = sum(c * tau_window[where[int(j)]] for j, c in zip(samples, weights))
        tau_p, dp_dq, dp_dqd = self.actuators.passive_moment(q, qd)
        tau_m = tau - tau_p
        cap = self.actuators.capacity(q, qd, tau_m, taud)
        T = cap.blended
        a = tau_m / T
        if not jac:
            return a, None, None
        dT_dq, dT_dqd, dT_dtau, dT_dtaud = cap.blended_partials
        da_dT = -a / T
        da_dtau_m = 1.0 / T + da_dT * dT_dtau
        nb, nc = len(a), len(b0)
        da_dx = np.zeros((nb, len(x_k)))
        moving = np.flatnonzero(self.active_of_dof >= 0)
        for j in moving:
            cols = slice(self.active_of_dof[j] * nc, (self.active_of_dof[j] + 1) * nc)
            da_dx[j, cols] = da_dT[j] * (dT_dq[j] * b0 + dT_dqd[j] * b1)
            if self.actuators.passive is not None:    # through τ_m = τ − τ_p(θ, θ̇)
                da_dx[j, cols] -= da_dtau_m[j] * (dp_dq[j] * b0 + dp_dqd[j] * b1)
        if self.evaluator.time_scaled:                 # ∂θ̇/∂λ = −θ̇/λ, ∂τ̇/∂λ = −τ̇/λ
            dqd = -qd / lam
            da_dx[:, -1] = da_dT * (dT_dqd * dqd - dT_dtaud * taud / lam)
            if self.actuators.passive is not None:
                da_dx[:, -1] -= da_dtau_m * dp_dqd * dqd
        da_dtau = np.zeros((nb, nb * len(window)))
        eye = np.arange(nb)
        da_dtau[eye, where[k] * nb + eye] += da_dtau_m
        for j, c in zip(samples, weights):
            da_dtau[eye, where[int(j)] * nb + eye] += da_dT * dT_dtaud * c
        return a, da_dx, da_dtau

    def sample_torques(self, x: np.ndarray, with_jacobian: bool) -> tuple[dict, dict]:
        """The body-DOF torques (N·m) at each of ``samples`` from the dynamics at x, and (with
        ``with_jacobian``, else None) each one's ∂τ/∂x_k over that sample's variables: by sample."""
        ev, x = self.evaluator, np.asarray(x, float)
        taus, dtaus = {}, {}
        for k in map(int, self.samples):
            y, dy = ev.sample(k, x[ev.sample_variables(k)], with_jacobian)
            taus[k], dtaus[k] = y[self.tau_channels], (None if dy is None else dy[self.tau_channels])
        return taus, dtaus

    def torques(self, x: np.ndarray) -> np.ndarray:
        """The body-DOF torques (N·m) at every grid sample (num_samples × 49; NaN at a sample
        outside ``samples``), from the dynamics at x: ``torques(x)[window(k)]`` is sample k's."""
        tau = np.full((self.evaluator.grid.num_samples, self.actuators.num_dofs), np.nan)
        for k, tau_k in self.sample_torques(x, False)[0].items():
            tau[k] = tau_k
        return tau

    def activations(self, x: np.ndarray) -> np.ndarray:
        """a (len(samples) × 49, rows in the order of ``samples``) at x, the torques from the dynamics."""
        ev, tau = self.evaluator, self.torques(x)
        return np.array([self.activation(k, np.asarray(x, float)[ev.sample_variables(k)], tau[self.window(k)], False)[0]
                         for k in self.samples])


class StrengthLimits:
    """−1 ≤ a_k ≤ 1 for every body DOF at every sample: the measured torque limits (a trajectory
    constraint: sample k reads the torques of its stencil). Not ``enforced``: only the torque box
    holds (the cold start's relaxed stage)."""

    group = STRENGTH_GROUP

    def __init__(self, actuation: Actuation, enforced: bool = True):
        self.actuation = actuation
        self.enforced = enforced

    def labels(self) -> list[str]:
        return [f"{name} torque" for name in self.actuation.actuators.dof_names]

    def worst_violation(self, evaluator: GridEvaluator, x: np.ndarray) -> Violation | None:
        a = self.actuation.activations(x)
        excess = excess_over_bounds(a, -1.0, 1.0)
        i, j = np.unravel_index(int(np.argmax(excess)), excess.shape)
        k = self.actuation.samples[i]
        return Violation(self.group, float(excess[i, j]), float(evaluator.grid.times_s[k]), self.labels()[j])

    def active_rows(self, evaluator: GridEvaluator, x: np.ndarray, tol: float) -> int:
        return int(np.sum(np.abs(np.abs(self.actuation.activations(x)) - 1.0) <= tol))

    def required_scale(self, evaluator: GridEvaluator, x: np.ndarray) -> tuple[float, str, float]:
        """The largest |a| (the strength factor the motion needs), its DOF and time: the one-group
        case of ``required_scales``."""
        return self.required_scales(evaluator, x, lambda channels: np.zeros(len(channels), dtype=int), 1)[0]

    def required_scales(self, evaluator: GridEvaluator, x: np.ndarray, groups_of: GroupsOf,
                        num_groups: int) -> list[tuple[float, str, float]]:
        """Per group g (``groups_of(tau_channels)``: each DOF's group, −1 none): the largest |a| of
        its DOFs (the factor s_g on their strength the motion needs), that DOF and its time (s)."""
        a = np.abs(self.actuation.activations(x))
        groups, labels = groups_of(self.actuation.tau_channels), self.labels()
        worst = [(0.0, "", 0.0)] * num_groups
        for i, k in enumerate(self.actuation.samples):
            worst = worst_by_group(worst, a[i], groups, labels, float(evaluator.grid.times_s[k]))
        return worst
