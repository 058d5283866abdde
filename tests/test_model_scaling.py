"""Anthropometric scaling: mass scales masses (kinematics unchanged), stature scales every length."""

import numpy as np
import pytest

from drake_runner.model.human import build_human


@pytest.fixture(scope="module")
def reference():
    return build_human()


def _points(model, q):
    plant = model.plant
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q)
    bodies = [plant.get_body(b) for b in plant.GetBodyIndices(plant.GetModelInstanceByName("human"))]
    origins = [plant.EvalBodyPoseInWorld(ctx, b).translation() for b in bodies]
    contacts = [model.p_WC(ctx, n) for n in sorted(model.contact_points)]
    return np.array(origins + contacts), plant.CalcCenterOfMassPositionInWorld(ctx)


def test_double_body_mass(reference):
    heavy = build_human(body_mass_kg=2 * reference.total_mass_kg)
    assert heavy.total_mass_kg == pytest.approx(2 * reference.total_mass_kg, rel=1e-12)
    q = np.random.default_rng(1).uniform(-0.5, 0.5, 55)
    p_ref, com_ref = _points(reference, q)
    p_heavy, com_heavy = _points(heavy, q)
    assert np.allclose(p_heavy, p_ref, atol=1e-12) and np.allclose(com_heavy, com_ref, atol=1e-12)
    assert heavy.stature_m == reference.stature_m
    assert heavy.segment_lengths() == reference.segment_lengths()
    for name in ("r_thigh", "head"):
        I_ref = reference.body_for_segment(name).default_rotational_inertia().CopyToFullMatrix3()
        I_heavy = heavy.body_for_segment(name).default_rotational_inertia().CopyToFullMatrix3()
        assert np.allclose(I_heavy, 2 * I_ref)


def test_stature_scaling(reference):
    s = 1.6 / reference.stature_m
    small = build_human(stature_m=1.6, body_mass_kg=55.0)
    assert small.stature_m == pytest.approx(1.6) and small.total_mass_kg == pytest.approx(55.0)
    q = np.random.default_rng(2).uniform(-0.5, 0.5, 55)
    q[0:3] = [0.3, -0.2, 0.9]
    q_small = q.copy()
    q_small[0:3] *= s  # base translations are lengths too
    p_ref, com_ref = _points(reference, q)
    p_small, com_small = _points(small, q_small)
    assert np.allclose(p_small, s * p_ref, atol=1e-12) and np.allclose(com_small, s * com_ref, atol=1e-12)
    for name, length in reference.segment_lengths().items():
        assert small.segment_lengths()[name] == pytest.approx(s * length)
    k = 55.0 / reference.total_mass_kg
    I_ref = reference.body_for_segment("r_thigh").default_rotational_inertia().CopyToFullMatrix3()
    I_small = small.body_for_segment("r_thigh").default_rotational_inertia().CopyToFullMatrix3()
    assert np.allclose(I_small, k * s**2 * I_ref)
    # standing pose still puts the soles on the ground
    ctx = small.plant.CreateDefaultContext()
    small.plant.SetPositions(ctx, small.standing_positions())
    assert max(abs(small.p_WC(ctx, n)[2]) for n in small.contact_points) < 1e-9
