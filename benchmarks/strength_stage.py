"""Wall time of the strength-imposed stage of a measured-strength cold start (the slow part of it),
from one relaxed point, for this checkout and for others side by side in one run. Timing lives
here, never in pass/fail tests.

    python benchmarks/strength_stage.py CASE [--relaxed X.npy] [--against DIR ...]
                                        [--ipopt KEY=VALUE ...] [--parallel]

The relaxed point (the kinematic warm-up, then the stage with the strength limits relaxed) is
solved by this checkout and saved to ``--relaxed`` unless that file exists; then the
``optimal`` stage runs from it once per checkout (this one, then each ``--against`` directory,
e.g. a ``git worktree`` of an older commit), each in its own process with that checkout first on
``PYTHONPATH`` (``--parallel``: all at once, else one after the other); the case file must be one
every checkout reads. ``--ipopt`` adds raw IPOPT options to every run (e.g.
``--ipopt output_file=ipopt.log --ipopt file_print_level=5`` keeps IPOPT's iteration log). Prints one row per checkout (wall time, IPOPT iterations,
evaluations, objective, worst violation, converged) and ends with one JSON line.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _options(case_path: str, ipopt: list[str], stages: tuple[str, ...]):
    from drake_runner.study import GaitStudy

    study = GaitStudy(case_path)
    extra = []
    for item in ipopt:
        key, value = item.split("=", 1)
        for kind in (int, float):
            try:
                value = kind(value)
                break
            except ValueError:
                pass
        extra.append((key, value))
    return study, dataclasses.replace(study.case.solver, stages=stages, extra=tuple(extra), progress_period_s=60.0)


def relax(case_path: str, out: str, ipopt: list[str]) -> None:
    """The kinematic warm-up and the relaxed stage; x saved to ``out``."""
    import numpy as np
    from drake_runner.solve import solve

    study, options = _options(case_path, ipopt, ("relaxed",))
    warm_up = study.kinematic_warm_up(True)
    result = solve(study.problem, warm_up.x, options)
    np.save(out, result.x)
    stage = result.stages[-1]
    print(f"relaxed: {stage.status}, {stage.iterations} iterations, {stage.wall_time_s:.0f} s, "
          f"objective {stage.objective:.6g}", file=sys.stderr)


def impose(case_path: str, relaxed: str, ipopt: list[str]) -> dict:
    """The optimal stage from the relaxed point, in this process."""
    import numpy as np
    from drake_runner.solve import solve

    study, options = _options(case_path, ipopt, ("optimal",))
    t0 = time.perf_counter()
    result = solve(study.problem, np.load(relaxed), options)
    stage = result.stages[-1]
    return {"wall_s": round(time.perf_counter() - t0, 1), "iterations": stage.iterations,
            "evaluations": stage.evaluations, "objective": float(stage.objective),
            "max_violation": float(stage.max_violation), "converged": bool(result.converged), "status": stage.status}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("case")
    parser.add_argument("--relaxed", default="relaxed.npy", help="the relaxed point (.npy): read, or solved and saved")
    parser.add_argument("--against", action="append", default=[], help="another checkout to time beside this one")
    parser.add_argument("--ipopt", action="append", default=[], help="a raw IPOPT option KEY=VALUE")
    parser.add_argument("--parallel", action="store_true", help="run the checkouts at once")
    parser.add_argument("--worker", choices=("relax", "impose"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker == "relax":
        relax(args.case, args.relaxed, args.ipopt)
        return 0
    if args.worker == "impose":
        print(json.dumps(impose(args.case, args.relaxed, args.ipopt)))
        return 0

    def command(checkout: Path, worker: str):
        env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(checkout), os.environ.get("PYTHONPATH", "")]))
        cmd = [sys.executable, __file__, args.case, "--relaxed", args.relaxed, "--worker", worker]
        cmd += [f"--ipopt={item}" for item in args.ipopt]
        return cmd, env

    if not Path(args.relaxed).exists():
        cmd, env = command(ROOT, "relax")
        subprocess.run(cmd, env=env, check=True)
    checkouts = [ROOT] + [Path(d).resolve() for d in args.against]

    def start(checkout: Path):
        cmd, env = command(checkout, "impose")
        return subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, text=True)

    results, running = {}, {}
    for checkout in checkouts:
        running[checkout] = start(checkout)
        if not args.parallel:
            results[str(checkout)] = _result(running.pop(checkout))
    for checkout, process in running.items():
        results[str(checkout)] = _result(process)
    print(f"{'checkout':40s} {'wall s':>8s} {'iter':>6s} {'evals':>6s} {'objective':>11s} {'violation':>10s} converged")
    for checkout, r in results.items():
        print(f"{checkout[-40:]:40s} {r['wall_s']:8.1f} {str(r['iterations']):>6s} {r['evaluations']:6d} "
              f"{r['objective']:11.6g} {r['max_violation']:10.2e} {r['converged']}")
    print(json.dumps({"case": args.case, "ipopt": args.ipopt, "results": results}))
    return 0


def _result(process: subprocess.Popen) -> dict:
    out, _ = process.communicate()
    if process.returncode != 0:
        raise SystemExit(f"a worker failed (exit {process.returncode})")
    return json.loads(out.strip().splitlines()[-1])


if __name__ == "__main__":
    sys.exit(main())
