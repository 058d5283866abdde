"""A kinematic running template from the gait timing: the generated cold start.

No stored solution, no hand-tuned guess file: pelvis moving at the running speed with a small
vertical bounce, and each leg following one periodic stride pattern (hip, knee, ankle, toe in
degrees over the stride phase) with the left leg half a stride behind the right. Any periodic
pattern is mirror-symmetric over a step, so the template already satisfies the symmetry
constraints; the first solver stage then makes it feasible.
"""

from __future__ import annotations

import numpy as np

from drake_runner.gait.running_timing import RunningTiming
from drake_runner.model.human import HumanModel


def _leg_pattern_deg(phase: np.ndarray, stance_fraction: float) -> dict[str, np.ndarray]:
    """Hip flexion, knee flexion, ankle plantar flexion and toe flexion (degrees) over a stride,
    phase ∈ [0, 1) from this leg's foot strike; stance lasts ``stance_fraction`` of the stride."""
    p = np.mod(phase, 1.0)
    stance = p < stance_fraction
    s = np.where(stance, p / stance_fraction, (p - stance_fraction) / (1 - stance_fraction))
    hip = 5.0 + 22.0 * np.cos(2 * np.pi * (p - 0.9))
    knee = np.where(stance, 20.0 + 20.0 * np.sin(np.pi * s), 20.0 + 80.0 * np.sin(np.pi * s))
    ankle = np.where(stance, -10.0 * np.sin(np.pi * s) + 20.0 * s ** 2, 20.0 * (1 - s) ** 2)
    toe = np.where(stance, -25.0 * np.clip(3 * s - 2, 0, 1) ** 2, -25.0 * (1 - s) ** 4)
    return {"hip_flexion": hip, "knee_flexion": knee, "ankle_flexion": ankle, "toe_flexion": toe}


def running_template(model: HumanModel, timing: RunningTiming, times_s: np.ndarray,
                     q_fixed: np.ndarray, heel_strike_x_m: float) -> np.ndarray:
    """Template positions (num_times, 55) for one step starting at right foot strike."""
    T = timing.step_time_s
    stance_fraction = timing.support_time_s / (2 * T)
    q = np.tile(q_fixed, (len(times_s), 1))
    standing = model.standing_positions()
    mid_support = timing.support_time_s / 2
    q[:, model.index("base_x")] = heel_strike_x_m + 0.1 + timing.speed_mps * (times_s - mid_support)
    q[:, model.index("base_z")] = standing[model.index("base_z")] - 0.04 + 0.02 * np.cos(
        2 * np.pi * (times_s - mid_support) / T + np.pi)
    for side, offset in (("r", 0.0), ("l", 0.5)):
        pattern = _leg_pattern_deg(times_s / (2 * T) + offset, stance_fraction)
        for joint, deg in pattern.items():
            i = model.index(f"{side}_{joint}")
            q[:, i] = np.clip(np.radians(deg), model.q_lower[i], model.q_upper[i])
    return q
