"""Start/end symmetry of a step under the left-right mirror map (thesis Eqs 7.33-7.34, walking
paper Eq 33): q(T) = mirror(q(0)) + shift and q̇(T) = mirror(q̇(0)). Linear in the control
points because the spline is clamped: q(0) = P[:, 0], q(T) = P[:, -1], and q̇ at the ends uses
the basis derivatives there. Optionally also q̈(T) = mirror(q̈(0)) (``accelerations``): the
periodic gait is then C² across the strike, so the ground reaction and the ZMP are continuous
from one step into the next."""

from __future__ import annotations

import numpy as np

from drake_runner.errors import InputError
from drake_runner.motion.bspline import BsplineMotion
from drake_runner.problem import LinearConstraint


def mirror_symmetry(motion: BsplineMotion, model, active: np.ndarray, shift: np.ndarray,
                    accelerations: bool = False) -> list[LinearConstraint]:
    """Rows over x = vec(P) (active coordinates × control points, row-major)."""
    active = list(map(int, active))
    m = motion.num_control_points
    pos = {i: a for a, i in enumerate(active)}
    b = motion.basis_matrices(np.array([0.0, motion.duration_s]))
    A_q, A_v, A_a, rhs, labels = [], [], [], [], []
    for a, i in enumerate(active):
        j = int(model.mirror_permutation[i])
        if j not in pos:
            raise InputError(f"freeze set is not mirror-symmetric: {model.joint_names[i]} is active "
                             f"but its mirror {model.joint_names[j]} is frozen")
        s = model.mirror_sign[i]
        for rows, basis in ((A_q, b.value), (A_v, b.d1), (A_a, b.d2)):
            row = np.zeros(len(active) * m)
            row[a * m:(a + 1) * m] += basis[1]
            row[pos[j] * m:(pos[j] + 1) * m] -= s * basis[0]
            rows.append(row)
        rhs.append(shift[i])
        labels.append(model.joint_names[i])
    out = [LinearConstraint("symmetry (positions)", np.array(A_q), np.array(rhs), np.array(rhs), labels)]
    for group, A, what in (("velocities", A_v, "velocity"), ("accelerations", A_a, "acceleration"))[:1 + accelerations]:
        out.append(LinearConstraint(f"symmetry ({group})", np.array(A), np.zeros(len(A)), np.zeros(len(A)),
                                    [f"{l} {what}" for l in labels]))
    return out
