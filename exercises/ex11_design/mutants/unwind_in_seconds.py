"""The horizon rule in seconds, not samples: the rate per second used as if it were per sample."""

from __future__ import annotations

import math

from auvlab.grading.keys.ex11 import design  # part 1 is right

__all__ = ["design", "unwind_samples"]

CAUGHT_BY = ["test_unwind_samples"]
MESSAGE_CONTAINS = {"test_unwind_samples": ["largest error", "rate_per_s·dt per sample"]}


def unwind_samples(n_peak, n_final, rate_per_s, dt):
    if not rate_per_s > 0:
        raise ValueError(f"rate_per_s: expected > 0, got {rate_per_s}")
    return math.ceil(abs(n_peak - n_final) / rate_per_s)
