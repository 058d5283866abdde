import math

import numpy as np
import pytest

from drake_runner.errors import InputError
from drake_runner.gait.path import RunningPath


@pytest.mark.parametrize("turn", ["left", "right"])
def test_circle_roll_unroll_and_geometry(turn):
    path = RunningPath(5.0, turn)
    s, n, yaw = np.array([0.0, 1.0, 7.0]), np.array([0.0, 0.2, -0.3]), np.array([0.0, 0.1, -0.2])
    x, y, psi = path.roll(s, n, yaw)
    assert (x[0], y[0], psi[0]) == (0.0, 0.0, 0.0)
    d = np.hypot(x - path.center_W[0], y - path.center_W[1])
    np.testing.assert_allclose(d, 5.0 - path.sign * n)            # n to the left: toward a left turn's marker
    back = path.unroll(x, y, psi)
    for a, b in zip(back, (s, n, yaw)):
        np.testing.assert_allclose(a, b, atol=1e-12)
    h = 1e-6                                                      # the heading is the line's tangent
    x1, y1, _ = path.roll(s + h, 0.0 * n)
    x0, y0, psi0 = path.roll(s, 0.0 * n)
    np.testing.assert_allclose(np.arctan2(y1 - y0, x1 - x0), psi0, atol=1e-6)
    assert path.turn_angle_rad(2.0) == pytest.approx(path.sign * 0.4)


def test_straight_is_identity_and_bad_input():
    path = RunningPath()
    assert path.straight and path.turn_angle_rad(3.0) == 0.0
    assert [float(v) for v in path.roll(1.0, 0.5, 0.1)] == [1.0, 0.5, 0.1]
    with pytest.raises(InputError, match="path_radius_m = -1"):
        RunningPath(-1.0)
    with pytest.raises(InputError, match="turn = 'up'"):
        RunningPath(math.inf, "up")
