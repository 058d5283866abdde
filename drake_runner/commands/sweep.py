"""``drake-runner sweep CASE.toml --param NAME=START:STOP:STEP --out OUTDIR [--jobs N]
[--warm-from DIR] [--warm-solver ipopt] [--scheduler ADDRESS] [--force]``: a case solved for each value of one setting.

``--param`` names a ``[settings]`` field of the case (or a [model] or [subject] field:
``model.torque_scale``, ``subject.body_mass_kg``, ``subject.stature_m``) and its values: a range
(stop included when on the grid) or a comma list, each validated by the case schema. Values are solved in warm-started
chains, in parallel processes (``--jobs``, default the core count) or on a Dask cluster
(``--scheduler``, the optional ``dask`` extra); results go to OUTDIR/<NAME>_<value>/ with
OUTDIR/summary.md and summary.csv (:mod:`drake_runner.sweep`). Progress per case on stderr.
Exit status 1 when a value did not converge (it stays in the table, marked), 2 on bad input, 130
on Ctrl-C (queued cases cancelled, workers stopped, only complete results directories left).
"""

from __future__ import annotations

from drake_runner.commands.solve import EXIT_NOT_CONVERGED


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("sweep", help="solve a case over a range of one setting, warm-started, in parallel")
    p.add_argument("case", metavar="CASE.toml", help="running case file (see examples/cases/)")
    p.add_argument("--param", required=True, metavar="NAME=START:STOP:STEP",
                   help="a [settings] field (or model.NAME, subject.NAME) and its values, e.g. speed_mps=2.5:5.0:0.5, "
                        "speed_mps=3.0,3.5 or model.torque_scale=1.25:1.0:-0.05")
    p.add_argument("--out", required=True, metavar="OUTDIR", help="directory for the results and summary tables")
    p.add_argument("--jobs", type=int, default=None, metavar="N",
                   help="parallel chains (default: core count, or the cluster's threads with --scheduler)")
    p.add_argument("--warm-from", metavar="DIR", default=None,
                   help="a solved results directory to start every chain from (default: cold start)")
    p.add_argument("--warm-solver", choices=("snopt", "ipopt"), default="snopt",
                   help="solver of the warm starts: snopt (default) for near neighbours, ipopt for steps far from "
                        "feasible (as `solve --warm-solver`)")
    p.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="run on this Dask distributed scheduler, e.g. tcp://127.0.0.1:8786 (needs the dask extra)")
    p.add_argument("--force", action="store_true", help="replace earlier results directories and tables")
    p.set_defaults(run=run)


def run(args) -> int:
    from drake_runner.case import load_case
    from drake_runner.sweep import parse_param, run_sweep

    case = load_case(args.case)
    param = parse_param(args.param, case)
    cases = run_sweep(case, param, args.out, jobs=args.jobs, warm_from=args.warm_from,
                      scheduler=args.scheduler, force=args.force, warm_solver=args.warm_solver)
    failed = [f"{param.name}={c.value}" for c in cases if not c.converged]
    if failed:
        print(f"NOT CONVERGED: {', '.join(failed)} (marked in {args.out}/summary.md)")
        return EXIT_NOT_CONVERGED
    print(f"all {len(cases)} converged: {args.out}/summary.md")
    return 0
