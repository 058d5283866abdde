"""``drake-runner solve CASE.toml [--out DIR] [--force] [--warm-from DIR [--warm-solver ipopt]]``: predict
a running stride, write its results.

Cold start by default (kinematic template, kinematic warm-up, the case's solver); ``--warm-from``
starts from a previous results directory instead (``GaitStudy.solve(x0=...)``: SNOPT from its motion,
or IPOPT with ``--warm-solver ipopt``).
The solver prints its progress (stage, evaluations, objective, worst violation, elapsed) to stderr.
The results directory (default ``results/<case name>``) is checked *before* solving (an existing one
is refused without ``--force``, one that cannot be written too) and written atomically after it
(``GaitSolution.save``); Ctrl-C or SIGTERM during the solve leaves nothing behind.

Not converged: the directory is still written (its trajectory is a useful warm start and shows
what went wrong) but its ``summary.json`` says ``"converged": false`` and carries the violations;
the violation report is printed and the exit status is 1. Bad input: one line, exit status 2.
"""

from __future__ import annotations

import sys
from pathlib import Path

EXIT_NOT_CONVERGED = 1


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("solve", help="solve a running case file and write a results directory")
    p.add_argument("case", metavar="CASE.toml", help="running case file (see examples/cases/)")
    p.add_argument("--out", metavar="DIR", default=None, help="results directory (default: results/<case name>)")
    p.add_argument("--force", action="store_true", help="replace an existing results directory")
    p.add_argument("--no-plots", action="store_true", help="skip writing plots/*.png")
    p.add_argument("--quiet", action="store_true", help="no solver progress on stderr")
    p.add_argument("--warm-from", metavar="DIR", default=None,
                   help="a results directory to warm-start from (SNOPT from its motion; default: cold start)")
    p.add_argument("--warm-solver", choices=("snopt", "ipopt"), default="snopt",
                   help="solver of a warm start: snopt (default) for a near neighbour, ipopt for a start far "
                        "from feasible (e.g. a straight stride laid on a tight circle)")
    p.set_defaults(run=run)


def run(args) -> int:
    from drake_runner.case import load_case
    from drake_runner.study import OUTPUT_STAGE, GaitStudy
    from drake_runner.results.solution import GaitSolution, check_target

    case = load_case(args.case)
    out = Path(args.out) if args.out else Path("results") / case.name
    check_target(out, args.force)
    warm = GaitSolution.load(args.warm_from) if getattr(args, "warm_from", None) else None
    s = case.settings
    study = GaitStudy(case)
    stages = study.planned_stages(warm)
    if stages and warm is None:
        stages = ("kinematic warm-up",) + stages + ((OUTPUT_STAGE,) if study.grid_first else ())
    print(f"solving {case.name}: {s.speed_mps:g} m/s, {len(case.loads)} external load(s), "
          f"{s.num_control_points} control points per DOF, solver {case.solver.solver} "
          f"(stages: {', '.join(stages) or 'none'})", file=sys.stderr, flush=True)
    solution = study.solve(x0=warm, progress=not args.quiet, warm_solver=getattr(args, "warm_solver", "snopt"))
    solution.save(out, force=args.force, plots=not args.no_plots)
    summary = solution.summary
    print(f"{out}: speed {summary.speed_mps:g} m/s, step {summary.step_length_m:.3f} m in "
          f"{summary.step_time_s:.3f} s, objective {summary.objective:.6g}, "
          f"{_work(summary)}, {summary.wall_time_s:.1f} s, "
          f"peak knee torque {summary.peak_knee_torque_Nm:.1f} N·m, peak vertical GRF "
          f"{summary.peak_grf_bw.vertical:.2f} BW")
    if not solution.converged:
        if args.quiet:       # otherwise the solve has printed it, at the end of its progress
            print(summary.violation_report)
        print(f"NOT CONVERGED: {out}/summary.json records \"converged\": false", file=sys.stderr)
        print(f"by how much the torque limits fall short: drake-runner strength {args.case} --warm-from {out}",
              file=sys.stderr)
        return EXIT_NOT_CONVERGED
    print("converged")
    return 0


def _work(summary: dict) -> str:
    its = summary.iterations
    evals = f"{summary.evaluations} evaluations"
    return evals if its is None else f"{its} iterations, {evals}"
