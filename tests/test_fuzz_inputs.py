"""Generated bad input (Hypothesis): damaged case files and damaged results directories thrown at
``load_case``, ``case_from_dict``, ``GaitSolution.load`` and every CLI verb that reads them. Each
must succeed or be refused with exactly one line on stderr and exit status 2: never a traceback,
never a partial results directory. No solver runs (the case's ``stages = []``; a generated case is
only handed to ``solve`` when it is refused), so this stays in the fast lane."""

from __future__ import annotations

import json
import math
import shutil
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from drake_runner.case import case_from_dict, load_case
from drake_runner.cli import main
from drake_runner.errors import InputError
from drake_runner.results.solution import GaitSolution

from test_bad_input import READERS, TINY

FUZZ = settings(deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


def fuzz(max_examples: int) -> settings:
    return settings(FUZZ, max_examples=max_examples)

# any JSON value (the types TOML shares with it, plus null for summary.json)
SCALARS = st.one_of(st.booleans(), st.integers(-10**12, 10**12), st.integers(),
                    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12))
JSON = st.recursive(st.none() | SCALARS, lambda inner: st.lists(inner, max_size=4)
                    | st.dictionaries(st.text(max_size=8), inner, max_size=4), max_leaves=8)
TOML_VALUES = st.recursive(SCALARS, lambda inner: st.lists(inner, max_size=4)
                           | st.dictionaries(st.text(max_size=8), inner, max_size=4), max_leaves=8)


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> Path:
    case = tmp_path_factory.mktemp("case") / "tiny.toml"
    case.write_text(TINY)
    out = tmp_path_factory.mktemp("solved") / "tiny"
    assert main(["solve", str(case), "--out", str(out), "--quiet"]) == 1
    return out


def assert_one_line_or_success(argv, capsys, out: Path, ok=(0,)) -> int:
    """Run the CLI; a refusal is one line with exit 2 and leaves ``out`` (and any hidden partial
    beside it) absent."""
    status = main(argv)
    event(f"{argv[0]}: exit {status}")
    err = capsys.readouterr().err
    assert "Traceback" not in err
    if status == 2:
        assert err.splitlines()[-1].startswith("drake-runner: ") and err.endswith("\n"), err
        assert len([line for line in err.splitlines() if line.startswith("drake-runner: ")]) == 1, err
        assert not out.exists()
    else:
        assert status in ok, (status, err)
    assert not [p for p in out.parent.glob(".*") if ".partial-" in p.name], "a partial results directory is left"
    return status


# -- case files ---------------------------------------------------------------------------------------
@st.composite
def damaged_bytes(draw, text: str) -> bytes:
    """``text`` with a few bytes replaced, inserted or cut."""
    data = bytearray(text.encode())
    for _ in range(draw(st.integers(1, 4))):
        at = draw(st.integers(0, len(data)))
        action = draw(st.sampled_from(("replace", "insert", "cut")))
        chunk = draw(st.binary(min_size=1, max_size=4))
        if action == "cut":
            del data[at:at + len(chunk)]
        elif action == "insert":
            data[at:at] = chunk
        else:
            data[at:at + len(chunk)] = chunk
    return bytes(data)


@fuzz(30)
@given(st.data())
def test_damaged_case_bytes(tmp_path, capsys, data):
    raw = data.draw(damaged_bytes(TINY))
    with tempfile.TemporaryDirectory(dir=tmp_path) as work:
        path = Path(work) / "case.toml"
        path.write_bytes(raw)
        try:
            load_case(path)
        except InputError as error:
            assert "\n" not in str(error)
            out = Path(work) / "res"
            assert assert_one_line_or_success(["solve", str(path), "--out", str(out), "--quiet"], capsys, out) == 2


KEYS = [("name",), ("motion",), ("description",), ("settings",), ("settings", "speed_mps"),
        ("settings", "num_control_points"), ("settings", "points_per_interval"), ("settings", "foot_offset_m"),
        ("settings", "unknown"), ("subject",), ("subject", "stature_m"), ("model",), ("model", "strength"),
        ("model", "joint_limit_overrides_deg"), ("loads",), ("solver",), ("solver", "name"), ("solver", "stages"),
        ("solver", "max_iterations"), ("solver", "time_limit_s"), ("extra",)]


@fuzz(120)
@given(st.lists(st.tuples(st.sampled_from(KEYS), TOML_VALUES), min_size=1, max_size=3))
def test_generated_case_values(changes):
    import tomllib

    data = tomllib.loads(TINY)
    for key, value in changes:
        table = data
        for part in key[:-1]:
            table = table.setdefault(part, {}) if isinstance(table.get(part, {}), dict) else {}
        table[key[-1]] = value
    try:
        case_from_dict(data, "fuzz.toml")
        event("accepted")
    except InputError as error:
        event("refused")
        assert "\n" not in str(error) and str(error).startswith("fuzz.toml: ")


# -- results directories ------------------------------------------------------------------------------
def _truncate(draw, text):
    return text[:draw(st.integers(0, len(text)))]


def _cell(draw, text):
    lines = text.split("\n")
    row = draw(st.integers(0, len(lines) - 1))
    cells = lines[row].split(",")
    cells[draw(st.integers(0, len(cells) - 1))] = draw(st.text(st.characters(blacklist_characters=",\n\r"),
                                                               max_size=6) | st.sampled_from(["nan", "inf", "-1e308"]))
    lines[row] = ",".join(cells)
    return "\n".join(lines)


def _cell_number(draw, text):
    """A sample given another finite number: loadable, so the verbs must cope with the motion."""
    lines = text.split("\n")
    row = draw(st.integers(1, max(1, len(lines) - 2)))
    cells = lines[row].split(",")
    cells[draw(st.integers(0, len(cells) - 1))] = repr(draw(st.floats(-1e4, 1e4)))
    lines[row] = ",".join(cells)
    return "\n".join(lines)


def _drop_line(draw, text):
    lines = text.split("\n")
    del lines[draw(st.integers(0, len(lines) - 1))]
    return "\n".join(lines)


def _json_object(text: str):
    """The JSON object of ``text``, or None when an earlier damage left none."""
    try:
        data = json.loads(text)
    except ValueError:
        return None
    return data if isinstance(data, dict) and data else None


def _summary_value(draw, text):
    data = _json_object(text)
    if data is None:
        return text
    key = draw(st.sampled_from(sorted(data)))
    if draw(st.booleans()):
        data[key] = draw(JSON)
    else:
        del data[key]
    return json.dumps(data)


def _summary_number(draw, text):
    """A number field given another number: the loader accepts it, so the verbs must cope."""
    data = _json_object(text)
    numbers = sorted(k for k, v in (data or {}).items() if isinstance(v, (int, float)) and not isinstance(v, bool))
    if not numbers:
        return text
    key = draw(st.sampled_from(numbers))
    data[key] = draw(st.floats(-1e6, 1e6) | st.integers(-3, 10**6))
    return json.dumps(data)


def _bytes(draw, text):
    return draw(damaged_bytes(text))


DAMAGE = {"trajectory.csv": (_truncate, _cell, _drop_line, _bytes),
          "summary.json": (_truncate, _summary_value, _summary_number, _bytes)}


# damage the loader accepts (other finite numbers), for the verbs' own code after loading
PLAUSIBLE = {"trajectory.csv": (_cell_number,), "summary.json": (_summary_number,)}


@st.composite
def damage(draw, kinds=DAMAGE):
    file = draw(st.sampled_from(sorted(kinds)))
    return file, draw(st.sampled_from(kinds[file]))


def _damaged_copy(results: Path, work: Path, data, kinds=DAMAGE) -> Path:
    copy = Path(shutil.copytree(results, work / "damaged"))
    for _ in range(data.draw(st.integers(1, 2))):
        file, change = data.draw(damage(kinds))
        path = copy / file
        text = path.read_text(errors="replace")
        new = change(data.draw, text)
        path.write_bytes(new) if isinstance(new, bytes) else path.write_text(new)
    return copy


@fuzz(100)
@given(st.data())
def test_damaged_results_load(results, tmp_path, data):
    with tempfile.TemporaryDirectory(dir=tmp_path) as work:
        copy = _damaged_copy(results, Path(work), data)
        try:
            solution = GaitSolution.load(copy)
        except InputError as error:
            event("refused")
            assert "\n" not in str(error)
        else:
            event("loaded")
            assert math.isfinite(float(solution.summary.speed_mps)) and len(solution.t_s) >= 2


@pytest.mark.parametrize("verb", [*READERS, "warm-from"])
@fuzz(3)
@given(data=st.data())
def test_damaged_results_cli(results, tmp_path, capsys, verb, data):
    with tempfile.TemporaryDirectory(dir=tmp_path) as work:
        work = Path(work)
        copy = _damaged_copy(results, work, data, data.draw(st.sampled_from([DAMAGE, PLAUSIBLE])))
        out = work / "out"
        if verb == "warm-from":
            case = work / "tiny.toml"
            case.write_text(TINY)
            argv, ok = ["solve", str(case), "--out", str(out), "--quiet", "--no-plots", "--warm-from", str(copy)], (1,)
        else:
            argv, ok = READERS[verb](copy, out, results), (0,)
        assert_one_line_or_success(argv, capsys, out, ok)
