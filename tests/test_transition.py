"""The walk–run transition study (``drake_runner.transition``): the cost both gaits minimise, read
back per metre by one code path; the transition speed where the cost curves cross; the files; and
the refusals of cases it cannot compare. No solving (the real study: tests/test_free_walking_solve.py
and the note's table)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from drake_runner.case import case_from_dict, load_case
from drake_runner.cli import main
from drake_runner.errors import FieldError, InputError
from drake_runner.study import GaitStudy
from drake_runner.transition import (GaitCost, TransitionResult, check_transition_cases, effort_per_metre,
                                     positive_work_per_kg_metre, published_timing, transition_speed,
                                     write_transition)

ROOT = Path(__file__).resolve().parent.parent
WALK, RUN = ROOT / "examples/cases/walk_free_1.4.toml", ROOT / "examples/cases/run_free_3.0.toml"


def _costs(gait, values):
    """GaitCosts at 1.6, 2.0, 2.4, 2.8 m/s: a number (converged) or None (not converged)."""
    return [GaitCost(gait, v, e is not None, f"{gait}/{v}", effort_per_m=math.nan if e is None else e)
            for v, e in zip((1.6, 2.0, 2.4, 2.8), values)]


def test_the_transition_is_where_running_becomes_cheaper():
    walking, running = _costs("walking", [0.5, 1.0, 2.0, 3.0]), _costs("running", [1.5, 1.6, 1.7, 1.8])
    speed, finding = transition_speed(walking, running)
    # run − walk: +0.6 at 2.0 m/s, −0.3 at 2.4 m/s
    assert speed == pytest.approx(2.0 + 0.4 * 0.6 / 0.9)
    assert "2.27 m/s" in finding and "between 2 and 2.4" in finding


def test_the_transition_of_another_cost_reads_that_field():
    walking = [GaitCost("walking", v, True, "", effort_per_m=9.0, positive_work_J_per_kg_m=w)
               for v, w in ((1.0, 1.0), (1.4, 3.0))]
    running = [GaitCost("running", v, True, "", effort_per_m=1.0, positive_work_J_per_kg_m=2.0) for v in (1.0, 1.4)]
    assert transition_speed(walking, running)[0] is None
    assert transition_speed(walking, running, "positive_work_J_per_kg_m")[0] == pytest.approx(1.2)


def test_no_crossing_is_reported_as_what_was_found():
    speed, finding = transition_speed(_costs("walking", [0.5, 0.6, 0.7, 0.8]), _costs("running", [1.5] * 4))
    assert speed is None and "walking stays cheaper up to 2.8" in finding
    speed, finding = transition_speed(_costs("walking", [2.0] * 4), _costs("running", [1.5] * 4))
    assert speed is None and "already cheaper at 1.6" in finding


def test_a_walker_that_cannot_go_faster_is_reported():
    walking = _costs("walking", [0.5, 1.0, None, None])
    speed, finding = transition_speed(walking, _costs("running", [1.5, 1.6, 1.7, 1.8]))
    assert speed is None and "walking has no solution from 2.4 m/s on, where running has" in finding
    # a failure between converged speeds is not a limit
    _, finding = transition_speed(_costs("walking", [0.5, None, 2.0, 3.0]), _costs("running", [1.5] * 4))
    assert "no solution" not in finding


def test_the_effort_per_metre_is_the_activation_goal_of_the_realized_step():
    """The effort read back from a (free-timing) solution is its realized problem's activation goal
    (weight 1) per metre of the step; the positive joint work is positive and finite."""
    study = GaitStudy(load_case(WALK))
    x = study.initial_guess()
    x[-1] = 0.9
    solution = study.solution(x)
    realized = GaitStudy(solution.case())
    assert realized.case.settings.torque_weight == 1.0 and realized.problem.objective_scale == 1.0
    goal = realized.problem.objective_terms(solution.x)["activation_squared"]
    assert effort_per_metre(solution) == pytest.approx(goal / (0.9 * 0.73), rel=1e-9)
    assert 0.0 < positive_work_per_kg_metre(solution) < math.inf
    step, cadence = published_timing(solution)     # people at 1.4 m/s (models/validation/walking.toml)
    assert step.startswith("0.7") and cadence.startswith("1") and "z = " in cadence


def test_the_cases_must_choose_their_timing_and_have_activations():
    walk, run = load_case(WALK), load_case(RUN)
    check_transition_cases(walk, run)
    with pytest.raises(InputError, match="expected 'walking'"):
        check_transition_cases(run, run)
    with pytest.raises(FieldError, match="free_timing"):
        check_transition_cases(walk.with_settings(free_timing=False), run)
    with pytest.raises(FieldError, match="strength"):
        check_transition_cases(walk, case_from_dict({**run.to_dict(), "model": {**run.to_dict()["model"],
                                                                                "strength": "thesis"}}))
    for other in ({"effort": "peak_normalized"}, {"activation_exponent": 3.0}):   # not the effort compared
        with pytest.raises(FieldError, match="the transition compares the activation effort"):
            check_transition_cases(walk, run.with_settings(**other))


def test_the_files_are_written_and_not_overwritten(tmp_path):
    walking, running = _costs("walking", [0.5, 1.0, 2.0, None]), _costs("running", [1.5, 1.6, 1.7, 1.8])
    result = TransitionResult(tuple(walking + running), *transition_speed(walking, running))
    written = write_transition(result, tmp_path, load_case(WALK), load_case(RUN))
    assert [p.name for p in written] == ["transition.csv", "transition.md", "transition.png"]
    csv_lines = (tmp_path / "transition.csv").read_text().splitlines()
    assert len(csv_lines) == 1 + 8 and csv_lines[0].startswith("gait,speed_mps,converged")
    text = (tmp_path / "transition.md").read_text()
    assert result.finding in text and "By the positive joint work per kg and metre instead" in text
    with pytest.raises(InputError, match="already exists"):
        write_transition(result, tmp_path, load_case(WALK), load_case(RUN))


def test_the_command_refuses_bad_input_before_solving(tmp_path, capsys):
    common = ["--out", str(tmp_path / "t")]
    assert main(["transition", "--walk", str(ROOT / "examples/cases/walk_1.3.toml"), "--run", str(RUN),
                 "--speeds", "1.6:2.0:0.4", *common]) == 2
    assert "free_timing" in capsys.readouterr().err
    assert main(["transition", "--walk", str(WALK), "--run", str(RUN), "--speeds", "1.6:9:0.4", *common]) == 2
    assert "--speeds speed_mps=1.6:9:0.4" in capsys.readouterr().err
    assert not (tmp_path / "t").exists()


def test_published_transition_speeds_pool_the_general_population():
    """models/validation/transition.toml: a preferred and an energetically optimal speed, each pooled
    from at least two cited studies of ordinary adults (gait-trained groups and repeated subjects
    listed but not pooled), near the ≈ 2 m/s every textbook gives."""
    from drake_runner.transition import published_comparison, published_transition_speeds

    published = published_transition_speeds()
    assert set(published) == {"preferred_transition_speed_mps", "energetically_optimal_transition_speed_mps"}
    for mean, sd, n, studies in published.values():
        assert 1.9 < mean < 2.3 and 0.05 < sd < 0.3 and n >= 20
        assert len({s.citation for s in studies}) >= 2 and not any("trained racewalkers" in s.population for s in studies)
    table = published_comparison(2.5)
    assert table.count("**no**") == 2 and "| preferred (PTS) | 2.10 ± 0.13 | 38 |" in table


def test_each_gait_starts_cold_at_the_end_nearest_its_own_speed():
    from drake_runner.transition import _from_nearest_end

    assert _from_nearest_end([1.8, 2.6, 1.4, 2.2], 3.0) == [2.6, 2.2, 1.8, 1.4]      # the running case
    assert _from_nearest_end([1.8, 2.6, 1.4, 2.2], 1.4) == [1.4, 1.8, 2.2, 2.6]      # the walking case


def test_numpy_numbers_are_written_as_numbers(tmp_path):
    import numpy as np

    from drake_runner.results.tables import csv_text
    assert csv_text([{"a": np.float64(0.25), "b": 1.5}]) == "a,b\n0.25,1.5\n"
