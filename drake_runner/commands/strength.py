"""``drake-runner strength CASE.toml [--per-joint [--uncapped]] [--out DIR] [--force] [--warm-from DIR]``:
how strong must the subject be? The smallest factor on every joint-torque limit at which the case has a
solution; with ``--per-joint``, one factor per joint group (``models/joint_groups.toml``: hip, knee,
ankle, toe, trunk, neck, shoulder, elbow, wrist; both sides each), so that an exoskeleton designer
sees what the task asks of each joint.

The strength study (``drake_runner.strength.solve_strength``) solves the case with each torque limit × a scale
s that is itself a variable, minimising W·s plus the case's goals (IPOPT; W = 10, then 1e3 from
there), from a cold start or ``--warm-from`` a results directory. The answer is a local one: the
smallest s that the optimiser found, with the motion that needs it — an upper bound on the strength
the task needs (another start may find less). For a case that is infeasible at its own limits
(``drake-runner solve`` exits 1) it says by how much the limits fall short and which joint gives out
first; for a feasible one, how much reserve the motion has.

The results directory (default ``results/<case name>_strength``) holds the motion as a solution of
the case with ``model.torque_scale`` × s: a warm start for ``drake-runner solve`` of that case. Its
``summary.json`` adds ``required_torque_scale`` {``factor``, ``torque_scale``, ``binding_torque``,
``time_s``}. Exit status 1 if the motion does not satisfy the other constraints (not converged).

``--per-joint`` (``drake_runner.strength.solve_joint_strength``) gives each group g its own
variable s_g (constant limits: s_g·τ_lower ≤ τ ≤ s_g·τ_upper; measured strength: |a| ≤ s_g) and
minimises W·Σ s_g the same way, each s_g at most the single-scale study's factor s* (solved first,
its motion the start): the least each group needs while none needs more than the whole body does
(``--uncapped``: at most ``MAX_TORQUE_SCALE``, the least total Σ s_g, which may trade one group's
strength for others'). Its results directory defaults to ``results/<case name>_joint_strength``.
It prints the table (group, the scale the motion needs of it, the
DOF and time where it binds), writes it to ``joint_strength.csv`` and ``joint_strength.md`` in the
results directory and to ``summary.json`` as ``required_joint_scales``; the motion is recorded at
``torque_scale`` × the largest s_g (``required_torque_scale``), which it needs of every limit, and
``single_scale_factor`` is s*. Each s_g is local and tied to the others: a weaker knee may be
offset by a stronger hip. It takes about twice as long as the single-scale study.
"""

from __future__ import annotations

import sys
from pathlib import Path

from drake_runner.commands.solve import EXIT_NOT_CONVERGED


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("strength", help="the smallest torque-limit scale at which a case has a solution "
                                                "(--per-joint: one per joint group)")
    p.add_argument("case", metavar="CASE.toml", help="case file (see examples/cases/)")
    p.add_argument("--per-joint", action="store_true",
                   help="one scale per joint group of models/joint_groups.toml (hip, knee, ankle, ...) instead "
                        "of one for all; writes joint_strength.csv/.md (default out: results/<case>_joint_strength)")
    p.add_argument("--uncapped", action="store_true",
                   help="with --per-joint: let a group need more than the single-scale factor (the least total "
                        "Σ s_g; one joint may then carry the others)")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="results directory (default: results/<case name>_strength)")
    p.add_argument("--force", action="store_true", help="replace an existing results directory")
    p.add_argument("--no-plots", action="store_true", help="skip writing plots/*.png")
    p.add_argument("--quiet", action="store_true", help="no solver progress on stderr")
    p.add_argument("--warm-from", metavar="DIR", default=None,
                   help="a results directory to start from (default: cold start)")
    p.set_defaults(run=run)


def run(args) -> int:
    from drake_runner.case import load_case
    from drake_runner.errors import InputError
    from drake_runner.model.joint_groups import load_joint_groups
    from drake_runner.results.solution import GaitSolution, check_target
    from drake_runner.strength import format_joint_table, solve_joint_strength, solve_strength, write_joint_table
    from drake_runner.study import GaitStudy

    case = load_case(args.case)
    suffix = "joint_strength" if args.per_joint else "strength"
    out = Path(args.out) if args.out else Path("results") / f"{case.name}_{suffix}"
    check_target(out, args.force)
    if args.uncapped and not args.per_joint:
        raise InputError("--uncapped: only with --per-joint (the single-scale study has one scale)")
    groups = load_joint_groups() if args.per_joint else None
    warm = GaitSolution.load(args.warm_from) if args.warm_from else None
    what = f"one factor per joint group ({', '.join(groups.names)})" if groups else "the smallest factor"
    print(f"strength study of {case.name}: {what} on its torque limits "
          f"(torque_scale {case.torque_scale:g}) with a solution", file=sys.stderr, flush=True)
    study = GaitStudy(case)
    if groups:
        solution = solve_joint_strength(study, groups, x0=warm, progress=not args.quiet, capped=not args.uncapped)
    else:
        solution = solve_strength(study, x0=warm, progress=not args.quiet)
    solution.save(out, force=args.force, plots=not args.no_plots)
    need = solution.summary.required_torque_scale
    if groups:
        write_joint_table(out, solution.summary.required_joint_scales)
        print(f"{out}: {case.name} needs of each joint group's torque limits (× torque_scale {case.torque_scale:g}):")
        print(format_joint_table(solution.summary.required_joint_scales))
        within = "every group within" if not args.uncapped else "uncapped; for comparison"
        print(f"{within} the single-scale study's × {solution.summary.single_scale_factor:.4f}; largest: "
              f"× {need.factor:.4f} ({need.binding_torque} at t = {need.time_s:.4f} s); the motion is recorded at "
              f"torque_scale {need.torque_scale:g}, objective {solution.summary.objective:.6g} there")
    else:
        print(f"{out}: {case.name} needs its torque limits × {need.factor:.4f} (torque_scale "
              f"{need.torque_scale:g}); the first to bind: {need.binding_torque} at t = {need.time_s:.4f} s; "
              f"objective {solution.summary.objective:.6g} at those limits")
    if not solution.converged:
        print(solution.summary.violation_report)
        print(f"NOT CONVERGED: {out}/summary.json records \"converged\": false", file=sys.stderr)
        return EXIT_NOT_CONVERGED
    print("converged")
    return 0
