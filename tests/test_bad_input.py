"""Bad input outside the case file's fields (issue 19): each is refused with exactly one line on
stderr naming the file or flag and what is allowed, exit status 2, and nothing half-written. The
results directory is a tiny case's template (``stages = []``: no solver runs)."""

from __future__ import annotations

import json
import os
import shutil
import socket
import stat
from pathlib import Path

import pytest

import drake_runner.results.solution as solution_module
from drake_runner.case import load_case
from drake_runner.cli import main
from drake_runner.errors import InputError
from drake_runner.results.solution import GaitSolution
from drake_runner.signals import Terminated

TINY = '''motion = "running"
name = "tiny"
[settings]
speed_mps = 3.0
num_control_points = 7
points_per_interval = 0
[solver]
stages = []
'''
READERS = {   # every verb that reads results directory d (compare: beside a good one), writing under `out`
    "report": lambda d, out, good: ["report", str(d), "--out", str(out / "report.md")],
    "play": lambda d, out, good: ["play", str(d), "--seconds", "0", "--port", "0"],
    "export": lambda d, out, good: ["export", str(d), "--mot", str(out / "x.mot")],
    "compare": lambda d, out, good: ["compare", str(good), str(d), "--out", str(out / "cmp")],
    "validate": lambda d, out, good: ["validate", str(d), "--out", str(out / "val")],
}


@pytest.fixture(scope="module")
def tiny_case(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("case") / "tiny.toml"
    path.write_text(TINY)
    return path


@pytest.fixture(scope="module")
def results(tiny_case, tmp_path_factory) -> Path:
    """A complete results directory (with plots, so ``report`` has nothing to regenerate)."""
    out = tmp_path_factory.mktemp("solved") / "tiny"
    assert main(["solve", str(tiny_case), "--out", str(out), "--quiet"]) == 1     # the template: not converged
    return out


@pytest.fixture
def damaged(results, tmp_path) -> Path:
    """A copy of the results directory to damage."""
    return Path(shutil.copytree(results, tmp_path / "damaged"))


def one_line(capsys) -> str:
    """The single line the CLI wrote to stderr (asserting there is exactly one)."""
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("drake-runner: "), err
    return err[len("drake-runner: "):-1]


def refused(argv, capsys) -> str:
    assert main(argv) == 2
    return one_line(capsys)


def read_only_dir(tmp_path) -> Path:
    """A directory this process cannot write into: a mode-0555 one, or (as root, whom modes do not
    stop) /sys, which is mounted read-only."""
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    try:
        (locked / "probe").write_text("")
    except OSError:
        return locked
    (locked / "probe").unlink()
    for candidate in (Path("/sys"), Path("/proc/sys")):
        try:
            (candidate / "drake-runner-probe").write_text("")
        except OSError:
            return candidate
    pytest.skip("no read-only directory here (root on a system without a read-only /sys)")


# -- the case file ------------------------------------------------------------------------------------
def test_binary_case_file(tmp_path, capsys):
    path = tmp_path / "binary.toml"
    path.write_bytes(b"\xff\xfe\x00\x01motion")
    assert refused(["solve", str(path)], capsys) == (
        f"{path}: not a text case file (byte 0 is not UTF-8); a case file is TOML text")


def test_control_points_are_bounded(tmp_path, capsys):
    path = tmp_path / "huge.toml"
    path.write_text(TINY.replace("num_control_points = 7", "num_control_points = 100000"))
    assert refused(["solve", str(path)], capsys) == (
        f"{path}: settings.num_control_points = 100000: allowed integer 7 ≤ num_control_points ≤ 40")
    path.write_text(TINY.replace("points_per_interval = 0", "points_per_interval = 1000"))
    assert refused(["solve", str(path)], capsys) == (
        f"{path}: settings.points_per_interval = 1000: allowed integer 0 ≤ points_per_interval ≤ 10")


@pytest.mark.parametrize("name", ["../../escape", "", ".hidden", "a/b", " padded"])
def test_case_name_must_be_one_safe_file_name(tmp_path, monkeypatch, capsys, name):
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "named.toml"
    path.write_text(TINY.replace('name = "tiny"', f"name = {json.dumps(name)}"))
    assert refused(["solve", str(path)], capsys) == (
        f"{path}: name = {name!r}: must be a file name of 1 to 100 printable characters, without '/', '\\' "
        "or ':', not starting with '.', no leading or trailing space")
    assert list(tmp_path.iterdir()) == [path]
    with pytest.raises(InputError):
        load_case(path)


# -- damaged results ----------------------------------------------------------------------------------
CSV_DAMAGE = {
    "truncated": (lambda text: "\n".join(text.splitlines()[:3] + [",".join(text.splitlines()[3].split(",")[:33])]),
                  "line 4 has 33 values, the header names 119 columns (truncated? solve the case again)"),
    "non-numeric": (lambda text: text.replace("\n0,", "\nabc,", 1), "line 2: 'abc' is not a number"),
    "header only": (lambda text: text.splitlines()[0] + "\n",
                    "0 sample row(s) under the header; a trajectory has at least 2 (truncated? solve the case again)"),
    "empty": (lambda text: "", "not a drake-runner trajectory (the first line must be the header t_s,...)"),
}


@pytest.mark.parametrize("damage", CSV_DAMAGE)
@pytest.mark.parametrize("verb", READERS)
def test_damaged_trajectory(damaged, results, tmp_path, capsys, damage, verb):
    change, message = CSV_DAMAGE[damage]
    csv = damaged / "trajectory.csv"
    csv.write_text(change(csv.read_text()))
    assert refused(READERS[verb](damaged, tmp_path / "out", results), capsys) == f"{csv}: {message}"
    assert not (tmp_path / "out").exists()


def test_binary_trajectory(damaged, capsys):
    csv = damaged / "trajectory.csv"
    csv.write_bytes(b"t_s,\xff\n")
    assert refused(["report", str(damaged)], capsys) == (
        f"{csv}: not UTF-8 text (byte 4); a damaged file? solve the case again")


def _without_x(text: str) -> str:
    data = json.loads(text)
    del data["x"]
    return json.dumps(data)


def _typed(key, value):
    def change(text: str) -> str:
        data = json.loads(text)
        data[key] = value
        return json.dumps(data)
    return change


SUMMARY_DAMAGE = {
    "[]": (lambda text: "[]", "must be a JSON object (a drake-runner solution's summary), not []"),
    "{}": (lambda text: "{}", "missing motion, name, speed_mps, step_length_m and 27 more "
                              "(written by an older drake-runner? solve again)"),
    "bad JSON": (lambda text: text[:100], "not valid JSON (Unterminated string starting at, line 6 column 2)"),
    "no x": (_without_x, "missing x (written by an older drake-runner? solve again)"),
    "string speed": (_typed("speed_mps", "fast"), "speed_mps = 'fast': must be a finite number"),
    "x of strings": (_typed("x", ["a"]), "x = [\"a\"]: must be a list of finite numbers"),
    "stages of numbers": (_typed("stages", [1]), "stages = [1]: must be a list of objects"),
    "peaks without fields": (_typed("peak_grf_N", {}), "peak_grf_N does not have the fields a drake-runner "
                                                      "summary writes (a damaged file? solve again)"),
}


@pytest.mark.parametrize("damage", SUMMARY_DAMAGE)
@pytest.mark.parametrize("verb", [*READERS, "warm-from"])
def test_damaged_summary(damaged, results, tiny_case, tmp_path, capsys, damage, verb):
    change, message = SUMMARY_DAMAGE[damage]
    summary = damaged / "summary.json"
    summary.write_text(change(summary.read_text()))
    out = tmp_path / "out"
    argv = (["solve", str(tiny_case), "--out", str(out), "--warm-from", str(damaged)] if verb == "warm-from"
            else READERS[verb](damaged, out, results))
    assert refused(argv, capsys) == f"{summary}: {message}"     # for --warm-from: before the solve starts
    assert not out.exists()


def test_warm_start_of_the_wrong_size(damaged, tiny_case, tmp_path, capsys):
    summary = damaged / "summary.json"
    data = json.loads(summary.read_text())
    data["x"] = data["x"][:-3]
    summary.write_text(json.dumps(data))
    assert main(["solve", str(tiny_case), "--out", str(tmp_path / "out"), "--warm-from", str(damaged)]) == 2
    assert capsys.readouterr().err.splitlines()[-1] == (
        "drake-runner: warm start from tiny: its summary.json x has 228 values, the problem of its case 231 "
        "(a damaged file? solve again)")
    assert not (tmp_path / "out").exists()


def test_loader_names_the_file(damaged):
    (damaged / "summary.json").write_text("{")
    with pytest.raises(InputError, match="summary.json: not valid JSON"):
        GaitSolution.load(damaged)


# -- output targets -----------------------------------------------------------------------------------
def test_read_only_targets_are_refused_before_any_work(results, tiny_case, tmp_path, capsys):
    locked = read_only_dir(tmp_path)
    why = f"cannot be written ({locked}: "
    for argv, target in (
            (["solve", str(tiny_case), "--out", str(locked / "res")], locked / "res"),
            (["report", str(results), "--out", str(locked / "r.md")], locked / "r.md"),
            (["export", str(results), "--mot", str(locked / "x.mot")], locked / "x.mot"),
            (["export", str(results), "--opensim", str(locked / "osim")], locked / "osim"),
            (["compare", str(results), str(results), "--out", str(locked / "cmp")], locked / "cmp" / "compare.md"),
            (["validate", str(results), "--out", str(locked / "val")], locked / "val" / "validation.md")):
        line = refused(argv, capsys)       # solve: the only line, so no "solving ..." before it
        assert line.startswith(f"{target}: {why}") and line.endswith("); choose a writable place"), line


# -- play and export options ----------------------------------------------------------------------------
@pytest.mark.parametrize("port", ["99999", "-5", "80"])
def test_play_port_is_bounded(results, capsys, port):
    assert refused(["play", str(results), "--port", port], capsys) == (
        f"--port {port}: allowed 1024 ≤ port ≤ 65535, or 0 for any free port (default: the first free port "
        "from 7000)")


def test_play_port_in_use(results, capsys):
    with socket.socket() as busy:
        busy.bind(("0.0.0.0", 0))
        busy.listen()
        port = busy.getsockname()[1]
        assert refused(["play", str(results), "--port", str(port), "--seconds", "0"], capsys) == (
            f"--port {port}: Meshcat cannot listen there (Meshcat failed to open a websocket port.); choose "
            "another port or leave --port out")


@pytest.mark.parametrize("verb", ["play", "export"])
def test_strides_and_time_scale_are_bounded(results, tmp_path, capsys, verb):
    base = ["play", str(results)] if verb == "play" else ["export", str(results), "--html", str(tmp_path / "x.html")]
    assert refused(base + ["--strides", "100000"], capsys) == "--strides 100000: allowed integer 1 ≤ strides ≤ 50"
    assert refused(base + ["--time-scale", "1e-9"], capsys) == (
        "--time-scale 1e-09: allowed 0.01 ≤ time scale ≤ 100 (1 real time, 0.25 four times slower)")
    assert not (tmp_path / "x.html").exists()


# -- modes and interruptions ------------------------------------------------------------------------------
def test_results_have_the_users_umask(tiny_case, results, tmp_path, capsys):
    previous = os.umask(0o027)
    try:
        out = tmp_path / "res"
        assert main(["solve", str(tiny_case), "--out", str(out), "--quiet", "--no-plots"]) == 1
        assert main(["export", str(results), "--mot", str(tmp_path / "x.mot")]) == 0
        assert main(["report", str(results), "--out", str(tmp_path / "r.md")]) == 0
    finally:
        os.umask(previous)
    mode = lambda p: stat.S_IMODE(p.stat().st_mode)
    assert mode(out) == 0o750
    assert {mode(p) for p in (out / "summary.json", out / "trajectory.csv", tmp_path / "x.mot", tmp_path / "r.md")} == {0o640}


@pytest.mark.parametrize("signal_error, status, line", [(KeyboardInterrupt, 130, "interrupted"),
                                                       (Terminated, 143, "terminated")])
def test_signal_during_save_leaves_nothing(tiny_case, tmp_path, monkeypatch, capsys, signal_error, status, line):
    def interrupted(*args, **kwargs):
        raise signal_error
    monkeypatch.setattr(solution_module, "_write_plots", interrupted)
    out = tmp_path / "res"
    assert main(["solve", str(tiny_case), "--out", str(out), "--quiet"]) == status
    assert capsys.readouterr().err.endswith(f"\ndrake-runner: {line}\n")
    assert list(tmp_path.iterdir()) == []


def test_verbose_and_quiet_exclude_each_other(tiny_case, capsys):
    assert refused(["solve", str(tiny_case), "-v", "--quiet"], capsys) == "-v/--verbose and --quiet: give one of them"
