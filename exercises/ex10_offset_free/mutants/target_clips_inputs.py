"""The unconstrained target, then u_s clipped to the limits (and x_s recomputed from it).

The clipped input is within the limits and x_s is stationary for it, but the references are no
longer met, and when another input could have made up for the clipped one it was not used.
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
    "test_target_calculation": ["largest error", "clipped to the limits"],
    "test_unreachable_target_is_reported": ["expected InfeasibleError"],
}


def target_calculation(A, B, Bd, d_hat, tracked, reference, u_min, u_max, u_ref=None):
    """The minimum-norm target, clipped into [u_min, u_max]."""
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    n, m = B.shape
    w = np.asarray(Bd, dtype=float) @ np.asarray(d_hat, dtype=float)
    u0 = np.zeros(m) if u_ref is None else np.asarray(u_ref, dtype=float)
    S = np.linalg.inv(np.eye(n) - A)
    M = (S @ B)[list(tracked)]
    b = np.asarray(reference, dtype=float) - (S @ w)[list(tracked)]
    u_s = np.clip(u0 + np.linalg.pinv(M) @ (b - M @ u0), u_min, u_max)
    return S @ (B @ u_s + w), u_s
