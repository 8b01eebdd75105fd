"""The disturbance estimate kept in the state but not fed into the prediction.

The filter carries d̂ (and the measurements still correct it), but the drift of the prediction
is f(x, u) instead of f(x, u) + E d̂, and the Jacobian lacks the E block: the model the
controller is offset-free with is not the one the filter predicts with.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from auvlab.dynamics import state_derivative
from auvlab.grading.keys.ex10 import settled_disturbance, target_calculation
from auvlab.jacobians import jacobian
from auvlab.vehicles.npsauv import NPSAUV

__all__ = ["ekf_step", "settled_disturbance", "target_calculation"]

CAUGHT_BY = ["test_ekf_step_estimate", "test_ekf_step_covariance"]
MESSAGE_CONTAINS = ["largest error", "not fed into the prediction"]


def ekf_step(xi, P, u, y, C, Q, R, dt, vehicle=None):
    """Predict with f(x, u) and [[df/dx, 0], [0, 0]], then update."""
    vehicle = NPSAUV() if vehicle is None else vehicle
    xi, P, u, C = (np.asarray(a, dtype=float) for a in (xi, P, u, C))
    x = xi[:12]
    A = np.zeros((18, 18))
    A[:12, :12] = jacobian(x, u, vehicle, ["n", "delta_s"])[0]  # the mistake: no E block
    f = np.zeros(18)
    f[:12] = state_derivative(x, u, vehicle)  # the mistake: no + E d
    Z = np.zeros((19, 19))
    Z[:18, :18], Z[:18, 18] = A, f
    E = scipy.linalg.expm(Z * dt)
    F, h = E[:18, :18], E[:18, 18]
    x_pred = xi + h
    P_pred = F @ P @ F.T + Q
    K = np.linalg.solve(C @ P_pred @ C.T + R, C @ P_pred).T
    x_new = x_pred + K @ (np.asarray(y, dtype=float) - C @ x_pred)
    IKC = np.eye(18) - K @ C
    return x_new, IKC @ P_pred @ IKC.T + K @ R @ K.T
