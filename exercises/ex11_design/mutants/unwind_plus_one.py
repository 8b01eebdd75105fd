"""The horizon rule as floor + 1: right for a partial last sample, one too many for an exact one."""

from __future__ import annotations

from auvlab.grading.keys.ex11 import design  # part 1 is right

__all__ = ["design", "unwind_samples"]

CAUGHT_BY = ["test_unwind_samples"]
MESSAGE_CONTAINS = {"test_unwind_samples": ["largest error 1", "rounding up"]}


def unwind_samples(n_peak, n_final, rate_per_s, dt):
    if not rate_per_s > 0:
        raise ValueError(f"rate_per_s: expected > 0, got {rate_per_s}")
    return int(abs(n_peak - n_final) / (rate_per_s * dt)) + 1
