"""Bad model data is refused with a message naming the file, the segment/joint and the field."""

import shutil

import pytest

from drake_runner.errors import InputError
from drake_runner.model.anthropometry import MODELS_DIR, load_model_data
from drake_runner.model.human import build_human


def _corrupt(tmp_path, filename, old, new):
    d = tmp_path / "models"
    shutil.copytree(MODELS_DIR, d)
    text = (d / filename).read_text()
    assert old in text
    (d / filename).write_text(text.replace(old, new, 1))
    return d


def test_pristine_copy_loads(tmp_path):
    d = _corrupt(tmp_path, "foot.toml", "[points]", "[points]")
    assert load_model_data(d).total_mass_kg == pytest.approx(70.49)


def test_negative_mass(tmp_path):
    d = _corrupt(tmp_path, "anthropometry.toml", "mass_kg = 9.54", "mass_kg = -9.54")
    with pytest.raises(InputError, match=r"anthropometry\.toml.*segment 'r_thigh'.*'mass_kg'"):
        load_model_data(d)


def test_unknown_parent_segment(tmp_path):
    d = _corrupt(tmp_path, "anthropometry.toml", 'parent = "r_thigh"', 'parent = "r_femur"')
    with pytest.raises(InputError, match=r"anthropometry\.toml.*segment 'r_shank'.*'parent' = 'r_femur'"):
        load_model_data(d)


def test_lower_limit_above_upper(tmp_path):
    d = _corrupt(tmp_path, "limits.toml", "Q39 = [10.0, 135.0]", "Q39 = [135.0, 10.0]")
    with pytest.raises(InputError, match=r"limits\.toml.*limit set 'running'.*Q39.*lower limit 135.0 > upper"):
        load_model_data(d)


def test_joint_with_unknown_child(tmp_path):
    d = _corrupt(tmp_path, "joints.toml", 'child = "r_shank"', 'child = "r_shin"')
    with pytest.raises(InputError, match=r"joints\.toml.*Q39 'r_knee_flexion'.*'child' = 'r_shin'"):
        load_model_data(d)


def test_bad_torque_limits(tmp_path):
    d = _corrupt(tmp_path, "torque_limits.toml", "Q39 = [-259.1, 103.2]", "Q39 = [103.2, -259.1]")
    with pytest.raises(InputError, match=r"torque_limits\.toml.*Q39.*lower limit"):
        load_model_data(d)


def test_bad_arguments():
    with pytest.raises(InputError, match="limit set 'sprinting'"):
        build_human(limit_set="sprinting")
    with pytest.raises(InputError, match="stature_m"):
        build_human(stature_m=-1.0)
    with pytest.raises(InputError, match="freeze set 'hopping'"):
        build_human().active_indices("hopping")
