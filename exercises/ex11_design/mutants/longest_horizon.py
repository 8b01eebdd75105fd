"""Longer is always better, read literally: Np = 160 (40 s) with Nc = 5 and the paper's weights.

With only 5 moves spread over a 40 s plan, and the terminal weight P = Q on the far end, the
controller is cautious: no overshoot, within the compute budget, but it settles too late.
"""

from __future__ import annotations

import math

from auvlab.grading.keys.ex11 import unwind_samples  # part 2 is right

__all__ = ["design", "unwind_samples"]

CAUGHT_BY = ["test_settling_time"]
MESSAGE_CONTAINS = {"test_settling_time": ["largest error", "settles", "over the spec"]}


def design():
    per_rad2 = 0.1 * (180.0 / math.pi) ** 2
    return {
        "Np": 160,
        "Nc": 5,
        "Q": {"u": 400.0, "v": 100.0, "w": 10.0, "p": 1.0, "q": 400.0, "r": 500.0, "theta": 400.0},
        "R": {"n": 0.01, "delta_s": per_rad2},
    }
