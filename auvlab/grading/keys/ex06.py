"""Answer key of exercise 06's understanding part: how long a horizon sees a move's effect.

Examples
--------
>>> samples_to_reach([[0.9]], [[0.1]], [[1.0]], 0.9)
22
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ...exceptions import ConfigurationError
from ...prediction import augment_delta_u, prediction_matrices

__all__ = ["samples_to_reach"]

_MAX_SAMPLES = 100_000


def samples_to_reach(A: ArrayLike, B: ArrayLike, C: ArrayLike, fraction: float) -> int:
    """First i >= 1 at which the predicted y(k+i) after one move reaches ``fraction`` of its end.

    With Nc = 1 the only move Δu_0 is a step of the input, held: the first column of Wang's Φ
    (with x_e = 0) is the plant's step response, y(k+i) = C (I + A + … + A^{i−1}) B Δu_0, and it
    tends to the DC gain y_∞ = C (I − A)⁻¹ B Δu_0. A horizon Np shorter than the answer never
    sees the move reach that fraction of its effect.

    Parameters
    ----------
    A : (nx, nx) array_like
        Stable discrete plant x_{k+1} = A x_k + B u_k (every |eigenvalue| < 1).
    B : (nx, 1) array_like
    C : (1, nx) array_like
        One input, one output, with a nonzero DC gain.
    fraction : float
        In (0, 1].

    Returns
    -------
    i : int
        The first sample with y(k+i)/y_∞ >= fraction (the first crossing, also when the
        response overshoots and comes back).

    Raises
    ------
    ConfigurationError
        If the plant is not single-input single-output, not stable, has zero DC gain, or the
        fraction is outside (0, 1].
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.asarray(B, dtype=float).reshape(A.shape[0], -1)
    C = np.asarray(C, dtype=float).reshape(-1, A.shape[0])
    if B.shape[1] != 1 or C.shape[0] != 1:
        raise ConfigurationError("B, C: expected one input and one output")
    if not 0.0 < float(fraction) <= 1.0:
        raise ConfigurationError(f"fraction: expected a number in (0, 1], got {fraction!r}")
    if np.max(np.abs(np.linalg.eigvals(A))) >= 1.0:
        raise ConfigurationError("A: expected a stable plant (every |eigenvalue| < 1)")
    dc = float((C @ np.linalg.solve(np.eye(A.shape[0]) - A, B))[0, 0])
    if abs(dc) < 1e-12:
        raise ConfigurationError("A, B, C: the DC gain is zero")
    A_e, B_e, C_e = augment_delta_u(A, B, C)
    Np = 64
    while Np <= _MAX_SAMPLES:
        _, Phi = prediction_matrices(A_e, B_e, C_e, Np, 1)
        ratio = Phi[:, 0] / dc
        hits = np.nonzero(ratio >= float(fraction) - 1e-12)[0]
        if hits.size:
            return int(hits[0]) + 1
        Np *= 2
    raise ConfigurationError(f"fraction: not reached within {_MAX_SAMPLES} samples")
