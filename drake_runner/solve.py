"""The seeds' two-stage solve: a feasible point under a constant objective, then the optimum from it.

SNOPT by default, IPOPT selectable, both from the drake wheel; each stage solves the problem's
transcription for its solver (``drake_runner.transcription``: IPOPT's with goals has the joint torques
and goal residuals as variables). Progress (stage and solver, evaluation count, objective, worst
violation, elapsed) is printed at most once per ``progress_period_s``.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import sys
import tempfile
import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.solvers import IpoptSolver, SnoptSolver, SolverOptions

from drake_runner.constraints.base import Violation
from drake_runner.dynamics.grid_evaluator import DEFAULT_DERIVATIVES, DERIVATIVES
from drake_runner.errors import InputError
from drake_runner.problem import PredictionProblem, format_violation_report
from drake_runner.transcription import transcribe

SOLVERS = ("snopt", "ipopt")
# without the goals (a feasible point); with them but without measured strength limits (a problem
# that has them: its cold start's first dynamic stage); the whole problem
STAGES = ("feasible", "relaxed", "optimal")
# What the exit codes mean (IPOPT 3.14's SolverReturn, as drake 1.51 reports it; SNOPT 7's INFO).
IPOPT_STATUS = {0: "success", 1: "iteration limit", 2: "CPU time limit", 3: "wall time limit",
                4: "stopped at tiny step", 5: "acceptable point", 6: "local infeasibility",
                7: "user stop", 8: "feasible point found", 9: "diverging iterates",
                10: "restoration failure", 11: "error in step computation", 12: "invalid number",
                13: "too few degrees of freedom", 14: "invalid option", 15: "out of memory",
                16: "internal error", 17: "unassigned"}
SNOPT_INFO = {1: "optimality conditions satisfied", 2: "feasible point found",
              3: "requested accuracy could not be achieved", 11: "infeasible linear constraints",
              12: "infeasible linear equalities", 13: "nonlinear infeasibilities minimized",
              14: "infeasibilities minimized", 15: "infeasible linear constraints in QP subproblem",
              21: "unbounded objective", 22: "constraint violation limit reached", 31: "iteration limit reached",
              32: "major iteration limit reached", 33: "the superbasics limit is too small", 34: "time limit reached",
              41: "current point cannot be improved", 42: "singular basis",
              43: "cannot satisfy the general constraints", 44: "ill-conditioned null-space basis"}


@dataclass(frozen=True)
class SolveOptions:
    solver: str = "snopt"
    feasibility_tolerance: float = 1e-6
    optimality_tolerance: float = 1e-4
    max_iterations: int = 3000
    stages: tuple[str, ...] = ("feasible", "optimal")
    time_limit_s: float = math.inf   # wall-time limit of each stage (IPOPT max_wall_time, SNOPT Time limit)
    polish: bool = False             # IPOPT's unconverged optimal stage → a SNOPT "polish" stage from its point
    progress_period_s: float = 2.0
    verbose: bool = True
    extra: tuple[tuple[str, object], ...] = ()   # raw solver options, e.g. (("Hessian full memory", 1),)
    derivatives: str = DEFAULT_DERIVATIVES   # the dynamics' Jacobians: "autodiff" (Drake) or "analytic" (Pinocchio)
    label: str = ""                  # the stages' name in progress and reports (e.g. "kinematic warm-up"); default their kind

    def __post_init__(self):
        if self.solver not in SOLVERS:
            raise InputError(f"solver = {self.solver!r}: allowed values are {', '.join(SOLVERS)}")
        if not self.time_limit_s > 0:
            raise InputError(f"time_limit_s = {self.time_limit_s}: must be > 0 s")
        for s in self.stages:
            if s not in STAGES:
                raise InputError(f"stages contains {s!r}: allowed stages are {', '.join(map(repr, STAGES))}")
        if self.derivatives not in DERIVATIVES:
            raise InputError(f"derivatives = {self.derivatives!r}: allowed values are {', '.join(DERIVATIVES)}")


@dataclass
class StageReport:
    """One solver stage. ``iterations`` is the solver's own count (IPOPT); SNOPT through pydrake
    does not expose it, so it is None there and ``evaluations`` (distinct iterates whose dynamics
    were evaluated, line-search trials included) is the measure of work."""

    stage: str
    solver: str
    success: bool
    status: str
    iterations: int | None
    evaluations: int
    wall_time_s: float
    objective: float
    max_violation: float
    dynamics_time_s: float = 0.0   # part of wall_time_s spent evaluating dynamics and derivatives


@dataclass
class SolveResult:
    x: np.ndarray
    converged: bool
    stages: list[StageReport] = field(default_factory=list)
    violations: list[Violation] = field(default_factory=list)
    wall_time_s: float = 0.0

    @property
    def iterations(self) -> int | None:
        """Sum of the iteration counts the solvers report (IPOPT); 0 without stages, None when
        only SNOPT (which reports none through pydrake) ran."""
        counts = [s.iterations for s in self.stages if s.iterations is not None]
        return sum(counts) if counts or not self.stages else None

    @property
    def evaluations(self) -> int:
        return sum(s.evaluations for s in self.stages)


def stage_tag(stage: str, solver: str) -> str:
    """How progress names a stage: its own name and the solver that runs it, "[optimal · IPOPT]"."""
    return f"[{stage} · {solver.upper()}]"


class _Progress:
    """A line at most every ``progress_period_s``: the stage and its solver, the evaluation count
    (pydrake exposes neither solver's iteration count while it runs: IPOPT's and SNOPT's logs are
    written only at the end), objective, worst violation and elapsed time; with a time limit, the
    time left to it (no ETA otherwise: a nonlinear solve's remaining work is not known)."""

    def __init__(self, problem: PredictionProblem, stage: str, options: SolveOptions, kind: str):
        self.problem, self.stage, self.options, self.kind = problem, stage, options, kind
        self.t0 = time.perf_counter()
        self.last = -np.inf

    def __call__(self, x):
        now = time.perf_counter()
        if not self.options.verbose or now - self.last < self.options.progress_period_s:
            return
        self.last = now
        v = self.problem.violations(x, tol=0.0)
        worst = f"{v[0].amount:.2e} ({v[0].group}: {v[0].label})" if v else "0"
        obj = sum(self.problem.objective_terms(x).values()) if self.kind != "feasible" else 0.0
        elapsed = now - self.t0
        limit = self.options.time_limit_s
        left = f", ≤ {limit - elapsed:.0f} s to its time limit" if math.isfinite(limit) else ""
        print(f"  {stage_tag(self.stage, self.options.solver)} evaluation {self.problem.evaluator.num_evaluations:5d}  "
              f"objective {obj:12.5g}{self.problem.progress_note(x)}  max violation {worst}  "
              f"elapsed {elapsed:6.1f} s{left}", file=sys.stderr, flush=True)


def _configure(options: SolveOptions, log_path: str):
    opts = SolverOptions()
    if options.solver == "snopt":
        sid = SnoptSolver().solver_id()
        opts.SetOption(sid, "Major feasibility tolerance", options.feasibility_tolerance)
        opts.SetOption(sid, "Major optimality tolerance", options.optimality_tolerance)
        opts.SetOption(sid, "Major iterations limit", options.max_iterations)
        opts.SetOption(sid, "Iterations limit", 100000)
        if math.isfinite(options.time_limit_s):
            opts.SetOption(sid, "Time limit", options.time_limit_s)
        for key, value in options.extra:
            opts.SetOption(sid, key, value)
        return SnoptSolver(), opts
    sid = IpoptSolver().solver_id()
    opts.SetOption(sid, "tol", options.optimality_tolerance)
    opts.SetOption(sid, "constr_viol_tol", options.feasibility_tolerance)
    opts.SetOption(sid, "max_iter", options.max_iterations)
    # IPOPT relaxes every bound by 1e-8 (relative) while it iterates; the joint limits are bounds on
    # the control points and must hold exactly in the result, so project the final point back.
    opts.SetOption(sid, "honor_original_bounds", "yes")
    if math.isfinite(options.time_limit_s):
        opts.SetOption(sid, "max_wall_time", options.time_limit_s)
    # Stop at a point that stays acceptable (10× the tolerances) for 10 iterations: on the running
    # problem IPOPT's quasi-Newton tail otherwise creeps for minutes at < 0.1 % objective change.
    opts.SetOption(sid, "acceptable_tol", 10 * options.optimality_tolerance)
    opts.SetOption(sid, "acceptable_constr_viol_tol", 10 * options.feasibility_tolerance)
    opts.SetOption(sid, "acceptable_iter", 10)
    # Drake's IPOPT factorises with SPRAL. Its default "matching" scaling re-runs the symbolic analysis
    # at every factorisation; Ruiz equilibration keeps one analysis (the same optimum; the running
    # cold start's time is in docs/results.md, measured by benchmarks/running.py).
    opts.SetOption(sid, "spral_scaling", "ruiz")
    opts.SetOption(sid, "print_level", 0)
    opts.SetOption(sid, "output_file", log_path)
    opts.SetOption(sid, "file_print_level", 3)
    for key, value in options.extra:
        opts.SetOption(sid, key, value)
    return IpoptSolver(), opts


def _iterations(log_path: str, solver: str) -> int | None:
    """IPOPT's iteration count from its output file; None for SNOPT (see ``StageReport``)."""
    if solver != "ipopt":
        return None
    with open(log_path, errors="replace") as f:
        hits = re.findall(r"Number of Iterations\.+:\s+(\d+)", f.read())
    return int(hits[-1]) if hits else None


def solve(problem: PredictionProblem, x0: np.ndarray, options: SolveOptions = SolveOptions()) -> SolveResult:
    """Run the requested stages from ``x0``; each stage starts where the previous one ended. With
    ``options.polish`` an unconverged last "optimal" stage of IPOPT is followed by a "polish"
    stage: SNOPT's active-set SQP from IPOPT's last point (same tolerances and time limit, the
    default iteration limit, no raw options)."""
    result = SolveResult(x=np.asarray(x0, dtype=float).copy(), converged=False)
    problem.evaluator.derivatives = options.derivatives
    t_start = time.perf_counter()
    for stage in options.stages:
        _run_stage(problem, result, stage, options)
        if not result.stages[-1].success and stage == "feasible" and result.violations:
            break
    if not result.stages:    # nothing solved: the report is of the start
        result.violations = problem.violations(result.x, tol=options.feasibility_tolerance * 10)
    result.converged = bool(result.stages and result.stages[-1].success and not result.violations)
    if (options.polish and not result.converged and options.solver == "ipopt"
            and result.stages and result.stages[-1].stage == "optimal"):
        polish = dataclasses.replace(options, solver="snopt", max_iterations=SolveOptions.max_iterations, extra=())
        _run_stage(problem, result, "polish", polish)
        result.converged = result.stages[-1].success and not result.violations
    if options.verbose and not result.converged:
        print(format_violation_report(result.violations), file=sys.stderr, flush=True)
    result.wall_time_s = time.perf_counter() - t_start
    return result


def _run_stage(problem: PredictionProblem, result: SolveResult, stage: str, options: SolveOptions) -> None:
    """One solver run from ``result.x``: "feasible" without the goals, "relaxed" with them but
    without measured strength limits, "optimal"/"polish" the whole problem; appends its
    ``StageReport`` and updates ``result.x`` and ``result.violations``."""
    evaluator = problem.evaluator
    if stage == "relaxed":
        if problem.strength is None:
            raise InputError("stage 'relaxed' relaxes measured strength limits: this problem has none")
        problem = problem.relaxed()
    prog, xvars = transcribe(problem, options.solver, with_goals=(stage != "feasible"), x0=result.x)
    name = options.label or stage
    prog.AddVisualizationCallback(_Progress(problem, name, options, stage), xvars)
    fd, log_path = tempfile.mkstemp(suffix=f".{options.solver}.log")
    os.close(fd)
    solver, opts = _configure(options, log_path)
    evals0, dyn0 = evaluator.num_evaluations, evaluator.dynamics_time_s
    t0 = time.perf_counter()
    try:
        out = solver.Solve(prog, None, opts)     # from the program's initial guess (x0 and its torques)
        iterations = _iterations(log_path, options.solver)
    finally:                                     # also on Ctrl-C: leave no solver log behind
        os.unlink(log_path)
    wall = time.perf_counter() - t0
    x_stage = np.asarray(out.GetSolution(xvars), dtype=float)
    # A solver stopped before its first iterate (e.g. a time limit) may return NaN: keep the start.
    x = x_stage if np.all(np.isfinite(x_stage)) else result.x
    details = out.get_solver_details()
    status = (f"SNOPT info {details.info} ({SNOPT_INFO.get(details.info, 'see the SNOPT manual')})"
              if options.solver == "snopt"
              else f"IPOPT status {details.status} ({IPOPT_STATUS.get(details.status, 'unknown')})")
    violations = problem.violations(x, tol=options.feasibility_tolerance * 10)
    report = StageReport(name, options.solver, bool(out.is_success()), status,
                         iterations,
                         evaluator.num_evaluations - evals0, wall,
                         sum(problem.objective_terms(x).values()),
                         violations[0].amount if violations else 0.0,
                         evaluator.dynamics_time_s - dyn0)
    result.stages.append(report)
    if options.verbose:
        print(f"  {stage_tag(name, options.solver)} {status}: success={report.success} iterations={report.iterations} "
              f"evaluations={report.evaluations} wall={wall:.1f} s (dynamics {report.dynamics_time_s:.1f} s) "
              f"objective={report.objective:.6g} "
              f"max violation={report.max_violation:.2e}", file=sys.stderr, flush=True)
    result.x, result.violations = x, violations
