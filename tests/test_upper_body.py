"""Upper-body motion (thesis ch. 10): the settings and case files, the wiring of the arm–leg coupling
(Eq 10.3) and the yaw-moment goal (Eq 10.2d) into the running step, their exact derivatives on a
small grid, the metrics of ``drake_runner.results.upper_body``, the CLI's honest report of an infeasible
case, and one real prediction: the upper-body case warm-started from the session's 3.0 m/s
solution (SNOPT; the slow lane), whose arms swing against their legs and whose thorax no
longer turns with the pelvis.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from drake_runner.case import load_case
from drake_runner.cli import main
from drake_runner.errors import InputError
from drake_runner.model.human import build_human
from drake_runner.gaits import gait
from drake_runner.gaits.running import RunningSettings
from drake_runner.results.solution import GaitSolution
from drake_runner.study import GaitStudy
from drake_runner.transcription import transcribe
from drake_runner.results.upper_body import (correlation, phase_difference_deg, upper_body_metrics,
                                     yaw_moment_profile)

CASES = Path(__file__).resolve().parent.parent / "examples" / "cases"
TOL = 1e-6
H = 1e-4
COUPLING = "arm-leg coupling"
YAW = "yaw_moment_squared"
SMALL = dict(speed_mps=3.0, num_control_points=7, points_per_interval=0, freeze_set="upper_body",
             foot_offset_m=0.06)
TINY = '''motion = "running"
name = "tiny_upper_body"
[settings]
speed_mps = 3.0
num_control_points = 7
points_per_interval = 0
freeze_set = "upper_body"
arm_leg_coupling = true
yaw_weight = 1e8
[model]
strength = "thesis"
limit_set = "upper_body"
torque_scale = 0.05
[solver]
name = "ipopt"
max_iterations = 2
stages = ["optimal"]
'''


# -- settings and case files ------------------------------------------------------------------------

@pytest.mark.parametrize("line, message", [
    ("arm_leg_coupling = 1", "settings.arm_leg_coupling = 1: must be true or false"),
    ("yaw_weight = -1.0", "settings.yaw_weight = -1.0: allowed yaw_weight ≥ 0"),
    ('yaw_weight = "1e5"', "settings.yaw_weight = '1e5': must be a number"),
    ("foot_offset_m = 0.6", "settings.foot_offset_m = 0.6: allowed 0 ≤ foot_offset_m ≤ 0.5 m"),
])
def test_settings_are_validated(tmp_path, line, message):
    path = tmp_path / "bad.toml"
    path.write_text(f'motion = "running"\n[settings]\nspeed_mps = 3.0\n{line}\n')
    with pytest.raises(InputError) as info:
        load_case(path)
    assert str(info.value) == f"{path}: {message}"


def test_settings_defaults_and_round_trip(tmp_path):
    assert RunningSettings(speed_mps=3.0).arm_leg_coupling is False
    assert RunningSettings(speed_mps=3.0).yaw_weight == 0.0
    path = tmp_path / "tiny.toml"
    path.write_text(TINY.replace("points_per_interval = 0", "points_per_interval = 0\nfoot_offset_m = 0.35"))
    case = load_case(path)
    assert (case.settings.arm_leg_coupling, case.settings.yaw_weight, case.settings.foot_offset_m) == (True, 1e8, 0.35)
    again = case.with_settings(yaw_weight=2e8)      # to_dict → case_from_dict keeps the new fields
    assert again.settings.arm_leg_coupling is True and again.settings.yaw_weight == 2e8


def test_shipped_upper_body_cases():
    """Thesis Tables 10.2-10.5 and §10.3.4 as case files (44 DOFs and Table 10.1 limits in all)."""
    cases = {p.stem: load_case(p) for p in sorted(CASES.glob("running_upper_body*.toml"))}
    expected = {  # name: (speed, D_f, torque scale, backpack N, formulation on)
        "running_upper_body": (3.0, 0.06, 1.0, 0.0, True),
        "running_upper_body_off": (3.0, 0.06, 1.0, 0.0, False),
        "running_upper_body_3.6_df0.00": (3.6, 0.0, 1.0, 0.0, True),
        "running_upper_body_3.6_df0.06": (3.6, 0.06, 1.0, 0.0, True),
        "running_upper_body_3.6_df0.085": (3.6, 0.085, 1.0, 0.0, True),
        "running_upper_body_3.6_df0.35": (3.6, 0.35, 1.0, 0.0, True),
        "running_upper_body_3.6_df0.35_torque2": (3.6, 0.35, 2.0, 0.0, True),
        "running_upper_body_3.7": (3.7, 0.06, 1.0, 0.0, True),
        "running_upper_body_backpack_500N": (3.0, 0.06, 1.0, 500.0, True),
        "running_upper_body_backpack_600N": (3.0, 0.06, 1.0, 600.0, True),
        "running_upper_body_backpack_600N_torque2": (3.0, 0.06, 2.0, 600.0, True),
        "running_upper_body_torque0.5": (3.0, 0.06, 0.5, 0.0, True),
        "running_upper_body_torque0.75": (3.0, 0.06, 0.75, 0.0, True),
        "running_upper_body_3.5": (3.5, 0.06, 1.0, 0.0, True),
        "running_upper_body_4.0": (4.0, 0.06, 1.0, 0.0, True),
    }
    assert set(cases) == set(expected)
    for name, (speed, df, scale, pack, on) in expected.items():
        case = cases[name]
        s = case.settings
        assert case.name == name
        assert (s.speed_mps, s.foot_offset_m, case.torque_scale) == (speed, df, scale), name
        assert (s.freeze_set, case.limit_set) == ("upper_body", "upper_body"), name
        assert (s.arm_leg_coupling, s.yaw_weight) == ((True, 1e8) if on else (False, 0.0)), name
        assert -sum(l.force_N[2] for l in case.loads) == pack, name
        assert all(l.segment == "thorax" for l in case.loads), name
        assert (s.torque_weight, s.impulse_weight) == (1.0, 0.5), name


# -- wiring -----------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def step():
    return gait("running").build(build_human(limit_set="upper_body"),
                                 RunningSettings(**SMALL, arm_leg_coupling=True, yaw_weight=1e8))


@pytest.fixture(scope="module")
def x0(step):
    """The template's control points plus small noise (arms moved off their degenerate hanging pose)."""
    ev = step.problem.evaluator
    q = step.template(ev.grid.times_s)
    x = ev.motion.fit(ev.grid.times_s, q[:, ev.active]).ravel()
    return x + 0.02 * np.random.default_rng(3).standard_normal(x.shape)


def test_families_appear_only_when_enabled(step):
    problem = step.problem
    ev = problem.evaluator
    coupling = [c for c in problem.path_constraints if c.group == COUPLING]
    assert len(coupling) == 2                       # left arm/right leg, right arm/left leg
    assert {c.names for c in coupling} == {("l_shoulder", "l_elbow", "r_hip", "r_knee"),
                                           ("r_shoulder", "r_elbow", "l_hip", "l_knee")}
    for c in coupling:
        assert list(c.samples) == list(range(ev.grid.num_samples))
    (yaw,) = [g for g in problem.goals if g.name == YAW]
    t_s = step.timing.phase_boundaries_s()[2]
    assert list(yaw.samples) == list(ev.grid.indices_in(0.0, t_s))   # the support, toe-off included
    assert yaw.weight == 1e8 and yaw.weights_s.sum() == pytest.approx(t_s, rel=1e-12)
    assert {"l_shoulder", "l_elbow", "r_hip", "r_knee", "r_shoulder", "r_elbow", "l_hip", "l_knee"} <= set(
        ev.dynamics.layout.point_names)
    assert len(ev.active) == 44

    plain = gait("running").build(build_human(limit_set="upper_body"), RunningSettings(**SMALL))
    assert COUPLING not in {c.group for c in plain.problem.path_constraints}
    assert YAW not in {g.name for g in plain.problem.goals}
    assert plain.problem.evaluator.dynamics.layout.size < ev.dynamics.layout.size  # no extra points


def test_the_stride_carries_the_formulation_over_both_steps():
    """formulation = "stride": the coupling at every sample and the yaw goal over both supports."""
    settings = RunningSettings(formulation="stride", arm_leg_coupling=True, yaw_weight=1e8, **SMALL)
    stride = gait("running").build(build_human(limit_set="upper_body"), settings)
    problem, ev = stride.problem, stride.problem.evaluator
    coupling = [c for c in problem.path_constraints if c.group == COUPLING]
    assert len(coupling) == 2 and all(list(c.samples) == list(range(ev.grid.num_samples)) for c in coupling)
    (yaw,) = [g for g in problem.goals if g.name == YAW]
    t1, t2, t_s, T = stride.timing.phase_boundaries_s()
    assert yaw.weights_s.sum() == pytest.approx(2 * t_s, rel=1e-12)    # two supports, no flight
    assert {"l_shoulder", "l_elbow", "r_hip", "r_knee", "r_shoulder", "r_elbow", "l_hip", "l_knee"} <= set(
        ev.dynamics.layout.point_names)
    x = np.zeros(ev.num_variables)
    assert np.isfinite(sum(problem.objective_terms(x).values())) and problem.violations(x)


def test_coupling_rows_reach_the_drake_program(step):
    prog, _ = transcribe(step.problem, "snopt")
    with_coupling = [b for b in prog.generic_constraints() if COUPLING in b.evaluator().get_description()]
    assert len(with_coupling) == step.problem.evaluator.grid.num_samples
    assert YAW in [b.evaluator().get_description() for b in prog.generic_costs()]


def _values(problem, x):
    ev = problem.evaluator
    cons = [c.stacked(ev, x, False)[0] for c in problem.path_constraints if c.group == COUPLING]
    goals = [np.array([g.value_and_gradient(ev, x, False)[0]]) for g in problem.goals if g.name == YAW]
    return cons + goals


def test_gradients_of_coupling_and_yaw_goal(step, x0):
    """Coupling Jacobians and the yaw goal's gradient against fourth-order central differences."""
    problem = step.problem
    ev = problem.evaluator
    n = len(x0)
    base = _values(problem, x0)
    J_fd = [np.zeros((len(v), n)) for v in base]
    for i in range(n):
        e = np.zeros(n)
        e[i] = H
        f = {s: _values(problem, x0 + s * e) for s in (-2, -1, 1, 2)}
        for j in range(len(base)):
            J_fd[j][:, i] = (8 * (f[1][j] - f[-1][j]) - (f[2][j] - f[-2][j])) / (12 * H)
    exact = [c.stacked(ev, x0, True)[1] for c in problem.path_constraints if c.group == COUPLING]
    exact += [g.value_and_gradient(ev, x0, True)[1][None, :] for g in problem.goals if g.name == YAW]
    assert len(exact) == 3
    for J, Jf in zip(exact, J_fd):
        assert np.max(np.abs(Jf)) > 1e-3            # the rows really depend on x
        error = np.max(np.abs(J - Jf)) / max(1.0, np.max(np.abs(Jf)))
        assert error < TOL, error


# -- metrics ----------------------------------------------------------------------------------------

def test_phase_and_correlation_on_sinusoids():
    t = np.arange(200) / 200
    a = np.sin(2 * np.pi * t)
    assert phase_difference_deg(-a, a) == pytest.approx(180.0, abs=1e-9)
    assert phase_difference_deg(np.sin(2 * np.pi * t - np.pi / 2), a) == pytest.approx(-90.0, abs=1e-9)
    assert phase_difference_deg(3 * a + 1, a) == pytest.approx(0.0, abs=1e-9)
    assert correlation(-a, a) == pytest.approx(-1.0) and correlation(2 * a, a) == pytest.approx(1.0)


def test_yaw_moment_profile_is_what_the_goal_integrates(step, x0):
    """At the support samples the metric's M_z is the goal's normalised moment × W·L (0 in flight),
    and the goal's value is w_Y × the trapezoid of that moment² over its samples."""
    problem = step.problem
    ev = problem.evaluator
    (yaw,) = [g for g in problem.goals if g.name == YAW]
    y = ev.evaluate(x0, False).y
    m_goal = np.array([yaw.moment(y[k])[0] for k in yaw.samples])
    m_metric = yaw_moment_profile(step, x0, ev.grid.times_s[yaw.samples])
    support = np.array([step.support_at(float(ev.grid.times_s[k])) is not None for k in yaw.samples])
    assert support[:-1].all() and not support[-1]          # the last sample is toe-off
    np.testing.assert_allclose(m_metric[support], m_goal[support] / yaw.scale, rtol=1e-10)
    assert m_metric[-1] == 0.0
    f, _ = yaw.value_and_gradient(ev, x0, False)
    assert f == pytest.approx(1e8 * np.sum(yaw.weights_s * m_goal ** 2), rel=1e-12)
    assert np.max(np.abs(m_metric)) > 1.0                  # a real moment (N·m) at the noisy template


def test_metrics_of_an_unsolved_template(step, x0):
    """Every metric is defined (finite) on any stride, and the coupling share is a fraction."""
    solution = GaitSolution.from_gait(step, x0, result=None, case=None, start="test")
    metrics = upper_body_metrics(solution, step).as_dict()
    assert all(v is not None and math.isfinite(v) for v in metrics.values()), metrics
    assert 0.0 <= metrics["coupling_satisfied_fraction"] <= 1.0
    assert -180.0 < metrics["pelvis_thorax_yaw_phase_deg"] <= 180.0
    assert metrics["yaw_moment_integral_Nm2s"] > 0 and metrics["yaw_moment_peak_Nm"] >= metrics["yaw_moment_rms_Nm"]


# -- an infeasible case through the CLI (cheap: 2 IPOPT iterations on a 5 % torque body) -----------

@pytest.mark.slow
def test_infeasible_case_reports_violations_and_exits_1(tmp_path, capsys):
    case = tmp_path / "tiny.toml"
    case.write_text(TINY)
    out = tmp_path / "res"
    assert main(["solve", str(case), "--out", str(out), "--quiet", "--no-plots"]) == 1
    captured = capsys.readouterr()
    assert "constraint group(s) violated" in captured.out and "joint torque limits" in captured.out
    assert "NOT CONVERGED" in captured.err and "\nconverged\n" not in captured.out
    summary = json.loads((out / "summary.json").read_text())
    assert summary["converged"] is False
    assert "joint torque limits" in summary["violation_report"]
    assert any(v["group"] == "joint torque limits" and v["amount"] > 0.1 for v in summary["violations"])
    assert summary["case"]["settings"]["arm_leg_coupling"] is True
    assert summary["stages"][-1]["status"] == "IPOPT status 1 (iteration limit)"

    # warm start from that directory: still infeasible, still reported, still exit 1
    again = tmp_path / "again"
    assert main(["solve", str(case), "--out", str(again), "--quiet", "--no-plots", "--warm-from", str(out)]) == 1
    summary = json.loads((again / "summary.json").read_text())
    assert summary["converged"] is False and summary["start"].startswith("warm")
    assert "violation_report" in summary


# -- one real prediction ------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def upper_body_run(running_3_0):
    """running_upper_body.toml warm-started from the session's 3.0 m/s solution (arms frozen), by
    IPOPT: its transcription carries the yaw-moment goal as variables (SNOPT's plain form from the
    same start reached a poorer optimum, 26 876 against 18 074, whose thorax still follows the pelvis
    at 0.82 of the frozen gain)."""
    _, reference = running_3_0
    study = GaitStudy(load_case(CASES / "running_upper_body.toml"))
    return study, study.solve(x0=reference, progress=False, warm_solver="ipopt"), reference


@pytest.mark.slow
def test_upper_body_counter_rotation(upper_body_run):
    """With the formulation: the solve converges, Eq 10.3 holds at the grid samples, each arm
    swings against its same-side leg (the thesis's Table 10.2 finding), the arms really swing, the
    thorax no longer follows the pelvis's yaw, and the ground's yaw moment is a fraction of the
    arms-frozen reference's (running_3.0)."""
    study, solution, reference = upper_body_run
    assert solution.converged, solution.summary.get("violation_report")
    problem = study.problem
    for c in (c for c in problem.path_constraints if c.group == COUPLING):
        assert c.stacked(problem.evaluator, solution.x, False)[0].min() >= -1e-5
    m = upper_body_metrics(solution, study.gait)
    ref = upper_body_metrics(reference)
    assert abs(m.arm_same_leg_phase_deg) > 150.0 and m.arm_same_leg_correlation < -0.5, m
    # Eq 10.3 is imposed at the grid samples (checked exactly above); at 250 Hz it holds over 83-97 % of
    # the stride in the optima seen, as the sign changes between samples are not simultaneous.
    assert m.coupling_satisfied_fraction > 0.8, m
    assert m.shoulder_flexion_range_deg > 10.0, m
    # Arms frozen, the thorax follows ≈ half the pelvis's yaw (gain 0.43-0.47); with the formulation
    # on this path it turns slightly against it (gain −0.05; other optima: −0.07 cold, 0.08, and
    # 0.23-0.36 for SNOPT's, docs/results_upper_body.md).
    assert ref.pelvis_thorax_yaw_correlation > 0.5 and ref.pelvis_thorax_yaw_gain > 0.3
    assert m.pelvis_thorax_yaw_gain < 0.5 * ref.pelvis_thorax_yaw_gain, (m, ref.pelvis_thorax_yaw_gain)
    assert m.yaw_moment_rms_Nm < 0.4 * ref.yaw_moment_rms_Nm, (m.yaw_moment_rms_Nm, ref.yaw_moment_rms_Nm)
