"""``results.output_checks`` finds what breaks the contact and strength laws between the grid's
samples: on a motion that was never solved (the cold start's template) it must report the ground
wrench in flight and the torques beyond strength; on solved motions (tests/test_person_run.py) it
must report nothing."""

from __future__ import annotations

import numpy as np
import pytest

from drake_runner.case import case_from_dict
from drake_runner.gait.schedule import phase_index
from drake_runner.results.output_checks import TOLERANCES, OutputChecks, _strike_samples, _within, output_checks
from drake_runner.study import GaitStudy


@pytest.fixture(scope="module", params=["thesis", "measured"])
def template(request):
    case = case_from_dict({"motion": "running", "name": "template", "settings": {
        "speed_mps": 3.0, "num_control_points": 7, "points_per_interval": 0},
        "model": {"strength": request.param}, "solver": {"stages": []}}, "t.toml")
    study = GaitStudy(case)
    return study, study.unsolved()


def test_an_unsolved_motion_breaks_the_laws_and_is_told(template):
    study, solution = template
    checks = output_checks(study, solution)
    assert checks.num_samples == len(solution.t_s)
    failures = checks.failures()
    assert "flight_wrench_bw" in failures and failures["flight_wrench_bw"] > 0.1

    # recomputed by hand: the largest |GRF| while neither foot is down, over the body weight
    phase = np.asarray(solution.t_s) % solution.step_time_s
    flight = phase > study.gait.timing.support_time_s + 1e-9
    by_hand = np.linalg.norm(solution.grf_N[flight], axis=1).max() / solution.summary["body_weight_N"]
    assert checks.flight_wrench_bw == pytest.approx(by_hand, rel=1e-9)


def test_failures_compare_each_check_with_its_tolerance():
    ok = OutputChecks(10, 0.5 * TOLERANCES["flight_wrench_bw"], -0.1, 0.0, 0.0, -0.2)
    assert ok.failures() == {}
    bad = OutputChecks(10, 0.02, 0.01, 0.0, 0.0, 0.05)
    assert bad.failures() == {"flight_wrench_bw": 0.02, "pull_bw": 0.01, "strength_excess": 0.05}


def test_the_strike_at_the_first_sample_is_seen_from_the_last(template):
    """The stride starts with the right heel's strike: its first two samples and its last (the same
    instant of the next stride) are skipped for the strength, as the samples around the left's
    strike in mid-stride are."""
    study, solution = template
    spec = study.gait.spec
    t = np.asarray(solution.t_s)
    T = spec.boundaries_s()[-1]
    phases = [spec.phases[phase_index(spec.boundaries_s(), _within(tk, T))] for tk in t]
    strikes = _strike_samples(t, phases)
    n, mid = len(t), int(np.argmin(np.abs(t - T)))
    assert {0, 1, n - 1} <= strikes and {mid - 1, mid, mid + 1} <= strikes
    assert len(strikes) == 7
