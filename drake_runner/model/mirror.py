"""The left/right (sagittal-plane, y -> -y) mirror map of the human's generalized coordinates.

Because left-limb joint axes are the mirror images of the right ones (models/joints.toml), the same angle
is the same anatomical motion on both sides, so mirrored coordinates are ``sign * q[perm]`` with:

- every ``r_*`` / ``l_*`` pair swapped, sign +1;
- spine and neck: ``*_tilt`` (about x, roll-like) and ``*_twist`` (about z, yaw-like) change sign,
  ``*_bend`` (about y, pitch-like) keeps its sign;
- base: ``base_y``, ``base_yaw``, ``base_roll`` change sign; ``base_x``, ``base_z``, ``base_pitch`` keep it.
  (Shifting forward by a step length is the caller's job, not the mirror's.)

The same map applies to velocities and accelerations (q̇ = v), and to generalized forces.
"""

from __future__ import annotations

import numpy as np

BASE_MIRROR_SIGN = {
    "base_x": 1.0,
    "base_y": -1.0,
    "base_z": 1.0,
    "base_yaw": -1.0,
    "base_pitch": 1.0,
    "base_roll": -1.0,
}


def mirror_name(name: str) -> str:
    """"r_knee_flexion" <-> "l_knee_flexion"; names without a side are their own mirror."""
    if name.startswith("r_"):
        return "l_" + name[2:]
    if name.startswith("l_"):
        return "r_" + name[2:]
    return name


def mirror_map(position_names: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """(permutation int (n,), sign float (n,)) such that mirrored q = sign * q[permutation]."""
    index = {n: i for i, n in enumerate(position_names)}
    perm = np.array([index[mirror_name(n)] for n in position_names], dtype=int)
    sign = np.ones(len(position_names))
    for i, n in enumerate(position_names):
        if n in BASE_MIRROR_SIGN:
            sign[i] = BASE_MIRROR_SIGN[n]
        elif not n.startswith(("r_", "l_")) and n.endswith(("_tilt", "_twist")):
            sign[i] = -1.0
    return perm, sign
