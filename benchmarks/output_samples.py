"""What the output samples (``[settings] sample_at_output``) cost per evaluation of a case's program.

Run: ``python benchmarks/output_samples.py [--case examples/cases/run_3.0.toml] [--repeats N]``

For each choice of families at the output samples (none; the flight wrench; the flight wrench, ZMP
and friction cone; those and the strength), builds the case's IPOPT program at the cold start's
template (``GaitStudy.initial_guess``) and times one evaluation of every constraint and cost
binding with its gradient (AutoDiff, as the solver asks at an accepted iterate), the per-sample
dynamics cache cleared first, the choices in turn ``--repeats`` times. Prints one line per choice — grid samples (of them output samples),
variables, constraint rows, the median evaluation time and its ratio to none — and ends with one
JSON line. On a shared machine compare the ratios, not the seconds.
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


def evaluation(study: GaitStudy):
    """One evaluation of all bindings of the case's IPOPT program with gradients (a callable) and
    the program's size."""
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
    rows = sum(b.evaluator().num_outputs() for b in prog.GetAllConstraints())
    return once, {"variables": prog.num_vars(), "constraint_rows": rows}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", default=str(ROOT / "examples/cases/run_3.0.toml"))
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    case = load_case(args.case)
    keys, runs, out = [], {}, {}
    for names in CHOICES:
        study = GaitStudy(case.with_settings(sample_at_output=list(names)))
        grid = study.problem.evaluator.grid
        key = ", ".join(names) or "none"
        runs[key], size = evaluation(study)
        keys.append(key)
        out[key] = {"samples": grid.num_samples, "output_samples": len(grid.output_samples), **size}
    times = {key: [] for key in keys}
    for _ in range(args.repeats):            # the choices in turn: a shared machine's load hits them alike
        for key in keys:
            t0 = time.perf_counter()
            runs[key]()
            times[key].append(time.perf_counter() - t0)
    for key in keys:
        o = out[key]
        o["evaluation_s"] = float(np.median(times[key]))
        ratio = o["evaluation_s"] / float(np.median(times["none"]))
        print(f"{key:48s} samples {o['samples']:4d} ({o['output_samples']:3d} output)  variables "
              f"{o['variables']:5d}  rows {o['constraint_rows']:6d}  evaluation {o['evaluation_s']:.3f} s  ×{ratio:.2f}",
              flush=True)
    print(json.dumps({"case": args.case, "per_evaluation": out}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
