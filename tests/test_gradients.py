"""Exact derivatives of small running and walking problems, with the analytic (Pinocchio) and the
AutoDiff (Drake) backend: every path-constraint family's Jacobian and every goal's gradient against
central finite differences, and the Drake ``MathematicalProgram`` wrapper (float and AutoDiffXd
evaluation) against the value path.

Error measure: max|J − J_fd| / max(1, max|J_fd|), with a fourth-order (Richardson) central
difference so truncation stays far below the 1e-6 tolerance.
"""

import numpy as np
import pytest
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff

from drake_runner.dynamics.grid_evaluator import DERIVATIVES
from drake_runner.model.human import build_human
from drake_runner.transcription import transcribe
from drake_runner.gaits import gait
from drake_runner.gaits.running import RunningSettings
from drake_runner.gaits.walking import WalkingSettings

TOL = 1e-6
H = 1e-4  # control-point units (rad or m)
COMMON = {"foot contact (placement and no slip)", "ground penetration and clearance", "ZMP in support region",
          "unilateral contact and friction cone", "joint torque limits"}
EXPECTED_FAMILIES = {"running": COMMON | {"zero ground wrench in flight"},
                     "walking": COMMON | {"arm-leg coupling", "self avoidance", "ZMP where a support takes over (heel strike)"}}
EXPECTED_GOALS = {"running": {"torque_squared", "impulse_squared"}, "walking": {"torque_squared"}}


@pytest.fixture(scope="module", params=[(motion, derivatives) for motion in ("running", "walking")
                                        for derivatives in DERIVATIVES], ids=lambda p: "-".join(p))
def step(request):
    """The small problem of each motion, with each derivative backend (``GridEvaluator.derivatives``)."""
    motion, derivatives = request.param
    if motion == "running":
        built = gait("running").build(build_human(), RunningSettings(speed_mps=3.0, num_control_points=7,
                                                                    points_per_interval=0))
    else:
        built = gait("walking").build(build_human(limit_set="walking"), WalkingSettings(points_per_interval=1))
    built.problem.evaluator.derivatives = derivatives
    return built


@pytest.fixture(scope="module")
def x0(step):
    """The template's control points plus small random noise (no symmetric or degenerate point)."""
    ev = step.problem.evaluator
    q = step.template(ev.grid.times_s)
    x = ev.motion.fit(ev.grid.times_s, q[:, ev.active]).ravel()
    return x + 0.01 * np.random.default_rng(0).standard_normal(x.shape)


def _values(problem, x):
    """Every path constraint's stacked values and every goal's value at x (one shared evaluation)."""
    ev = problem.evaluator
    return ([c.stacked(ev, x, False)[0] for c in problem.path_constraints],
            [np.array([g.value_and_gradient(ev, x, False)[0]]) for g in problem.goals])


@pytest.fixture(scope="module")
def finite_differences(step, x0):
    """Fourth-order central differences of every path constraint and goal, column by column."""
    problem = step.problem
    n = len(x0)
    cons, goals = _values(problem, x0)
    J_c = [np.zeros((len(c), n)) for c in cons]
    J_g = [np.zeros((1, n)) for _ in goals]
    for i in range(n):
        e = np.zeros(n)
        e[i] = H
        f = {s: _values(problem, x0 + s * e) for s in (-2, -1, 1, 2)}
        for J, which in ((J_c, 0), (J_g, 1)):
            for j in range(len(J)):
                d1 = f[1][which][j] - f[-1][which][j]
                d2 = f[2][which][j] - f[-2][which][j]
                J[j][:, i] = (8 * d1 - d2) / (12 * H)
    return J_c, J_g


def _error(J, J_fd):
    return float(np.max(np.abs(J - J_fd), initial=0.0) / max(1.0, np.max(np.abs(J_fd), initial=0.0)))


def test_every_family_is_present_and_nonempty(step):
    problem = step.problem
    assert {c.group for c in problem.path_constraints} == EXPECTED_FAMILIES[step.motion]
    assert all(len(c.samples) for c in problem.path_constraints)
    assert {g.name for g in problem.goals} == EXPECTED_GOALS[step.motion]


def test_path_constraint_jacobians(step, x0, finite_differences):
    problem, ev = step.problem, step.problem.evaluator
    J_c, _ = finite_differences
    errors = {}
    for c, J_fd in zip(problem.path_constraints, J_c):
        value, J = c.stacked(ev, x0, True)
        assert J.shape == J_fd.shape == (len(value), ev.num_variables)
        assert np.max(np.abs(J_fd)) > 1e-3, c.group  # a real test: the rows do depend on x
        errors[c.group] = _error(J, J_fd)
    assert max(errors.values()) < TOL, errors


def test_goal_gradients(step, x0, finite_differences):
    problem, ev = step.problem, step.problem.evaluator
    _, J_g = finite_differences
    for goal, J_fd in zip(problem.goals, J_g):
        f, g = goal.value_and_gradient(ev, x0, True)
        assert f == pytest.approx(goal.value_and_gradient(ev, x0, False)[0], rel=1e-14)
        assert g.shape == (ev.num_variables,)
        assert np.max(np.abs(J_fd)) > 1e-3, goal.name
        assert _error(g[None, :], J_fd) < TOL, (goal.name, _error(g[None, :], J_fd))


def test_jacobian_request_does_not_change_values(step, x0):
    """Double and AutoDiff evaluations agree, and the per-x cache never serves another x."""
    ev = step.problem.evaluator
    x, other = x0 + 1e-7, x0 + 2e-7
    y_plain = ev.evaluate(x, False).y.copy()
    y_other = ev.evaluate(other, True).y.copy()
    assert not np.array_equal(y_plain, y_other)
    y_jac = ev.evaluate(x, True).y
    assert np.allclose(y_jac, y_plain, rtol=1e-12, atol=1e-9)
    assert np.array_equal(ev.evaluate(x, False).y, y_jac)  # served from the Jacobian evaluation
    assert np.allclose(ev.evaluate(other, False).y, y_other, rtol=1e-12, atol=1e-9)


def _binding_columns(binding, xvars):
    index = {v.get_id(): i for i, v in enumerate(xvars)}
    return np.array([index[v.get_id()] for v in binding.variables()], dtype=int)


def test_drake_program_wrapper(step, x0):
    """Drake's view of the constraints and costs: one binding per grid sample stacking the rows of
    every family at that sample, over that sample's control points, its declared sparsity pattern
    covering every non-zero of the Jacobian (at x0, not a probe point); float Eval is the value path,
    AutoDiff Eval carries the exact Jacobian (also through a non-identity seed, J·dx)."""
    problem = step.problem
    ev = problem.evaluator
    prog, xvars = transcribe(problem, "snopt")
    bindings = prog.generic_constraints()
    rng = np.random.default_rng(1)
    seen_groups = set()
    declared_entries = []
    for binding in bindings:
        t = float(binding.evaluator().get_description().split("s:")[0][2:])
        k = ev.grid.index_of(t, tol=1e-4)
        cols = _binding_columns(binding, xvars)
        assert np.array_equal(np.sort(cols), ev.sample_variables(k))
        families = [c for c in problem.path_constraints if k in set(map(int, c.samples))]
        seen_groups |= {c.group for c in families}
        parts = [c.sample_rows(ev, k, x0[ev.sample_variables(k)], True) for c in families]
        value = np.concatenate([p[0] for p in parts])
        J_k = np.vstack([p[1] for p in parts])
        order = np.argsort(np.argsort(cols))       # binding columns vs sorted sample variables
        e = binding.evaluator()
        assert np.allclose(e.Eval(x0[cols]), value, rtol=0, atol=1e-12)
        out = e.Eval(InitializeAutoDiff(x0[cols]).reshape(-1))
        assert np.allclose(ExtractValue(out).reshape(-1), value, rtol=0, atol=1e-12)
        assert np.allclose(ExtractGradient(out), J_k[:, order], rtol=0, atol=1e-10)
        declared = np.zeros(J_k.shape, dtype=bool)      # the sparsity the solver is told
        rows_, cols_ = zip(*e.gradient_sparsity_pattern())
        declared[list(rows_), order[list(cols_)]] = True
        outside = np.max(np.abs(J_k[~declared]), initial=0.0)   # round-off only (≈ 1e-18)
        assert outside <= 1e-12 * max(1.0, np.abs(J_k).max()), "Jacobian entry outside the declared pattern"
        declared_entries += [declared.sum(), declared.size]
        seed = rng.standard_normal((len(cols), 3))
        out = e.Eval(InitializeAutoDiff(x0[cols], seed).reshape(-1))
        assert np.allclose(ExtractGradient(out), J_k[:, order] @ seed, rtol=1e-12, atol=1e-9)
        lo = np.concatenate([c.bounds(k)[0] for c in families])
        hi = np.concatenate([c.bounds(k)[1] for c in families])
        assert np.array_equal(e.lower_bound(), lo) and np.array_equal(e.upper_bound(), hi)
    assert seen_groups == EXPECTED_FAMILIES[step.motion]
    assert sum(declared_entries[::2]) < 0.8 * sum(declared_entries[1::2])   # the solver sees real sparsity (measured 50-52 %)

    costs = prog.generic_costs()
    assert [b.evaluator().get_description() for b in costs] == [g.name for g in problem.goals]
    for binding, goal in zip(costs, problem.goals):
        cols = _binding_columns(binding, xvars)
        f, g = goal.value_and_gradient(ev, x0, True)
        s = problem.objective_scale
        assert binding.evaluator().Eval(x0[cols])[0] == pytest.approx(s * f, rel=1e-14)
        out = binding.evaluator().Eval(InitializeAutoDiff(x0[cols]).reshape(-1))
        assert ExtractValue(out)[0, 0] == pytest.approx(s * f, rel=1e-14)
        full = np.zeros(len(x0))
        full[cols] = ExtractGradient(out)[0]
        assert np.allclose(full, s * g, rtol=1e-12, atol=1e-12)


def test_sample_variables_program(step, x0):
    """IPOPT's transcription: per sample, variables u_k = τ_k(x)/100 N·m bounded by the torque
    limits, rows τ_k(x)/100 − u_k = 0 whose Jacobian is the limit rows' and −I (inside the declared
    pattern); the residuals of the other sum-of-squares goals that ask for it as unbounded variables
    v_k = r_k(x); those goals quadratics in these variables equal to the goal at x, the rest generic
    costs as in the plain program; the families as in the plain program (the limit rows are gone
    from the sample bindings)."""
    _check_sample_variables(step.problem, x0)


def test_sample_variables_program_with_the_yaw_goal():
    """The upper-body formulation's yaw-moment goal (Eq 10.2d) as variables: one per support sample."""
    step = gait("running").build(build_human(limit_set="upper_body"),
                                 RunningSettings(speed_mps=3.0, num_control_points=7, points_per_interval=0,
                                              freeze_set="upper_body", arm_leg_coupling=True, yaw_weight=1e8))
    ev = step.problem.evaluator
    x = ev.motion.fit(ev.grid.times_s, step.template(ev.grid.times_s)[:, ev.active]).ravel()
    x0 = x + 0.02 * np.random.default_rng(3).standard_normal(x.shape)
    (yaw,) = [g for g in step.problem.goals if g.name == "yaw_moment_squared"]
    assert yaw.as_variables and len(yaw.terms(ev)) >= 4          # the support samples of this coarse grid
    _check_sample_variables(step.problem, x0)


def _check_sample_variables(problem, x0):
    """The program checks shared by the tests above."""
    ev = problem.evaluator
    (limits,) = [c for c in problem.path_constraints if c.group == "joint torque limits"]
    prog, xvars = transcribe(problem, "ipopt", x0=x0)
    residual_goals = [g for g in problem.goals if g.name != "torque_squared" and g.as_variables]
    num_residuals = sum(g.residual_size(ev) * len(g.terms(ev)) for g in residual_goals)
    assert prog.num_vars() == len(x0) + sum(len(limits.channels[int(k)]) for k in limits.samples) + num_residuals
    x_index = {v.get_id(): i for i, v in enumerate(xvars)}
    bounds = {b.variables()[0].get_id(): b for b in prog.bounding_box_constraints()}
    rng = np.random.default_rng(2)

    def check_rows(binding, k, n, expected, J):
        """The binding's rows vanish at the initial guess, equal expected − v elsewhere, and have the
        Jacobian [J, −I] inside the declared pattern; returns the variables v."""
        variables = binding.variables()
        cols = np.array([x_index[v.get_id()] for v in variables[:-n]])
        v = variables[-n:]
        assert np.array_equal(np.sort(cols), ev.sample_variables(k))
        v0 = prog.GetInitialGuess(v)
        tol = 1e-12 * max(1.0, np.abs(expected).max())          # the template's yaw moment reaches 1e4
        np.testing.assert_allclose(v0, expected, rtol=0, atol=tol)          # started on the outputs at x0
        e = binding.evaluator()
        assert np.allclose(e.Eval(np.r_[x0[cols], v0]), 0.0, rtol=0, atol=tol)
        z = np.r_[x0[cols], v0 + rng.standard_normal(n)]
        out = e.Eval(InitializeAutoDiff(z).reshape(-1))
        np.testing.assert_allclose(ExtractValue(out).reshape(-1), expected - z[len(cols):], rtol=0, atol=tol)
        order = np.argsort(np.argsort(cols))
        J_full = np.hstack([J[:, order], -np.eye(n)])
        np.testing.assert_allclose(ExtractGradient(out), J_full, rtol=0, atol=1e-10)
        declared = np.zeros(J_full.shape, dtype=bool)
        r, c = zip(*e.gradient_sparsity_pattern())
        declared[list(r), list(c)] = True
        assert np.max(np.abs(J_full[~declared]), initial=0.0) <= 1e-12 * np.abs(J_full).max()
        return v

    torque_rows = [b for b in prog.generic_constraints() if b.evaluator().get_description().endswith("joint torque variables")]
    assert len(torque_rows) == ev.grid.num_samples
    assert not any("joint torque limits" in b.evaluator().get_description() for b in prog.generic_constraints())
    for binding, k in zip(torque_rows, map(int, limits.samples)):
        tau_rows, J = limits.sample_rows(ev, k, x0[ev.sample_variables(k)], True)
        u = check_rows(binding, k, len(limits.channels[k]), tau_rows, J)
        box = bounds[u[0].get_id()].evaluator()
        lo, hi = limits.bounds(k)
        assert np.array_equal(box.lower_bound(), lo) and np.array_equal(box.upper_bound(), hi)
    for goal in residual_goals:
        rows = [b for b in prog.generic_constraints() if b.evaluator().get_description().endswith(f"{goal.name} variables")]
        assert len(rows) == len(goal.terms(ev))
        for binding, (k, _) in zip(rows, goal.terms(ev)):
            y, dy = ev.sample(k, x0[ev.sample_variables(k)], True)
            r, dr = goal.residual(ev, y, dy)
            v = check_rows(binding, k, goal.residual_size(ev), r, dr)
            assert v[0].get_id() not in bounds                                  # unbounded
    quadratic = {}
    for cost in prog.quadratic_costs():
        name = cost.evaluator().get_description()
        quadratic[name] = quadratic.get(name, 0.0) + cost.evaluator().Eval(prog.GetInitialGuess(cost.variables()))[0]
    lifted = [g for g in problem.goals if g.name == "torque_squared" or g.as_variables]
    assert set(quadratic) == {g.name for g in lifted}
    for goal in lifted:
        assert quadratic[goal.name] == pytest.approx(problem.objective_scale * goal.value_and_gradient(ev, x0, False)[0],
                                                     rel=1e-12)
    assert [b.evaluator().get_description() for b in prog.generic_costs()] == [
        g.name for g in problem.goals if g not in lifted]
