"""What the output samples (``[settings] sample_at_output``) cost per evaluation of a case's program.

Run: ``python benchmarks/output_samples.py [--case examples/cases/run_3.0.toml] [--repeats N]``

For each choice of families at the output samples (none; the flight wrench; the flight wrench, ZMP
and friction cone; those and the strength), builds the case's IPOPT program at the cold start's
template (``GaitStudy.initial_guess``) and times one evaluation of every constraint and cost
binding with its gradient (AutoDiff, as the solver asks at an accepted iterate), the per-sample
dynamics cache cleared first. Prints one line per choice — grid samples (of them output samples),
variables, constraint rows, the median evaluation time and its ratio to none — and ends with one
JSON line. Times of one run on a shared machine: compare the ratios, not the seconds.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from pydrake.autodiffutils import InitializeAutoDiff

from drake_runner.case import load_case
from drake_runner.study import GaitStudy
from drake_runner.transcription import transcribe

ROOT = Path(__file__).resolve().parent.parent
CHOICES = ((), ("flight_wrench",), ("flight_wrench", "zmp", "friction_cone"),
           ("flight_wrench", "zmp", "friction_cone", "strength"))


def evaluation_s(study: GaitStudy, repeats: int) -> tuple[float, dict]:
    """Median wall time (s) of one evaluation of all bindings with gradients, and the program's size."""
    problem = study.problem
    prog, _ = transcribe(problem, "ipopt", x0=study.initial_guess())
    z = prog.initial_guess()
    bindings = [(b, prog.FindDecisionVariableIndices(b.variables()))
                for b in list(prog.GetAllConstraints()) + list(prog.GetAllCosts())]

    def once():
        problem.evaluator._cache.clear()
        for b, idx in bindings:
            b.evaluator().Eval(InitializeAutoDiff(z[idx]))

    once()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        once()
        times.append(time.perf_counter() - t0)
    rows = sum(b.evaluator().num_outputs() for b in prog.GetAllConstraints())
    return float(np.median(times)), {"variables": prog.num_vars(), "constraint_rows": rows}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", default=str(ROOT / "examples/cases/run_3.0.toml"))
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    case = load_case(args.case)
    out = {}
    for names in CHOICES:
        study = GaitStudy(case.with_settings(sample_at_output=list(names)))
        grid = study.problem.evaluator.grid
        seconds, size = evaluation_s(study, args.repeats)
        key = ", ".join(names) or "none"
        out[key] = {"samples": grid.num_samples, "output_samples": len(grid.output_samples), "evaluation_s": seconds,
                    **size}
        ratio = seconds / out["none"]["evaluation_s"]
        print(f"{key:48s} samples {grid.num_samples:4d} ({len(grid.output_samples):3d} output)  variables "
              f"{size['variables']:5d}  rows {size['constraint_rows']:6d}  evaluation {seconds:.3f} s  ×{ratio:.2f}",
              flush=True)
    print(json.dumps({"case": args.case, "per_evaluation": out}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
