"""The target without the input limits: the minimum-norm stationary pair on the references.

Right whenever no limit is active; otherwise u_s lies outside [u_min, u_max] (a steady state
the MPC can never reach), and an unreachable reference is returned instead of reported.
"""

from __future__ import annotations

import numpy as np

from auvlab.grading.keys.ex10 import ekf_step, settled_disturbance

__all__ = ["ekf_step", "settled_disturbance", "target_calculation"]

CAUGHT_BY = [
    "test_target_calculation",
    "test_target_is_a_steady_state_within_the_limits",
    "test_unreachable_target_is_reported",
]
MESSAGE_CONTAINS = {
    "test_target_calculation": ["largest error", "without the input limits"],
    "test_target_is_a_steady_state_within_the_limits": ["outside [u_min, u_max]", "largest error"],
    "test_unreachable_target_is_reported": ["expected InfeasibleError"],
}


def target_calculation(A, B, Bd, d_hat, tracked, reference, u_min, u_max, u_ref=None):
    """min |u_s - u_ref|^2 s.t. the steady state meets the references; the limits ignored."""
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    n, m = B.shape
    w = np.asarray(Bd, dtype=float) @ np.asarray(d_hat, dtype=float)
    u0 = np.zeros(m) if u_ref is None else np.asarray(u_ref, dtype=float)
    S = np.linalg.inv(np.eye(n) - A)
    M = (S @ B)[list(tracked)]
    b = np.asarray(reference, dtype=float) - (S @ w)[list(tracked)]
    u_s = u0 + np.linalg.pinv(M) @ (b - M @ u0)
    return S @ (B @ u_s + w), u_s
