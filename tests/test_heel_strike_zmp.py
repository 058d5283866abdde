"""At the walking step's heel strike the front foot takes its load from zero: the ZMP is still under
the rear forefoot, where single support left it (``WalkingSettings.strike_unloaded``), a row the
cold start imposes with the strength limits after its relaxed stage (``PredictionProblem.final_stage``)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from drake_runner.case import load_case
from drake_runner.gait.builder import START_ZMP_GROUP
from drake_runner.gait.footprint import Footprint
from drake_runner.study import GaitStudy

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def walk():
    return GaitStudy(load_case(ROOT / "examples/cases/walk_1.3.toml"))


def _start_rows(problem):
    return [c for c in problem.path_constraints if c.group == START_ZMP_GROUP]


def _wrench_at(layout, zmp_xy, fz_N=700.0, fx_N=60.0):
    """The packed sample vector of a ground force whose centre of pressure on level ground is ``zmp_xy``."""
    y = np.zeros(layout.size)
    F, M = layout.slices["grf_force_W"], layout.slices["grf_moment_O_W"]
    f = np.array([fx_N, 0.0, fz_N])
    y[F], y[M] = f, np.cross(np.r_[zmp_xy, 0.0], f)
    return y


def test_the_strike_holds_the_zmp_under_the_rear_forefoot(walk):
    """One row family at the first sample only, the rear (left) foot's ball-to-toe region: a centre of
    pressure at the rear ball passes it, one at the front heel fails it, though the double-support
    region holds both."""
    gait = walk.gait
    (rows,) = _start_rows(walk.problem)
    assert list(rows.samples) == [0]
    L, D = gait.timing.step_length_m, walk.case.settings.foot_offset_m
    rear = Footprint.from_standing(walk.model, "l", heel_center_W=np.array([-L, D]))
    np.testing.assert_array_equal(gait.schedule.start_polygons[0], rear.region("toe_off"))
    region = next(c for c in walk.problem.path_constraints if c.group == "ZMP in support region")
    layout = walk.problem.evaluator.dynamics.layout
    rear_ball = np.mean(rear.region("toe_off"), axis=0)
    front_heel = np.mean(gait.footprint("r").region("strike"), axis=0)
    for zmp, unloaded in ((rear_ball, True), (front_heel, False)):
        y = _wrench_at(layout, zmp)
        assert (rows.value(0, y).min() >= 0.0) == unloaded
        assert region.value(0, y).min() >= 0.0


def test_the_relaxed_stage_leaves_the_strike_row_out(walk):
    """``relaxed`` drops the final-stage rows and nothing else; the full problem keeps them."""
    problem = walk.problem
    assert _start_rows(problem) and all(any(c is f for f in problem.final_stage) for c in _start_rows(problem))
    relaxed = problem.relaxed()
    assert not _start_rows(relaxed) and not relaxed.strength.enforced
    assert [c.group for c in relaxed.path_constraints] == [c.group for c in problem.path_constraints
                                                          if c.group != START_ZMP_GROUP]


def test_the_paper_s_leap_is_still_selectable(walk):
    """``strike_unloaded = false`` builds the walking paper's strike (the ZMP anywhere in the
    double-support region at once); running has no such row."""
    case = dataclasses.replace(walk.case, settings=dataclasses.replace(walk.case.settings, strike_unloaded=False))
    free = GaitStudy(case)
    assert not _start_rows(free.problem) and free.problem.final_stage == ()
    assert not free.gait.schedule.start_polygons
    run = GaitStudy(load_case(ROOT / "examples/cases/run_3.0.toml"))
    assert not _start_rows(run.problem) and not run.gait.schedule.start_polygons
