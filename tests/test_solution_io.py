"""GaitSolution: stride sampling and mirroring, summary keys, save → load identical arrays, plots,
warm starts. Built from cheap, honestly unconverged runs (the template x, or a 1-iteration solve)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from drake_runner.errors import InputError
from drake_runner.case import case_from_dict
from drake_runner.study import GaitStudy
from drake_runner.results.solution import PLOT_FILES, GaitSolution

TINY = {"motion": "running", "name": "tiny",
        "settings": {"speed_mps": 3.0, "num_control_points": 7, "points_per_interval": 0},
        "model": {"strength": "thesis"},
        "loads": [{"name": "pack", "segment": "thorax", "point_m": [-0.15, 0.0, 0.14], "weight_N": 100.0}],
        "solver": {"stages": []}}
ISSUE_4_KEYS = {"speed_mps", "step_length_m", "step_time_s", "flight_time_s", "converged", "solver", "iterations",
                "objective", "objective_terms", "wall_time_s", "total_mass_kg", "peak_knee_torque_Nm",
                "peak_grf_bw", "active_constraints", "external_loads"}
ARRAYS = ("t_s", "q", "tau", "grf_N", "zmp_m", "com_m", "grf_feet_N")


@pytest.fixture(scope="module")
def study():
    return GaitStudy(case_from_dict(TINY, "tiny.toml"))


@pytest.fixture(scope="module")
def solution(study):
    return study.solve(progress=False)        # stages = []: the template, evaluated, not solved


def test_stride_sampling_and_mirror(study, solution):
    model, timing = study.model, study.gait.timing
    T, sl = timing.step_time_s, timing.step_length_m
    t = solution.t_s
    assert t[0] == 0.0 and t[-1] == pytest.approx(2 * T) and np.max(np.diff(t)) <= 1 / 200
    n = len(t) // 2                            # t[n] = T
    assert t[n] == pytest.approx(T)
    assert solution.q.shape == (len(t), 55) and solution.tau.shape == (len(t), 49)
    assert solution.position_names == model.position_names
    shift = np.zeros(55)
    shift[0] = sl
    np.testing.assert_allclose(solution.q[n + 1:], model.mirror(solution.q[1:n + 1]) + shift)
    # second step: right and left swapped (knee torques), GRF and COM mirrored (y → −y) and shifted
    np.testing.assert_allclose(solution.tau_of("r_knee_flexion")[n + 1:], solution.tau_of("l_knee_flexion")[1:n + 1])
    np.testing.assert_allclose(solution.grf_N[n + 1:], solution.grf_N[1:n + 1] * [1, -1, 1])
    np.testing.assert_allclose(solution.com_m[n + 1:], solution.com_m[1:n + 1] * [1, -1, 1] + [sl, 0, 0])
    flight = (t > timing.support_time_s + 1e-9) & (t < T - 1e-9)
    assert np.isnan(solution.zmp_m[flight]).all() and not np.isnan(solution.zmp_m[5]).any()


def test_summary_is_honest_and_complete(solution):
    s = solution.summary
    assert ISSUE_4_KEYS <= set(s)
    assert s["converged"] is False and s["iterations"] == 0 and s["solved"] is False
    assert s["violations"] and s["violation_report"].startswith(f"{len(s['violations'])} constraint group")
    assert set(s["peak_grf_bw"]) == {"vertical", "forward", "lateral"}
    assert s["external_loads"] == [{"name": "pack", "segment": "thorax", "force_N": [0.0, 0.0, -100.0],
                                    "point_m": [-0.15, 0.0, 0.14]}]
    assert s["objective"] == pytest.approx(sum(s["objective_terms"].values()))
    assert s["peak_knee_torque_Nm"] == pytest.approx(np.max(np.abs(solution.tau[:, [38, 45]])))
    # On a straight path without sideways tilt the thorax's lean is the pelvis pitch plus the
    # spine's bends (the template's trunk: 4.0° forward).
    sagittal = np.degrees(solution.q_of("base_pitch") + solution.spine_flexion_rad())
    lean = s["trunk_lean_deg"]
    assert lean["min"] <= lean["mean"] <= lean["max"]
    assert lean["mean"] == pytest.approx(np.mean(sagittal), abs=0.5) and lean["mean"] > 1.0
    assert lean["max"] == pytest.approx(np.max(sagittal), abs=0.5)
    json.dumps(s.to_dict(), allow_nan=False)                 # what summary.json holds


def test_round_trip_identical_arrays(tmp_path, solution):
    out = solution.save(tmp_path / "res")
    assert sorted(p.name for p in out.iterdir()) == ["plots", "summary.json", "trajectory.csv"]
    assert sorted(p.name for p in (out / "plots").iterdir()) == sorted(PLOT_FILES)
    header = (out / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert header[:2] == ["t_s", "base_x"] and "tau_r_knee_flexion_Nm" in header and "base_x" in header
    assert header[-14:] == ["grf_x_N", "grf_y_N", "grf_z_N", "zmp_x_m", "zmp_y_m", "com_x_m", "com_y_m", "com_z_m",
                            "grf_r_x_N", "grf_r_y_N", "grf_r_z_N", "grf_l_x_N", "grf_l_y_N", "grf_l_z_N"]
    assert len(header) == 1 + 55 + 49 + 8 + 6
    loaded = GaitSolution.load(out)
    for name in ARRAYS:
        assert np.array_equal(getattr(loaded, name), getattr(solution, name), equal_nan=True), name
    assert loaded.position_names == solution.position_names and loaded.tau_joint_names == solution.tau_joint_names
    assert loaded.summary == solution.summary                 # every typed field, read back
    assert json.loads((out / "summary.json").read_text()) == json.loads(json.dumps(solution.summary.to_dict()))
    assert np.array_equal(loaded.x, solution.x)
    assert [p.name for p in tmp_path.iterdir()] == ["res"]          # no temp dirs left behind


def test_save_refuses_existing_unless_forced(tmp_path, solution):
    out = tmp_path / "res"
    solution.save(out, plots=False)
    with pytest.raises(InputError, match=r"res: already exists; choose another --out or pass --force"):
        solution.save(out, plots=False)
    (out / "marker").write_text("old")
    solution.save(out, force=True, plots=False)
    assert not (out / "marker").exists() and (out / "summary.json").is_file()
    precious = tmp_path / "precious"
    precious.mkdir()
    (precious / "thesis.tex").write_text("do not delete")
    with pytest.raises(InputError, match="not a drake-runner results directory"):
        solution.save(precious, force=True)
    assert (precious / "thesis.tex").read_text() == "do not delete"


def test_plots_return_figures(solution):
    for make in (solution.plot_knee_torque, solution.plot_grf, solution.plot_stick_figure,
                 solution.plot_joint_torques, solution.plot_gait_determinants, solution.plot_zmp_path):
        fig = make()
        assert fig.axes and fig.axes[0].lines


def test_filtered_torques_are_smoother_and_keep_the_mean(solution):
    """The 8 Hz option (walking paper Fig 16) removes jumps but not the cycle's mean torque."""
    raw = solution.plot_joint_torques().axes[1].lines[0].get_ydata()
    smooth = solution.plot_joint_torques(filter_hz=8.0).axes[1].lines[0].get_ydata()
    assert np.max(np.abs(np.diff(smooth))) < np.max(np.abs(np.diff(raw)))
    assert np.mean(smooth[:-1]) == pytest.approx(np.mean(raw[:-1]), abs=1e-6 * np.max(np.abs(raw)) + 1e-9)


def test_warm_start_from_loaded_solution(tmp_path, study, solution):
    loaded = GaitSolution.load(solution.save(tmp_path / "res", plots=False))
    assert np.array_equal(study.warm_start_from(loaded), solution.x)      # same problem: x as is
    faster = GaitStudy(study.case.with_settings(speed_mps=3.5, num_control_points=7))
    x = faster.warm_start_from(loaded)
    assert x.shape == (faster.problem.num_variables,) and np.isfinite(x).all()
    q, _, _ = faster.problem.evaluator.states(x, np.array([0.0, faster.gait.timing.step_time_s]))
    assert q[0, 0] == pytest.approx(solution.q[0, 0] * faster.gait.timing.step_length_m
                                    / solution.summary["step_length_m"], abs=0.02)
    with pytest.raises(InputError, match="x0 has shape"):
        faster.solve(x0=np.zeros(3), progress=False)


def test_short_solve_reports_what_happened(study):
    """Cold start (kinematic warm-up) then one SNOPT major iteration: stages recorded, never
    claimed converged."""
    case = case_from_dict({**TINY, "solver": {"max_iterations": 1, "stages": ["feasible"]}}, "tiny.toml")
    sol = GaitStudy(case).solve(progress=False)
    s = sol.summary
    assert s["solved"] is True and [st["stage"] for st in s["stages"]] == ["kinematic warm-up", "feasible"]
    assert s["converged"] is False and "violations" in s and s["wall_time_s"] > 0
    assert s["solver"] == "snopt" and s["evaluations"] >= 1
    assert s["iterations"] is None or s["iterations"] >= 0        # SNOPT via pydrake reports none
