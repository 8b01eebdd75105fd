"""The paper's own design: Np = Nc = 40 with its weights (Q on u, v, w, p, q, r plus θ).

Its 10 s horizon is shorter than the 17.6 s the propeller needs to come back from its peak
(about 1500 RPM) to the 796 RPM of 1 m/s: it overshoots by about 13 %, rings, settles late, and
its 80 move variables are twice the compute budget.
"""

from __future__ import annotations

import math

from auvlab.grading.keys.ex11 import unwind_samples  # part 2 is right

__all__ = ["design", "unwind_samples"]

CAUGHT_BY = ["test_settling_time", "test_overshoot", "test_compute_budget"]
MESSAGE_CONTAINS = {
    "test_settling_time": ["largest error", "settles", "allowed <= 60 s"],
    "test_overshoot": ["largest error", "overshoots"],
    "test_compute_budget": ["largest error", "move variables", "got Nc·nu = 40·2 = 80"],
}


def design():
    per_rad2 = 0.1 * (180.0 / math.pi) ** 2  # 0.1 per deg²
    return {
        "Np": 40,
        "Nc": 40,
        "Q": {"u": 400.0, "v": 100.0, "w": 10.0, "p": 1.0, "q": 400.0, "r": 500.0, "theta": 400.0},
        "R": {"n": 0.01, "delta_s": per_rad2},
    }
