"""Self-avoidance by spheres (walking paper Eq 32): two body points A and B (e.g. wrist and hip),
each the centre of a sphere of radius r_A, r_B (m), keep the spheres apart:

    d(q, t) − r_A − r_B ≥ 0,      d = |p_WA − p_WB|  (m, world frame).

Written here with the squared distance, which is smooth everywhere (d itself has no derivative
where A = B):

    c = (d² − R²) / (2R) ≥ 0,     R = r_A + r_B               [m]

Same feasible set (d ≥ R ⇔ d² ≥ R² for d, R ≥ 0), and c = (d − R)(d + R)/(2R) ≈ d − R near the
boundary, so the row and its violation read in metres there. Jacobian: ∂c/∂p_WA = −∂c/∂p_WB =
(p_WA − p_WB)/R. A and B must be ``TrackedPoint``s of the dynamics.
"""

from __future__ import annotations

import numpy as np

from drake_runner.constraints.base import GridConstraint
from drake_runner.dynamics.whole_body import SampleLayout


class SelfAvoidance(GridConstraint):
    """(|p_A − p_B|² − (r_A + r_B)²) / (2(r_A + r_B)) ≥ 0 at each sample (metres)."""

    def __init__(self, layout: SampleLayout, samples, point_a: str, point_b: str,
                 radius_a_m: float, radius_b_m: float, group: str = "self avoidance"):
        super().__init__(group, samples)
        for name in (point_a, point_b):
            if name not in layout.point_names:
                raise ValueError(f"'{name}' is not a tracked point of the dynamics: {layout.point_names}")
        self.R = float(radius_a_m) + float(radius_b_m)
        if self.R <= 0:
            raise ValueError(f"radii {radius_a_m}, {radius_b_m}: their sum must be > 0 m")
        self.a, self.b = layout.point_rows("p_WQ", point_a), layout.point_rows("p_WQ", point_b)
        self.size = layout.size
        self.names = (point_a, point_b)

    def value(self, k, y):
        d = y[self.a] - y[self.b]
        return np.array([(d @ d - self.R ** 2) / (2.0 * self.R)])

    def dvalue_dy(self, k, y):
        d = y[self.a] - y[self.b]
        J = np.zeros((1, self.size))
        J[0, self.a] += d / self.R
        J[0, self.b] -= d / self.R
        return J

    def bounds(self, k):
        return np.zeros(1), np.full(1, np.inf)

    def labels(self, k):
        return [f"{self.names[0]} clear of {self.names[1]} by {self.R:.3f} m"]
