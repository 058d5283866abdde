"""The ``drake-runner`` command line: one module per sub-command in ``drake_runner.commands``."""

from __future__ import annotations

import argparse
import importlib
import sys

from drake_runner.errors import InputError

# Each entry names a module in drake_runner.commands exposing
# ``add_parser(subparsers) -> None`` (which calls ``set_defaults(run=run)``) and
# ``run(args) -> int``.
COMMANDS = ("model", "view_model", "solve", "strength", "play", "export", "report", "validate", "compare", "sweep")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="drake-runner",
        description="Predict 3D human running and walking by optimisation (predictive dynamics).",
    )
    subparsers = parser.add_subparsers(dest="command", required=True)
    for name in COMMANDS:
        module = importlib.import_module(f"drake_runner.commands.{name}")
        module.add_parser(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.run(args) or 0)
    except InputError as error:
        print(f"drake-runner: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("drake-runner: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
