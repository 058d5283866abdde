"""Arm–leg coupling (thesis Eq 10.3, §10.2.3; walking paper Eq 31): the arm swings with the
contralateral leg in the sagittal plane.

With r₁ = p_W(elbow) − p_W(shoulder) of the left arm and r₂ = p_W(knee) − p_W(hip) of the right leg
(thesis; the walking paper uses shoulder→wrist and hip→ankle, η₁ and η₂), both in world axes (m),
and n the unit forward direction, the condition is

    c = (r₁·n)(r₂·n) / L² ≥ 0                               [dimensionless]

i.e. the left arm points forward while the right thigh points forward and backward while it points
backward. The thesis's n_z is its global forward axis (its frame has y up and z forward, "sagittal
plane (z-y plane)"); in drake_runner's world frame (x forward, y left, z up) that is n = e_x, the
default. L² (``length_scale_m2``, m²) scales the row; the product of the two segment lengths
(upper arm × thigh) makes c the product of the sines of the two sagittal swing angles.

The four points must be ``TrackedPoint``s of the dynamics (``coupling_points`` gives them at the
joint centres, i.e. the origins of the distal bodies). The condition only fixes the swing
*directions*; the optimiser chooses the angles. It is bilinear, so its Jacobian is exact and
analytic: ∂c/∂p_elbow = −∂c/∂p_shoulder = (r₂·n) n / L², ∂c/∂p_knee = −∂c/∂p_hip = (r₁·n) n / L².
"""

from __future__ import annotations

import numpy as np

from drake_runner.constraints.base import GridConstraint
from drake_runner.dynamics.whole_body import SampleLayout, TrackedPoint


def coupling_points(arm_side: str = "l") -> list[TrackedPoint]:
    """Shoulder and elbow of the ``arm_side`` arm and hip and knee of the other leg, as tracked
    points at the joint centres (origins of the upper arm, forearm, thigh and shank bodies), named
    ``{side}_shoulder``, ``{side}_elbow``, ``{other}_hip``, ``{other}_knee``."""
    leg = {"l": "r", "r": "l"}[arm_side]
    zero = np.zeros(3)
    return [TrackedPoint(f"{arm_side}_shoulder", f"{arm_side}_upper_arm", zero),
            TrackedPoint(f"{arm_side}_elbow", f"{arm_side}_forearm", zero),
            TrackedPoint(f"{leg}_hip", f"{leg}_thigh", zero),
            TrackedPoint(f"{leg}_knee", f"{leg}_shank", zero)]


class ArmLegCoupling(GridConstraint):
    """(r₁·n)(r₂·n)/L² ≥ 0 at each sample; r₁ = arm_distal − arm_proximal, r₂ = leg_distal −
    leg_proximal (names of tracked points in ``layout``)."""

    def __init__(self, layout: SampleLayout, samples, arm_proximal: str = "l_shoulder",
                 arm_distal: str = "l_elbow", leg_proximal: str = "r_hip", leg_distal: str = "r_knee",
                 forward_W=(1.0, 0.0, 0.0), length_scale_m2: float = 1.0,
                 group: str = "arm-leg coupling"):
        super().__init__(group, samples)
        for name in (arm_proximal, arm_distal, leg_proximal, leg_distal):
            if name not in layout.point_names:
                raise ValueError(f"'{name}' is not a tracked point of the dynamics: {layout.point_names}")
        n = np.asarray(forward_W, float)
        self.n = n / np.linalg.norm(n)
        self.size = layout.size
        self.rows = [layout.point_rows("p_WQ", p) for p in (arm_proximal, arm_distal, leg_proximal, leg_distal)]
        self.s = 1.0 / length_scale_m2
        self.names = (arm_proximal, arm_distal, leg_proximal, leg_distal)

    def _projections(self, y):
        a0, a1, l0, l1 = (y[r] for r in self.rows)
        return (a1 - a0) @ self.n, (l1 - l0) @ self.n

    def value(self, k, y):
        u1, u2 = self._projections(y)
        return np.array([self.s * u1 * u2])

    def dvalue_dy(self, k, y):
        u1, u2 = self._projections(y)
        d = np.zeros((1, self.size))
        for rows, coef in zip(self.rows, (-u2, u2, -u1, u1)):
            d[0, rows] += self.s * coef * self.n
        return d

    def bounds(self, k):
        return np.zeros(1), np.full(1, np.inf)

    def labels(self, k):
        a0, a1, l0, l1 = self.names
        return [f"({a0}->{a1})·n and ({l0}->{l1})·n same sign"]
