"""The scalar fast path equals the numpy reference model to 1e-12."""

import numpy as np
import pytest

from prr_model.dynamics import Dynamics
from prr_model.fast import FastModel, solve3
from prr_model.kinematics import Kinematics, WorkspaceError


def test_solve3_matches_numpy():
    rng = np.random.default_rng(0)
    for _ in range(100):
        A, b = rng.normal(size=(3, 3)), rng.normal(size=3)
        np.testing.assert_allclose(
            solve3(A.tolist(), b.tolist()), np.linalg.solve(A, b), rtol=1e-10
        )


@pytest.mark.parametrize("friction", [True, False])
def test_fast_model_equals_reference(params, friction):
    kin = Kinematics(params)
    dyn = Dynamics(params, kin, friction=friction)
    fast = FastModel(params, friction=friction)
    rng = np.random.default_rng(5)
    for x in kin.random_poses(200, rng):
        xd = rng.normal(0, 1, 3) * [0.4, 0.4, 1.0]
        cfg = kin.inverse(x)
        ref = dyn.terms(cfg, xd)
        qad = ref.J_qax @ xd
        st = fast.evaluate(cfg.qa, qad, x + rng.normal(0, 1e-3, 3), qp_measured=cfg.qp)
        np.testing.assert_allclose(st.x, x, atol=1e-12)
        np.testing.assert_allclose(st.xd, xd, atol=1e-11)
        np.testing.assert_allclose(st.qp, cfg.qp, atol=1e-12)
        for a, b in ((st.J, ref.J), (st.M, ref.M), (st.C, ref.C), (st.friction, ref.friction)):
            np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-10 * np.max(np.abs(b)))
        F = rng.normal(0, 10, 3)
        np.testing.assert_allclose(st.torques(F), ref.torques(F), rtol=1e-10)


def test_assembly_mode_check(params):
    kin = Kinematics(params)
    cfg = kin.inverse(np.zeros(3))
    with pytest.raises(WorkspaceError, match="assembly_mode"):
        FastModel(params).evaluate(
            cfg.qa, np.zeros(3), np.zeros(3), qp_measured=cfg.qp + [0.0, 0.3, 0.0]
        )
