"""Kinematic gait templates from the timing: the generated cold starts (no stored solution, no
hand-tuned guess file).

The pelvis moves at the gait speed with a small vertical bounce, and each leg follows one periodic
stride pattern (hip, knee, ankle and toe flexion in degrees over the stride phase) with the left
leg half a stride behind the right. Any periodic pattern is mirror-symmetric over a step, so a
template already satisfies the symmetry constraints; the kinematic warm-up then makes it exact.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from drake_runner.model.human import HumanModel

LegPattern = Callable[[np.ndarray, float], dict[str, np.ndarray]]


def _stance_swing(phase: np.ndarray, stance_fraction: float):
    """(in stance?, progress s ∈ [0, 1) through the current stance or swing) at stride phases."""
    p = np.mod(phase, 1.0)
    stance = p < stance_fraction
    return stance, np.where(stance, p / stance_fraction, (p - stance_fraction) / (1 - stance_fraction))


def running_leg_pattern_deg(phase: np.ndarray, stance_fraction: float) -> dict[str, np.ndarray]:
    """Running: hip flexion, knee flexion, ankle plantar flexion and toe flexion (deg), phase ∈
    [0, 1) from this leg's foot strike; stance lasts ``stance_fraction`` of the stride."""
    stance, s = _stance_swing(phase, stance_fraction)
    hip = 5.0 + 22.0 * np.cos(2 * np.pi * (np.mod(phase, 1.0) - 0.9))
    knee = np.where(stance, 20.0 + 20.0 * np.sin(np.pi * s), 20.0 + 80.0 * np.sin(np.pi * s))
    ankle = np.where(stance, -10.0 * np.sin(np.pi * s) + 20.0 * s ** 2, 20.0 * (1 - s) ** 2)
    toe = np.where(stance, -25.0 * np.clip(3 * s - 2, 0, 1) ** 2, -25.0 * (1 - s) ** 4)
    return {"hip_flexion": hip, "knee_flexion": knee, "ankle_flexion": ankle, "toe_flexion": toe}


def walking_leg_pattern_deg(phase: np.ndarray, stance_fraction: float) -> dict[str, np.ndarray]:
    """Walking (the shape of Perry's normal gait curves): hip 25° flexed at strike to 10° extended
    at late stance; knee 5°, a loading flexion of 15°, then 60° early in swing; ankle dorsiflexing
    through stance and plantar flexed at push-off; toes extended at push-off; the same-side arm
    swinging against the leg (shoulder ±12°, elbow flexed 20°: ``elbow_flexion`` is positive in
    extension)."""
    stance, s = _stance_swing(phase, stance_fraction)
    hip = 7.5 + 17.5 * np.cos(2 * np.pi * (np.mod(phase, 1.0) - 0.9))
    knee = np.where(stance, 5.0 + 12.0 * np.sin(np.pi * np.clip(s / 0.67, 0, 1))
                    + 44.0 * np.clip((s - 0.67) / 0.33, 0, 1) ** 2,
                    5.0 + 55.0 * np.sin(np.pi * (0.3 + 0.7 * s)))
    ankle = np.where(stance, -10.0 * np.sin(np.pi * s) + 25.0 * np.clip((s - 0.8) / 0.2, 0, 1) ** 2,
                     15.0 * (1 - s) ** 2)
    toe = np.where(stance, -20.0 * np.clip((s - 0.7) / 0.3, 0, 1) ** 2, -20.0 * (1 - s) ** 4)
    shoulder = -12.0 * np.cos(2 * np.pi * (np.mod(phase, 1.0) - 0.9))
    return {"hip_flexion": hip, "knee_flexion": knee, "ankle_flexion": ankle, "toe_flexion": toe,
            "shoulder_flexion": shoulder, "elbow_flexion": np.full_like(hip, -20.0)}


def gait_template(model: HumanModel, times_s: np.ndarray, q_fixed: np.ndarray, *, step_time_s: float,
                  stance_fraction: float, pattern: LegPattern, base_x_m: np.ndarray,
                  base_z_m: np.ndarray) -> np.ndarray:
    """Template positions (num_times, 55) of a step starting at right foot strike: the frozen
    coordinates at ``q_fixed``, the pelvis at ``base_x_m``, ``base_z_m`` (m, per time), the legs
    following ``pattern`` (clipped to the joint limits)."""
    q = np.tile(q_fixed, (len(times_s), 1))
    q[:, model.index("base_x")] = base_x_m
    q[:, model.index("base_z")] = base_z_m
    for side, offset in (("r", 0.0), ("l", 0.5)):
        legs = pattern(np.asarray(times_s) / (2 * step_time_s) + offset, stance_fraction)
        for joint, deg in legs.items():
            i = model.index(f"{side}_{joint}")
            q[:, i] = np.clip(np.radians(deg), model.q_lower[i], model.q_upper[i])
    return q
