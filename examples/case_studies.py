"""The thesis's chapter-8 case studies (Tables 8.1-8.3): solve each case file, save its results
directory, and print the comparison table beside the thesis's values as Markdown.

    python examples/case_studies.py --out results/case_studies [--force] [--warm]

``--warm`` starts each case from the 3.0 m/s solution (the thesis did the same: "one of the
optimal solutions is used as default starting point for various case studies").
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from drake_runner.running.case import load_case
from drake_runner.running.study import RunningStudy

ROOT = Path(__file__).resolve().parent.parent
CASES = ["running_3.0", "running_3.5", "running_4.0", "running_backpack_500N", "running_armor"]
# Thesis Tables 8.1 and 8.2: peak knee torque (N·m), peak GRF (body weights: vertical, forward
# FS / TO, lateral), performance measure, iterations, CPU time (s).
THESIS = {
    "running_3.0": (-135.7226, 1.3499, "-0.5556 / 0.4875", 0.1738, 12168, 28, 290),
    "running_3.5": (-180.5822, 1.4301, "-0.5607 / 0.5775", 0.1912, 12619, 41, 356),
    "running_4.0": (-198.9258, 1.4380, "-0.6509 / 0.5712", 0.2708, 17859, 131, 4128),
    "running_backpack_500N": (-259.3351, 1.9192, "-0.6098 / 0.4998", 0.1271, 14801, 57, 427),
    "running_armor": (-198.4213, 1.2976, "-0.5626 / 0.4649", 0.1207, 14494, 34, 460),
}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(ROOT / "results/case_studies"))
    parser.add_argument("--force", action="store_true", help="replace earlier results directories")
    parser.add_argument("--warm", action="store_true", help="warm-start every case from the 3.0 m/s one")
    args = parser.parse_args(argv)

    rows, first = [], None
    for name in CASES:
        study = RunningStudy(load_case(ROOT / "examples/cases" / f"{name}.toml"))
        solution = study.solve(x0=first if args.warm else None)
        first = first or solution
        solution.save(Path(args.out) / name, force=args.force)
        s = solution.summary
        grf = solution.grf_N / (study.model.total_mass_kg * 9.81)
        rows.append((name, s, grf))

    print("| case | peak knee torque N·m (ours / thesis) | peak vertical GRF BW | forward GRF BW min / max "
          "(thesis FS / TO) | peak lateral GRF BW | objective (thesis) | torque² + impulse² | "
          "evaluations (thesis iterations) | wall s (thesis CPU s) | converged |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, s, grf in rows:
        t = THESIS[name]
        terms = s["objective_terms"]
        print(f"| {name} | {s['peak_knee_torque_Nm']:.1f} / {abs(t[0]):.1f} | {grf[:, 2].max():.3f} ({t[1]}) | "
              f"{grf[:, 0].min():.3f} / {grf[:, 0].max():.3f} ({t[2]}) | {abs(grf[:, 1]).max():.3f} ({t[3]}) | "
              f"{s['objective']:.0f} ({t[4]}) | {terms['torque_squared']:.0f} + {terms['impulse_squared']:.0f} | "
              f"{s['evaluations']} ({t[5]}) | {s['wall_time_s']:.0f} ({t[6]}) | {s['converged']} |")
    return 0 if all(s["converged"] for _, s, _ in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
