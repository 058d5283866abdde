"""``drake-runner solve``: results directory, --force semantics, refusing overwrite, atomic writes
(an interrupted save leaves no results directory), exit statuses. Tiny cases with ``stages = []``
(the template evaluated, honestly reported as not converged) keep this fast."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import drake_runner.results.solution as solution_module
from drake_runner.results.solution import PLOT_FILES
from drake_runner.cli import main

ROOT = Path(__file__).resolve().parent.parent
TINY = '''motion = "running"
name = "tiny"
[settings]
speed_mps = 3.0
num_control_points = 7
points_per_interval = 0
[model]
strength = "thesis"     # the solver mechanics under test (SNOPT warm starts, two stages)
[solver]
stages = []
'''


@pytest.fixture
def case(tmp_path):
    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    return path


def test_solve_writes_unconverged_results_and_exits_1(tmp_path, case, capsys):
    out = tmp_path / "res"
    assert main(["solve", str(case), "--out", str(out), "--quiet"]) == 1
    captured = capsys.readouterr()
    assert "constraint group(s) violated" in captured.out and "NOT CONVERGED" in captured.err
    assert f"drake-runner strength {case} --warm-from {out}" in captured.err     # the next step offered
    summary = json.loads((out / "summary.json").read_text())
    assert summary["converged"] is False and summary["violations"]
    assert (out / "trajectory.csv").is_file() and len(list((out / "plots").glob("*.png"))) == len(PLOT_FILES)


def test_the_violation_report_is_printed_once(tmp_path, case, capsys):
    """Without --quiet the solve prints its report at the end of its progress (stderr), and the
    command does not print it again; with no stage solved, the report is of the start (the
    template), not "all constraints satisfied"."""
    assert main(["solve", str(case), "--out", str(tmp_path / "res")]) == 1
    captured = capsys.readouterr()
    assert (captured.out + captured.err).count("constraint group(s) violated") == 1
    assert "all constraints satisfied" not in captured.out + captured.err


@pytest.mark.parametrize("strength, warm, expected", [
    ("thesis", False, "kinematic warm-up, feasible, optimal"),
    ("measured", False, "kinematic warm-up, relaxed, optimal"),
    ("thesis", True, "optimal"),
])
def test_the_header_names_the_stages_that_run(tmp_path, capsys, monkeypatch, strength, warm, expected):
    """The first line names the stages the solve will run: a cold start's kinematic warm-up and, at
    measured strength, the relaxed stage before the case's; a warm start one optimal stage."""
    import drake_runner.study as study_module

    path = tmp_path / "case.toml"
    stages = '["feasible", "optimal"]' if strength == "thesis" else '["optimal"]\nname = "ipopt"'
    path.write_text(TINY.replace('strength = "thesis"', f'strength = "{strength}"').replace("stages = []",
                                                                                          f"stages = {stages}"))
    seed = tmp_path / "seed"
    if warm:                      # a results directory to start from: the tiny case's template
        (tmp_path / "tiny.toml").write_text(TINY)
        assert main(["solve", str(tmp_path / "tiny.toml"), "--out", str(seed), "--quiet"]) == 1
        capsys.readouterr()

    class Stop(Exception):
        pass

    def stop(*args, **kwargs):
        raise Stop
    monkeypatch.setattr(study_module.GaitStudy, "solve", stop)
    with pytest.raises(Stop):
        main(["solve", str(path), "--out", str(tmp_path / "res")] + (["--warm-from", str(seed)] if warm else []))
    assert f"(stages: {expected})" in capsys.readouterr().err.splitlines()[0]


@pytest.mark.slow
def test_time_limit_stops_a_solve_and_is_reported(tmp_path, case, capsys):
    case.write_text(TINY.replace("stages = []", 'name = "ipopt"\nstages = ["optimal"]\ntime_limit_s = 2.0'))
    out = tmp_path / "res"
    assert main(["solve", str(case), "--out", str(out), "--quiet"]) == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["converged"] is False and summary["case"]["solver"]["time_limit_s"] == 2.0
    (kinematic, optimal) = summary["stages"]
    assert optimal["status"] == "IPOPT status 3 (wall time limit)" and optimal["wall_time_s"] < 10.0
    assert "NOT CONVERGED" in capsys.readouterr().err


def test_refuses_overwrite_without_force(tmp_path, case, capsys):
    out = tmp_path / "res"
    assert main(["solve", str(case), "--out", str(out), "--quiet", "--no-plots"]) == 1
    (out / "marker").write_text("first run")
    capsys.readouterr()
    assert main(["solve", str(case), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err == f"drake-runner: {out}: already exists; choose another --out or pass --force to replace it\n"
    assert (out / "marker").read_text() == "first run"
    assert main(["solve", str(case), "--out", str(out), "--quiet", "--no-plots", "--force"]) == 1
    assert not (out / "marker").exists() and (out / "summary.json").is_file()


def test_force_never_replaces_a_foreign_directory(tmp_path, case, capsys):
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("keep")
    assert main(["solve", str(case), "--out", str(foreign), "--force", "--quiet"]) == 2
    assert "not a drake-runner results directory" in capsys.readouterr().err
    assert (foreign / "notes.txt").read_text() == "keep"


def test_bad_case_is_one_line_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(TINY.replace("speed_mps = 3.0", "speed_mps = 9.0"))
    assert main(["solve", str(bad), "--out", str(tmp_path / "res")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "settings.speed_mps = 9.0" in err
    assert not (tmp_path / "res").exists()


def _interrupt(*args, **kwargs):
    raise KeyboardInterrupt


def test_interrupted_save_leaves_nothing(tmp_path, case, monkeypatch, capsys):
    """Ctrl-C while the results are being written (after the CSV, before plots and summary)."""
    monkeypatch.setattr(solution_module, "_write_plots", _interrupt)
    out = tmp_path / "res"
    assert main(["solve", str(case), "--out", str(out), "--quiet"]) == 130
    assert list(tmp_path.iterdir()) == [case]                 # no results dir, no temp dir


def test_interrupted_forced_save_keeps_the_old_results(tmp_path, case, monkeypatch):
    out = tmp_path / "res"
    assert main(["solve", str(case), "--out", str(out), "--quiet", "--no-plots"]) == 1
    before = (out / "trajectory.csv").read_text()
    monkeypatch.setattr(solution_module, "_write_plots", _interrupt)
    assert main(["solve", str(case), "--out", str(out), "--quiet", "--force"]) == 130
    assert (out / "trajectory.csv").read_text() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["res", "tiny.toml"]


def test_killed_process_leaves_no_complete_looking_results(tmp_path, case):
    """A hard kill (no clean-up runs) mid-save: the target never appears; only a hidden partial dir
    without summary.json remains."""
    out = tmp_path / "res"
    script = (
        "import os, sys\n"
        "import drake_runner.results.solution as s\n"
        "real = s._write_plots\n"
        "def die(*a, **k):\n"
        "    os._exit(9)\n"
        "s._write_plots = die\n"
        "from drake_runner.cli import main\n"
        f"sys.exit(main(['solve', {str(case)!r}, '--out', {str(out)!r}, '--quiet']))\n")
    proc = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=120)
    assert proc.returncode == 9, proc.stderr
    assert not out.exists()
    partial = [p for p in tmp_path.iterdir() if p.name.startswith(".res.partial-")]
    assert len(partial) == 1 and (partial[0] / "trajectory.csv").exists()
    assert not (partial[0] / "summary.json").exists()


@pytest.mark.slow
def test_warm_solver_chooses_the_solver_of_a_warm_start(tmp_path, case, capsys):
    """--warm-from starts SNOPT by default; --warm-solver ipopt hands the warm start to IPOPT
    (here stopped by a 2 s time limit, honestly reported); another name is refused (exit 2)."""
    start = tmp_path / "start"
    assert main(["solve", str(case), "--out", str(start), "--quiet", "--no-plots"]) == 1
    case.write_text(TINY.replace("stages = []", 'name = "ipopt"\nstages = ["optimal"]\ntime_limit_s = 2.0'))
    for flag, solver in (([], "snopt"), (["--warm-solver", "ipopt"], "ipopt")):
        out = tmp_path / solver
        main(["solve", str(case), "--out", str(out), "--quiet", "--no-plots", "--warm-from", str(start)] + flag)
        summary = json.loads((out / "summary.json").read_text())
        assert [s["solver"] for s in summary["stages"]] == [solver] and summary["start"].startswith("warm")
    with pytest.raises(SystemExit) as refused:
        main(["solve", str(case), "--warm-from", str(start), "--warm-solver", "mumps"])
    assert refused.value.code == 2 and "--warm-solver" in capsys.readouterr().err
