"""The effort a gait minimises, one recipe for every gait: the thesis's torque² (Eq 7.17a), the walking
paper's torques normalised by their constant limits (Eq 26), the same normalised by a measured
strength set's peak capacities, or the squared activations of that set's muscle-tendon generators
(``costs.activation``)."""

from __future__ import annotations

import numpy as np

from drake_runner.costs.activation import ActivationEffort
from drake_runner.costs.effort import TorqueEffort
from drake_runner.errors import FieldError
from drake_runner.gait.spec import GaitContext
from drake_runner.model.human import NUM_BASE

EFFORTS = ("auto", "torque_squared", "normalized", "peak_normalized", "activation")


def effort_goal(ctx: GaitContext, effort: str, weight: float, seed_effort: str, exponent: float = 2.0):
    """The goal of ``effort`` (one of ``EFFORTS``) × ``weight``: "torque_squared" Σ τ² over the body
    joints, "normalized" Σ (τ/τ_limit)² with τ_limit = max(|lower|, |upper|) of the model's limits,
    "peak_normalized" Σ (τ/T_peak)² with T_peak each DOF's largest isometric capacity over its angle
    range (the stronger sign; ``constraints.actuation.peak_isometric_capacity``): Eq 26 with measured
    strength, whose angle and velocity dependence then bounds the torques without pricing them,
    "activation" Σ |a|^exponent (both need a measured ``[model] strength``); "auto": "activation" with
    measured strength, else the gait's seed's effort ``seed_effort``."""
    if effort == "auto":
        effort = "activation" if ctx.actuation is not None else seed_effort
    if effort != "activation" and exponent != 2.0:
        raise FieldError("activation_exponent", exponent, f"is a power of the activation effort; effort = "
                         f"{effort!r} is a sum of squares (allowed: 2)")
    if effort in ("activation", "peak_normalized") and ctx.actuation is None:
        raise FieldError("effort", effort, "needs measured joint strength: [model] strength = "
                         "\"measured\" or \"dynamometry\" (the thesis's constant limits have no activation)")
    if effort == "activation":
        return ActivationEffort(ctx.actuation, weight, exponent)
    model = ctx.model
    body = np.arange(model.num_positions) >= NUM_BASE
    if effort == "peak_normalized":
        return TorqueEffort(np.r_[np.zeros(NUM_BASE), 1.0 / ctx.actuation.peak_capacity_Nm], weight)
    if effort == "normalized":
        tau_max = np.maximum(np.abs(model.tau_lower), np.abs(model.tau_upper))
        with np.errstate(divide="ignore"):
            return TorqueEffort(np.where(body, 1.0 / tau_max, 0.0), weight)
    return TorqueEffort(body.astype(float), weight)


