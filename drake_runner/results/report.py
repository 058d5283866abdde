"""The Markdown report of one results directory (``drake-runner report DIR``).

Sections: the case, the gait timing, convergence (stages, work, wall time; the violation report when
not converged), the objective and its terms, peaks (knee torque, GRF per component in N and body
weights), active constraints by group, the impulse balance over the stride (∫F dt against the weight
impulse, :func:`drake_runner.results.physics_checks.impulse_balance`) and links to the plots, which are
regenerated from the trajectory when missing.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from drake_runner.files import check_writable
from drake_runner.results.exports import check_file_target, write_text_atomically
from drake_runner.results.physics_checks import impulse_balance
from drake_runner.results.solution import PLOT_FILES, GaitSolution
from drake_runner.results.summary import SolutionSummary
from drake_runner.results.tables import GRF_COMPONENTS
from drake_runner.validation.reference import SPEED_WINDOW_MPS
from drake_runner.validation.write import validate_solution

REPORT_FILE = "report.md"
GRF_AXES = {"forward": 0, "lateral": 1, "vertical": 2}


@dataclass(frozen=True)
class ReportFiles:
    report: Path
    plots_written: list[Path]


def write_report(directory: str | Path, out: str | Path | None = None, force: bool = False) -> ReportFiles:
    """Write the report of results directory ``directory`` to ``out`` (default DIR/report.md);
    an existing report is refused unless ``force``. Missing plots are written into DIR/plots."""
    directory = Path(directory)
    out = Path(out) if out is not None else directory / REPORT_FILE
    check_file_target(out, force)
    solution = GaitSolution.load(directory)
    if not all((directory / "plots" / name).is_file() for name in PLOT_FILES):
        check_writable(directory / "plots" / PLOT_FILES[0])      # the missing plots are written there
    written = solution.save_plots(directory / "plots", only_missing=True)
    write_text_atomically(out, report_markdown(solution, directory, out))
    return ReportFiles(out, written)


def load_weight_N(summary: SolutionSummary) -> float:
    """The weight of the external loads (N): minus the sum of their vertical forces."""
    return -sum(load.force_N[2] for load in summary.external_loads)


def report_markdown(solution: GaitSolution, directory: Path, report_path: Path) -> str:
    """The report text; plot links are relative to ``report_path``."""
    s = solution.summary
    description = (s.case or {}).get("description")
    parts = [f"# {s.name}\n", f"{description}\n" if description else "",
             f"Results directory: `{directory}`\n",
             _case_section(s), _timing_section(s), _convergence_section(s), _objective_section(s),
             _peaks_section(s), _active_section(s), _impulse_section(solution), _validation_section(solution),
             _plots_section(directory, report_path)]
    return "\n".join(p for p in parts if p)


def _table(header: tuple[str, ...], rows: list[tuple]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def _case_section(s: SolutionSummary) -> str:
    case = s.case or {}
    subject = case.get("subject", {})
    model = case.get("model", {})
    solver = case.get("solver", {})
    rows = [("speed", f"{s.speed_mps:g} m/s"),
            ("subject", f"{_subject(subject)}; model mass {s.total_mass_kg:.2f} kg, "
                        f"body weight {s.body_weight_N:.1f} N")]
    if model:
        rows.append(("model", f"limit set {model['limit_set']}, torque scale {model['torque_scale']:g}, "
                              f"{len(model['joint_limit_overrides_deg'])} joint-limit override(s)"))
    for load in s.external_loads:
        force = ", ".join(f"{f:g}" for f in load.force_N)
        point = ", ".join(f"{p:g}" for p in load.point_m)
        rows.append((f"load `{load.name}`", f"({force}) N at ({point}) m on {load.segment}"))
    rows.append(("discretisation", f"{s.num_control_points} control points per DOF, "
                                   f"{len(s.active_coordinates)} active coordinates"))
    if solver:
        rows.append(("solver", f"{solver['name']}, stages {', '.join(solver['stages']) or 'none'}, feasibility "
                               f"{solver['feasibility_tolerance']:g}, optimality {solver['optimality_tolerance']:g}"))
    return "## Case\n\n" + _table(("field", "value"), rows)


def _subject(subject: dict) -> str:
    stature = f"{subject['stature_m']:g} m" if "stature_m" in subject else "reference stature"
    mass = f"{subject['body_mass_kg']:g} kg" if "body_mass_kg" in subject else "reference mass"
    return f"{stature}, {mass}"


def _timing_section(s: SolutionSummary) -> str:
    rows = [(f"{s.step_length_m:.4f}", f"{s.step_time_s:.4f}", f"{s.support_time_s:.4f}",
             f"{s.flight_time_s:.4f}", f"{s.stride_time_s:.4f}")]
    return "## Gait timing\n\n" + _table(("step length m", "step time s", "support s", "flight s",
                                          "stride s"), rows)


def _convergence_section(s: SolutionSummary) -> str:
    state = "converged" if s.converged else "**NOT CONVERGED**"
    iterations = "not reported" if s.iterations is None else s.iterations
    head = (f"## Convergence\n\n{state}; start: {s.start}; solver iterations: {iterations}; "
            f"evaluations: {s.evaluations}; wall time {s.wall_time_s:.1f} s\n\n")
    rows = [(st.stage, st.solver, "yes" if st.success else "no", st.status,
             "—" if st.iterations is None else st.iterations, st.evaluations,
             f"{st.wall_time_s:.1f}", f"{st.objective:.6g}", f"{st.max_violation:.3g}")
            for st in s.stages]
    text = head + (_table(("stage", "solver", "success", "status", "iterations", "evaluations", "wall s",
                           "objective", "max violation"), rows) if rows else "no solver stage ran\n")
    if not s.converged and s.violation_report:
        text += f"\n```\n{s.violation_report}\n```\n"
    return text


def _objective_section(s: SolutionSummary) -> str:
    total = s.objective
    rows = [(term, f"{value:.6g}", f"{100 * value / total:.1f} %" if total else "—")
            for term, value in s.objective_terms.items()]
    rows.append(("**total**", f"{total:.6g}", "100 %"))
    return "## Objective\n\n" + _table(("term", "value", "share"), rows)


def _peaks_section(s: SolutionSummary) -> str:
    rows = [("knee flexion torque, either knee", f"{s.peak_knee_torque_Nm:.2f} N·m", "—")]
    rows += [(f"{c} GRF", f"{getattr(s.peak_grf_N, c):.1f} N", f"{getattr(s.peak_grf_bw, c):.4f}") for c in GRF_COMPONENTS]
    return ("## Peaks over the stride\n\nLargest magnitudes (for the vertical GRF: its largest upward value).\n\n"
            + _table(("quantity", "value", "body weights"), rows))


def _active_section(s: SolutionSummary) -> str:
    active = s.active_constraints
    if not active:
        return "## Active constraints\n\nno inequality at a bound\n"
    rows = sorted(active.items(), key=lambda kv: -kv[1])
    return ("## Active constraints\n\nInequality rows at a bound (within 1e-4, scaled units), by group; "
            f"{sum(active.values())} in all.\n\n" + _table(("group", "active rows"), rows))


def _impulse_section(solution: GaitSolution) -> str:
    s = solution.summary
    loads_N = load_weight_N(s)
    weight_N = s.body_weight_N + loads_N
    span_s = float(solution.t_s[-1] - solution.t_s[0])
    balance = impulse_balance(solution.t_s, solution.grf_N, weight_N)
    integral = np.trapezoid(solution.grf_N, solution.t_s, axis=0)
    rows = [(axis, f"{integral[i]:.3f}", f"{weight_N * span_s if axis == 'vertical' else 0.0:.3f}",
             f"{getattr(balance, axis):.5f}", "1" if axis == "vertical" else "0")
            for axis, i in GRF_AXES.items()]
    worst = max(abs(balance.vertical - 1.0), abs(balance.forward), abs(balance.lateral))
    return (f"## Impulse balance over the stride\n\nOver a periodic stride the ground must carry the weight "
            f"m g + loads = {s.body_weight_N:.2f} + {loads_N:.2f} = {weight_N:.2f} N for "
            f"T = {span_s:.4f} s and give no net horizontal impulse. Worst deviation: "
            f"{100 * worst:.2f} % of the weight impulse.\n\n"
            + _table(("axis", "∫F dt N·s", "expected N·s", "∫F dt / (W T)", "expected"), rows))


def _validation_section(solution: GaitSolution) -> str:
    s = solution.summary
    radius_m = float((s.case or {}).get("settings", {}).get("path_radius_m", math.inf))
    if s.external_loads or s.motion not in SPEED_WINDOW_MPS or math.isfinite(radius_m):
        return ("## Human-likeness\n\nNot compared: the published references are of unloaded people "
                "walking or running straight on the level.\n")
    table = validate_solution(solution).markdown().replace("# Validation", "## Human-likeness: validation", 1)
    return table + "\n`drake-runner validate DIR` writes this table as CSV and the curve overlays.\n"


def _plots_section(directory: Path, report_path: Path) -> str:
    links = []
    for name in PLOT_FILES:
        target = os.path.relpath((directory / "plots" / name).absolute(), report_path.absolute().parent)
        links.append(f"![{name[:-4].replace('_', ' ')}]({Path(target).as_posix()})")
    return "## Plots\n\n" + "\n\n".join(links) + "\n"
