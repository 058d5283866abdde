"""Running step length, step time and flight time from speed (thesis §7.2.5-7.2.6,
Bruderlin and Calvert 1996), and the even split of support into strike / mid-support / toe-off.

The formulas own their range: Eq 7.1 (step length) holds up to 400 m/min, Eq 7.3 (flight time) up
to 320 steps/min. A run outside it is refused only when it relies on the formula: a sprint with a
given step length and flight time (measured ones) has no speed limit here."""

from __future__ import annotations

from dataclasses import dataclass

from drake_runner.errors import FieldError

MAX_FORMULA_SPEED_MPS = 400.0 / 60.0   # Eq 7.1 holds up to 400 m/min
MAX_STEP_FREQUENCY_PER_MIN = 320.0     # Eq 7.3b holds up to 320 steps/min


@dataclass(frozen=True)
class RunningTiming:
    speed_mps: float
    step_length_m: float
    step_time_s: float
    flight_time_s: float
    foot_flat_fraction: float = 1.0 / 3.0   # end of the strike phase, as a fraction of support
    heel_off_fraction: float = 2.0 / 3.0    # end of mid-support (the heel rises), as a fraction of support

    @property
    def support_time_s(self) -> float:
        return self.step_time_s - self.flight_time_s

    @property
    def step_frequency_per_min(self) -> float:
        return 60.0 / self.step_time_s

    def phase_boundaries_s(self) -> tuple[float, float, float, float]:
        """(end of foot strike, end of mid-support, toe-off, next strike): support split at the
        foot-flat and heel-off fractions (the thesis: in thirds)."""
        ts = self.support_time_s
        return self.foot_flat_fraction * ts, self.heel_off_fraction * ts, ts, self.step_time_s


def step_length_m(speed_mps: float, body_height_m: float, level: float = 0.001) -> float:
    """Eq 7.1: sl = 0.1394 + (0.00465 + level)·v·√(h/1.8), v in m/min, capped at 400 m/min (the
    formula's own range: ``running_timing`` refuses faster runs that rely on it)."""
    v_m_per_min = min(speed_mps, MAX_FORMULA_SPEED_MPS) * 60.0
    return 0.1394 + (0.00465 + level) * v_m_per_min * (body_height_m / 1.8) ** 0.5


def flight_time_s(step_frequency_per_min: float, level2: float = 0.0001) -> float:
    """Eqs 7.3a (sf ≤ 180 steps/min) and 7.3b (180 < sf ≤ 320)."""
    sf = step_frequency_per_min
    if sf <= 180.0:
        return -0.675e-3 - (0.15e-3 + level2) * sf + 0.542e-5 * sf ** 2
    if sf <= MAX_STEP_FREQUENCY_PER_MIN:
        return -8.925 + (0.131 + level2) * sf - 0.623e-3 * sf ** 2 + 0.979e-6 * sf ** 3
    raise FieldError("step_frequency_per_min", round(sf, 1), "Eq 7.3 is defined up to 320 steps/min")


def running_timing(speed_mps: float, body_height_m: float, level: float = 0.001,
                   level2: float = 0.0001, step_length_override_m: float | None = None,
                   flight_time_override_s: float | None = None, foot_flat_fraction: float = 1.0 / 3.0,
                   heel_off_fraction: float = 2.0 / 3.0) -> RunningTiming:
    """Step length from Eq 7.1 (or ``step_length_override_m``, e.g. a measured one: thesis ch. 9's
    slow jog, 0.889 m at 2.35 m/s), step time sl/v, flight time from the step frequency (Eq 7.3;
    or ``flight_time_override_s``, e.g. a measured one — Eq 7.3 gives ≈ 0.10 s at 4-5 m/s, where
    runners fly 0.11-0.14 s)."""
    if not speed_mps > 0:
        raise FieldError("speed_mps", speed_mps, "must be > 0 m/s")
    if not -0.001 <= level <= 0.001:
        raise FieldError("level", level, "allowed range is -0.001 (poor) to 0.001 (skilled)")
    if not -0.0001 <= level2 <= 0.0001:
        raise FieldError("level2", level2, "allowed range is -0.0001 (poor) to 0.0001 (skilled)")
    if step_length_override_m is None and speed_mps > MAX_FORMULA_SPEED_MPS:
        raise FieldError("speed_mps", speed_mps, f"allowed 0 < speed_mps ≤ {MAX_FORMULA_SPEED_MPS:.2f} m/s with "
                         "the step length of Eq 7.1 (it holds up to 400 m/min); give step_length_m and "
                         "flight_time_s to run faster")
    sl = step_length_m(speed_mps, body_height_m, level) if step_length_override_m is None else step_length_override_m
    if not sl > 0:
        raise FieldError("step_length_m", sl, "must be > 0 m")
    t_step = sl / speed_mps
    if flight_time_override_s is not None:
        if not 0.0 < flight_time_override_s < t_step:
            raise FieldError("flight_time_s", flight_time_override_s,
                             f"allowed 0 < flight_time_s < step time {t_step:.4f} s")
        return RunningTiming(speed_mps, sl, t_step, flight_time_override_s, foot_flat_fraction, heel_off_fraction)
    try:
        t_flight = flight_time_s(60.0 / t_step, level2)
    except FieldError as error:
        # the cadence comes from the step length when it is given, from the speed otherwise
        field, value = (("speed_mps", speed_mps) if step_length_override_m is None
                        else ("step_length_m", step_length_override_m))
        raise FieldError(field, value, f"gives {error.value} steps/min at {speed_mps:g} m/s: Eq 7.3 (the flight "
                         "time) is defined up to 320 steps/min; give flight_time_s") from None
    if not 0.0 < t_flight < t_step:
        raise FieldError("speed_mps", speed_mps, f"gives flight time {t_flight:.4f} s outside (0, step time "
                         f"{t_step:.4f} s) by Eq 7.3; running needs a flight phase (or give flight_time_s)")
    return RunningTiming(speed_mps, sl, t_step, t_flight, foot_flat_fraction, heel_off_fraction)
