"""Muscle-tendon torque generators: the capacity and its partials, the torque-rate stencils, the
activation rows and costs of the IPOPT transcription (values, Jacobians and declared sparsity
against finite differences), the strength limits' reports, and the rules that tie a measured
strength set to its solver and effort. No solving."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.autodiffutils import ExtractGradient, InitializeAutoDiff

from drake_runner.case import case_from_dict
from drake_runner.constraints.actuation import rate_stencils
from drake_runner.errors import FieldError, InputError
from drake_runner.gaits import gait
from drake_runner.gaits.running import RunningSettings
from drake_runner.model.actuators import MIN_VELOCITY_FRACTION, tendon_stiffness
from drake_runner.model.human import build_human
from drake_runner.transcription import STRENGTH_BACK_OFF, transcribe

H = 1e-6


@pytest.fixture(scope="module")
def measured():
    return build_human(strength="measured")


@pytest.fixture(scope="module")
def built(measured):
    settings = RunningSettings(speed_mps=3.0, num_control_points=7, points_per_interval=0, effort="activation",
                               stance="heel_toe", foot_flat_fraction=0.15, heel_off_fraction=0.5)
    return gait("running").build(measured, settings)


def test_capacity_partials_match_finite_differences(measured):
    act, n = measured.actuators, measured.actuators.num_dofs
    rng = np.random.default_rng(3)
    state = [rng.uniform(-0.6, 1.2, n), rng.uniform(-25.0, 25.0, n), rng.uniform(-300.0, 300.0, n),
             rng.uniform(-8e3, 8e3, n)]
    cap = act.capacity(*state)
    for i in range(4):
        plus, minus = [s.copy() for s in state], [s.copy() for s in state]
        plus[i] += H
        minus[i] -= H
        hi, lo = act.capacity(*plus), act.capacity(*minus)
        for field in ("upper", "lower", "blended"):
            fd = (getattr(hi, field) - getattr(lo, field)) / (2 * H)
            exact = getattr(cap, f"{field}_partials")[i]
            assert np.allclose(exact, fd, rtol=1e-5, atol=1e-5 * (1 + np.abs(fd).max())), (field, i)
    assert np.all(cap.upper > 0) and np.all(cap.lower < 0)


def test_tendon_stretch_moves_the_fibre_not_the_joint(measured):
    """With a plantar-flexor torque rising as fast as the joint dorsiflexes would stretch the tendon
    (τ̇/k = −θ̇), the fibres are isometric: the capacity equals the isometric one at the joint angle
    (the surface's, measured with the tendon stretched by the maximal torque)."""
    act, n = measured.actuators, measured.actuators.num_dofs
    j = act.dof_names.index("r_ankle_flexion")
    k = 1.0 / act.inv_k_pos[j]
    assert np.isfinite(k)
    q, tau = np.zeros(n), np.zeros(n)
    q[j], tau[j] = -0.3, 150.0
    qd, taud = np.zeros(n), np.zeros(n)
    qd[j], taud[j] = -4.0, 4.0 * k
    iso = act.strength.evaluate(q, np.zeros(n)).positive_Nm[j]
    assert act.capacity(q, qd, tau, taud).upper[j] == pytest.approx(iso, rel=1e-4)   # the floor's smoothing
    assert act.capacity(q, np.zeros(n), tau, taud).upper[j] < iso   # a still joint, a rising torque: fibres shorten
    assert act.capacity(q, qd, tau, np.zeros(n)).upper[j] > iso     # dorsiflexing at a steady torque: they lengthen
    assert act.capacity(q, qd, 0.5 * tau, taud).upper[j] == pytest.approx(iso, rel=1e-4)  # the torque: no shift


def test_capacity_never_falls_below_its_floor(measured):
    act, n = measured.actuators, measured.actuators.num_dofs
    q = np.full(n, 0.3)
    cap = act.capacity(q, np.full(n, 60.0), np.zeros(n), np.zeros(n))   # far beyond any measured speed
    iso = act.capacity(q, np.zeros(n), np.zeros(n), np.zeros(n))
    assert np.all(cap.upper >= MIN_VELOCITY_FRACTION * iso.upper * (1 - 1e-9))


def test_rate_stencils_are_exact_for_linear_torques_and_stop_at_strikes():
    t = np.array([0.0, 0.01, 0.03, 0.04, 0.07])
    stencils = rate_stencils(t, breaks={3})
    tau = 5.0 + 200.0 * t
    for k, (samples, weights) in enumerate(stencils):
        assert weights @ tau[samples] == pytest.approx(200.0)
        assert not (k < 3 <= samples.max() and samples.min() < 3) or k >= 3      # no difference across 3
    assert list(stencils[2][0]) == [1, 2] and list(stencils[3][0]) == [3, 4]


def _check_binding(prog, binding, z0, rng):
    idx = [prog.FindDecisionVariableIndex(v) for v in binding.variables()]
    z = z0[idx] + 0.01 * rng.standard_normal(len(idx))
    f = binding.evaluator()
    J = np.atleast_2d(ExtractGradient(f.Eval(InitializeAutoDiff(z))))
    fd = np.column_stack([(np.atleast_1d(f.Eval(z + H * e)) - np.atleast_1d(f.Eval(z - H * e))) / (2 * H)
                          for e in np.eye(len(z))])
    assert np.allclose(J, fd, rtol=1e-5, atol=1e-6 * (1 + np.abs(fd).max()))
    return J


def test_activation_rows_have_exact_jacobians_inside_their_pattern_and_bounded_variables(built):
    x0 = built.problem.evaluator.motion.fit(built.problem.evaluator.grid.times_s,
                                            built.template(built.problem.evaluator.grid.times_s)
                                            [:, built.problem.evaluator.active]).ravel()
    prog, _ = transcribe(built.problem, "ipopt", x0=x0)
    z0 = prog.initial_guess()
    rng = np.random.default_rng(0)
    rows = [b for b in prog.generic_constraints() if b.evaluator().get_description().endswith("activation variables")]
    costs = [b for b in prog.quadratic_costs() if b.evaluator().get_description() == "activation_squared"]
    assert len(rows) == built.problem.evaluator.grid.num_samples and costs
    nb = built.problem.strength.actuation.actuators.num_dofs
    bound = 1.0 - STRENGTH_BACK_OFF
    for binding in rows:     # a_k(x_k, u) − α_k = 0 at the start, and α_k within the strength limits ±1 (backed off)
        alpha = binding.variables()[-nb:]
        assert np.allclose(binding.evaluator().Eval(z0[[prog.FindDecisionVariableIndex(v) for v in
                                                        binding.variables()]]), 0.0, atol=1e-12)
        boxes = [b for b in prog.bounding_box_constraints() if b.variables()[0].get_id() == alpha[0].get_id()]
        assert len(boxes) == 1 and np.all(boxes[0].evaluator().lower_bound() == -bound) \
            and np.all(boxes[0].evaluator().upper_bound() == bound)
    for binding in rows[::5]:
        J = _check_binding(prog, binding, z0, rng)
        declared = np.zeros_like(J, dtype=bool)
        for r, c in binding.evaluator().gradient_sparsity_pattern():
            declared[r, c] = True
        assert not np.any((J != 0) & ~declared)


@pytest.fixture(scope="module")
def built_cubed(measured):
    settings = RunningSettings(speed_mps=3.0, num_control_points=7, points_per_interval=0, effort="activation",
                               activation_exponent=3.0, stance="heel_toe", foot_flat_fraction=0.15,
                               heel_off_fraction=0.5)
    return gait("running").build(measured, settings)


@pytest.mark.parametrize("which, name", [("built", "activation_squared"), ("built_cubed", "activation_power_3")])
def test_the_plain_effort_equals_the_lifted_one(which, name, request):
    """ActivationEffort at x (torques from the dynamics) = the transcription's activation costs at
    x and u = τ(x)/100 (Σ a² a quadratic cost, Σ |a|³ a cost with its gradient), and its gradient
    matches finite differences."""
    built = request.getfixturevalue(which)
    ev = built.problem.evaluator
    x = ev.motion.fit(ev.grid.times_s, built.template(ev.grid.times_s)[:, ev.active]).ravel()
    effort = next(g for g in built.problem.goals if g.name.startswith("activation"))
    assert effort.name == name
    f, g = effort.value_and_gradient(ev, x, True)
    prog, _ = transcribe(built.problem, "ipopt", x0=x)
    z0 = prog.initial_guess()
    lifted = sum(float(b.evaluator().Eval(z0[[prog.FindDecisionVariableIndex(v) for v in b.variables()]])[0])
                 for b in prog.GetAllCosts() if b.evaluator().get_description() == name)
    assert lifted == pytest.approx(built.problem.objective_scale * f, rel=1e-9)
    rng = np.random.default_rng(1)
    for i in rng.choice(len(x), 6, replace=False):
        e = np.zeros(len(x))
        e[i] = 1e-5
        fd = (effort.value_and_gradient(ev, x + e, False)[0] - effort.value_and_gradient(ev, x - e, False)[0]) / 2e-5
        assert g[i] == pytest.approx(fd, rel=1e-4, abs=1e-6 * abs(f))


def test_the_peak_normalised_effort_prices_torque_by_the_joints_peak_strength(measured):
    """effort = "peak_normalized": Σ_k w_k Σ_j (τ_j/T_peak,j)² over the body DOFs, T_peak the DOF's
    largest isometric capacity over its angle range (the stronger sign), recomputed here from the
    capacity surface on a fine angle grid; the strength limits stay the full surfaces."""
    settings = RunningSettings(speed_mps=3.0, num_control_points=7, points_per_interval=0, effort="peak_normalized",
                               stance="heel_toe", foot_flat_fraction=0.15, heel_off_fraction=0.5)
    built = gait("running").build(measured, settings)
    act = built.problem.strength.actuation
    lo, hi = measured.q_lower[6:], measured.q_upper[6:]
    angles = np.linspace(lo, hi, 400)
    zero = np.zeros_like(angles)
    cap = measured.actuators.capacity(angles, zero, zero, zero)
    peak = np.maximum(cap.upper, -cap.lower).max(axis=0)
    assert act.peak_capacity_Nm == pytest.approx(peak, rel=0.02)      # 41 angles against 400
    j = measured.actuators.dof_names.index("r_knee_flexion")
    standing = measured.actuators.capacity(*(np.zeros(measured.actuators.num_dofs),) * 4)
    assert act.peak_capacity_Nm[j] > 2.0 * -standing.lower[j]          # the knee extensors: 248 against 36 N·m
    ev = built.problem.evaluator
    x = ev.motion.fit(ev.grid.times_s, built.template(ev.grid.times_s)[:, ev.active]).ravel()
    effort = next(g for g in built.problem.goals if g.name == "torque_squared")
    tau = act.torques(x)
    expected = sum(w * float(np.sum((tau[k] / act.peak_capacity_Nm) ** 2))
                   for k, w in enumerate(ev.grid.weights_s) if w > 0.0)
    assert effort.value_and_gradient(ev, x, False)[0] == pytest.approx(expected, rel=1e-9)
    assert not any(g.name.startswith("activation") for g in built.problem.goals)
    assert built.problem.strength is not None                            # the surfaces still bound τ
    with pytest.raises(FieldError, match="effort = 'peak_normalized': needs measured joint strength"):
        gait("running").build(build_human(), RunningSettings(speed_mps=3.0, effort="peak_normalized"))


def test_strength_limits_report_the_needed_scale(built):
    ev = built.problem.evaluator
    x = ev.motion.fit(ev.grid.times_s, built.template(ev.grid.times_s)[:, ev.active]).ravel()
    limits = built.problem.strength
    a = limits.actuation.activations(x)
    factor, label, time_s = limits.required_scale(ev, x)
    assert factor == pytest.approx(np.abs(a).max())
    worst = limits.worst_violation(ev, x)
    assert worst.amount == pytest.approx(max(factor - 1.0, 0.0)) and worst.label == label and worst.time_s == time_s
    assert built.problem.torque_limits() is None       # the table's constant limits are not added


def test_measured_strength_needs_ipopt_and_activation_needs_measured_strength():
    base = {"motion": "running", "settings": {"speed_mps": 3.0}}
    assert case_from_dict(base, "c").solver.solver == "ipopt"          # the default with measured strength
    with pytest.raises(InputError, match=r"^c: solver.name = 'snopt': model.strength = 'measured'"):
        case_from_dict({**base, "solver": {"name": "snopt"}}, "c")
    thesis = case_from_dict({**base, "model": {"strength": "thesis"}}, "c")
    assert thesis.solver.solver == "snopt" and thesis.build_model().actuators is None
    with pytest.raises(FieldError, match="effort"):
        gait("running").build(build_human(), RunningSettings(speed_mps=3.0, effort="activation"))
    with pytest.raises(FieldError, match=r"activation_exponent = 3.0: is a power of the activation effort"):
        gait("running").build(build_human(), RunningSettings(speed_mps=3.0, activation_exponent=3.0))


def test_tendons_serve_their_exertions_sign(measured):
    """The cited tendons (models/tendons.toml) land on their DOFs and torque sign: the Achilles on
    plantar flexion (+), the patellar tendon on knee extension (−), all else rigid."""
    names = measured.actuators.dof_names
    k_plus, k_minus = tendon_stiffness(names)
    ankle, knee = names.index("r_ankle_flexion"), names.index("r_knee_flexion")
    assert k_plus[ankle] == pytest.approx(532.33) and k_minus[ankle] == pytest.approx(220.41)
    assert k_minus[knee] == pytest.approx(1941.73) and np.isinf(k_plus[knee])
    assert np.isinf(k_plus[names.index("r_hip_flexion")])


@pytest.mark.parametrize("free_timing", [False, True])
def test_the_activation_rate_is_the_lifted_one_and_its_gradient_exact(measured, free_timing):
    """The activation-rate goal at x (activations from the dynamics) = the transcription's costs over
    the activation variables at x (a quadratic with prescribed timing, a cost in (α, λ) with free
    timing), and its gradient matches central differences."""
    extra = {"free_timing": True, "rear_heel_limit": False, "min_step_length_m": 0.8,
             "max_step_length_m": 1.5} if free_timing else {}
    settings = RunningSettings(speed_mps=3.0, step_length_m=1.08, flight_time_s=0.1, num_control_points=7,
                               points_per_interval=0, effort="activation", stance="heel_toe",
                               foot_flat_fraction=0.15, heel_off_fraction=0.5, activation_rate_weight_s2=1e-3,
                               **extra)
    built = gait("running").build(measured, settings)
    ev = built.problem.evaluator
    x = ev.motion.fit(ev.grid.times_s, built.template(ev.grid.times_s)[:, ev.active]).ravel()
    if free_timing:
        x = np.r_[x, 1.1]
    goal = next(g for g in built.problem.goals if g.name == "activation_rate_squared")
    f, g = goal.value_and_gradient(ev, x, True)
    assert f > 0 and f == pytest.approx(goal.value_and_gradient(ev, x, False)[0], rel=1e-14)
    prog, _ = transcribe(built.problem, "ipopt", x0=x)
    z0 = prog.initial_guess()
    lifted = sum(float(b.evaluator().Eval(z0[[prog.FindDecisionVariableIndex(v) for v in b.variables()]])[0])
                 for b in prog.GetAllCosts() if b.evaluator().get_description() == goal.name)
    assert lifted == pytest.approx(built.problem.objective_scale * f, rel=1e-9)
    rng = np.random.default_rng(2)
    for i in [len(x) - 1, *rng.choice(len(x) - 1, 6, replace=False)]:
        e = np.zeros(len(x))
        e[i] = 1e-6
        fd = (goal.value_and_gradient(ev, x + e, False)[0] - goal.value_and_gradient(ev, x - e, False)[0]) / 2e-6
        assert g[i] == pytest.approx(fd, rel=1e-4, abs=1e-6 * abs(f)), i
