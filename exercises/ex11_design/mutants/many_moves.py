"""A good loop at too high a price: Bryson's weights, Np = 80 and Nc = 25 moves.

It settles fast with no overshoot, but its QP has 50 move variables per step, over the compute
budget of 40: five moves more than it needs (Nc = 10 meets the same specification).
"""

from __future__ import annotations

import math

from auvlab.grading.keys.ex11 import unwind_samples  # part 2 is right

__all__ = ["design", "unwind_samples"]

CAUGHT_BY = ["test_compute_budget"]
MESSAGE_CONTAINS = {
    "test_compute_budget": ["largest error", "move variables", "got Nc·nu = 25·2 = 50"]
}


def design():
    deg = math.pi / 180.0
    return {
        "Np": 80,
        "Nc": 25,
        "Q": {"u": 1e4, "w": 400.0, "theta": 1.0 / (5 * deg) ** 2, "q": 1.0 / (2 * deg) ** 2},
        "R": {"n": 0.01, "delta_s": 1.0 / deg**2},
    }
