"""A real walking prediction (1.2 m/s, 0.6 m steps, from a cold start) and the laws it must obey,
checked on the solution sampled at 250 Hz over a stride — not on the optimiser's own numbers.

One cold-start solve (a few minutes), shared by every check.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from drake_runner.constants import GRAVITY_M_S2
from drake_runner.gait.footprint import Footprint, convex_hull_ccw
from drake_runner.results.physics_checks import distance_outside_polygon_m, impulse_balance, newton_residual_N
from drake_runner.case import load_case
from drake_runner.study import GaitStudy

pytestmark = pytest.mark.slow   # real solves (tests/conftest.py)


ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def run():
    study = GaitStudy(load_case(ROOT / "examples/cases/walking_1.2.toml"))
    return study, study.solve(progress=False)


def _body_weight_N(study):
    return study.model.total_mass_kg * GRAVITY_M_S2


def test_converged_from_cold_start(run):
    _, sol = run
    assert sol.summary["converged"], sol.summary.get("violation_report")
    assert sol.summary["start"].startswith("cold") and sol.summary["motion"] == "walking"


def test_impulse_balance_over_a_stride(run):
    """∫F dt = m g T vertically and 0 horizontally over the stride, each within 1 %."""
    study, sol = run
    ib = impulse_balance(sol.t_s, sol.grf_N, _body_weight_N(study))
    assert abs(ib.vertical - 1.0) < 0.01, ib
    assert abs(ib.forward) < 0.01 and abs(ib.lateral) < 0.01, ib


def test_vertical_force_has_the_loading_peak(run):
    """The loading-response peak above body weight and a mid-stance minimum below it after it.
    The push-off peak is not asserted: the cold start's local optimum depends on the machine's
    round-off, and at objective 0.935 (2026-12-16) both peaks were above body weight, while at
    0.837 (2026-12-21, the same code on another 2-core box) the force falls from the loading peak
    through the rest of the step (0.95 BW at the end): a finding about the seed's formulation, in
    the session note, not a property this test can promise."""
    study, sol = run
    k = sol.step_samples()
    t, fz = sol.t_s[k], sol.grf_N[k, 2] / _body_weight_N(study)
    half = t < sol.step_time_s / 2
    first = np.argmax(np.where(half, fz, -np.inf))
    assert fz[first] > 1.0 and fz[first:].min() < 1.0, (fz[first], fz[first:].min())


def test_ground_reaction_is_newtons_law(run):
    """GRF + loads = m·(a_COM − g) at every sample, a_COM by central differences of the sampled COM
    path (samples next to a heel strike, where the acceleration jumps, are left out; tolerance: the
    finite-difference error at 250 Hz)."""
    study, sol = run
    residual = newton_residual_N(sol.t_s, sol.com_m, sol.grf_N, study.model.total_mass_kg, np.zeros(3))
    phase = sol.t_s[1:-1] % sol.step_time_s
    h = sol.t_s[1] - sol.t_s[0]
    away = (phase > 1.5 * h) & (phase < sol.step_time_s - 1.5 * h)
    assert residual[away].max() < 0.03 * _body_weight_N(study), residual[away].max()


def test_feet_share_the_reaction_and_both_push(run):
    """The two feet's shares sum to the total at every sample; in double support both carry part
    of it, in single support only the stance foot; each inside the friction cone."""
    study, sol = run
    right, left = sol.grf_feet_N[:, :3], sol.grf_feet_N[:, 3:]
    np.testing.assert_allclose(right + left, sol.grf_N, rtol=0, atol=1e-9)
    t_ds, _, T = study.gait.timing.phase_boundaries_s()
    phase = sol.t_s % T
    first_step = sol.t_s <= T
    double = (phase > 1e-9) & (phase < t_ds - 1e-9)
    assert np.all(right[double & first_step, 2] > 0) and np.all(left[double & first_step, 2] > 0)
    single = first_step & (phase > t_ds + 1e-9)
    assert np.all(left[single] == 0.0)
    mu = study.case.settings.friction_coefficient
    for foot in (right, left):
        assert foot[:, 2].min() >= -1e-6 * _body_weight_N(study)
        assert np.all(np.linalg.norm(foot[:, :2], axis=1) <= mu * foot[:, 2] + 0.02 * _body_weight_N(study))


def _grid_rows_hold(study, sol, group: str, tol: float) -> None:
    """The constraint family ``group`` holds at every grid sample (where it is imposed)."""
    problem = study.problem
    for c in (c for c in problem.path_constraints if c.group == group):
        values, _ = c.stacked(problem.evaluator, sol.x, False)
        lo, hi = c.stacked_bounds()
        assert np.all(values >= lo - tol) and np.all(values <= hi + tol), group


def test_zmp_inside_the_support_polygon(run):
    """Fig 5: the hull of the front foot's rear half and the rear foot's ball-to-toe area in double
    support, the whole stance foot in rear-foot support, ball to toe in forefoot support. Exact at
    the grid samples (the constraint). Between them (250 Hz) measured as distance outside × F_z:
    0.035 BW·m, 4 ms after heel-off (t_rf), where the region shrinks to ball-to-toe while the
    centre of pressure is still 5 cm behind the ball line; the next sample is 50 ms later (at the
    optimum 0.935 reached on 2026-12-16; 0.081 BW·m at the optimum 0.837 the same code reaches on
    another box, 2026-12-21: the cold start's path depends on the machine's round-off)."""
    study, sol = run
    _grid_rows_hold(study, sol, "ZMP in support region", 1e-5)
    t_ds, t_rf, T = study.gait.timing.phase_boundaries_s()
    L, D = study.gait.timing.step_length_m, study.case.settings.foot_offset_m
    right = study.gait.footprint("r")
    left = Footprint.from_standing(study.model, "l", heel_center_W=np.array([-L, D]))
    double = convex_hull_ccw(np.vstack([right.region("strike"), left.region("toe_off")]))
    worst = 0.0
    for i in np.flatnonzero(sol.t_s <= T):
        t = sol.t_s[i]
        region = double if t < t_ds else right.region("mid") if t < t_rf else right.region("toe_off")
        worst = max(worst, distance_outside_polygon_m(sol.zmp_m[i], region) * sol.grf_N[i, 2] / _body_weight_N(study))
    assert worst < 0.1, f"centre of pressure outside its polygon by {worst:.4f} BW·m"


def test_each_foot_is_pushed_under_itself_in_double_support(run):
    """Unilateral contact per foot: in double support the rear foot's centre of pressure lies in its
    ball-to-toe area and the front foot's in its heel half (``interop.loads``, the loads the
    dynamics applied), measured as distance outside × the foot's F_z: 0.015 BW·m (1.4 cm, rear
    foot) at the 1.2 m/s optimum of 2026-12-24. The walking paper's Eqs 23-24 (both feet pressed
    at the ZMP between them) put it 0.12 BW·m outside (21-24 cm) on the same motion."""
    from drake_runner.interop.loads import stride_loads

    study, sol = run
    t_ds, _, _ = study.gait.timing.phase_boundaries_s()
    L, D = study.gait.timing.step_length_m, study.case.settings.foot_offset_m
    regions = {"r_rearfoot": study.gait.footprint("r").region("strike"),
               "l_forefoot": Footprint.from_standing(study.model, "l", heel_center_W=np.array([-L, D])).region("toe_off")}
    double = (sol.t_s > 1e-9) & (sol.t_s < t_ds - 1e-9)
    contacts = {c.body: c for c in stride_loads(sol, study).contacts}
    for body, region in regions.items():
        c = contacts[body]
        samples = np.flatnonzero(double & c.loaded)
        assert len(samples) >= 5
        worst = max(distance_outside_polygon_m(c.p_W_m[k, :2], region) * c.f_W_N[k, 2] / _body_weight_N(study)
                    for k in samples)
        assert worst < 0.04, f"{body}: centre of pressure outside its foot by {worst:.4f} BW·m"


def test_the_front_foot_loads_from_zero_at_heel_strike(run):
    """At each heel strike (t = 0 and T, 250 Hz) the striking foot carries at most 0.02 BW and the
    rear foot the rest; through double support its load then rises without a step (at most
    0.25 BW from one 4 ms sample to the next): the load passes from foot to foot, not at once (the
    paper's ZMP leaps to the front heel). Measured 0.001 BW at both strikes and steps of at most
    0.19 BW (1.2 m/s, 2026-12-25); the 1.3 m/s person walk of 2026-12-24 put 0.94 BW on the front
    heel at once."""
    study, sol = run
    t_ds, _, T = study.gait.timing.phase_boundaries_s()
    fz = sol.grf_feet_N[:, [2, 5]] / _body_weight_N(study)
    for t_strike, front, rear in ((0.0, 0, 1), (T, 1, 0)):
        k = int(np.argmin(np.abs(sol.t_s - t_strike)))
        assert fz[k, front] <= 0.02 and fz[k, rear] > 0.8, (t_strike, fz[k])
        double = np.flatnonzero((sol.t_s >= t_strike - 1e-9) & (sol.t_s <= t_strike + t_ds + 1e-9))
        assert np.diff(fz[double, front]).max() < 0.25, (t_strike, np.diff(fz[double, front]).max())


def test_stance_foot_stays_put_and_nothing_goes_below_ground(run):
    """The stance foot's heel centre stays on its print through double and rear-foot support
    (within the between-knot band plus interpolation); every clearance row holds at the grid
    samples, and between them (250 Hz), where the rows are not imposed, no foot point is more than
    5 mm below ground (measured 3.4 mm and 4.2 mm at the two cold-start optima we have seen: the
    swing foot's lateral ball point between two samples 50 ms apart, mid-swing)."""
    study, sol = run
    _grid_rows_hold(study, sol, "ground penetration and clearance", 1e-5)
    model = study.model
    context = model.plant.CreateDefaultContext()
    t_ds, t_rf, T = study.gait.timing.phase_boundaries_s()
    target = study.gait.footprint("r").p_W["heel_center"]
    band = study.case.settings.contact_band_m
    lowest, slip = np.inf, 0.0
    for t, q in zip(sol.t_s, sol.q):
        model.plant.SetPositions(context, q)
        lowest = min(lowest, min(model.p_WC(context, c)[2] for c in model.contact_points))
        if t <= t_rf:
            slip = max(slip, np.linalg.norm(model.p_WC(context, "r_heel_center") - target))
    assert lowest > -0.005, lowest
    assert slip < 2 * band, slip


def test_swing_knee_window_and_joint_limits(run):
    """Eq 34: the swing (left) knee at 60 ± 5 deg at mid-swing; every joint within Table AI."""
    study, sol = run
    model = study.model
    t_ds, _, T = study.gait.timing.phase_boundaries_s()
    knee = np.degrees(np.interp((t_ds + T) / 2, sol.t_s, sol.q_of("l_knee_flexion")))
    assert 55.0 - 1e-3 <= knee <= 65.0 + 1e-3, knee
    assert np.all(sol.q[:, 6:] >= model.q_lower[6:] - 1e-9) and np.all(sol.q[:, 6:] <= model.q_upper[6:] + 1e-9)


def test_arms_swing_against_the_legs(run):
    """Eq 31 at the grid samples: each arm (shoulder → wrist) points forward when the opposite
    leg (hip → ankle) does; and the arms really swing (not just hang at zero)."""
    study, sol = run
    problem = study.problem
    for c in (c for c in problem.path_constraints if c.group == "arm-leg coupling"):
        values, _ = c.stacked(problem.evaluator, sol.x, False)
        assert values.min() >= -1e-5
    swing = np.ptp(np.degrees(sol.q_of("l_shoulder_flexion")))
    assert swing > 2.0, swing


def test_start_and_end_states_mirror(run):
    study, sol = run
    model = study.model
    n = len(sol.t_s) // 2
    shift = np.zeros(model.num_positions)
    shift[0] = sol.summary["step_length_m"]
    np.testing.assert_allclose(sol.q[n], model.mirror(sol.q[0]) + shift, atol=1e-4)
    _, v, _ = study.problem.evaluator.states(sol.x, np.array([0.0, sol.step_time_s]))
    np.testing.assert_allclose(v[1], model.mirror(v[0]), atol=1e-4)
