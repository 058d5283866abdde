"""Shared fixtures: the one real cold-start running prediction of the suite (3.0 m/s with the
weapon, ≈ 7 min on 2 cores), solved once per session and shared by the physics checks, the report,
compare, sweep and notebook tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from drake_runner.case import load_case
from drake_runner.study import GaitStudy

ROOT = Path(__file__).resolve().parent.parent
RUNNING_3_0 = ROOT / "examples/cases/running_3.0.toml"


@pytest.fixture(scope="session")
def running_3_0():
    """(study, solution) of examples/cases/running_3.0.toml, solved from a cold start."""
    study = GaitStudy(load_case(RUNNING_3_0))
    return study, study.solve(progress=False)


@pytest.fixture(scope="session")
def running_3_0_dir(running_3_0, tmp_path_factory) -> Path:
    """That solution saved as a results directory (tests that write into it work on a copy)."""
    _, solution = running_3_0
    return solution.save(tmp_path_factory.mktemp("solved") / "running_3.0")
