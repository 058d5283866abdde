"""``drake-runner model`` / ``view-model``."""

import json

import numpy as np
import pytest

from drake_runner.cli import main
from drake_runner.model.human import build_human


def test_model_json(capsys):
    assert main(["model", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["num_positions"] == 55 and out["num_velocities"] == 55
    assert out["total_mass_kg"] == pytest.approx(70.49) and out["stature_m"] == pytest.approx(1.77)
    assert len(out["joints"]) == 55 and out["num_active"] == 33
    knee = next(j for j in out["joints"] if j["name"] == "r_knee_flexion")
    assert knee["lower"] == pytest.approx(np.radians(10.0)) and knee["upper"] == pytest.approx(np.radians(135.0))
    assert knee["effort"] == pytest.approx(259.1)
    assert {"name", "lower", "upper", "effort"} <= set(out["joints"][0])


@pytest.mark.parametrize("task, active", [("walking", 38), ("upper_body", 44), ("none", 55)])
def test_model_tasks(capsys, task, active):
    assert main(["model", "--json", "--task", task]) == 0
    assert json.loads(capsys.readouterr().out)["num_active"] == active


def test_model_text(capsys):
    assert main(["model"]) == 0
    out = capsys.readouterr().out
    assert "55 positions" in out and "70.49 kg" in out and "r_knee_flexion" in out


def test_view_model_diagram_with_meshcat():
    from pydrake.geometry import Meshcat

    from drake_runner.model.viewer import show_model

    meshcat = Meshcat()
    model = show_model(meshcat, build_human(with_scene_graph=True))
    assert model.diagram is not None and model.scene_graph is not None
    assert meshcat.HasPath("/contact_points/r_heel_center")
    assert meshcat.web_url().startswith("http")
