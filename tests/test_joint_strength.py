"""The per-joint strength study (``drake-runner strength --per-joint``): the joint groups' data file
and its errors, the program's group scales and rows (constant limits and measured strength, values
and Jacobians against finite differences), the summary's table through summary.json, and a real
study of walking_1.2 checked against the model's limits directly and against the single-scale study."""

from __future__ import annotations

import csv
import dataclasses
import json

import numpy as np
import pytest
from pydrake.autodiffutils import ExtractGradient, InitializeAutoDiff

from drake_runner.case import load_case
from drake_runner.cli import main
from drake_runner.errors import InputError
from drake_runner.gaits import gait
from drake_runner.gaits.running import RunningSettings
from drake_runner.model.anthropometry import MODELS_DIR
from drake_runner.model.human import build_human
from drake_runner.model.joint_groups import GROUP_FILE, JointGroups, load_joint_groups
from drake_runner.model.strength import body_dof_names
from drake_runner.problem import MAX_TORQUE_SCALE
from drake_runner.results.solution import GaitSolution
from drake_runner.results.summary import JointScale, SolutionSummary
from drake_runner.strength import JOINT_TABLE, STRENGTH_WEIGHTS, solve_joint_strength, solve_strength, write_joint_table
from drake_runner.study import GaitStudy
from drake_runner.transcription import transcribe
from conftest import WALKING_1_2

WEIGHT = STRENGTH_WEIGHTS[-1]
H = 1e-6
# A scale the motion needs may exceed its variable by the rows' feasibility tolerance (1e-5 of
# 100 N·m over a limit ≥ 6 N·m, or of an activation): 2-3e-6 measured.
FEASIBILITY = 2e-4


def _cap(s_star: float) -> float:
    """The per-joint study's cap: the single-scale factor rounded up to 1e-4."""
    return float(np.ceil(s_star * (1 + 1e-9) * 1e4) / 1e4)


# -- the groups' data file ---------------------------------------------------------------------------

def test_every_body_dof_is_in_exactly_one_group():
    groups = load_joint_groups()
    members = [d for dofs in groups.dofs for d in dofs]
    assert sorted(members) == sorted(body_dof_names()) and len(members) == len(set(members)) == 49
    assert {"hip", "knee", "ankle", "trunk", "shoulder", "elbow", "wrist"} <= set(groups.names)
    for name in ("hip", "knee", "ankle", "elbow"):        # both sides in one group
        dofs = groups.dofs[groups.names.index(name)]
        assert {d[2:] for d in dofs if d.startswith("r_")} == {d[2:] for d in dofs if d.startswith("l_")} != set()


def _corrupt(tmp_path, old, new):
    path = tmp_path / GROUP_FILE
    text = (MODELS_DIR / GROUP_FILE).read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))
    return path


@pytest.mark.parametrize("old, new, message", [
    ('"r_knee_flexion", "l_knee_flexion"', '"r_knee_flex", "l_knee_flexion"',
     r"joint_groups\.toml: group\[knee\]\.dofs = 'r_knee_flex': a body DOF name of models/joints\.toml"),
    ('"r_knee_flexion", "l_knee_flexion"', '"r_knee_flexion", "l_knee_flexion", "r_hip_flexion"',
     r"group\[knee\]\.dofs = 'r_hip_flexion': a DOF of no other group \(it is in 'hip'\)"),
    ('"r_knee_flexion", "l_knee_flexion"', '"r_knee_flexion"',
     r"group = \['l_knee_flexion'\]: every body DOF of models/joints\.toml in one group"),
    ('name = "knee"', 'name = "hip"', r"group\[1\]\.name = 'hip': a name no other group has"),
    ('name = "knee"', 'name = ""', r"group\[1\]\.name = '': a non-empty string"),
    ('dofs = ["r_knee_flexion", "l_knee_flexion"]', 'dofs = "r_knee_flexion"',
     r"group\[knee\]\.dofs = 'r_knee_flexion': a non-empty list of body DOF names"),
])
def test_a_bad_group_file_is_a_one_line_error_naming_the_field(tmp_path, old, new, message):
    with pytest.raises(InputError, match=message) as error:
        load_joint_groups(_corrupt(tmp_path, old, new))
    assert "\n" not in str(error.value) and str(tmp_path / GROUP_FILE) in str(error.value)


def test_an_unreadable_group_file_is_an_input_error(tmp_path):
    path = tmp_path / GROUP_FILE
    path.write_text("[[group]\n")
    with pytest.raises(InputError, match="cannot read joint groups"):
        load_joint_groups(path)


def test_coordinates_map_to_their_groups():
    groups = load_joint_groups()
    names = ["base_x", "r_knee_flexion", "spine1_bend", "l_wrist_flexion"]
    assert groups.of_coordinates(names) == (-1, groups.names.index("knee"), groups.names.index("trunk"),
                                            groups.names.index("wrist"))
    assert set(JointGroups.single().of_coordinates(list(body_dof_names()))) == {0}


# -- the program: constant limits (thesis) ------------------------------------------------------------

@pytest.fixture(scope="module")
def thesis():
    """A coarse running step (Table 7.5 limits), a point near its template, and the per-joint transform."""
    model = build_human()
    step = gait("running").build(model, RunningSettings(speed_mps=3.0, num_control_points=7, points_per_interval=0))
    ev = step.problem.evaluator
    x = ev.motion.fit(ev.grid.times_s, step.template(ev.grid.times_s)[:, ev.active]).ravel()
    x = x + 0.01 * np.random.default_rng(0).standard_normal(x.shape)
    groups = load_joint_groups()
    problem = step.problem.with_limit_scale(WEIGHT, MAX_TORQUE_SCALE, groups.names,
                                            groups.of_coordinates(model.position_names))
    return model, step, x, groups, problem


def _needs_from_the_model(model, evaluator, x, groups, samples):
    """Per group: max over samples and its DOFs of τ/τ_upper (τ > 0) or τ/τ_lower (τ < 0), straight
    from the model's limits and the dynamics at x."""
    tau = evaluator.dynamics.layout.slices["tau"]
    index = {n: i for i, n in enumerate(model.position_names)}
    needs = []
    for dofs in groups.dofs:
        cols = [index[d] for d in dofs if model.tau_upper[index[d]] > model.tau_lower[index[d]]]
        worst = 0.0
        for k in samples:
            t = evaluator.sample(int(k), x[evaluator.sample_variables(int(k))], False)[0][tau][cols]
            worst = max(worst, float(np.max(np.where(t > 0, t / model.tau_upper[cols], t / model.tau_lower[cols]))))
        needs.append(worst)
    return np.array(needs)


def test_group_needs_are_the_torque_to_limit_ratios_of_their_dofs(thesis):
    model, step, x, groups, problem = thesis
    ev = problem.evaluator
    needs = problem.required_scales(x)
    expected = _needs_from_the_model(model, ev, x, groups, problem.torque_limits().samples)
    assert [n[0] for n in needs] == pytest.approx(expected, rel=1e-12)
    for g, (_, label, _) in enumerate(needs):
        assert label.removesuffix(" torque") in groups.dofs[g]
    single = step.problem.torque_limits().required_scale(ev, x)       # the one-group case: their max
    assert single[0] == pytest.approx(max(expected), rel=1e-12)
    assert single[1] == needs[int(np.argmax(expected))][1]


def test_per_joint_program_has_one_scale_per_group_within_its_rows(thesis):
    """One variable per group in [0, MAX], started at the group's need (clipped), cost W·Σ s_g; the
    rows s_g(j)·τ_lower ≤ u_j ≤ s_g(j)·τ_upper hold at the start's torques with s = the groups'
    needs and fail when any one s_g is lowered by 0.1 %."""
    model, step, x, groups, problem = thesis
    prog, _ = transcribe(problem, "ipopt", x0=x)
    scales = [v for v in prog.decision_variables() if v.get_name().startswith("torque_scale")]
    assert [v.get_name() for v in scales] == [f"torque_scale[{n}](0)" for n in groups.names]
    needs = np.array([n[0] for n in problem.required_scales(x)])
    assert prog.GetInitialGuess(scales) == pytest.approx(np.minimum(needs, MAX_TORQUE_SCALE), rel=1e-12)
    (cost,) = prog.linear_costs()
    assert list(cost.evaluator().a()) == [WEIGHT] * len(groups.names)
    rows = [b for b in prog.linear_constraints() if b.evaluator().get_description() == "scaled joint torque limits"]
    assert len(rows) == len(problem.torque_limits().samples)
    ids = [v.get_id() for v in scales]

    def worst_excess(s):
        worst = -np.inf
        for b in rows:
            z = prog.GetInitialGuess(b.variables())
            position = {v.get_id(): i for i, v in enumerate(b.variables())}
            for g, i in enumerate(ids):
                z[position[i]] = s[g]
            e = b.evaluator()
            value = e.GetDenseA() @ z
            worst = max(worst, np.max(np.maximum(e.lower_bound() - value, value - e.upper_bound())))
        return worst

    assert worst_excess(needs) <= 1e-12          # (the template needs more than MAX of some groups)
    for g in range(len(needs)):
        lowered = needs.copy()
        lowered[g] *= 0.999
        assert worst_excess(lowered) > 0.0, groups.names[g]
    (box,) = [b for b in prog.bounding_box_constraints() if ids[0] in {v.get_id() for v in b.variables()}]
    assert list(box.evaluator().lower_bound()) == [0.0] * len(ids)
    assert list(box.evaluator().upper_bound()) == [MAX_TORQUE_SCALE] * len(ids)


def test_the_single_scale_is_the_one_group_case(thesis):
    """``with_limit_scale(W)`` is one variable named torque_scale with the rows of every limit."""
    model, step, x, groups, _ = thesis
    one = JointGroups.single()
    prog, _ = transcribe(step.problem.with_limit_scale(WEIGHT, MAX_TORQUE_SCALE, one.names,
                                                       one.of_coordinates(model.position_names)), "ipopt", x0=x)
    plain, _ = transcribe(step.problem.with_limit_scale(WEIGHT), "ipopt", x0=x)
    for p in (prog, plain):
        assert [v.get_name() for v in p.decision_variables() if v.get_name().startswith("torque_scale")] == \
            ["torque_scale(0)"]
    a = [b.evaluator().GetDenseA() for b in prog.linear_constraints()
         if b.evaluator().get_description() == "scaled joint torque limits"]
    b = [b.evaluator().GetDenseA() for b in plain.linear_constraints()
         if b.evaluator().get_description() == "scaled joint torque limits"]
    assert len(a) == len(b) and all(np.array_equal(p, q) for p, q in zip(a, b))


# -- the program: measured strength ---------------------------------------------------------------------

@pytest.fixture(scope="module")
def measured():
    model = build_human(strength="measured")
    settings = RunningSettings(speed_mps=3.0, num_control_points=7, points_per_interval=0, effort="activation",
                               stance="heel_toe", foot_flat_fraction=0.15, heel_off_fraction=0.5)
    built = gait("running").build(model, settings)
    ev = built.problem.evaluator
    x = ev.motion.fit(ev.grid.times_s, built.template(ev.grid.times_s)[:, ev.active]).ravel()
    groups = load_joint_groups()
    problem = built.problem.with_limit_scale(WEIGHT, MAX_TORQUE_SCALE, groups.names,
                                             groups.of_coordinates(model.position_names))
    return model, built, x, groups, problem


def test_measured_group_needs_are_the_largest_activations_of_their_dofs(measured):
    model, built, x, groups, problem = measured
    a = np.abs(built.problem.strength.actuation.activations(x))
    names = list(model.actuators.dof_names)
    expected = [a[:, [names.index(d) for d in dofs]].max() for dofs in groups.dofs]
    assert [n[0] for n in problem.required_scales(x)] == pytest.approx(expected, rel=1e-12)
    assert built.problem.strength.required_scale(problem.evaluator, x)[0] == pytest.approx(max(expected), rel=1e-12)


def test_measured_scaled_rows_have_exact_jacobians_inside_their_pattern(measured):
    """The activation rows a_k(x_k, u_window) − α_k = 0 at every sample: their Jacobian matches
    finite differences and lies inside the declared pattern; the linear rows α − G s ≤ 0 ≤ α + G s
    hold at s = the groups' needs, and lowering one group's s by 0.1 % breaks a row of that group only."""
    model, built, x, groups, problem = measured
    prog, _ = transcribe(problem, "ipopt", x0=x)
    z0 = prog.initial_guess()
    activation_rows = [b for b in prog.generic_constraints()
                       if b.evaluator().get_description().endswith(": activation variables")]
    rows = [b for b in prog.linear_constraints() if b.evaluator().get_description().endswith("scaled joint strength")]
    assert len(rows) == len(activation_rows) == problem.evaluator.grid.num_samples
    assert not [b for b in prog.bounding_box_constraints() if b.evaluator().get_description().endswith(": joint strength")]
    rng = np.random.default_rng(2)
    for binding in activation_rows[::4]:
        idx = [prog.FindDecisionVariableIndex(v) for v in binding.variables()]
        assert np.allclose(binding.evaluator().Eval(z0[idx]), 0.0, atol=1e-12)
        z = z0[idx] + 0.01 * rng.standard_normal(len(idx))
        f = binding.evaluator()
        J = np.atleast_2d(ExtractGradient(f.Eval(InitializeAutoDiff(z))))
        fd = np.column_stack([(f.Eval(z + H * e) - f.Eval(z - H * e)) / (2 * H) for e in np.eye(len(z))])
        assert np.allclose(J, fd, rtol=1e-5, atol=1e-6 * (1 + np.abs(fd).max()))
        declared = np.zeros_like(J, dtype=bool)
        for r, c in f.gradient_sparsity_pattern():
            declared[r, c] = True
        assert not np.any((J != 0) & ~declared)
    needs = np.array([n[0] for n in problem.required_scales(x)])
    scale_index = [prog.FindDecisionVariableIndex(v) for v in prog.decision_variables()
                   if v.get_name().startswith("torque_scale")]

    def excess(s):
        z = z0.copy()
        z[scale_index] = s
        worst = -np.inf
        for b in rows:
            f = b.evaluator()
            value = f.Eval(z[[prog.FindDecisionVariableIndex(v) for v in b.variables()]])
            worst = max(worst, np.max(np.maximum(f.lower_bound() - value, value - f.upper_bound())))
        return worst

    assert excess(needs) <= 1e-9
    for g in (groups.names.index("knee"), groups.names.index("ankle")):
        lowered = needs.copy()
        lowered[g] *= 0.999
        assert excess(lowered) > 0.0


# -- the summary and the table -------------------------------------------------------------------------

def test_joint_scales_round_trip_through_summary_json_and_the_table_files(tmp_path, warm_up_dirs):
    summary = GaitSolution.load(warm_up_dirs["walking_1.2"]).summary
    scales = [JointScale("knee", 1.25, "r_knee_flexion torque", 0.12),
              JointScale("ankle", 0.5, "l_ankle_flexion torque", 0.3)]
    summary.required_joint_scales, summary.single_scale_factor = scales, 1.3
    again = SolutionSummary.from_dict(json.loads(json.dumps(summary.to_dict())))
    assert again.required_joint_scales == scales and again.single_scale_factor == 1.3
    assert again["required_joint_scales"][0] == {"group": "knee", "factor": 1.25,
                                                 "binding_torque": "r_knee_flexion torque", "time_s": 0.12}
    csv_path, md_path = write_joint_table(tmp_path, scales)
    with open(csv_path) as f:
        rows = list(csv.DictReader(f))
    assert [(r["group"], float(r["required_scale"]), r["binding_torque"], float(r["time_s"])) for r in rows] == \
        [("knee", 1.25, "r_knee_flexion torque", 0.12), ("ankle", 0.5, "l_ankle_flexion torque", 0.3)]
    assert "| knee | 1.2500 | r_knee_flexion torque | 0.1200 |" in md_path.read_text()
    assert csv_path.name == f"{JOINT_TABLE}.csv"


def test_per_joint_refuses_to_overwrite(tmp_path, capsys):
    out = tmp_path / "taken"
    out.mkdir()
    (out / "mine.txt").write_text("keep")
    assert main(["strength", str(WALKING_1_2), "--per-joint", "--out", str(out), "--quiet"]) == 2
    assert "already exists" in capsys.readouterr().err
    assert (out / "mine.txt").read_text() == "keep"


def test_uncapped_needs_per_joint(tmp_path, capsys):
    assert main(["strength", str(WALKING_1_2), "--uncapped", "--out", str(tmp_path / "o"), "--quiet"]) == 2
    assert "--uncapped: only with --per-joint" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


# -- a real study -------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def walking_studies(tmp_path_factory):
    """``drake-runner strength --per-joint`` of walking_1.2 from a cold start (≈ 2 min), and the
    single-scale study of the same case (≈ 1 min)."""
    out = tmp_path_factory.mktemp("joint_strength") / "walking_1.2_joint_strength"
    status = main(["strength", str(WALKING_1_2), "--per-joint", "--out", str(out), "--quiet", "--no-plots"])
    single = solve_strength(GaitStudy(load_case(WALKING_1_2)), progress=False)
    return status, out, single


@pytest.mark.slow
def test_each_group_scale_covers_what_the_motion_needs_of_it(walking_studies):
    """Recomputed from the saved motion and the model's own limits: each group's torque/limit ratio
    at the grid samples (where the transcription imposes the limits) is the reported scale (within
    1e-6), bound by one of the group's DOFs; the largest is the recorded single factor. (Between
    the samples, at the 250 Hz output, the ankle torque of this coarse walking grid exceeds its
    limit, as the single-scale study's motion does: a property of the grid, not of the scales.)"""
    status, out, _ = walking_studies
    solution = GaitSolution.load(out)
    assert status == 0 and solution.converged, solution.summary.get("violation_report")
    study = GaitStudy(load_case(WALKING_1_2))
    model, ev = study.model, study.problem.evaluator
    groups = load_joint_groups()
    reported = {s.group: s for s in solution.summary.required_joint_scales}
    assert list(reported) == list(groups.names)
    needs = _needs_from_the_model(model, ev, solution.x, groups, study.problem.torque_limits().samples)
    for g, name in enumerate(groups.names):
        assert reported[name].factor >= needs[g] - 1e-6 and reported[name].factor == pytest.approx(needs[g], abs=1e-6)
        assert reported[name].binding_torque.removesuffix(" torque") in groups.dofs[g]
    need = solution.summary.required_torque_scale
    assert need.factor == pytest.approx(max(needs), abs=1e-6)
    with open(out / f"{JOINT_TABLE}.csv") as f:
        assert [r["group"] for r in csv.DictReader(f)] == list(groups.names)


@pytest.mark.slow
def test_no_group_needs_more_than_the_single_scale_study(walking_studies):
    """The largest group scale is at most the single-scale study's factor s* (its cap, rounded up to
    1e-4, + the rows' feasibility tolerance) and within 3 % of an independent single-scale study's;
    some group needs clearly less (the table says something)."""
    _, out, single = walking_studies
    summary = GaitSolution.load(out).summary
    s_single = single.summary.required_torque_scale.factor
    largest = max(s.factor for s in summary.required_joint_scales)
    assert summary.single_scale_factor == pytest.approx(s_single, rel=1e-3)     # the same study, run again
    assert largest <= _cap(summary.single_scale_factor) + FEASIBILITY
    assert 0.97 * s_single <= largest <= 1.001 * s_single
    assert min(s.factor for s in summary.required_joint_scales) < 0.8 * s_single


@pytest.mark.slow
def test_the_motion_obeys_each_groups_scaled_limits_and_the_rest(walking_studies):
    """Per DOF j: s_g(j)·τ_lower,j − tol ≤ τ_j(t_k) ≤ s_g(j)·τ_upper,j + tol at every grid sample
    (tol: the feasibility tolerance, 1e-5 × 100 N·m); and with every limit × the recorded
    torque_scale no constraint of the case is violated."""
    _, out, _ = walking_studies
    solution = GaitSolution.load(out)
    study = GaitStudy(load_case(WALKING_1_2))
    model, ev = study.model, study.problem.evaluator
    groups = load_joint_groups()
    scale = {d: s.factor for s in solution.summary.required_joint_scales
             for d in groups.dofs[groups.names.index(s.group)]}
    index = {n: i for i, n in enumerate(model.position_names)}
    cols = [index[d] for d in scale]
    s = np.array(list(scale.values()))
    tau = ev.dynamics.layout.slices["tau"]
    tol = 1e-5 * 100.0
    for k in study.problem.torque_limits().samples:
        t = ev.sample(int(k), solution.x[ev.sample_variables(int(k))], False)[0][tau][cols]
        assert np.all(t <= s * model.tau_upper[cols] + tol) and np.all(t >= s * model.tau_lower[cols] - tol)
    scaled = GaitStudy(load_case(WALKING_1_2).with_field("model.torque_scale",
                                                          solution.summary.required_torque_scale.torque_scale))
    assert not scaled.problem.violations(solution.x, tol=1e-4)


@pytest.mark.slow
def test_uncapped_groups_need_less_in_total_and_cover_their_motion(walking_studies):
    """Without the single factor as a cap (W·Σ s_g with s_g ≤ MAX, from the single study's motion)
    the groups need at most the capped study's total (+1 %), each reported scale is its group's
    torque/limit ratio recomputed from the model's limits, and the motion is a converged solution."""
    _, out, single = walking_studies
    capped = GaitSolution.load(out).summary.required_joint_scales
    study = GaitStudy(load_case(WALKING_1_2))
    solution = solve_joint_strength(study, x0=single, progress=False, capped=False)
    assert solution.converged, solution.summary.violation_report
    groups = load_joint_groups()
    scales = solution.summary.required_joint_scales
    needs = _needs_from_the_model(study.model, study.problem.evaluator, solution.x, groups,
                                  study.problem.torque_limits().samples)
    assert [s.factor for s in scales] == pytest.approx(needs, abs=1e-6)
    assert sum(s.factor for s in scales) <= 1.01 * sum(s.factor for s in capped)


MEASURED_CASE = """motion = "running"
name = "run_measured_coarse"
description = "3.0 m/s, measured strength, coarse grid (the per-joint strength test)"

[settings]
speed_mps = 3.0
effort = "activation"
stance = "heel_toe"
foot_flat_fraction = 0.15
heel_off_fraction = 0.5
num_control_points = 7
points_per_interval = 0

[model]
strength = "measured"
"""


@pytest.fixture(scope="module")
def measured_study(tmp_path_factory):
    """``drake-runner strength --per-joint`` of a coarse measured-strength running step, cold."""
    root = tmp_path_factory.mktemp("measured_joint_strength")
    case_path = root / "run_measured_coarse.toml"
    case_path.write_text(MEASURED_CASE)
    out = root / "out"
    status = main(["strength", str(case_path), "--per-joint", "--out", str(out), "--quiet", "--no-plots"])
    return status, case_path, out


@pytest.mark.slow
def test_measured_groups_need_their_activations_and_the_motion_is_strong_enough(measured_study):
    """Measured strength: each group's scale is its DOFs' largest |a| recomputed from the motion;
    generators with each DOF's strength × its group's scale (``JointActuators.scaled``) hold every
    |a| ≤ 1 (+ the feasibility tolerance); the largest scale is the single-scale factor (its cap,
    within 3 %); at the recorded torque_scale no constraint is violated."""
    status, case_path, out = measured_study
    solution = GaitSolution.load(out)
    assert status == 0 and solution.converged, solution.summary.get("violation_report")
    study = GaitStudy(load_case(case_path))
    actuation, groups = study.problem.strength.actuation, load_joint_groups()
    names = list(actuation.actuators.dof_names)
    a = np.abs(actuation.activations(solution.x))
    scales = {s.group: s.factor for s in solution.summary.required_joint_scales}
    assert list(scales) == list(groups.names)
    for name, dofs in zip(groups.names, groups.dofs):
        assert scales[name] == pytest.approx(a[:, [names.index(d) for d in dofs]].max(), abs=1e-6)
    factors = np.array([scales[groups.names[g]] for d in names
                        for g in [next(i for i, dofs in enumerate(groups.dofs) if d in dofs)]])
    stronger = dataclasses.replace(actuation, actuators=actuation.actuators.scaled(factors))
    assert np.abs(stronger.activations(solution.x)).max() <= 1.0 + 1e-4
    s_star = solution.summary.single_scale_factor
    largest = max(scales.values())
    assert 0.97 * s_star <= largest <= _cap(s_star) + FEASIBILITY
    scaled = GaitStudy(load_case(case_path).with_field("model.torque_scale",
                                                        solution.summary.required_torque_scale.torque_scale))
    assert not scaled.problem.violations(solution.x, tol=1e-4)
