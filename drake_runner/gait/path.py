"""The running line: straight along +x, or a circle of radius R around a marker (thesis ch. 9,
Eqs 9.4-9.7), turning left (counter-clockwise, marker at (0, R)) or right (clockwise, marker at
(0, −R)). The runner starts at the origin heading +x.

"Straight" coordinates describe a point by its arc length s along the line and its offset n to
the left of it; ``roll`` maps them (and a heading relative to the line) into the world, ``unroll``
back. A straight path leaves them unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drake_runner.errors import InputError


@dataclass(frozen=True)
class RunningPath:
    radius_m: float = math.inf
    turn: str = "left"

    def __post_init__(self):
        if not self.radius_m > 0:
            raise InputError(f"path_radius_m = {self.radius_m}: must be > 0 m (inf: straight)")
        if self.turn not in ("left", "right"):
            raise InputError(f"turn = {self.turn!r}: allowed values are 'left', 'right'")

    @property
    def straight(self) -> bool:
        return math.isinf(self.radius_m)

    @property
    def sign(self) -> float:
        """+1 turning left (heading grows), −1 turning right."""
        return 1.0 if self.turn == "left" else -1.0

    @property
    def center_W(self) -> np.ndarray:
        """The marker (x, y), m; only for a circle."""
        return np.array([0.0, self.sign * self.radius_m])

    def heading_rad(self, s_m):
        """Heading of the line (yaw about +z from +x) at arc length s."""
        return 0.0 * np.asarray(s_m, float) if self.straight else self.sign * np.asarray(s_m, float) / self.radius_m

    def roll(self, s_m, n_m, yaw_rel_rad=0.0):
        """World (x, y, yaw) of the point at arc length s, n to the left of the line, heading
        ``yaw_rel_rad`` relative to the line. On the circle (σ = ±1 for left/right, φ = s/R,
        r = R − σ·n from the marker): x = r·sin φ, y = σ·(R − r·cos φ), yaw = σ·φ + yaw_rel."""
        s, n = np.asarray(s_m, float), np.asarray(n_m, float)
        if self.straight:
            return s, n, 0.0 * s + yaw_rel_rad
        R, sigma = self.radius_m, self.sign
        phi, r = s / R, R - sigma * n
        return r * np.sin(phi), sigma * (R - r * np.cos(phi)), sigma * phi + yaw_rel_rad

    def unroll(self, x_m, y_m, yaw_rad=0.0):
        """Inverse of ``roll``: (s, n, yaw relative to the line)."""
        x, y = np.asarray(x_m, float), np.asarray(y_m, float)
        if self.straight:
            return x, y, 0.0 * x + yaw_rad
        R, sigma = self.radius_m, self.sign
        phi = np.arctan2(x, R - sigma * y)
        r = np.hypot(x, R - sigma * y)
        return R * phi, sigma * (R - r), yaw_rad - sigma * phi

    def turn_angle_rad(self, s_m: float) -> float:
        """The heading change over an arc length s (0 on a straight line)."""
        return float(self.heading_rad(s_m))
