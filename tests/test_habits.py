"""Command-line habits (issue 19): ``--version``; ``-v/--verbose`` beside ``--quiet`` (Drake's own
INFO lines only at -v); progress lines that name the stage and the solver that actually runs it
and give elapsed time (no invented ETA); SIGTERM and SIGINT during a solve leave no solver log and
no results; the ``[notebooks]`` extra."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tomllib
from importlib import metadata
from pathlib import Path

import pytest

from drake_runner.case import case_from_dict
from drake_runner.cli import main
from drake_runner.solve import SolveOptions, solve
from drake_runner.study import GaitStudy

from test_bad_input import TINY

ROOT = Path(__file__).resolve().parent.parent


def test_version(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out == f"drake-runner {metadata.version('drake_runner')}\n"


def _cli(*argv: str, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "drake_runner.cli", *argv], cwd=ROOT, capture_output=True,
                          text=True, timeout=120, **kwargs)


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> Path:
    case = tmp_path_factory.mktemp("case") / "tiny.toml"
    case.write_text(TINY)
    out = tmp_path_factory.mktemp("solved") / "tiny"
    assert main(["solve", str(case), "--out", str(out), "--quiet", "--no-plots"]) == 1
    return out


def test_drake_info_lines_only_when_verbose(results, tmp_path):
    quiet = _cli("export", str(results), "--html", str(tmp_path / "a.html"))
    loud = _cli("export", str(results), "--html", str(tmp_path / "b.html"), "-v")
    assert quiet.returncode == loud.returncode == 0, quiet.stderr + loud.stderr
    assert "INFO:drake:Meshcat listening" not in quiet.stderr and quiet.stderr == ""
    assert "INFO:drake:Meshcat listening for connections at http://localhost:" in loud.stderr


@pytest.fixture(scope="module")
def study() -> GaitStudy:
    import tomllib as toml

    return GaitStudy(case_from_dict(toml.loads(TINY), "tiny.toml"))


def test_progress_names_the_stage_and_its_solver(study, capsys):
    """The kinematic warm-up runs SNOPT whatever the case's solver (IPOPT here) and says so; the same
    problem under IPOPT says IPOPT. A stage with a time limit gives the time left to it."""
    study.kinematic_warm_up(progress=True)
    lines = capsys.readouterr().err.splitlines()
    assert lines and all(line.startswith("  [kinematic warm-up · SNOPT] ") for line in lines), lines
    assert "evaluation" in lines[0] and "elapsed" in lines[0]
    assert lines[-1].startswith("  [kinematic warm-up · SNOPT] SNOPT info ")

    ev = study.problem.evaluator
    problem = study.gait.kinematic_problem(study.gait.template(ev.grid.times_s)[:, ev.active])
    result = solve(problem, study.initial_guess(), SolveOptions(solver="ipopt", stages=("optimal",), time_limit_s=60.0,
                                                                label="warm-up"))
    lines = capsys.readouterr().err.splitlines()
    assert result.stages[0].stage == "warm-up" and result.stages[0].solver == "ipopt"
    assert lines[0].startswith("  [warm-up · IPOPT] evaluation ") and "s to its time limit" in lines[0], lines
    assert not any("SNOPT" in line for line in lines)


@pytest.mark.slow
@pytest.mark.parametrize("sig, status, line", [(signal.SIGTERM, 143, "terminated"), (signal.SIGINT, 130, "interrupted")])
@pytest.mark.parametrize("stage", ["[kinematic warm-up · SNOPT]", "[relaxed · IPOPT]"])
def test_signal_during_a_solve_leaves_nothing(tmp_path, sig, status, line, stage):
    """The signal arrives while the solver runs (its progress line just printed): inside SNOPT,
    which wraps it in a RuntimeError, and inside IPOPT. No solver log is left in the temporary
    directory and no results directory, not even a hidden partial one."""
    case = tmp_path / "tiny.toml"
    case.write_text(TINY.replace("stages = []", 'stages = ["optimal"]'))
    temp = tmp_path / "tmp"
    temp.mkdir()
    out = tmp_path / "res"
    proc = subprocess.Popen([sys.executable, "-m", "drake_runner.cli", "solve", str(case), "--out", str(out)],
                            cwd=ROOT, stderr=subprocess.PIPE, text=True, env={**os.environ, "TMPDIR": str(temp)})
    err = []
    while not err or not err[-1].startswith(f"  {stage} evaluation"):
        err.append(proc.stderr.readline())
        assert err[-1], "".join(err)
    assert list(temp.glob("tmp*.log")) or stage.endswith("SNOPT]"), "the stage's log exists while it runs"
    proc.send_signal(sig)
    assert proc.wait(timeout=60) == status
    rest = proc.stderr.read()
    assert rest.endswith(f"drake-runner: {line}\n") and "Traceback" not in rest, rest
    assert list(temp.iterdir()) == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tiny.toml", "tmp"]


def test_notebooks_extra_installs_jupyter():
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    assert any(req.startswith("jupyter") for req in extras["notebooks"])
    assert any(req.startswith("ipykernel") for req in extras["notebooks"])


@pytest.mark.slow
def test_sigterm_stops_a_sweep_and_its_workers_leave_no_logs(tmp_path):
    """SIGTERM to a sweep while both workers are inside IPOPT (their logs exist): the workers are
    stopped, remove their logs on the way out, and no results are written."""
    import time

    case = tmp_path / "tiny.toml"
    case.write_text(TINY.replace("stages = []", 'stages = ["optimal"]'))
    temp = tmp_path / "tmp"
    temp.mkdir()
    out = tmp_path / "sweep"
    proc = subprocess.Popen([sys.executable, "-m", "drake_runner.cli", "sweep", str(case), "--param",
                             "speed_mps=3.0,3.1", "--out", str(out), "--jobs", "2"], cwd=ROOT,
                            stderr=subprocess.PIPE, text=True, env={**os.environ, "TMPDIR": str(temp)})
    deadline = time.monotonic() + 120
    while len(list(temp.glob("tmp*.ipopt.log"))) < 2:
        assert time.monotonic() < deadline and proc.poll() is None, "the workers never reached IPOPT"
        time.sleep(0.2)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) == 143
    assert proc.stderr.read().endswith("drake-runner: terminated\n")
    assert list(temp.iterdir()) == []
    assert not out.exists() or not any(p for p in out.rglob("summary.json"))
