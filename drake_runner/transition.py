"""The walk–run transition (issue 18 item 3): a walking and a running case, both with free step
time, each solved over the same speeds (two ``sweep``s, one after the other: by default one chain
per gait, cold at the end of the range nearest the case's own speed, then warm-started from each
converged neighbour), and their costs per distance compared.

The cost compared is the one both problems minimise (at the default power 2), the activation effort
Σ_j a_j² of the measured strength's torque generators integrated over a step (trapezoidal rule on
each problem's grid, the effort's own quadrature) per metre travelled (s/m), recomputed for every
solution by the same code whatever its case's goal weights; running's strike-impulse term, which walking has not, is left out
and reported with the solution. Beside it, the positive joint work per kilogram and metre
(J kg⁻¹ m⁻¹: Σ_j ∫ max(τ_j q̇_j, 0) dt over a step at the 250 Hz output), a mechanical cost that
does not depend on the effort's form.

The predicted transition speed is where running's effort per metre falls below walking's: the
first speed interval, among speeds where both gaits converged, across which their difference
changes sign, by linear interpolation. If walking has no solution above some speed while running
does, that is reported too (a walker cannot go faster there). Results: ``OUT/walking/`` and
``OUT/running/`` (the sweeps' results directories and tables), ``OUT/transition.csv``, ``.md`` and
``.png``; existing results are refused unless ``force``.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

import numpy as np

from drake_runner.case import GaitCase
from drake_runner.costs.activation import ActivationEffort
from drake_runner.errors import FieldError, InputError
from drake_runner.model.strength import CALIBRATIONS
from drake_runner.results.exports import check_file_target, write_text_atomically
from drake_runner.results.figures import new_figure, save_png
from drake_runner.results.solution import GaitSolution
from drake_runner.results.tables import csv_text, markdown_table
from drake_runner.sweep import SweepCase, run_sweep, sweep_param
from drake_runner.validation.reference import REFERENCE_DIR, Study, pooled
from drake_runner.validation.write import validate_solution

GAITS = ("walking", "running")
FILES = ("transition.csv", "transition.md", "transition.png")
PUBLISHED = REFERENCE_DIR / "transition.toml"
PUBLISHED_IDS = {"preferred_transition_speed_mps": "preferred (PTS)",
                 "energetically_optimal_transition_speed_mps": "energetically optimal (EOTS)"}


@dataclass(frozen=True)
class GaitCost:
    """One gait at one speed: whether it converged, the timing it chose and its costs per distance."""

    gait: str
    speed_mps: float
    converged: bool
    directory: str
    step_length_m: float = math.nan
    cadence_steps_per_min: float = math.nan
    effort_per_m: float = math.nan             # Σ a² · s per metre (s/m)
    positive_work_J_per_kg_m: float = math.nan
    published: tuple[str, ...] = ()            # "mean ± SD (z)" of people's step length and cadence at the speed
    error: str = ""

    def row(self) -> dict:
        step, cadence = self.published or ("", "")
        return {"gait": self.gait, "speed_mps": self.speed_mps, "converged": self.converged,
                "step_length_m": self.step_length_m, "published_step_length_m": step,
                "cadence_steps_per_min": self.cadence_steps_per_min, "published_cadence": cadence,
                "effort_per_m": self.effort_per_m, "positive_work_J_per_kg_m": self.positive_work_J_per_kg_m,
                "dir": self.directory, "error": self.error}


@dataclass(frozen=True)
class TransitionResult:
    """Both gaits' costs over the speeds, and the predicted transition speed (None: no crossing)."""

    costs: tuple[GaitCost, ...]
    transition_speed_mps: float | None
    finding: str

    def of(self, gait: str) -> list[GaitCost]:
        return sorted((c for c in self.costs if c.gait == gait), key=lambda c: c.speed_mps)


def effort_per_metre(solution: GaitSolution) -> float:
    """∫ Σ a² dt over the solved step per metre of it (s/m), on the grid of the solution's own
    (realized) case; a ``FieldError`` when its strength has no activations (a table of limits)."""
    from drake_runner.study import GaitStudy

    study = GaitStudy(solution.case())
    if study.problem.strength is None:
        raise FieldError("strength", study.case.strength, 'the transition compares activation efforts: '
                         'strength = "measured"')
    effort = ActivationEffort(study.problem.strength.actuation)
    value, _ = effort.value_and_gradient(study.problem.evaluator, solution.x, False)
    return float(value) / float(solution.summary.step_length_m)


def positive_work_per_kg_metre(solution: GaitSolution) -> float:
    """Σ_j ∫ max(τ_j q̇_j, 0) dt of the joints over the solved step, per kilogram of body and metre
    (J kg⁻¹ m⁻¹); q̇ by central differences of the output samples."""
    k = solution.step_samples()
    t = solution.t_s[k]
    qdot = np.gradient(solution.q[k][:, [solution.position_names.index(n) for n in solution.tau_joint_names]], t,
                       axis=0)
    power_W = np.maximum(solution.tau[k] * qdot, 0.0).sum(axis=1)
    work_J = float(np.sum(0.5 * (power_W[1:] + power_W[:-1]) * np.diff(t)))
    return work_J / (float(solution.summary.total_mass_kg) * float(solution.summary.step_length_m))


def gait_cost(gait: str, case: SweepCase) -> GaitCost:
    """The costs of one solved sweep value (its results directory), or why there are none."""
    base = dict(gait=gait, speed_mps=float(case.value), directory=str(case.directory))
    if not case.converged:
        return GaitCost(converged=False, error=case.error or "not converged", **base)
    solution = GaitSolution.load(case.directory)
    return GaitCost(converged=True, step_length_m=float(solution.summary.step_length_m),
                    cadence_steps_per_min=60.0 / solution.step_time_s, effort_per_m=effort_per_metre(solution),
                    positive_work_J_per_kg_m=positive_work_per_kg_metre(solution),
                    published=published_timing(solution), **base)


def published_timing(solution: GaitSolution) -> tuple[str, str]:
    """People's step length and cadence at the solution's speed and load ("mean ± SD (z = …)",
    pooled as ``validate`` pools them; "" where no source is near)."""
    rows = {r.measure: r for r in validate_solution(solution).rows}
    cells = []
    for measure in ("step_length_m", "cadence_steps_per_min"):
        r = rows.get(measure)
        cells.append("" if r is None or r.reference is None
                     else f"{r.reference.mean:.3g} ± {r.reference.sd:.2g} (z = {r.z:+.1f})")
    return tuple(cells)


def transition_speed(walking: list[GaitCost], running: list[GaitCost],
                     cost: str = "effort_per_m") -> tuple[float | None, str]:
    """Where running's ``cost`` per metre (a ``GaitCost`` field: the effort, or the positive joint
    work) falls below walking's (linear interpolation within the first interval of speeds both
    converged at across which the difference changes sign), and a sentence saying what was found."""
    walk = {c.speed_mps: getattr(c, cost) for c in walking if c.converged}
    run = {c.speed_mps: getattr(c, cost) for c in running if c.converged}
    both = sorted(set(walk) & set(run))
    difference = [run[v] - walk[v] for v in both]
    limit = _walking_limit(walking, running)
    for (v0, d0), (v1, d1) in zip(zip(both, difference), zip(both[1:], difference[1:])):
        if d0 > 0.0 >= d1:
            v = v0 + (v1 - v0) * d0 / (d0 - d1)
            return v, f"running becomes cheaper than walking at {v:.2f} m/s (between {v0:g} and {v1:g} m/s){limit}"
    if both and difference[0] <= 0.0:
        return None, f"running is already cheaper at {both[0]:g} m/s, the slowest speed both gaits reached{limit}"
    if both:
        return None, f"walking stays cheaper up to {both[-1]:g} m/s, the fastest speed both gaits reached{limit}"
    return None, f"no speed at which both gaits converged{limit}"


def _walking_limit(walking: list[GaitCost], running: list[GaitCost]) -> str:
    """'; walking has no solution from v m/s on' when every walking speed from some v up failed
    while running converged there."""
    failed = [c.speed_mps for c in walking if not c.converged]
    reached = [c.speed_mps for c in walking if c.converged]
    ran = {c.speed_mps for c in running if c.converged}
    if failed and (not reached or min(failed) > max(reached)) and min(failed) in ran:
        return f"; walking has no solution from {min(failed):g} m/s on, where running has"
    return ""


def published_transition_speeds(path: Path = PUBLISHED) -> dict[str, tuple[float, float, int, list[Study]]]:
    """{id: (mean, SD, n, studies)} of the pooled entries of ``path`` (``models/validation/transition.toml``),
    each id's studies taken as one population (``validation.reference.pooled``)."""
    entries = tomllib.loads(Path(path).read_text()).get("measure", [])
    out = {}
    for key in PUBLISHED_IDS:
        # the measure is itself a speed: recorded as the study's speed too
        studies = [Study(id=key, speed_mps=float(e["mean"]), mean=float(e["mean"]), sd=float(e["sd"]), n=int(e["n"]),
                         citation=e["citation"], population=e.get("population", ""))
                   for e in entries if e["id"] == key and e.get("pooled", True)]
        if studies:
            out[key] = (*pooled(studies), studies)
    return out


def published_comparison(speed_mps: float | None) -> str:
    """Markdown lines: the predicted transition speed beside each pooled published one (mean ± SD,
    n, z-score, inside ±2 SD?) and their sources."""
    lines = ["| published | mean ± SD (m/s) | n | studies | predicted − mean | z | inside ±2 SD |",
             "|---|---|---|---|---|---|---|"]
    for key, (mean, sd, n, studies) in published_transition_speeds().items():
        cites = "; ".join(sorted({s.citation for s in studies}))
        if speed_mps is None:
            lines.append(f"| {PUBLISHED_IDS[key]} | {mean:.2f} ± {sd:.2f} | {n} | {cites} | — | — | — |")
            continue
        z = (speed_mps - mean) / sd
        lines.append(f"| {PUBLISHED_IDS[key]} | {mean:.2f} ± {sd:.2f} | {n} | {cites} | {speed_mps - mean:+.2f} | "
                     f"{z:+.2f} | {'yes' if abs(z) <= 2 else '**no**'} |")
    return "\n".join(lines)


def check_transition_cases(walking: GaitCase, running: GaitCase) -> None:
    """Each case of its gait, with free timing, measured strength and the activation effort Σ a²
    (``FieldError``/``InputError``)."""
    for case, gait in ((walking, "walking"), (running, "running")):
        if case.motion != gait:
            raise InputError(f"the {gait} case {case.name!r} has motion = {case.motion!r}; expected {gait!r}")
        if not case.settings.free_timing:
            raise FieldError("free_timing", False, f"the {gait} case {case.name!r}: the transition compares "
                             "gaits that choose their own step (free_timing = true)")
        if case.strength not in CALIBRATIONS:
            raise FieldError("strength", case.strength, f"the {gait} case {case.name!r}: the transition compares "
                             f"activation efforts (strength one of {', '.join(CALIBRATIONS)})")
        if case.settings.effort not in ("auto", "activation") or case.settings.activation_exponent != 2.0:
            raise FieldError("effort", case.settings.effort, f"the {gait} case {case.name!r} (activation_exponent "
                             f"{case.settings.activation_exponent:g}): the transition compares the activation effort "
                             "Σ a² both problems minimise (effort = \"auto\" or \"activation\", exponent 2)")


def _from_nearest_end(speeds_mps, case_speed_mps: float) -> list[float]:
    """The speeds in order, starting at the end of their range nearest the case's own speed (where
    its nominal timing fits): a chain's cold start there, its warm starts walking away from it."""
    ordered = sorted(float(v) for v in speeds_mps)
    return ordered[::-1] if abs(ordered[-1] - case_speed_mps) < abs(ordered[0] - case_speed_mps) else ordered


def run_transition(walking: GaitCase, running: GaitCase, speeds_mps, out_dir: str | Path, *,
                   jobs: int = 1, force: bool = False, log: TextIO | None = None) -> TransitionResult:
    """Solve both cases at every speed (module docstring) and write the comparison under ``out_dir``.
    ``jobs``: chains per gait (default one: every speed but the first a warm start from its neighbour)."""
    check_transition_cases(walking, running)
    out_dir = Path(out_dir)
    for name in FILES:
        check_file_target(out_dir / name, force)
    params = {gait: sweep_param(case, "speed_mps", _from_nearest_end(speeds_mps, case.settings.speed_mps))
              for gait, case in zip(GAITS, (walking, running))}
    costs = []
    for gait, case in zip(GAITS, (walking, running)):
        solved = run_sweep(case, params[gait], out_dir / gait, jobs=jobs, force=force, log=log)
        costs += [gait_cost(gait, c) for c in solved]
    result = TransitionResult(tuple(costs), *transition_speed(
        [c for c in costs if c.gait == "walking"], [c for c in costs if c.gait == "running"]))
    write_transition(result, out_dir, walking, running, force=force)
    return result


def write_transition(result: TransitionResult, out_dir: Path, walking: GaitCase, running: GaitCase,
                     force: bool = False) -> list[Path]:
    """``transition.csv`` (one row per gait and speed), ``transition.md`` (the table and the
    finding) and ``transition.png`` (effort and positive work per metre against speed)."""
    rows = [c.row() for gait in GAITS for c in result.of(gait)]
    csv_path, md_path, png_path = (out_dir / name for name in FILES)
    for path in (csv_path, md_path, png_path):
        check_file_target(path, force)
    write_text_atomically(csv_path, csv_text(rows))
    by_work = transition_speed(result.of("walking"), result.of("running"), "positive_work_J_per_kg_m")[1]
    write_text_atomically(md_path, f"# Walk–run transition: {walking.name} and {running.name}\n\n"
                                   f"**{result.finding}.**\n\nBy the positive joint work per kg and metre "
                                   f"instead (not the goal the problems minimise): {by_work}.\n\nCost per distance: the activation effort ∫Σa² dt per "
                                   f"metre (s/m) both problems minimise, and the positive joint work per kg and metre "
                                   f"(drake_runner.transition).\n\n{markdown_table(rows)}\n\n"
                                   f"## Against published human transition speeds (models/validation/transition.toml)\n\n"
                                   f"{published_comparison(result.transition_speed_mps)}\n")
    save_png(plot_transition(result), png_path)
    return [csv_path, md_path, png_path]


def plot_transition(result: TransitionResult):
    """Both gaits' effort per metre (left) and positive joint work per kg and metre (right) against
    speed; converged points filled, the predicted transition speed marked."""
    fig, (left, right) = new_figure(1, 2, figsize=(10, 4))
    for gait, colour in zip(GAITS, ("tab:blue", "tab:red")):
        points = [c for c in result.of(gait) if c.converged]
        for ax, value in ((left, "effort_per_m"), (right, "positive_work_J_per_kg_m")):
            ax.plot([c.speed_mps for c in points], [getattr(c, value) for c in points], "o-", color=colour, label=gait)
    for ax, label in ((left, "activation effort per metre ∫Σa² dt / d (s/m)"),
                      (right, "positive joint work (J kg⁻¹ m⁻¹)")):
        if result.transition_speed_mps is not None:
            ax.axvline(result.transition_speed_mps, color="k", ls="--", lw=1,
                       label=f"transition {result.transition_speed_mps:.2f} m/s")
        ax.set_xlabel("speed (m/s)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend()
    fig.suptitle(result.finding, fontsize=9)
    fig.tight_layout()
    return fig
