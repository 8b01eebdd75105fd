"""The covariance updated in the wrong order: the gain from P_{k−1|k−1}, then the propagation.

The mean is predicted correctly, but the Kalman gain is computed from the covariance before the
time update (K = P Cᵀ(C P Cᵀ + R)⁻¹ instead of P⁻), and the covariance returned is the updated
one propagated afterwards, F P_upd Fᵀ + Q: the update and the prediction of P swapped.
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
MESSAGE_CONTAINS = ["largest error", "covariance before the prediction"]


def ekf_step(xi, P, u, y, C, Q, R, dt, vehicle=None):
    """Gain and covariance update with the old P, then P propagated."""
    vehicle = NPSAUV() if vehicle is None else vehicle
    xi, P, u, C = (np.asarray(a, dtype=float) for a in (xi, P, u, C))
    x, d = xi[:12], xi[12:]
    A = np.zeros((18, 18))
    A[:12, :12] = jacobian(x, u, vehicle, ["n", "delta_s"])[0]
    A[6:12, 12:] = np.eye(6)
    f = np.zeros(18)
    f[:12] = state_derivative(x, u, vehicle)
    f[6:12] += d
    Z = np.zeros((19, 19))
    Z[:18, :18], Z[:18, 18] = A, f
    E = scipy.linalg.expm(Z * dt)
    F, h = E[:18, :18], E[:18, 18]
    K = np.linalg.solve(C @ P @ C.T + R, C @ P).T  # the mistake: P instead of P⁻
    IKC = np.eye(18) - K @ C
    P_upd = IKC @ P @ IKC.T + K @ R @ K.T
    x_pred = xi + h
    x_new = x_pred + K @ (np.asarray(y, dtype=float) - C @ x_pred)
    return x_new, F @ P_upd @ F.T + Q
