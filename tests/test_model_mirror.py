"""The left/right mirror map: involution, and it mirrors every body and contact point (y -> -y)."""

import numpy as np
import pytest

from drake_runner.model.human import build_human
from drake_runner.model.mirror import mirror_name

M = np.diag([1.0, -1.0, 1.0])


@pytest.fixture(scope="module")
def model():
    return build_human()


def _random_pose(model, seed):
    rng = np.random.default_rng(seed)
    q = rng.uniform(-0.6, 0.6, 55)
    q[0:3] = rng.uniform(-1.0, 1.0, 3)
    return q


def test_mirror_twice_is_identity(model):
    for seed in range(5):
        q = _random_pose(model, seed)
        assert np.array_equal(model.mirror(model.mirror(q)), q)
    assert model.mirror_permutation.dtype.kind == "i" and model.mirror_sign.shape == (55,)


def test_mirror_map_entries(model):
    i = model.index
    assert model.mirror_permutation[i("r_knee_flexion")] == i("l_knee_flexion")
    assert model.mirror_sign[i("r_knee_flexion")] == 1.0
    assert [model.mirror_sign[k] for k in range(6)] == [1, -1, 1, -1, 1, -1]
    assert model.mirror_sign[i("spine1_tilt")] == -1 and model.mirror_sign[i("spine1_twist")] == -1
    assert model.mirror_sign[i("spine1_bend")] == 1 and model.mirror_sign[i("neck2_bend")] == 1


def test_mirror_mirrors_every_body_and_contact_point(model):
    plant = model.plant
    ctx, ctx_m = plant.CreateDefaultContext(), plant.CreateDefaultContext()
    bodies = [plant.get_body(b) for b in plant.GetBodyIndices(plant.GetModelInstanceByName("human"))]
    bodies += [plant.GetBodyByName(f"{n}_link") for n in ("base_x", "base_y", "base_z", "base_yaw", "base_pitch")]
    for seed in range(3):
        q = _random_pose(model, seed)
        plant.SetPositions(ctx, q)
        plant.SetPositions(ctx_m, model.mirror(q))
        for body in bodies:
            X = plant.EvalBodyPoseInWorld(ctx, body)
            X_m = plant.EvalBodyPoseInWorld(ctx_m, plant.GetBodyByName(mirror_name(body.name())))
            assert np.allclose(X_m.translation(), M @ X.translation(), atol=1e-9), body.name()
            assert np.allclose(X_m.rotation().matrix(), M @ X.rotation().matrix() @ M, atol=1e-9), body.name()
        for name in model.contact_points:
            assert np.allclose(model.p_WC(ctx_m, mirror_name(name)), M @ model.p_WC(ctx, name), atol=1e-9), name
        com = plant.CalcCenterOfMassPositionInWorld(ctx)
        assert np.allclose(plant.CalcCenterOfMassPositionInWorld(ctx_m), M @ com, atol=1e-9)
