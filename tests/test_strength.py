"""The strength study: every joint-torque limit × a variable scale s, minimised (``drake-runner
strength``). The program's rows and start, the scale a motion needs against the model's own limits,
and a real study from the suite's 3.0 m/s optimum: a feasible case needs at most its own limits, and
the motion found needs exactly the scale reported."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from drake_runner.case import load_case
from drake_runner.errors import InputError
from drake_runner.cli import main
from drake_runner.model.human import build_human
from drake_runner.results.physics_checks import impulse_balance
from drake_runner.problem import MAX_TORQUE_SCALE
from drake_runner.gaits import gait
from drake_runner.gaits.running import RunningSettings
from drake_runner.solve import SolveOptions
from drake_runner.strength import STRENGTH_WEIGHTS
from drake_runner.transcription import transcribe
from drake_runner.results.solution import GaitSolution
from drake_runner.study import GaitStudy
from conftest import RUNNING_3_0

WEIGHT = STRENGTH_WEIGHTS[-1]


@pytest.fixture(scope="module")
def small():
    """A coarse running step and a point near its template (not a solution)."""
    model = build_human()
    step = gait("running").build(model, RunningSettings(speed_mps=3.0, num_control_points=7, points_per_interval=0))
    ev = step.problem.evaluator
    x = ev.motion.fit(ev.grid.times_s, step.template(ev.grid.times_s)[:, ev.active]).ravel()
    return model, step, x + 0.01 * np.random.default_rng(0).standard_normal(x.shape)


def test_required_scale_is_the_largest_torque_to_limit_ratio(small):
    """Against the model's limits directly: max over samples and joints of τ/τ_upper (τ > 0) or
    τ/τ_lower (τ < 0), for every joint with a finite non-zero range."""
    model, step, x = small
    problem = step.problem
    ev = problem.evaluator
    tau = ev.dynamics.layout.slices["tau"]
    limited = np.isfinite(model.tau_upper) & (model.tau_upper > model.tau_lower)
    ratios = []
    for k in problem.torque_limits().samples:
        t = ev.sample(int(k), x[ev.sample_variables(int(k))], False)[0][tau]
        ratios.append(np.where(t > 0, t / np.where(limited, model.tau_upper, 1.0),
                               t / np.where(limited, model.tau_lower, -1.0))[limited])
    factor, label, time_s = problem.torque_limits().required_scale(ev, x)
    assert factor == pytest.approx(np.max(ratios), rel=1e-12)
    k, j = np.unravel_index(np.argmax(ratios), np.shape(ratios))
    assert label == f"{np.array(model.joint_names)[limited][j]} torque"
    assert time_s == pytest.approx(ev.grid.times_s[int(problem.torque_limits().samples[k])])


def test_strength_program(small):
    """One scale variable s ∈ [0, MAX], started at the scale x0 needs (clipped to MAX: this
    template needs ≈ ×100), cost W·s; the torque
    variables lose their bounds and gain rows s·τ_lower ≤ u ≤ s·τ_upper, which hold at the start and
    fail for the binding joint when s is lowered by 0.1 %."""
    _, step, x = small
    problem = step.problem
    limits = problem.torque_limits()
    prog, _ = transcribe(problem.with_limit_scale(WEIGHT), "ipopt", x0=x)
    (s,) = [v for v in prog.decision_variables() if v.get_name().startswith("torque_scale")]
    needed = limits.required_scale(problem.evaluator, x)[0]
    assert prog.GetInitialGuess(s) == pytest.approx(min(needed, MAX_TORQUE_SCALE), rel=1e-12)
    (box,) = [b for b in prog.bounding_box_constraints() if s.get_id() in {v.get_id() for v in b.variables()}]
    assert box.evaluator().lower_bound()[0] == 0.0 and box.evaluator().upper_bound()[0] == MAX_TORQUE_SCALE
    (cost,) = prog.linear_costs()
    assert cost.evaluator().a()[0] == WEIGHT and cost.variables()[0].get_id() == s.get_id()
    rows = [b for b in prog.linear_constraints() if b.evaluator().get_description() == "scaled joint torque limits"]
    assert len(rows) == len(limits.samples)
    torque_vars = {v.get_id() for b in rows for v in b.variables()[:-1]}
    assert not any(v.get_id() in torque_vars for b in prog.bounding_box_constraints() for v in b.variables())

    def worst_excess(scale):
        worst = -np.inf
        for b in rows:
            e = b.evaluator()
            z = prog.GetInitialGuess(b.variables())
            z[-1] = scale
            value = e.GetDenseA() @ z
            worst = max(worst, np.max(np.maximum(e.lower_bound() - value, value - e.upper_bound())))
        return worst

    assert worst_excess(needed) <= 1e-12
    assert worst_excess(needed * 0.999) > 0.0


def test_strength_needs_the_transcription_ipopt_gets(small):
    """The limit-scaled problem needs the torque variables of IPOPT's transcription: asking SNOPT's
    is an input error, and so is a problem without torque limits to scale."""
    _, step, x = small
    with pytest.raises(InputError, match="strength"):
        transcribe(step.problem.with_limit_scale(WEIGHT), "snopt", x0=x)
    unlimited = dataclasses.replace(step.problem, path_constraints=[
        c for c in step.problem.path_constraints if c.group != "joint torque limits"])
    with pytest.raises(ValueError, match="no joint torque limits"):
        unlimited.with_limit_scale(WEIGHT)


def test_strength_stage_is_named_and_the_solve_options_have_no_strength():
    """solve knows nothing of the study: its stages are 'feasible', 'relaxed' and 'optimal' only."""
    with pytest.raises(InputError, match="allowed stages are 'feasible', 'relaxed', 'optimal'"):
        SolveOptions(solver="ipopt", stages=("strength",))


@pytest.fixture(scope="module")
def strength_dir(running_3_0_dir, tmp_path_factory):
    """``drake-runner strength`` of running_3.0, warm from the suite's cold-start optimum (at ×1)."""
    out = tmp_path_factory.mktemp("strength") / "running_3.0_strength"
    status = main(["strength", str(RUNNING_3_0), "--warm-from", str(running_3_0_dir), "--out", str(out),
                   "--quiet", "--no-plots"])
    return status, out


@pytest.mark.slow
def test_a_feasible_case_needs_at_most_its_own_limits(running_3_0, strength_dir):
    """The optimum at ×1 has torques on their limits (it needs ≈ ×1); the study finds a motion of
    the same case needing less, recorded as a converged solution at the rounded-up scale."""
    study, optimum = running_3_0
    status, out = strength_dir
    solution = GaitSolution.load(out)
    need = solution.summary["required_torque_scale"]
    at_optimum = study.problem.torque_limits().required_scale(study.problem.evaluator, optimum.x)[0]
    assert status == 0 and solution.converged, solution.summary.get("violation_report")
    assert 0.99 < at_optimum <= 1.0 + 1e-4          # the limits hold to the feasibility tolerance
    assert need["factor"] < at_optimum - 0.02
    assert need["torque_scale"] == pytest.approx(np.ceil(need["factor"] * 1e4) / 1e4, abs=1e-9)
    assert solution.summary["case"]["model"]["torque_scale"] == need["torque_scale"]


@pytest.mark.slow
def test_the_motion_needs_exactly_the_reported_scale(running_3_0, strength_dir):
    """Against the original limits the motion's torque/limit ratio peaks at the factor, at the joint
    and time reported; with the limits scaled by it no constraint is violated; and it is a running
    motion: ∫F dt = (m g T, 0, 0) within 1 %."""
    study, _ = running_3_0
    solution = GaitSolution.load(strength_dir[1])
    need = solution.summary["required_torque_scale"]
    factor, label, time_s = study.problem.torque_limits().required_scale(study.problem.evaluator, solution.x)
    assert (factor, label, time_s) == (pytest.approx(need["factor"], rel=1e-12), need["binding_torque"],
                                       pytest.approx(need["time_s"]))
    scaled = GaitStudy(load_case(RUNNING_3_0).with_field("model.torque_scale", need["torque_scale"]))
    assert not scaled.problem.violations(solution.x, tol=1e-4)
    assert not study.problem.violations(solution.x, tol=1e-4)          # factor < 1: the case's own limits hold too
    tighter = GaitStudy(load_case(RUNNING_3_0).with_field("model.torque_scale", need["factor"] * 0.99))
    assert [v.group for v in tighter.problem.violations(solution.x, tol=1e-4)] == ["joint torque limits"]
    weight_N = solution.summary["body_weight_N"] - sum(l["force_N"][2] for l in solution.summary["external_loads"])
    ib = impulse_balance(solution.t_s, solution.grf_N, weight_N)
    assert abs(ib.vertical - 1.0) < 0.01 and abs(ib.forward) < 0.01 and abs(ib.lateral) < 0.01, ib


def test_strength_refuses_to_overwrite(tmp_path, capsys):
    """An existing results directory is refused before any solving (exit 2), and left as it was."""
    out = tmp_path / "taken"
    out.mkdir()
    (out / "mine.txt").write_text("keep")
    assert main(["strength", str(RUNNING_3_0), "--out", str(out), "--quiet"]) == 2
    assert "already exists" in capsys.readouterr().err
    assert (out / "mine.txt").read_text() == "keep"
