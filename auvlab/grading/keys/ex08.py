"""Answer key of exercise 08's understanding part: what a closed-loop Jacobian says about growth.

Examples
--------
>>> verdict, rho, gain = perturbation_growth([[0.9, 1.5], [0.0, 0.5]])
>>> verdict, round(rho, 6), round(gain, 4)
('grows then decays', 0.9, 1.8021)
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ...exceptions import ConfigurationError

__all__ = ["VERDICTS", "perturbation_growth"]

VERDICTS = ("decays", "grows then decays", "grows", "marginal")
"""The possible answers of :func:`perturbation_growth`."""

_MARGIN = 1e-9


def perturbation_growth(J: ArrayLike) -> tuple[str, float, float]:
    """Classify how a small perturbation δx_{k+1} = J δx_k of a closed loop evolves.

    The spectral radius ρ(J) = max |λ_i| governs the **asymptotic** behaviour: ‖J^k‖ ~ ρ^k, so
    every perturbation dies out iff ρ < 1. The growth over **one** sample is bounded by the
    induced 2-norm ‖J‖₂ (the largest singular value), reached by the worst perturbation. For a
    non-normal J, ‖J‖₂ > 1 > ρ is possible: a perturbation first grows, then decays.

    Parameters
    ----------
    J : (n, n) array_like
        The Jacobian of the closed-loop map x_{k+1} = Φ(x_k) at a fixed point (or any matrix).

    Returns
    -------
    verdict : str
        ``"marginal"`` if |ρ − 1| <= 1e-9; else ``"grows"`` if ρ > 1; else ``"grows then
        decays"`` if ‖J‖₂ > 1 + 1e-9; else ``"decays"`` (no perturbation grows, at any sample).
    spectral_radius : float
        ρ(J).
    one_step_gain : float
        ‖J‖₂ = max over δx of ‖J δx‖ / ‖δx‖.

    Raises
    ------
    ConfigurationError
        If J is not a finite square matrix.
    """
    M = np.asarray(J, dtype=float)
    if M.ndim != 2 or M.shape[0] != M.shape[1] or M.size == 0 or not np.all(np.isfinite(M)):
        raise ConfigurationError(f"J: expected a finite square matrix, got shape {M.shape}")
    rho = float(np.max(np.abs(np.linalg.eigvals(M))))
    gain = float(np.linalg.norm(M, 2))
    if abs(rho - 1.0) <= _MARGIN:
        verdict = "marginal"
    elif rho > 1.0:
        verdict = "grows"
    elif gain > 1.0 + _MARGIN:
        verdict = "grows then decays"
    else:
        verdict = "decays"
    return verdict, rho, gain
