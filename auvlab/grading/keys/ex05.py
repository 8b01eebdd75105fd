"""Answer key of exercise 05's understanding part: the largest stable forward-Euler step.

Examples
--------
>>> round(euler_step_limit([[-4.0, 0.0], [0.0, -1.0]]), 12)
0.5
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ...exceptions import ConfigurationError

__all__ = ["euler_step_limit"]


def euler_step_limit(A: ArrayLike) -> float:
    """Largest Δt for which forward Euler keeps every decaying mode of ẋ = A x decaying.

    Forward Euler maps an eigenvalue λ of A to 1 + λΔt (the exact map is e^{λΔt}). A mode with
    Re λ < 0 decays in the Euler model iff |1 + λΔt| < 1, i.e. Δt < −2 Re λ / |λ|²; for a real
    λ this is Δt < 2/|λ|, but for a lightly damped complex pair it is much less than 2/|λ|.
    Integrators (λ = 0) stay at 1 for every Δt and do not limit it.

    Parameters
    ----------
    A : (n, n) array_like
        Continuous-time system matrix with no eigenvalue of positive real part.

    Returns
    -------
    dt_max : float
        min over the eigenvalues with Re λ < 0 of −2 Re λ / |λ|² [s]; ``inf`` if there is none.

    Raises
    ------
    ConfigurationError
        If A is not square, not finite, or has an eigenvalue with Re λ > 0 (a mode that grows
        in continuous time: there is no step to keep it "decaying").
    """
    A = np.asarray(A, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1] or not np.all(np.isfinite(A)):
        raise ConfigurationError(f"A: expected a finite square matrix, got shape {A.shape}")
    values = np.linalg.eigvals(A)
    scale = max(1.0, float(np.max(np.abs(values)))) if values.size else 1.0
    tol = 1e-9 * scale
    if np.any(values.real > tol):
        raise ConfigurationError("A: has an eigenvalue with positive real part (an unstable mode)")
    decaying = values[values.real < -tol]
    if decaying.size == 0:
        return float("inf")
    return float(np.min(-2.0 * decaying.real / np.abs(decaying) ** 2))
