"""The covariance propagated with the Jacobian at the predicted mean x̂⁻ instead of x̂_{k−1|k−1}.

The mean is right (the exact ZOH from the updated estimate); F = e^{AΔt} is then re-evaluated at
the point the prediction arrives at, so P⁻ = F(x̂⁻) P F(x̂⁻)ᵀ + Q. Away from a steady state the
two points differ by h and so do the covariance and the gain.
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
MESSAGE_CONTAINS = ["largest error", "Jacobian at the predicted estimate"]


def _augmented(xi, u, vehicle):
    x, d = xi[:12], xi[12:]
    A = np.zeros((18, 18))
    A[:12, :12] = jacobian(x, u, vehicle, ["n", "delta_s"])[0]
    A[6:12, 12:] = np.eye(6)
    f = np.zeros(18)
    f[:12] = state_derivative(x, u, vehicle)
    f[6:12] += d
    return A, f


def ekf_step(xi, P, u, y, C, Q, R, dt, vehicle=None):
    """Predict (F at the predicted mean), then update."""
    vehicle = NPSAUV() if vehicle is None else vehicle
    xi, P, u, C = (np.asarray(a, dtype=float) for a in (xi, P, u, C))
    A, f = _augmented(xi, u, vehicle)
    Z = np.zeros((19, 19))
    Z[:18, :18], Z[:18, 18] = A, f
    h = scipy.linalg.expm(Z * dt)[:18, 18]
    x_pred = xi + h
    A_pred, _ = _augmented(x_pred, u, vehicle)  # the mistake: the Jacobian at x̂⁻
    F = scipy.linalg.expm(A_pred * dt)
    P_pred = F @ P @ F.T + Q
    K = np.linalg.solve(C @ P_pred @ C.T + R, C @ P_pred).T
    x_new = x_pred + K @ (np.asarray(y, dtype=float) - C @ x_pred)
    IKC = np.eye(18) - K @ C
    return x_new, IKC @ P_pred @ IKC.T + K @ R @ K.T
