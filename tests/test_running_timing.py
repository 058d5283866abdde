"""Running gait timing from speed (thesis §7.2.5-7.2.6): Tables 7.1 and 7.2 reproduced, the
400 m/min cap, and bad input refused."""

import pytest

from drake_runner.errors import InputError
from drake_runner.gait.running_timing import running_timing, step_length_m

THESIS_HEIGHT_M = 1.5934
# speed m/s: (step length m [Table 7.1], step time s, support time s, flight time s [Table 7.2])
TABLES_7_1_7_2 = {
    2.5: (0.9367, 0.3747, 0.2764, 0.0982), 3.0: (1.0962, 0.3654, 0.2610, 0.1043),
    3.5: (1.2557, 0.3587, 0.2496, 0.1090), 4.0: (1.4152, 0.3538, 0.2409, 0.1128),
    4.5: (1.5746, 0.3499, 0.2341, 0.1158), 5.0: (1.7341, 0.3468, 0.2285, 0.1182),
    5.5: (1.8936, 0.3442, 0.2239, 0.1203), 6.0: (2.0531, 0.3421, 0.2200, 0.1221),
    6.5: (2.2125, 0.3403, 0.2167, 0.1236),
}


@pytest.mark.parametrize("speed", sorted(TABLES_7_1_7_2))
def test_tables_7_1_and_7_2(speed):
    sl, t_step, t_support, t_flight = TABLES_7_1_7_2[speed]
    timing = running_timing(speed, THESIS_HEIGHT_M)
    assert timing.step_length_m == pytest.approx(sl, abs=2e-4)
    assert timing.step_time_s == pytest.approx(t_step, abs=2e-4)
    assert timing.support_time_s == pytest.approx(t_support, abs=2e-4)
    assert timing.flight_time_s == pytest.approx(t_flight, abs=2e-4)
    t1, t2, ts, T = timing.phase_boundaries_s()
    assert (t1, t2) == pytest.approx((ts / 3, 2 * ts / 3)) and T == timing.step_time_s


def test_step_length_is_capped_above_400_m_per_min():
    assert step_length_m(7.5, THESIS_HEIGHT_M) == step_length_m(400 / 60, THESIS_HEIGHT_M)


@pytest.mark.parametrize("kwargs, message", [
    ({"speed_mps": 0.0}, "speed_mps = 0.0: must be > 0 m/s"),
    ({"speed_mps": 3.0, "level": 0.01}, "level = 0.01: allowed range is -0.001 (poor) to 0.001 (skilled)"),
    ({"speed_mps": 3.0, "level2": -0.01}, "level2 = -0.01: allowed range is -0.0001 (poor) to 0.0001 (skilled)"),
])
def test_bad_input_is_refused(kwargs, message):
    with pytest.raises(InputError) as error:
        running_timing(body_height_m=THESIS_HEIGHT_M, **kwargs)
    assert str(error.value) == message


def test_a_given_flight_time_replaces_eq_7_3():
    eq = running_timing(4.0, 1.77)
    given = running_timing(4.0, 1.77, flight_time_override_s=0.125)
    assert (given.step_length_m, given.step_time_s) == (eq.step_length_m, eq.step_time_s)
    assert given.flight_time_s == 0.125 and given.support_time_s == pytest.approx(eq.step_time_s - 0.125)
    with pytest.raises(InputError, match=r"^flight_time_s = 0.5: allowed 0 < flight_time_s < step time 0.3710 s$"):
        running_timing(4.0, 1.77, flight_time_override_s=0.5)
