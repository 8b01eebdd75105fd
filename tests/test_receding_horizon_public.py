"""The receding-horizon move and plan (auvlab.receding_horizon.receding_horizon_move and
planned_inputs): hand-worked values, and agreement with what LinearMPC applies and reports."""

from __future__ import annotations

import numpy as np
import pytest

import auvlab as auv
from auvlab.exceptions import DimensionError, NonFiniteError


def test_move_and_plan_by_hand():
    dU = [1.0, 10.0, 2.0, 20.0, 3.0, 30.0]  # [du_0; du_1; du_2] for two inputs
    np.testing.assert_array_equal(auv.receding_horizon_move(dU, [0.5, 5.0]), [1.5, 15.0])
    np.testing.assert_array_equal(
        auv.planned_inputs(dU, [0.5, 5.0]), [[1.5, 3.5, 6.5], [15.0, 35.0, 65.0]]
    )


@pytest.mark.parametrize(
    ("dU", "u_prev", "error"),
    [
        (np.arange(5.0), np.zeros(2), DimensionError),
        (np.zeros(0), np.zeros(2), DimensionError),
        ([np.nan, 0.0], np.zeros(2), NonFiniteError),
        (np.zeros(2), [np.inf, 0.0], NonFiniteError),
    ],
)
def test_move_and_plan_reject(dU, u_prev, error):
    for func in (auv.receding_horizon_move, auv.planned_inputs):
        with pytest.raises(error):
            func(dU, u_prev)


@pytest.mark.parametrize("Nc", [1, 3, 8])
def test_move_and_plan_are_what_linear_mpc_applies(Nc):
    rng = np.random.default_rng(11)
    F = 0.8 * np.eye(3) + rng.uniform(-0.15, 0.15, (3, 3))
    G = rng.uniform(-0.5, 0.5, (3, 2))
    mpc = auv.LinearMPC(
        F,
        G,
        Np=8,
        Nc=Nc,
        Q=[1.0, 1.0, 0.5],
        R=[0.1, 0.1],
        x_ref=[1.0, -0.5, 0.0],
        du_min=[-0.3, -0.2],
        du_max=[0.3, 0.2],
    )
    u_prev = np.array([0.5, -0.4])
    u, info = mpc.step([0.2, 0.1, -0.3], u_prev)
    assert info.success
    # the plan's moves, recovered from an independent QP solve of the same problem (DAQP)
    X_free = mpc.prediction.Sx @ np.array([0.2, 0.1, -0.3]) + mpc.prediction.Su @ u_prev
    qp = mpc.builder.build(X_free, mpc.prediction.Sdu, mpc.x_ref, u_prev)
    dU = auv.QPSolver("daqp").solve(qp).du
    np.testing.assert_allclose(auv.receding_horizon_move(dU, u_prev), u, atol=1e-8)
    np.testing.assert_allclose(auv.planned_inputs(dU, u_prev), info.planned_inputs, atol=1e-7)
