"""The body's joint actuators as muscle-tendon torque generators: how much torque each body DOF can
produce, given its angle, its velocity and the torque it is producing.

A generator is a strength surface (``drake_runner.model.strength``: the maximal voluntary torque
τ_max(θ, ω) for each torque sign) in series with an elastic tendon of rotational stiffness k
(N·m/rad, ``models/tendons.toml``; none: rigid). The tendon's stretch rate τ̇/k moves the fibres
against the joint, so the contractile part shortens at the fibre velocity

    ω_f = θ̇ + τ̇/k

(θ our coordinate; τ > 0 pulls it positive). While a joint dorsiflexes under a rising plantar-flexor
torque the fibres barely move: the tendon takes the stretch, the fibres keep their isometric
strength — the elastic mechanism of running. The surface is read at the joint angle θ: a
dynamometer measures the maximal torque at a joint angle with the tendon stretched by that torque,
so at the strength limit the fibres sit where the dynamometer's did (reading it at θ + τ/k would
count the stretch twice: 0.3-0.5 rad at the ankle's limit). The capacity of each sign is

    T₊ = τ_max,₊(θ, θ̇ + τ̇/k₊),   T₋ = τ_max,₋(θ, θ̇ + τ̇/k₋)   (both > 0),

the torque limits are −T₋ ≤ τ ≤ T₊ and the activation is a = τ/T(τ) with the capacity of the
torque's own sign, blended smoothly across τ = 0: T = ½(T₊ + T₋) + ½(T₊ − T₋)·tanh(τ/ε). Every
quantity comes with its exact partial derivatives (each DOF depends on its own θ, θ̇, τ, τ̇ only).

With passive tissue (``drake_runner.model.passive``: a parallel elastic element τ_p(θ, θ̇) per DOF) the
generators produce only the rest of the joint torque, τ_m = τ − τ_p: the activation is a = τ_m/T(τ_m), the
capacity's sign that of τ_m. The tendon's stretch rate stays τ̇ of the whole torque (see ``activation``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from drake_runner.model.passive import PassiveMoments
from drake_runner.model.strength import StrengthModel
from drake_runner.model.tendons import load_tendons

SIGN_BLEND_NM = 2.0        # ε of the capacity's blend across τ = 0, N·m
# The least capacity at any fibre velocity, as a fraction of the isometric one at the joint angle:
# the surfaces are measured up to ≈ 5 rad/s and extrapolate to zero torque near 20 rad/s; far-off
# solver iterates (a tendon stretching at an absurd rate) would otherwise sit on a cliff of zero
# capacity. Motions of interest stay in the measured range, where this changes nothing.
MIN_VELOCITY_FRACTION = 0.1
FLOOR_SMOOTHING = 0.01     # of the isometric capacity: the width of the smooth maximum


@dataclass(frozen=True)
class Capacity:
    """The capacity of every DOF at (θ, θ̇, τ, τ̇) (arrays shaped like θ, last axis = DOF): ``lower``
    (−T₋) and ``upper`` (T₊), N·m, and the blended T of the activation, each with ∂/∂θ, ∂/∂θ̇,
    ∂/∂τ, ∂/∂τ̇ (N·m/rad, N·m·s/rad, 1, s)."""

    upper: np.ndarray
    upper_partials: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
    lower: np.ndarray
    lower_partials: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
    blended: np.ndarray
    blended_partials: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


class JointActuators:
    """Torque generators for the body DOFs ``dof_names`` (see the module docstring): a strength model,
    the tendon stiffness of each DOF and torque sign (``np.inf``: rigid) and the passive tissue in parallel
    (None: none)."""

    def __init__(self, strength: StrengthModel, stiffness_positive: np.ndarray, stiffness_negative: np.ndarray,
                 name: str, passive: PassiveMoments | None = None):
        self.strength = strength
        self.dof_names = strength.dof_names
        self.name = name
        self.passive = passive
        self.inv_k_pos = 1.0 / np.asarray(stiffness_positive, float)
        self.inv_k_neg = 1.0 / np.asarray(stiffness_negative, float)

    @property
    def num_dofs(self) -> int:
        return len(self.dof_names)

    def _side(self, q, qd, taud, inv_k, positive: bool):
        """One sign's capacity and its partials wrt (θ, θ̇, τ, τ̇): the strength at the joint angle
        and the fibre velocity, kept above ``MIN_VELOCITY_FRACTION`` of the isometric strength at
        that angle by a smooth maximum (independent of τ itself: its partial is zero)."""
        theta, omega = q, qd + taud * inv_k

        def sign_of(b):
            return ((b.positive_Nm, b.dpositive_dq, b.dpositive_dqdot) if positive
                    else (b.negative_Nm, b.dnegative_dq, b.dnegative_dqdot))

        T, dT_dth, dT_dom = sign_of(self.strength.evaluate(theta, omega))
        iso, diso_dth, _ = sign_of(self.strength.evaluate(theta, np.zeros_like(omega)))
        floor, dfloor_dth = MIN_VELOCITY_FRACTION * iso, MIN_VELOCITY_FRACTION * diso_dth
        width = FLOOR_SMOOTHING * iso
        root = np.sqrt((T - floor) ** 2 + width ** 2)
        C = 0.5 * (T + floor + root)
        dC_dT = 0.5 * (1.0 + (T - floor) / root)
        dC_dfloor = 0.5 * (1.0 - (T - floor) / root)
        dC_dwidth = 0.5 * width / root
        dC_dth = dC_dT * dT_dth + dC_dfloor * dfloor_dth + dC_dwidth * FLOOR_SMOOTHING * diso_dth
        dC_dom = dC_dT * dT_dom
        return C, (dC_dth, dC_dom, np.zeros_like(dC_dth), dC_dom * inv_k)

    def capacity(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray, taud: np.ndarray) -> Capacity:
        """The capacity at the joint angle and the fibre velocity (module docstring), rad, rad/s, N·m, N·m/s."""
        Tp, dp = self._side(q, qd, taud, self.inv_k_pos, True)
        Tn, dn = self._side(q, qd, taud, self.inv_k_neg, False)
        s = np.tanh(tau / SIGN_BLEND_NM)
        mean = [0.5 * (a + b) for a, b in zip(dp, dn)]
        half = [0.5 * (a - b) for a, b in zip(dp, dn)]
        blended = 0.5 * (Tp + Tn) + 0.5 * (Tp - Tn) * s
        partials = [m + h * s for m, h in zip(mean, half)]
        partials[2] = partials[2] + 0.5 * (Tp - Tn) * (1.0 - s ** 2) / SIGN_BLEND_NM
        return Capacity(Tp, dp, -Tn, tuple(-d for d in dn), blended, tuple(partials))

    def passive_moment(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(τ_p, ∂τ_p/∂θ, ∂τ_p/∂θ̇) of the passive tissue (N·m, N·m/rad, N·m·s/rad); zeros without it."""
        if self.passive is None:
            zero = np.zeros(np.shape(q))
            return zero, zero, zero
        return self.passive.moment(q, qd)

    def activation(self, q, qd, tau, taud) -> np.ndarray:
        """a = τ_m/T(τ_m) with τ_m = τ − τ_p the generators' share of the joint torque τ (dimensionless;
        |a| ≤ 1 within the torque limits). The fibre velocity reads τ̇ of the whole torque: the rate of the
        passive moment, (∂τ_p/∂θ)θ̇ + (∂τ_p/∂θ̇)θ̈, is left out of the tendon's stretch rate."""
        tau_m = tau - self.passive_moment(q, qd)[0]
        return tau_m / self.capacity(q, qd, tau_m, taud).blended

    def scaled(self, factors: np.ndarray) -> "JointActuators":
        """These generators with every DOF's strength × ``factors`` (the per-joint strength study; the
        passive tissue unchanged)."""
        with np.errstate(divide="ignore"):              # a rigid side: 1/0 = inf, its stiffness
            k_pos, k_neg = 1.0 / self.inv_k_pos, 1.0 / self.inv_k_neg
        return JointActuators(_ScaledStrength(self.strength, np.asarray(factors, float)), k_pos, k_neg, self.name,
                              self.passive)


class _ScaledStrength:
    """A strength model × a factor per DOF."""

    def __init__(self, strength, factors: np.ndarray):
        self.base, self.factors, self.dof_names = strength, factors, strength.dof_names

    def evaluate(self, q, qdot):
        b = self.base.evaluate(q, qdot)
        f = self.factors
        return type(b)(b.positive_Nm * f, b.negative_Nm * f, b.dpositive_dq * f, b.dpositive_dqdot * f,
                       b.dnegative_dq * f, b.dnegative_dqdot * f)


def tendon_stiffness(dof_names: tuple[str, ...], path: str | Path | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(k₊, k₋) per DOF, N·m/rad, from the tendons of ``models/tendons.toml`` (or ``path``; cited and
    checked by ``drake_runner.model.tendons``): each tendon serves one exertion's DOFs on its torque
    sign; DOFs and signs without a tendon are rigid (inf)."""
    k = {"positive": np.full(len(dof_names), np.inf), "negative": np.full(len(dof_names), np.inf)}
    for tendon in load_tendons(path).values():
        for name in tendon.dofs:
            k[tendon.direction][dof_names.index(name)] = tendon.k_theta_Nm_per_rad
    return k["positive"], k["negative"]
