"""Output samples (``sample_at_output``, issue 15 item 3): the grid holds every 250 Hz output time
for the constraint families a case names and for those only; the costs keep the base samples'
quadrature, so the objective at a motion does not change; a bad value of the setting is refused."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

from drake_runner.case import case_from_dict
from drake_runner.constants import OUTPUT_RATE_HZ
from drake_runner.constraints.limits import TorqueLimits
from drake_runner.dynamics.grid_evaluator import GridEvaluator
from drake_runner.errors import InputError
from drake_runner.gait.spec import OUTPUT_FAMILIES
from drake_runner.motion.grid import TimeGrid, output_times
from drake_runner.study import OUTPUT_STAGE, GaitStudy
from drake_runner.transcription import transcribe

FAMILY_GROUPS = {"flight_wrench": "zero ground wrench in flight", "zmp": "ZMP in support region",
                 "friction_cone": "unilateral contact and friction cone"}


def _study(at_output, strength="measured", solver=None) -> GaitStudy:
    return GaitStudy(case_from_dict({"motion": "running", "name": "output samples", "settings": {
        "speed_mps": 3.0, "num_control_points": 7, "points_per_interval": 0, "sample_at_output": list(at_output)},
        "model": {"strength": strength}, "solver": solver or {"stages": []}}, "t.toml"))


@pytest.fixture(scope="module")
def studies() -> dict[tuple, GaitStudy]:
    return {names: _study(names) for names in [(), ("flight_wrench",), ("zmp",), OUTPUT_FAMILIES]}


def _samples(study: GaitStudy, group: str) -> set[int]:
    return {int(k) for c in study.problem.path_constraints if c.group == group for k in c.samples}


def test_output_times_join_the_grid_without_quadrature_weight():
    grid = TimeGrid.from_breakpoints([0.0, 0.1, 0.3], 1)
    out = grid.with_output_times(50.0)
    assert np.array_equal(out.times_s[out.base_samples], grid.times_s)
    np.testing.assert_array_equal(out.weights_s[out.base_samples], grid.weights_s)
    assert np.all(out.weights_s[out.output_samples] == 0.0) and out.weights_s.sum() == pytest.approx(0.3)
    expected = [t for t in output_times(0.3, 50.0) if np.abs(grid.times_s - t).min() > 1e-9]
    np.testing.assert_allclose(out.times_s[out.output_samples], expected)
    assert len(grid.output_samples) == 0 and np.array_equal(grid.base_samples, np.arange(grid.num_samples))
    with pytest.raises(ValueError, match="before the output samples"):
        out.with_times([0.05])


def test_the_named_families_and_only_they_hold_at_the_output_samples(studies):
    base = studies[()]
    base_times = base.problem.evaluator.grid.times_s
    for names, study in studies.items():
        grid = study.problem.evaluator.grid
        assert np.array_equal(grid.times_s[grid.base_samples], base_times)
        needed = lambda t: "strength" in names or (("flight_wrench" in names) if study.gait.support_at(t) is None
                                                   else bool({"zmp", "friction_cone"} & set(names)))
        expected = [t for t in output_times(grid.times_s[-1], OUTPUT_RATE_HZ)
                    if np.abs(base_times - t).min() > 1e-9 and needed(t)]
        np.testing.assert_allclose(grid.times_s[grid.output_samples], expected)
        outputs, supported = set(grid.output_samples.tolist()), study.gait.schedule.supports
        for family, group in FAMILY_GROUPS.items():
            samples = _samples(study, group)
            at_base = {int(k) for k in grid.base_samples} & samples
            assert {grid.times_s[k] for k in at_base} == {base_times[k] for k in _samples(base, group)}
            in_phase = {k for k in outputs if (supported[k] is None) == (family == "flight_wrench")}
            assert samples & outputs == (in_phase if family in names else set()), (names, family)
        for group in ("foot contact (placement and no slip)", "ground penetration and clearance"):
            assert not _samples(study, group) & outputs
        strength = study.problem.strength.actuation.samples
        assert np.array_equal(strength, np.arange(grid.num_samples) if "strength" in names else grid.base_samples)


def test_thesis_torque_limits_at_the_output_samples_when_named():
    grid_of = lambda s: s.problem.evaluator.grid
    for names in [("zmp",), ("strength",)]:
        study = _study(names, strength="thesis")
        limits = next(c for c in study.problem.path_constraints if isinstance(c, TorqueLimits))
        expected = np.arange(grid_of(study).num_samples) if "strength" in names else grid_of(study).base_samples
        assert np.array_equal(np.sort(limits.samples), expected)


def test_the_objective_keeps_the_base_quadrature(studies):
    base = studies[()]
    x = base.initial_guess()
    for names in [("flight_wrench",), ("zmp",)]:
        np.testing.assert_array_equal(studies[names].initial_guess(), x)
        assert studies[names].problem.objective_terms(x) == pytest.approx(base.problem.objective_terms(x), rel=1e-12)


@pytest.mark.parametrize("value, allowed", [
    ("true", "must be a list of names (possibly empty): allowed values are 'flight_wrench', 'zmp', "
             "'friction_cone', 'strength'"),
    ('["flight"]', "allowed values are 'flight_wrench', 'zmp', 'friction_cone', 'strength', each at most once"),
    ('["zmp", "zmp"]', "allowed values are 'flight_wrench', 'zmp', 'friction_cone', 'strength', each at most once"),
])
def test_a_bad_value_of_the_setting_is_refused(tmp_path, value, allowed):
    path = tmp_path / "bad.toml"
    path.write_text(f'motion = "running"\n[settings]\nspeed_mps = 3.0\nsample_at_output = {value}\n')
    shown = repr(tomllib.loads(f"v = {value}")["v"])
    with pytest.raises(InputError) as error:
        GaitStudy(path)
    assert str(error.value) == f"{path}: settings.sample_at_output = {shown}: {allowed}"


@pytest.mark.parametrize("derivatives", ["autodiff", "analytic"])
def test_output_samples_evaluate_the_ground_wrench_only_and_exactly(studies, derivatives):
    """Without strength rows an output sample's families read only the ground wrench, so the
    evaluator computes nothing else there (the other channels zero): the wrench and every
    family's rows and Jacobians equal those of the full evaluation."""
    for names in [("flight_wrench", "zmp", "friction_cone"), ("flight_wrench",)]:
        study = _study(names) if names not in studies else studies[names]
        ev = study.problem.evaluator
        ev.derivatives = derivatives
        full = GridEvaluator(ev.dynamics, ev.motion, ev.grid, ev.active, ev.q_fixed, ev.support_bodies, derivatives)
        x = study.initial_guess()
        layout = ev.dynamics.layout
        wrench = np.zeros(layout.size, bool)
        for name in ("base_residual", "grf_force_W", "grf_moment_O_W"):
            wrench[layout.slices[name]] = True
        assert ev.wrench_samples == set(ev.grid.output_samples.tolist()) and ev.wrench_samples
        families = [c for c in study.problem.path_constraints if set(c.samples.tolist()) & ev.wrench_samples]
        assert {c.group for c in families} == {FAMILY_GROUPS[n] for n in names}
        for k in map(int, ev.grid.output_samples):
            idx = ev.sample_variables(k)
            y, J = ev.sample(k, x[idx], True)
            y_full, J_full = full.sample(k, x[idx], True)
            assert not np.any(y[~wrench]) and not np.any(J[~wrench])
            np.testing.assert_array_equal(y[wrench], y_full[wrench])
            np.testing.assert_array_equal(J[wrench], J_full[wrench])
            for c in families:
                if k in set(c.samples.tolist()):
                    rows, rows_J = c.sample_rows(ev, k, x[idx], True)
                    rows_full, rows_J_full = c.sample_rows(full, k, x[idx], True)
                    np.testing.assert_array_equal(rows, rows_full)
                    np.testing.assert_array_equal(rows_J, rows_J_full)
    assert not studies[OUTPUT_FAMILIES].problem.evaluator.wrench_samples


def test_the_program_with_output_samples_is_finite_at_the_cold_start(studies):
    """Every constraint and cost of the IPOPT program, at the start it is given, is a number."""
    study = studies[("zmp",)]
    prog, _ = transcribe(study.problem, "ipopt", x0=study.initial_guess())
    z = prog.initial_guess()
    for b in list(prog.GetAllConstraints()) + list(prog.GetAllCosts()):
        value = b.evaluator().Eval(z[prog.FindDecisionVariableIndices(b.variables())])
        assert np.all(np.isfinite(value)), b.evaluator().get_description()


def test_the_grid_is_a_same_variable_problem_without_output_rows(studies):
    """``at_grid``: the case with ``sample_at_output`` emptied — the same control points, no row at an
    output sample; only a case holding the strength there starts from it (``grid_first``)."""
    study = studies[OUTPUT_FAMILIES]
    grid = study.at_grid()
    assert study.grid_first and not grid.grid_first and not studies[("zmp",)].grid_first
    assert grid.problem.num_variables == study.problem.num_variables
    assert not grid.problem.evaluator.grid.output_samples.size
    np.testing.assert_array_equal(grid.initial_guess(), study.initial_guess())


def test_a_grid_first_cold_start_solves_at_the_grid_then_at_the_output_samples():
    """The cold start of a case with the strength at the output samples: the kinematic warm-up and
    the grid's own stages, then one IPOPT stage of the whole problem (a few iterations each here: the
    order and the hand-over are tested, not the optimum)."""
    few = {"name": "ipopt", "stages": ["optimal"], "max_iterations": 2}
    solution = _study(OUTPUT_FAMILIES, solver=few).solve(progress=False)
    stages = solution.summary.stages
    assert [s.stage for s in stages] == ["kinematic warm-up", "relaxed", "optimal", OUTPUT_STAGE]
    assert stages[-1].solver == "ipopt" and solution.summary.start.endswith("then at the grid)")
    direct = _study(("zmp",), solver=few).solve(progress=False)
    assert [s.stage for s in direct.summary.stages] == ["kinematic warm-up", "relaxed", "optimal"]
