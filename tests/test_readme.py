"""The README's commands, checked and run, and its prose held to what the code does.

Every command in a ```bash block is checked by its own program: a ``drake-runner`` command by
``drake_runner.cli.build_parser()`` (the verb, every option spelled exactly as it is defined, no
abbreviation, and every ``examples/`` path it names must exist); a ``python SCRIPT`` command by the
script's own argparse parser, stopped right after parsing; the install command's extras by
``pyproject.toml``; the test command by ``.ci/run``, whose last line it must be.

The cheap commands are then run for real, in README order, in a temporary directory that sees the
repository's ``examples/``: ``--version``, ``model``, ``validate``, ``report``, ``export``,
``compare``, ``play`` and ``view-model`` (given ``--seconds 0``, so that they return instead of
serving Meshcat until Ctrl-C), and the ``solve`` commands whose results a later one reads, with
their cases' solver stages removed (the kinematic template evaluated and saved, not optimised:
seconds instead of the half hour the README states); what the README quotes of the main command's
output and names of what it writes is checked against what it printed and wrote. The README's
Python API block runs likewise. The cold solves themselves, ``strength``, ``sweep``, the notebooks
and the benchmarks are checked by the parse alone; the main prediction's real cold start is
tests/test_person_run.py's (slow). The prose is checked too: the verbs, options, Python names,
repository paths and links it names exist, and no run of eight words is said twice.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import json
import re
import shlex
import sys
import tomllib
from collections import Counter
from pathlib import Path

import matplotlib.pyplot as plt
import pytest

import drake_runner.case
from drake_runner.cli import build_parser, main

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())

CHEAP = {"model", "view-model", "validate", "report", "export", "compare", "play"}   # run for real, in seconds
ADDED_ARGS = {"play": ["--seconds", "0", "--port", "0"], "view-model": ["--seconds", "0"]}  # else: until Ctrl-C
WRITES = ("out", "html", "mot", "opensim", "c3d")                        # options naming what a command writes
REPO_DIRS = (".ci", "benchmarks", "docs", "drake_runner", "examples", "models", "sdf", "tests", "validation")


def _blocks(language: str) -> list[str]:
    return re.findall(rf"^```{language}\n(.*?)^```", README, re.S | re.M)


def _commands() -> list[list[str]]:
    """The words of each command in the README's bash blocks (continuations joined, comments and
    ``&&`` split off)."""
    commands = []
    for block in _blocks("bash"):
        for line in block.replace("\\\n", " ").splitlines():
            words = shlex.split(line, comments=True)
            while words:
                end = words.index("&&") if "&&" in words else len(words)
                commands.append(words[:end])
                words = words[end + 1:]
    return commands


COMMANDS = _commands()
PARSER = build_parser()
SUBPARSERS = next(a for a in PARSER._actions if isinstance(a, argparse._SubParsersAction)).choices


def _prose() -> str:
    """The README without its code blocks."""
    return re.sub(r"^```.*?^```", "", README, flags=re.S | re.M)


def _exact_options(words: list[str], *parsers: argparse.ArgumentParser) -> None:
    """Every option in ``words`` is one the parsers define, spelled out (argparse would accept an
    abbreviation, which a renamed option could then silently become)."""
    defined = set().union(*(p._option_string_actions for p in parsers))
    for word in words:
        if word.startswith("-") and not re.fullmatch(r"-[\d.]+", word):
            assert word.split("=")[0] in defined, f"{word}: not an option of {' '.join(words)}"


def _examples_exist(words: list[str]) -> None:
    for word in words:
        for path in re.findall(r"(?:^|=)(examples/\S*)", word):
            assert list(ROOT.glob(path)), f"{path} (in the README's {' '.join(words)}): no such file"


def _cli_args(words: list[str]) -> argparse.Namespace | None:
    """``drake-runner`` arguments parsed by the command line's own parser; None for ``--version``
    (which argparse answers by exiting 0)."""
    try:
        args = PARSER.parse_args(words)
    except SystemExit as error:
        if words == ["--version"] and error.code == 0:
            return None
        pytest.fail(f"the README's `drake-runner {shlex.join(words)}` does not parse (exit {error.code})")
    _exact_options(words, PARSER, SUBPARSERS[args.command])
    return args


class _Parsed(Exception):
    """Raised by a script's parse_args once it has parsed: stops the script before it works."""


def _script_parses(words: list[str], monkeypatch) -> None:
    """``python SCRIPT ARGS``: SCRIPT's own argparse parser parses ARGS, options spelled out."""
    path = ROOT / words[0]
    assert path.is_file(), f"the README runs {words[0]}: no such file"
    spec = importlib.util.spec_from_file_location(f"readme_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    parse_args = argparse.ArgumentParser.parse_args

    def parse_then_stop(self, args=None, namespace=None):
        parse_args(self, args, namespace)
        raise _Parsed(self)

    monkeypatch.setattr(argparse.ArgumentParser, "parse_args", parse_then_stop)
    monkeypatch.setattr(sys, "argv", [str(path), *words[1:]])
    try:
        module.main()
    except _Parsed as parsed:
        _exact_options(words[1:], parsed.args[0])
    except SystemExit as error:
        pytest.fail(f"the README's `python {shlex.join(words)}` does not parse (exit {error.code})")
    else:
        pytest.fail(f"{words[0]}: main() returned without parsing its arguments with argparse")


def _ci_commands() -> list[str]:
    return [line for line in (ROOT / ".ci/run").read_text().splitlines() if line and not line.startswith("#")]


@pytest.mark.parametrize("words", COMMANDS, ids=[shlex.join(c)[:70] for c in COMMANDS])
def test_every_command_is_known_and_parses(words, monkeypatch):
    """Each command is checked by what will run it; one of a kind this test does not know fails."""
    program, rest = words[0], words[1:]
    if program == "drake-runner":
        _cli_args(rest)
        _examples_exist(rest)
    elif program in ("python", "python3") and rest[:3] == ["-m", "pip", "install"]:
        extras = re.fullmatch(r"\.\[([\w,]+)\]", rest[-1])
        assert rest[3:] == ["-e", rest[-1]] and extras, f"{shlex.join(words)}: expected pip install -e \".[EXTRAS]\""
        assert set(extras[1].split(",")) <= set(PYPROJECT["project"]["optional-dependencies"])
    elif program == "python" and rest[:2] == ["-m", "pytest"]:
        assert shlex.join(words) == _ci_commands()[-1], "the README's test command is not the one .ci/run runs"
    elif program in ("python", "python3"):
        _script_parses(rest, monkeypatch)
        _examples_exist(rest)
    elif program == "jupyter":
        assert rest[0] == "lab" and all((ROOT / p).exists() for p in rest[1:]), shlex.join(words)
    else:
        pytest.fail(f"the README runs `{shlex.join(words)}`: a command this test does not check")


def test_the_extras_exist_and_ci_installs_those_of_the_readme():
    for extras in re.findall(r'"\.\[([\w,]+)\]"', README):           # also those named in the prose
        assert set(extras.split(",")) <= set(PYPROJECT["project"]["optional-dependencies"]), extras
    setup = [c for c in COMMANDS if c[:4] == ["python3", "-m", "pip", "install"]][0]
    ci_install = [shlex.split(c) for c in _ci_commands() if " pip install " in c and " -e " in c]
    assert [c[-1] for c in ci_install] == [setup[-1]]
    assert sum(c[:3] == ["python", "-m", "pytest"] for c in COMMANDS) == 1
    assert PYPROJECT["project"]["scripts"]["drake-runner"] == "drake_runner.cli:main"   # what main() below runs


def _without_solver_stages(load_case):
    def load(path, *args, **kwargs):
        case = load_case(path, *args, **kwargs)
        return dataclasses.replace(case, solver=dataclasses.replace(case.solver, stages=()))
    return load


@pytest.fixture
def readme_dir(tmp_path, monkeypatch):
    """A working directory where the README's relative paths resolve, cases loaded without stages."""
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(drake_runner.case, "load_case", _without_solver_stages(drake_runner.case.load_case))
    yield tmp_path
    plt.close("all")


def test_the_cheap_commands_run(readme_dir, capsys):
    runs = [c[1:] for c in COMMANDS if c[0] == "drake-runner"]
    parsed = [_cli_args(words) for words in runs]
    read = {d for args in parsed if args is not None and args.command in CHEAP
            for d in getattr(args, "dirs", None) or [getattr(args, "dir", None)]}
    main_out = parsed[0].out
    ran = []
    for words, args in zip(runs, parsed):
        capsys.readouterr()
        if args is None:
            with pytest.raises(SystemExit, match="^0$"):
                main(words)
            assert re.fullmatch(r"drake-runner \d+\.\d+\.\d+\n", capsys.readouterr().out)
            ran.append("--version")
            continue
        if not (args.command in CHEAP or (args.command == "solve" and args.out in read)):
            continue
        status = main(words + ADDED_ARGS.get(args.command, []))
        out, err = capsys.readouterr()
        assert status == (1 if args.command == "solve" else 0), f"drake-runner {shlex.join(words)}: {err}"
        if args.command == "solve":          # not optimised: honestly unconverged
            assert json.loads((Path(args.out) / "summary.json").read_text())["converged"] is False
        if args.command == "solve" and args.out == main_out:     # what the README quotes of its output
            quoted = [" ".join(q.split()) for q in re.findall(r"`([^`]+)`", _prose())]
            for start, printed in ((f"{main_out}:", out), ("solving ", err)):
                lines = [q for q in quoted if q.startswith(start)]
                assert lines and all(q in printed for q in lines), (lines, printed)
        for dest in WRITES:
            target = getattr(args, dest, None)
            assert target is None or Path(target).exists(), f"drake-runner {shlex.join(words)} wrote no {target}"
        ran.append(args.command)
    assert {"solve", "--version"} | CHEAP <= set(ran), ran
    writes = re.search(r"\*\*What it writes:\*\*(.*?)\n\n", README, re.S)[1]
    base, *names = re.findall(r"`([^`]+)`", writes)
    assert base.rstrip("/") == main_out
    for name in (n for n in names if "." in n or n.endswith("/")):     # files and folders, somewhere in it
        assert list(Path(base).rglob(name.rstrip("/"))), f"the README says {base} receives {name}; it does not"


def test_the_python_api_block_runs(readme_dir):
    (block,) = _blocks("python")
    exec(compile(block, "README.md (Python API)", "exec"), {})
    assert (readme_dir / "results").is_dir()


def test_options_and_verbs_named_in_the_prose_exist():
    prose = _prose()
    for verb in re.findall(r"drake-runner ([a-z][a-z-]*)", README):
        assert verb in SUBPARSERS, f"drake-runner {verb}: no such command"
    options = set(PARSER._option_string_actions).union(*(p._option_string_actions for p in SUBPARSERS.values()))
    for option in re.findall(r"(?<![\w-])(--[a-z][a-z0-9-]*)", prose):
        assert option in options, f"the README names {option}: no drake-runner command has it"


def test_python_names_in_the_prose_exist():
    for name in re.findall(r"`(drake_runner(?:\.\w+)+)", README):
        parts = name.split(".")
        for split in range(len(parts), 0, -1):          # the longest importable module, then attributes
            try:
                obj = importlib.import_module(".".join(parts[:split]))
                break
            except ModuleNotFoundError:
                continue
        for attribute in parts[split:]:
            assert hasattr(obj, attribute), f"the README names {name}: no such thing"
            obj = getattr(obj, attribute)


def test_paths_and_links_stay_in_the_repository_and_exist():
    assert "../" not in README
    for token in re.findall(r"`([^`\s]+)`", README):
        if token.split("/")[0] in REPO_DIRS and "/" in token:
            assert list(ROOT.glob(token.rstrip("/"))), f"the README names {token}: no such path"
    headings = {re.sub(r"[^\w\- ]", "", h).strip().lower().replace(" ", "-")
                for h in re.findall(r"^#+ (.+)$", _prose(), re.M)}
    for target in re.findall(r"\]\(([^)]+)\)", README):
        if target.startswith("#"):
            assert target[1:] in headings, f"link to {target}: no such heading"
        elif not target.startswith(("http://", "https://")):
            assert (ROOT / target).exists(), f"link to {target}: no such file"


def test_nothing_is_said_twice():
    """No run of eight words occurs twice in the prose: a repeated sentence, or one glued into
    another ("… the violation reportAn infeasible case ends …"), shows up as one."""
    words = _prose().split()
    runs = Counter(" ".join(words[i:i + 8]) for i in range(len(words) - 7))
    assert not [run for run, n in runs.items() if n > 1]
