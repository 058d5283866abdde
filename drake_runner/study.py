"""``GaitStudy`` (Moco's vocabulary): a case → the step problem → solve → ``GaitSolution``.

The CLI's ``solve`` command and scripts/notebooks use this one code path::

    from drake_runner.case import load_case
    from drake_runner.study import GaitStudy

    case = load_case("examples/cases/running_3.0.toml").with_settings(speed_mps=3.2)
    solution = GaitStudy(case).solve()          # cold start from the kinematic template
    solution.save("results/running_3.2")
    faster = GaitStudy(case.with_settings(speed_mps=3.5)).solve(x0=solution)   # warm start
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from drake_runner.case import GaitCase, load_case
from drake_runner.errors import InputError
from drake_runner.gait.path import RunningPath
from drake_runner.results.solution import GaitSolution
from drake_runner.solve import SolveOptions, solve

FIT_SAMPLES_PER_CONTROL_POINT = 10
# What a free-timing solve chooses (the validation's measure ids): one time scale sets the step time,
# hence the cadence and the step length at the speed, and the contact and flight times with it; the
# duty factor stays the nominal one.
TIME_SCALE_CHOOSES = ("step_time_s", "step_length_m", "cadence_steps_per_min", "contact_time_s", "flight_time_s")
# The last stage of a ``grid_first`` cold start: the whole problem, the output samples' rows included.
OUTPUT_STAGE = "at the output samples"
WARM_START_RATE_HZ = 4000.0   # resampling of a warm-start solution: linear interpolation error ~1e-7 rad


def _straightened(solution: GaitSolution, path: RunningPath) -> np.ndarray:
    """The solution's positions with the pelvis unrolled from its running line ``path`` (as they
    are on a straight one)."""
    q = np.array(solution.q, dtype=float)
    ix, iy, iyaw = (solution.position_names.index(n) for n in ("base_x", "base_y", "base_yaw"))
    q[:, ix], q[:, iy], q[:, iyaw] = path.unroll(q[:, ix], q[:, iy], q[:, iyaw])
    return q


class GaitStudy:
    def __init__(self, case: GaitCase | str | Path):
        self.case = case if isinstance(case, GaitCase) else load_case(case)
        self.model = self.case.build_model()
        self.gait = self.case.build_gait(self.model)

    @classmethod
    def of(cls, solution: GaitSolution) -> "GaitStudy":
        """The study a saved solution came from (rebuilt from the case in its summary)."""
        return cls(solution.case())

    @property
    def problem(self):
        return self.gait.problem

    def _fit_times(self) -> np.ndarray:
        ev = self.problem.evaluator
        dense = np.linspace(0.0, ev.motion.duration_s, FIT_SAMPLES_PER_CONTROL_POINT * ev.num_control_points)
        return np.union1d(ev.grid.times_s[ev.grid.base_samples], dense)

    def _fit(self, times_s: np.ndarray, q: np.ndarray, time_scale: float = 1.0) -> np.ndarray:
        """x of the spline through q at the (nominal) times; with free timing, the time scale last."""
        ev = self.problem.evaluator
        P = ev.motion.fit(times_s, q[:, ev.active]).ravel()
        return np.r_[P, time_scale] if ev.time_scaled else P

    def initial_guess(self) -> np.ndarray:
        """The cold start: the kinematic template of the gait timing fitted to this problem's spline."""
        times = self._fit_times()
        return self._fit(times, self.gait.template(times))

    def kinematic_warm_up(self, progress: bool = True):
        """The cold start's first stage: the template made kinematically exact (footprints, no
        slip at strike, clearance, symmetry, joint limits) by the nearest motion to it, without
        dynamics (SNOPT). Returns its ``SolveResult``."""
        ev = self.problem.evaluator
        q_reference = self.gait.template(ev.grid.times_s)
        problem = self.gait.kinematic_problem(q_reference[:, ev.active])
        options = SolveOptions(solver="snopt", stages=("optimal",), verbose=progress,
                               derivatives=self.case.solver.derivatives, label="kinematic warm-up")
        return solve(problem, self.initial_guess(), options)

    def warm_start_from(self, solution: GaitSolution) -> np.ndarray:
        """Control points from a previous solution: its x as is when it solved the same spline
        (same step time, control points and active set), else its q(t) refitted here (its first
        step for a step problem, its stride for a stride problem), time-scaled to this step time,
        base_x scaled by the step-length ratio (both start with the right heel at x = 0) and, for a
        stride, unrolled from the solution's running line and rolled onto this one's. With free
        timing the time scale starts at the solution's step time (within its bounds), so its motion
        is kept as it is where it can be."""
        ev = self.problem.evaluator
        timing = self.gait.timing
        scale = 1.0
        if ev.time_scaled:
            lo, hi = self.gait.spec.time_scale_range
            scale = min(max(solution.step_time_s / timing.step_time_s, lo), hi)
        previous = GaitStudy.of(solution) if solution.has_case else None
        path = previous.gait.path if previous is not None else RunningPath()
        x = solution.x
        if previous is not None and len(x) != previous.problem.num_variables:
            raise InputError(f"warm start from {solution.summary.name}: its summary.json x has {len(x)} values, "
                             f"the problem of its case {previous.problem.num_variables} (a damaged file? solve again)")
        same = (len(x) == ev.num_variables
                and solution.summary.num_control_points == ev.num_control_points
                and solution.summary.active_coordinates == [self.model.position_names[i] for i in ev.active]
                and abs(solution.step_time_s - timing.step_time_s) <= 1e-12 * timing.step_time_s
                and path == self.gait.path)
        if same:
            return x.copy()
        if list(solution.position_names) != list(self.model.position_names):
            raise InputError("warm start: the solution's coordinates differ from this model's")
        stride = self.gait.covers_stride
        if previous is not None:   # sampled again from its own spline, so a refit reproduces its accelerations
            solution = GaitSolution.from_gait(previous.gait, solution.x, case=previous.case,
                                              sample_rate_hz=WARM_START_RATE_HZ)
        k = slice(None) if stride else solution.step_samples()
        t_prev, q_prev = solution.t_s[k], _straightened(solution, path)[k]
        times = self._fit_times()
        s = times * (solution.step_time_s / timing.step_time_s)      # the same share of the step
        q = np.column_stack([np.interp(s, t_prev, q_prev[:, j]) for j in range(q_prev.shape[1])])
        q[:, 0] *= scale * timing.step_length_m / float(solution.summary.step_length_m)
        return self._fit(times, self.gait.onto_path(q) if stride else q, scale)

    def solve(self, x0: np.ndarray | GaitSolution | None = None, progress: bool = True,
              warm_solver: str = "snopt") -> GaitSolution:
        """Solve from ``x0``: None → cold start (template); a ``GaitSolution`` → warm start;
        an array → those control points. ``progress`` prints the solver's progress to stderr.
        ``warm_solver`` solves a warm start: SNOPT (default) for a nearby neighbour, IPOPT for a
        start far from feasible (a straight stride laid on a circle: SNOPT converged from one start and
        failed from another 1e-8 away, IPOPT converged from both)."""
        options = dataclasses.replace(self.case.solver, verbose=progress, stages=self.planned_stages(x0))
        if x0 is None and options.stages and self.grid_first:
            return self._solve_grid_first(options, progress)
        warm_up, x_start, start = self.start(x0, progress, bool(options.stages))
        if x0 is not None and options.stages:
            # By default a warm start is polished by SNOPT's active-set SQP, which exploits a nearby
            # solution; IPOPT's interior point pushes it back into the interior and takes many times
            # longer for the same step (benchmarks/running.py times the SNOPT warm start). Measured
            # strength limits need IPOPT's form.
            options = dataclasses.replace(options, solver="ipopt" if self.problem.strength is not None else warm_solver)
        result = self.solve_from(warm_up, x_start, options)
        return self.solution(result.x, result=result, start=start)

    @property
    def grid_first(self) -> bool:
        """Whether a cold start solves at the grid first: the case holds the strength at the output
        samples too (``sample_at_output`` names "strength"), whose activations and torque rates
        change with the samples; the output rows are then imposed last, from the grid's optimum, as
        the strength limits are imposed after the relaxed stage (imposed from the start, the 1.3 m/s
        walk settles in an optimum 50 % higher: docs/human_likeness.md)."""
        return "strength" in getattr(self.case.settings, "sample_at_output", ())

    def at_grid(self) -> "GaitStudy":
        """This study's case with every family at the grid only (``sample_at_output`` empty): the
        same control points, so its solution starts this one."""
        return GaitStudy(self.case.with_settings(sample_at_output=[]))

    def _solve_grid_first(self, options: SolveOptions, progress: bool) -> GaitSolution:
        """The cold start of a ``grid_first`` case: the case at its grid (its own stages), then this
        problem with IPOPT from that point, one stage labelled ``OUTPUT_STAGE``."""
        grid = self.at_grid()
        warm_up, x_start, _ = grid.start(None, progress, True)
        first = grid.solve_from(warm_up, x_start, dataclasses.replace(options, stages=grid.planned_stages()))
        final = dataclasses.replace(options, stages=("optimal",), solver="ipopt", label=OUTPUT_STAGE)
        result = self.solve_from(first, first.x, final)
        return self.solution(result.x, result=result,
                             start="cold (kinematic template, kinematic warm-up, then at the grid)")

    def solution(self, x: np.ndarray, result=None, start: str = "given x") -> GaitSolution:
        """The ``GaitSolution`` at x of this study's problem. With free timing it is the solution of
        the realized case — the case with the timing x chose prescribed (λ × the nominal step
        length and flight time), at the same control points — so that every result, check and warm
        start reads it as any other; its summary's ``free_timing`` records the choice and the
        free problem's objective (the effort per distance, in units of the nominal step)."""
        x = np.asarray(x, dtype=float)
        if not self.problem.evaluator.time_scaled:
            return GaitSolution.from_gait(self.gait, x, result=result, case=self.case, start=start)
        scale = float(x[-1])
        realized = GaitStudy(self.case.with_settings(**self.case.settings.realized(scale, self.model.stature_m)))
        solution = GaitSolution.from_gait(realized.gait, x[:-1], result=result, case=realized.case, start=start)
        timing = self.gait.timing
        solution.summary.free_timing = {
            "time_scale": scale, "time_scale_range": list(self.gait.spec.time_scale_range),
            "nominal_step_length_m": timing.step_length_m, "nominal_step_time_s": timing.step_time_s,
            "objective_per_nominal_step": float(sum(self.problem.objective_terms(x).values())),
            "chosen": list(TIME_SCALE_CHOOSES), "case": self.case.to_dict()}
        return solution

    def planned_stages(self, x0=None) -> tuple[str, ...]:
        """The solver stages ``solve(x0)`` runs after a cold start's kinematic warm-up: the case's;
        a warm start (``x0`` given) one "optimal" stage; a cold start at measured strength with
        "relaxed" first (from the kinematic warm-up the torques are far from any strength surface,
        a strike without dynamics: the limits are imposed once the goals have shaped the motion)."""
        stages = tuple(self.case.solver.stages)
        if not stages:
            return ()
        if x0 is not None:
            return ("optimal",)
        if self.problem.strength is not None and "relaxed" not in stages:
            return ("relaxed",) + stages
        return stages

    def start(self, x0, progress: bool, solving: bool):
        """(kinematic warm-up result or None, start point, description) for ``x0`` as in ``solve``."""
        if x0 is None and solving:
            warm_up = self.kinematic_warm_up(progress)
            return warm_up, warm_up.x, "cold (kinematic template, then kinematic warm-up)"
        if x0 is None:
            return None, self.initial_guess(), "cold (kinematic template)"
        if isinstance(x0, GaitSolution):
            return None, self.warm_start_from(x0), f"warm (from {x0.summary.name})"
        x_start = np.asarray(x0, dtype=float)
        if x_start.shape != (self.problem.num_variables,):
            raise InputError(f"x0 has shape {x_start.shape}: this problem has "
                             f"{self.problem.num_variables} control-point values")
        return None, x_start, "given x"

    def solve_from(self, earlier, x_start: np.ndarray, options: SolveOptions, problem=None):
        """``solve`` this study's problem (or ``problem``, e.g. a transform of it) from x_start, the
        stages and time of ``earlier`` (a ``SolveResult`` or None) put first in its result."""
        result = solve(self.problem if problem is None else problem, x_start, options)
        if earlier is not None:
            result.stages[:0] = earlier.stages
            result.wall_time_s += earlier.wall_time_s
        return result

    def unsolved(self, x: np.ndarray | None = None) -> GaitSolution:
        """A solution object for x (default: the cold start) without running the solver; honest:
        ``converged`` is False and its violations are recorded."""
        x = self.initial_guess() if x is None else np.asarray(x, dtype=float)
        return self.solution(x, start="not solved")
