"""A horizon a little shorter than the propeller's way back: Np = 50 (12.5 s), Nc = 5.

It settles in time, but the plan still cannot see the propeller return from its peak at
40 RPM/s (71 samples), so it drives it a little too high: an overshoot of a few percent.
"""

from __future__ import annotations

import math

from auvlab.grading.keys.ex11 import unwind_samples  # part 2 is right

__all__ = ["design", "unwind_samples"]

CAUGHT_BY = ["test_overshoot"]
MESSAGE_CONTAINS = {"test_overshoot": ["largest error", "overshoots", "allowed <= 1 %"]}


def design():
    per_rad2 = 0.1 * (180.0 / math.pi) ** 2
    return {
        "Np": 50,
        "Nc": 5,
        "Q": {"u": 400.0, "v": 100.0, "w": 10.0, "p": 1.0, "q": 400.0, "r": 500.0, "theta": 400.0},
        "R": {"n": 0.01, "delta_s": per_rad2},
        "P": "Q",
    }
