"""Wall time of a running prediction: 3.0 m/s from a cold start, then a neighbouring speed warm-
started from it. Ends with one JSON line (cold_start_wall_s, warm_start_wall_s, iterations,
converged, ...). Timing lives here, never in pass/fail tests.

    python benchmarks/running.py [--case examples/cases/running_3.0.toml] [--warm-speed 3.1]
                                 [--control-points N] [--points-per-interval N]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from drake_runner.case import load_case
from drake_runner.study import GaitStudy

ROOT = Path(__file__).resolve().parent.parent


def _run(case, x0=None) -> tuple[object, float]:
    t0 = time.perf_counter()
    solution = GaitStudy(case).solve(x0=x0, progress=True)
    return solution, time.perf_counter() - t0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", default=str(ROOT / "examples/cases/running_3.0.toml"))
    parser.add_argument("--warm-speed", type=float, default=3.1, help="neighbouring speed, m/s")
    parser.add_argument("--control-points", type=int, default=None)
    parser.add_argument("--points-per-interval", type=int, default=None)
    args = parser.parse_args(argv)

    case = load_case(args.case)
    changes = {k: v for k, v in (("num_control_points", args.control_points),
                                 ("points_per_interval", args.points_per_interval)) if v is not None}
    if changes:
        case = case.with_settings(**changes)
    cold, cold_s = _run(case)
    warm, warm_s = _run(case.with_settings(speed_mps=args.warm_speed), x0=cold)
    s = cold.summary
    row = {
        "case": case.name,
        "num_control_points": case.settings.num_control_points,
        "points_per_interval": case.settings.points_per_interval,
        "solver": s["solver"],
        "cold_start_wall_s": round(cold_s, 1),
        "cold_stage_wall_s": {st["stage"]: round(st["wall_time_s"], 1) for st in s["stages"]},
        "warm_start_speed_mps": args.warm_speed,
        "warm_start_wall_s": round(warm_s, 1),
        "iterations": s["iterations"],
        "evaluations": s["evaluations"],
        "converged": s["converged"],
        "warm_converged": warm.summary["converged"],
        "objective": s["objective"],
        "objective_terms": s["objective_terms"],
    }
    print(json.dumps(row))
    return 0 if s["converged"] and warm.summary["converged"] else 1


if __name__ == "__main__":
    sys.exit(main())
