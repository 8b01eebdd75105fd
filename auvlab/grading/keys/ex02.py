"""Answer key of exercise 02's understanding part: the axis of a steady, stable free spin.

Examples
--------
>>> import numpy as np
>>> axis = free_spin_axis(np.diag([1.0, 3.0, 2.0]))
>>> np.round(np.abs(axis), 12)
array([0., 1., 0.])
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ...exceptions import ConfigurationError

__all__ = ["free_spin_axis"]


def free_spin_axis(inertia: ArrayLike) -> np.ndarray:
    """Unit axis about which a body spins steadily with no moment, and stably.

    A body rotating at ω with v = 0 needs the moment ω × (I_b ω) (Euler's equations, the
    ω × I_b ω term of C_RB(ν)ν). It vanishes exactly when I_b ω is parallel to ω: ω along an
    eigenvector of I_b, a principal axis. Of the three, rotation about the axes of the largest
    and the smallest principal moment is stable, about the intermediate one it is not
    (Goldstein, *Classical Mechanics*, sec. 5.6); this returns the axis of the **largest**.

    Parameters
    ----------
    inertia : (3, 3) array_like
        A symmetric, positive definite inertia tensor I_b.

    Returns
    -------
    axis : (3,) ndarray
        Unit eigenvector of the largest eigenvalue (its sign is arbitrary).

    Raises
    ------
    ConfigurationError
        If ``inertia`` is not a symmetric 3×3 matrix.
    """
    I_b = np.asarray(inertia, dtype=float)
    if I_b.shape != (3, 3) or not np.allclose(I_b, I_b.T, rtol=1e-12, atol=1e-12):
        raise ConfigurationError(f"inertia: expected a symmetric (3, 3) tensor, got {I_b!r}")
    _, vectors = np.linalg.eigh(I_b)  # ascending eigenvalues, eigenvectors in columns
    axis = vectors[:, -1]
    return axis / np.linalg.norm(axis)
