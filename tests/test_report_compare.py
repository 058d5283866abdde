"""``drake-runner report`` and ``drake-runner compare`` on the real 3.0 m/s prediction (solved once
per session, tests/conftest.py) and a cheap unconverged case: the numbers written are the
solution's, plots are regenerated when missing, and nothing is overwritten without --force."""

from __future__ import annotations

import csv
import re
import shutil

import numpy as np
import pytest

from drake_runner.cli import main
from drake_runner.results.compare import COMPARE_PLOTS, load_solutions, plot_grf_overlay, plot_knee_torque_overlay
from drake_runner.results.physics_checks import impulse_balance
from drake_runner.case import case_from_dict
from drake_runner.study import GaitStudy
from drake_runner.results.solution import PLOT_FILES, GaitSolution
from drake_runner.validation.write import validate_solution

TINY = {"motion": "running", "name": "tiny",
        "settings": {"speed_mps": 3.2, "num_control_points": 7, "points_per_interval": 0},
        "solver": {"stages": []}}
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def tiny_dir(tmp_path_factory):
    """An honestly unconverged case (the template evaluated, not solved), 3.2 m/s."""
    solution = GaitStudy(case_from_dict(TINY, "tiny.toml")).solve(progress=False)
    return solution.save(tmp_path_factory.mktemp("tiny") / "tiny_3.2")


@pytest.fixture
def solved(running_3_0_dir, tmp_path):
    """A copy of the solved results directory (the report writes into it)."""
    return shutil.copytree(running_3_0_dir, tmp_path / "running_3.0")


def _links(markdown: str) -> list[str]:
    return re.findall(r"!\[[^\]]*\]\(([^)]+)\)", markdown)


@pytest.mark.slow
def test_report_states_the_solution_and_regenerates_missing_plots(solved, capsys):
    (solved / "plots" / "grf.png").unlink()
    kept = (solved / "plots" / "knee_torque.png").stat().st_mtime_ns
    assert main(["report", str(solved)]) == 0
    assert "regenerated grf.png" in capsys.readouterr().out
    assert (solved / "plots" / "grf.png").read_bytes()[:8] == PNG_MAGIC
    assert (solved / "plots" / "knee_torque.png").stat().st_mtime_ns == kept     # existing plots kept

    text = (solved / "report.md").read_text()
    sol = GaitSolution.load(solved)
    s = sol.summary
    assert "converged" in text and "NOT CONVERGED" not in text
    assert f"{s['peak_knee_torque_Nm']:.2f} N·m" in text
    for c in ("vertical", "forward", "lateral"):
        assert f"| {c} GRF | {s['peak_grf_N'][c]:.1f} N | {s['peak_grf_bw'][c]:.4f} |" in text
    for term, value in s["objective_terms"].items():
        assert f"| {term} | {value:.6g} |" in text
    for group, count in s["active_constraints"].items():
        assert f"| {group} | {count} |" in text
    # impulse balance: the weight carried is the body's plus the loads' (the weapon, 37.04 N)
    weight_N = s["body_weight_N"] + 37.04
    ib = impulse_balance(sol.t_s, sol.grf_N, weight_N)
    assert f"= {weight_N:.2f} N" in text
    assert f"| vertical | {np.trapezoid(sol.grf_N[:, 2], sol.t_s):.3f} | {weight_N * sol.t_s[-1]:.3f} | " \
           f"{ib.vertical:.5f} | 1 |" in text
    assert abs(ib.vertical - 1) < 0.01
    links = _links(text)
    assert sorted(links) == sorted(f"plots/{name}" for name in PLOT_FILES)
    assert all((solved / link).is_file() for link in links)


def test_report_refuses_to_overwrite_without_force(tiny_dir, tmp_path, capsys):
    results = shutil.copytree(tiny_dir, tmp_path / "tiny_3.2")
    assert main(["report", str(results)]) == 0
    report = results / "report.md"
    report.write_text("my notes")
    capsys.readouterr()
    assert main(["report", str(results)]) == 2
    assert capsys.readouterr().err == (f"drake-runner: {report}: already exists; choose another file or pass "
                                       "--force to replace it\n")
    assert report.read_text() == "my notes"
    assert main(["report", str(results), "--force"]) == 0
    assert report.read_text().startswith("# tiny")


@pytest.mark.slow
def test_report_elsewhere_links_back_to_the_plots(solved, tmp_path):
    out = tmp_path / "docs" / "summary.md"
    assert main(["report", str(solved), "--out", str(out)]) == 0
    assert not (solved / "report.md").exists()
    links = _links(out.read_text())
    assert len(links) == len(PLOT_FILES) and all((out.parent / link).resolve().is_file() for link in links)


def test_report_of_an_unconverged_case_shows_its_violations(tiny_dir, tmp_path):
    out = tmp_path / "tiny.md"
    assert main(["report", str(tiny_dir), "--out", str(out)]) == 0
    text = out.read_text()
    assert "**NOT CONVERGED**" in text and "constraint group(s) violated" in text


def test_report_sets_an_unloaded_straight_run_beside_published_gait(tiny_dir, tmp_path):
    out = tmp_path / "tiny.md"
    assert main(["report", str(tiny_dir), "--out", str(out)]) == 0
    text = out.read_text()
    table = validate_solution(GaitSolution.load(tiny_dir))
    assert "## Human-likeness: validation against published human running near 3.2 m/s" in text
    assert table.score() in text and len(table.compared) >= 10
    for row in table.compared:
        assert f"| {row.measure} | {row.unit} | {row.predicted:.3g} | {row.reference.mean:.3g} " in text


@pytest.mark.slow
def test_report_does_not_compare_a_loaded_run(solved):
    assert main(["report", str(solved)]) == 0
    assert "Not compared: the published references are of unloaded people" in (solved / "report.md").read_text()


def _markdown_rows(text: str) -> tuple[list[str], list[list[str]]]:
    lines = [l for l in text.splitlines() if l.startswith("| ")]
    split = lambda l: [c.strip() for c in l.strip("|").split(" | ")]
    return split(lines[0]), [split(l) for l in lines[1:]]


@pytest.mark.slow
def test_compare_table_equals_the_summaries(solved, tiny_dir, tmp_path, capsys):
    out = tmp_path / "cmp"
    assert main(["compare", str(solved), str(tiny_dir), "--out", str(out)]) == 0
    summaries = [GaitSolution.load(d).summary for d in (solved, tiny_dir)]

    with open(out / "compare.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["case"] for r in rows] == ["running_3.0", "tiny_3.2"]
    header, md_rows = _markdown_rows((out / "compare.md").read_text())
    assert header == list(rows[0])
    for row, md, s in zip(rows, md_rows, summaries):
        expected = {"speed_mps": s["speed_mps"], "step_length_m": s["step_length_m"],
                    "step_time_s": s["step_time_s"], "objective": s["objective"],
                    "peak_knee_torque_Nm": s["peak_knee_torque_Nm"], "wall_time_s": s["wall_time_s"],
                    **{f"objective_{k}": v for k, v in s["objective_terms"].items()},
                    **{f"peak_grf_{c}_bw": v for c, v in s["peak_grf_bw"].items()}}
        for key, value in expected.items():
            assert float(row[key]) == value, key                          # CSV: exact
            assert float(md[header.index(key)]) == pytest.approx(value, rel=1e-5, abs=1e-12), key
        assert row["converged"] == str(s["converged"])
        assert md[header.index("converged")] == ("yes" if s["converged"] else "**NO**")
    assert [s["converged"] for s in summaries] == [True, False]
    for name in COMPARE_PLOTS:
        assert (out / name).read_bytes()[:8] == PNG_MAGIC
    assert sorted(_links((out / "compare.md").read_text())) == sorted(COMPARE_PLOTS)

    capsys.readouterr()
    assert main(["compare", str(solved), str(tiny_dir), "--out", str(out)]) == 2
    assert "already exists" in capsys.readouterr().err
    assert main(["compare", str(solved), str(tiny_dir), "--out", str(out), "--force"]) == 0


@pytest.mark.slow
def test_overlay_plots_draw_every_case(solved, tiny_dir):
    solutions = load_solutions([solved, tiny_dir])
    ax = plot_knee_torque_overlay(solutions).axes[0]
    assert len(ax.lines) == 3                                   # the cases, then the 50 % marker
    for line, sol in zip(ax.lines, solutions.values()):
        np.testing.assert_array_equal(line.get_ydata(), sol.tau_of("r_knee_flexion"))
        assert line.get_xdata()[0] == 0.0 and line.get_xdata()[-1] == 100.0
    vertical = plot_grf_overlay(solutions).axes[0]
    for line, sol in zip(vertical.lines, solutions.values()):
        np.testing.assert_allclose(line.get_ydata(), sol.grf_N[:, 2] / sol.summary["body_weight_N"])


def test_compare_needs_two_distinct_directories(tiny_dir, tmp_path, capsys):
    assert main(["compare", str(tiny_dir), "--out", str(tmp_path / "c")]) == 2
    assert capsys.readouterr().err == "drake-runner: compare: give at least two results directories\n"
    assert main(["compare", str(tiny_dir), str(tiny_dir), "--out", str(tmp_path / "c")]) == 2
    assert "given twice" in capsys.readouterr().err
    assert not (tmp_path / "c").exists()


def test_thesis_table_beside_a_case(tiny_dir):
    """The thesis's reference values load (examples/thesis_tables.toml) and a case without them
    shows "(—)" beside each of its numbers."""
    from drake_runner.results.thesis import thesis_tables, vs_thesis_markdown

    assert thesis_tables()["running_3.0"]["performance_measure"] == 12168
    row = vs_thesis_markdown({"tiny_3.2": GaitSolution.load(tiny_dir)}).splitlines()[-1]
    assert row.startswith("| tiny_3.2 |") and row.count("(—)") >= 5 and row.endswith("| **NO** |")
