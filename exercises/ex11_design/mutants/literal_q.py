"""The paper's Q read literally (on u, v, w, p, q, r only: the pitch angle unweighted), Np = 20.

Nothing pulls θ back to 0: the vehicle noses down to gain speed, the 5 s plan does not see the
dive coming, and the depth bound z <= 11 m is broken (by almost 2 m) — besides the overshoot.
"""

from __future__ import annotations

import math

from auvlab.grading.keys.ex11 import unwind_samples  # part 2 is right

__all__ = ["design", "unwind_samples"]

CAUGHT_BY = ["test_limits_held", "test_settling_time", "test_overshoot"]
MESSAGE_CONTAINS = {
    "test_limits_held": ["largest error", "beyond depth z <= 11 m at t = "],
    "test_settling_time": ["largest error"],
    "test_overshoot": ["largest error"],
}


def design():
    per_rad2 = 0.1 * (180.0 / math.pi) ** 2
    return {
        "Np": 20,
        "Nc": 20,
        "Q": {"u": 400.0, "v": 100.0, "w": 10.0, "p": 1.0, "q": 400.0, "r": 500.0},
        "R": {"n": 0.01, "delta_s": per_rad2},
    }
