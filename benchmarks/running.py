"""Wall time of the predictions, with each derivative backend, in one run: running 3.0 m/s from a
cold start, 3.1 m/s warm-started from it, walking 1.2 m/s from a cold start. Timing lives here,
never in pass/fail tests.

    python benchmarks/running.py [--backends autodiff,analytic] [--warm-speed 3.1]
                                 [--case examples/cases/running_3.0.toml]
                                 [--walking-case examples/cases/walking_1.2.toml]
                                 [--solves "running cold,running warm,walking cold"]

The README's main prediction, a person running (measured strength; about half an hour), alone:

    python benchmarks/running.py --case examples/cases/run_3.0.toml --solves "running cold" --backends autodiff

Each backend (``[solver] derivatives``: "autodiff", the Drake plant in AutoDiffXd, the old path;
"analytic", Pinocchio with hand-derived Jacobians) runs in its own process, one after the other, so
each reports its own peak memory (max RSS). Prints a table with the new/old ratios and ends with
one JSON line (per backend: wall time, IPOPT iterations, evaluations, time in the dynamics,
objective and convergence of each solve, the wall time of each of its stages, and peak RSS).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SOLVES = ("running cold", "running warm", "walking cold")


def _timed(study, x0=None) -> tuple[object, dict]:
    t0 = time.perf_counter()
    solution = study.solve(x0=x0, progress=False)
    s = solution.summary
    return solution, {"wall_s": round(time.perf_counter() - t0, 2), "iterations": s["iterations"],
                      "evaluations": s["evaluations"], "converged": s["converged"],
                      "dynamics_s": round(sum(st.get("dynamics_time_s", 0.0) for st in s["stages"]), 2),
                      "objective": s["objective"],
                      "stages_s": {st["stage"]: round(st["wall_time_s"], 1) for st in s["stages"]}}


def _solves(text: str) -> list[str]:
    solves = text.split(",")
    if not set(solves) <= set(SOLVES):
        raise argparse.ArgumentTypeError(f"{text!r}: give a comma list of {', '.join(SOLVES)}")
    return solves


def worker(backend: str, case_path: str, warm_speed: float, walking_path: str, solves: list[str]) -> dict:
    """``solves`` (of ``SOLVES``) with ``backend``, in this process; the warm start needs the cold one."""
    from drake_runner.case import load_case
    from drake_runner.study import GaitStudy

    def with_backend(case):
        return dataclasses.replace(case, solver=dataclasses.replace(case.solver, derivatives=backend))

    running = with_backend(load_case(case_path))
    out = {}
    if {"running cold", "running warm"} & set(solves):
        cold, out["running cold"] = _timed(GaitStudy(running))
    if "running warm" in solves:
        _, out["running warm"] = _timed(GaitStudy(running.with_settings(speed_mps=warm_speed)), x0=cold)
    if "walking cold" in solves:
        _, out["walking cold"] = _timed(GaitStudy(with_backend(load_case(walking_path))))
    out["peak_rss_MB"] = round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1)
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", default=str(ROOT / "examples/cases/running_3.0.toml"))
    parser.add_argument("--walking-case", default=str(ROOT / "examples/cases/walking_1.2.toml"))
    parser.add_argument("--warm-speed", type=float, default=3.1, help="neighbouring speed, m/s")
    parser.add_argument("--backends", default="autodiff,analytic", help="comma list, old first")
    parser.add_argument("--solves", type=_solves, default=list(SOLVES), help=f"comma list of {', '.join(SOLVES)}")
    parser.add_argument("--worker", default=None, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        print(json.dumps(worker(args.worker, args.case, args.warm_speed, args.walking_case, args.solves)))
        return 0

    results = {}
    for backend in args.backends.split(","):
        print(f"solving with the {backend} backend ...", file=sys.stderr, flush=True)
        run = subprocess.run([sys.executable, __file__, "--worker", backend, "--case", args.case,
                              "--walking-case", args.walking_case, "--warm-speed", str(args.warm_speed),
                              "--solves", ",".join(args.solves)],
                             capture_output=True, text=True, check=True)
        results[backend] = json.loads(run.stdout.strip().splitlines()[-1])
    backends = list(results)
    print(f"{'solve':<14}" + "".join(f"{b + ' s':>14}{'iters':>7}{'objective':>12}" for b in backends)
          + ("  new/old" if len(backends) == 2 else ""))
    for solve in args.solves:
        cells = "".join(f"{r[solve]['wall_s']:14.1f}{r[solve]['iterations'] or 0:7d}{r[solve]['objective']:12.4f}"
                        + ("" if r[solve]["converged"] else " (not converged)") for r in results.values())
        ratio = (f"  {results[backends[1]][solve]['wall_s'] / results[backends[0]][solve]['wall_s']:.2f}"
                 if len(backends) == 2 else "")
        print(f"{solve:<14}{cells}{ratio}")
    print(f"{'peak RSS MB':<14}" + "".join(f"{r['peak_rss_MB']:14.1f}{'':19}" for r in results.values()))
    print(json.dumps(results))
    return 0 if all(r[s]["converged"] for r in results.values() for s in args.solves) else 1


if __name__ == "__main__":
    sys.exit(main())
