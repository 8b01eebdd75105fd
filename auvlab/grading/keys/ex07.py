"""Answer key of exercise 07's understanding part: the moves a rate limit needs for a change.

Examples
--------
>>> samples_to_undo([400.0, 0.1], [800.0, 0.0], [40.0, 0.0698], 0.25)
40
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from ...exceptions import ConfigurationError
from ...mpc.qp import rate_bounds_per_step

__all__ = ["samples_to_undo"]


def samples_to_undo(
    u_prev: ArrayLike, u_target: ArrayLike, rate_per_s: ArrayLike, dt: float
) -> int:
    """Fewest samples in which rate-limited moves take every input from ``u_prev`` to ``u_target``.

    Each move is bounded by |Δu_j| <= rate·Δt (Table 2's limits are per second; a move lasts
    one sample), so input i needs ⌈|u_target,i − u_prev,i| / (rate_i Δt)⌉ moves, and all inputs
    move at once: the answer is the largest of these. A plan with fewer moves (Nc), or a
    prediction horizon with fewer samples (Np), cannot contain the whole change.

    Parameters
    ----------
    u_prev, u_target : (nu,) array_like
        The input now and the input to reach.
    rate_per_s : (nu,) array_like
        Rate limits per second (>= 0, ``inf`` for none).
    dt : float
        Sample time [s], > 0.

    Returns
    -------
    n : int
        The number of samples (0 if the inputs are already there).

    Raises
    ------
    ConfigurationError
        If the shapes differ, a change is needed on an input whose rate limit is 0, or the
        limits or dt are invalid (from :func:`auvlab.rate_bounds_per_step`).
    """
    start = np.atleast_1d(np.asarray(u_prev, dtype=float))
    end = np.atleast_1d(np.asarray(u_target, dtype=float))
    if start.shape != end.shape or start.ndim != 1:
        raise ConfigurationError(
            f"u_target: expected the shape of u_prev {start.shape}, got {end.shape}"
        )
    _, step = rate_bounds_per_step(rate_per_s, dt, 1)
    if step.shape != start.shape:
        raise ConfigurationError(f"rate_per_s: expected {start.size} limits, got {step.size}")
    n = 0
    for change, bound in zip(np.abs(end - start), step, strict=True):
        if change == 0.0:
            continue
        if bound == 0.0:
            raise ConfigurationError("rate_per_s: an input with a zero rate limit cannot move")
        n = max(n, 1 if math.isinf(bound) else math.ceil(change / bound - 1e-9))
    return n
