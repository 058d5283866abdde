"""``drake-runner validate DIR [--out OUTDIR] [--force]``: a prediction beside published human gait.

Writes OUTDIR (default DIR/validation/): ``validation.md`` and ``validation.csv`` (each measure:
predicted, the pooled published mean ± SD at the predicted speed, z-score, inside ±2 SD?, the
studies) and ``validation_<curve>.png`` (the predicted curve on the published mean ± 1, 2 SD), and
prints the table. Existing files are refused unless ``--force`` (:mod:`drake_runner.validation`).
"""

from __future__ import annotations

from pathlib import Path


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("validate", help="set a prediction beside published human gait measures")
    p.add_argument("dir", metavar="DIR", help="results directory (from drake-runner solve)")
    p.add_argument("--out", metavar="OUTDIR", default=None, help="write here (default: DIR/validation)")
    p.add_argument("--force", action="store_true", help="replace existing validation files")
    p.set_defaults(run=run)


def run(args) -> int:
    from drake_runner.results.solution import GaitSolution
    from drake_runner.validation.write import write_validation

    directory = Path(args.dir)
    files = write_validation(GaitSolution.load(directory), Path(args.out) if args.out else directory / "validation",
                             force=args.force)
    print(files.table.markdown().split("\nSources:")[0].rstrip())
    print(f"\nwrote {files.markdown}, {files.csv} and {len(files.plots)} overlay plot(s)")
    return 0
