"""Structure of the 55-DOF human: DOFs and their order, freeze sets, masses, lengths, limits, SDF."""

import math

import numpy as np
import pytest
from pydrake.multibody.tree import JointActuatorIndex

from drake_runner.model.anthropometry import load_model_data
from drake_runner.model.human import BASE_JOINTS, build_human
from drake_runner.model.sdf_writer import SDF_PATH, generate_sdf


@pytest.fixture(scope="module")
def model():
    return build_human()


@pytest.fixture(scope="module")
def data():
    return load_model_data()


def test_dof_count_and_base_order(model):
    plant = model.plant
    assert plant.num_positions() == plant.num_velocities() == 55
    assert plant.num_actuators() == 49
    assert model.position_names[:6] == list(BASE_JOINTS)
    assert list(plant.GetVelocityNames(add_model_instance_prefix=False, always_add_suffix=False))[:6] == list(BASE_JOINTS)
    assert model.joint_names == model.position_names
    for i, name in enumerate(BASE_JOINTS):
        joint = plant.GetJointByName(name)
        assert joint.position_start() == i and joint.velocity_start() == i and joint.num_positions() == 1
    # body DOFs in thesis order: q[5 + n] is Qn
    assert model.thesis_index["Q01"] == 6 and model.thesis_index["Q49"] == 54
    assert model.position_names[model.thesis_index["Q39"]] == "r_knee_flexion"
    assert model.position_names[model.thesis_index["Q46"]] == "l_knee_flexion"
    assert model.index("base_z") == 2 and model.index("Q42") == 47
    # q̇ = v: the N(q) map is the identity
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, np.random.default_rng(0).uniform(-0.3, 0.3, 55))
    v = np.arange(55.0)
    assert np.allclose(plant.MapVelocityToQDot(context, v), v)


def test_every_body_joint_is_an_actuated_revolute(model):
    plant = model.plant
    for name in model.position_names[6:]:
        joint = plant.GetJointByName(name)
        assert joint.type_name() == "revolute"
    actuated = {plant.get_joint_actuator(JointActuatorIndex(i)).joint().name() for i in range(plant.num_actuators())}
    assert actuated == set(model.position_names[6:])


@pytest.mark.parametrize("freeze_set, count", [("running", 33), ("upper_body", 44), ("walking", 38), ("none", 55)])
def test_active_counts(model, freeze_set, count):
    active = model.active_indices(freeze_set)
    frozen = model.frozen_indices(freeze_set)
    assert len(active) == count
    assert len(frozen) == 55 - count
    assert np.all(np.diff(active) > 0) and set(active[:6]) == set(range(6))
    assert sorted(set(active) | set(frozen)) == list(range(55))


def test_running_freeze_set_is_thesis_7_6_1(model):
    frozen = {model.position_names[i] for i in model.frozen_indices("running")}
    expected_q = ["Q06", "Q09", "Q12", "Q13", "Q14", "Q22", "Q23", "Q15", "Q16", "Q17", "Q24", "Q25", "Q26",
                  "Q18", "Q19", "Q27", "Q28", "Q20", "Q21", "Q29", "Q30", "Q35"]
    assert frozen == {model.position_names[model.thesis_index[q]] for q in expected_q}


def test_total_mass_and_segment_lengths(model, data):
    assert model.total_mass_kg == pytest.approx(sum(s.mass_kg for s in data.segments.values()), abs=1e-12)
    assert model.total_mass_kg == pytest.approx(70.49, abs=1e-9)
    # each body's mass equals the data
    for name, seg in data.segments.items():
        assert model.body_for_segment(name).default_mass() == pytest.approx(seg.mass_kg)
    assert model.segment_lengths() == {n: s.length_m for n, s in data.segments.items()}
    # Table I link lengths (walking paper) appear as joint-to-joint distances in the plant
    plant = model.plant
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, model.standing_positions())

    def p(body):
        return plant.EvalBodyPoseInWorld(context, plant.GetBodyByName(body)).translation()

    for side in "rl":
        assert np.linalg.norm(p(f"{side}_shank") - p(f"{side}_thigh")) == pytest.approx(0.44)
        assert np.linalg.norm(p(f"{side}_talus") - p(f"{side}_shank")) == pytest.approx(0.43)
        assert np.linalg.norm(p(f"{side}_forearm") - p(f"{side}_upper_arm")) == pytest.approx(0.28)
        assert np.linalg.norm(p(f"{side}_hand") - p(f"{side}_forearm")) == pytest.approx(0.26)
        assert np.linalg.norm(p(f"{side}_upper_arm") - p(f"{side}_clavicle")) == pytest.approx(0.21)
    # stature: sole to vertex
    head_top = p("head") + np.array([0, 0, data.segments["head"].length_m])
    assert head_top[2] == pytest.approx(model.stature_m, abs=1e-12)
    assert model.stature_m == pytest.approx(1.77)


# A few values copied from the seed tables, to tie the data files to their sources.
THESIS_SPOT_CHECKS = {
    "running": {"Q39": (10.0, 135.0), "Q18": (-91.0, -89.9427), "Q40": (-20.1175, 54.4721), "Q42": (-70.8319, 0.0229),
                "Q36": (-20.0, 10.0), "Q03": (-15.0177, 15.0521)},
    "upper_body": {"Q06": (-15.0, 15.0), "Q18": (-120.0, -89.9427), "Q15": (-10.0, -0.5730), "Q39": (10.0, 135.0)},
    "walking": {"Q39": (0.0, 138.0), "Q40": (-20.0, 55.0), "Q36": (-46.0, 34.0), "Q18": (-140.0, 0.0),
                "Q37": (-41.0, 102.0), "Q41": (-10.0, 10.0)},
}


@pytest.mark.parametrize("limit_set", ["running", "upper_body", "walking"])
def test_joint_limits_equal_tables(data, limit_set):
    model = build_human(limit_set=limit_set)
    table = data.limit_sets_deg[limit_set]
    for q, (lo, hi) in table.items():
        joint = model.plant.GetJointByName(model.position_names[model.thesis_index[q]])
        assert joint.position_lower_limits()[0] == pytest.approx(math.radians(lo), abs=1e-12)
        assert joint.position_upper_limits()[0] == pytest.approx(math.radians(hi), abs=1e-12)
        i = model.thesis_index[q]
        assert model.q_lower[i] == pytest.approx(math.radians(lo), abs=1e-12)
        assert model.q_upper[i] == pytest.approx(math.radians(hi), abs=1e-12)
    for q, (lo, hi) in THESIS_SPOT_CHECKS[limit_set].items():
        assert table[q] == (lo, hi)
    assert np.all(np.isinf(model.q_lower[:6])) and np.all(np.isinf(model.q_upper[:6]))


def test_upper_body_falls_back_to_running(data):
    ub, run = data.limit_sets_deg["upper_body"], data.limit_sets_deg["running"]
    changed = {q for q in run if ub[q] != run[q]}
    assert changed == {"Q06", "Q09", "Q12", "Q15", "Q16", "Q17", "Q18", "Q24", "Q25", "Q26", "Q27"}


def test_effort_limits_equal_table_7_5(model, data):
    plant = model.plant
    for i in range(plant.num_actuators()):
        actuator = plant.get_joint_actuator(JointActuatorIndex(i))
        q = next(k for k, j in model.thesis_index.items() if model.position_names[j] == actuator.joint().name())
        lo, hi = data.torque_limits[q]
        assert actuator.effort_limit() == pytest.approx(max(abs(lo), abs(hi)))
        assert model.tau_lower[model.thesis_index[q]] == lo and model.tau_upper[model.thesis_index[q]] == hi
    assert data.torque_limits["Q39"] == (-259.1, 103.2) and data.torque_limits["Q37"] == (-167.0, 204.0)
    assert np.all(model.tau_lower[:6] == 0) and np.all(model.tau_upper[:6] == 0)
    doubled = build_human(torque_scale=2.0)
    assert np.allclose(doubled.tau_upper, 2 * model.tau_upper)
    assert doubled.plant.get_joint_actuator(JointActuatorIndex(0)).effort_limit() == pytest.approx(300.0)


def test_committed_sdf_equals_generator_output():
    assert SDF_PATH.read_text() == generate_sdf(), "run: python -m drake_runner.model.sdf_writer"


def test_contact_points(model):
    names = {f"{s}_{a}_{b}" for s in "rl" for a in ("heel", "ball", "toe") for b in ("center", "medial", "lateral")}
    assert set(model.contact_points) == names
    for name, point in model.contact_points.items():
        assert point.p_BC.shape == (3,)
        frame = model.plant.GetFrameByName(name)  # SDF <frame> on the foot link
        assert frame.body().name() == point.body_name
        assert np.allclose(frame.GetFixedPoseInBodyFrame().translation(), point.p_BC)
    assert model.contact_points["r_toe_center"].body_name == "r_forefoot"
    assert model.contact_points["l_heel_center"].body_name == "l_rearfoot"


def test_q_neutral_uses_midpoints_for_frozen(model):
    q = model.q_neutral()
    i = model.thesis_index["Q18"]
    assert q[i] == pytest.approx(math.radians(0.5 * (-91.0 - 89.9427)))
    assert np.all(q[6:] >= model.q_lower[6:] - 1e-12) and np.all(q[6:] <= model.q_upper[6:] + 1e-12)


def test_joint_limit_overrides():
    m = build_human(joint_limit_overrides={"r_knee_flexion": (0.0, 2.0), "Q46": (0.1, 2.1)})
    assert m.q_lower[m.thesis_index["Q39"]] == 0.0 and m.q_upper[m.thesis_index["Q46"]] == 2.1
