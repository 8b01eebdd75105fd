"""Answer key of exercise 09's understanding part: the heading that holds a track in a current.

Examples
--------
>>> import numpy as np
>>> np.round(crab_heading(1.0, [0.0, 0.5], 0.0), 6)  # north along a track, current to the east
array([-0.523599,  0.866025])
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from ...exceptions import ConfigurationError
from ...kinematics import wrap_to_pi

__all__ = ["crab_heading"]


def crab_heading(speed: float, current: ArrayLike, track: float) -> np.ndarray:
    """Heading ψ and speed over ground of a vehicle that holds a straight track in a current.

    The vehicle moves through the water at ``speed`` U along its heading (no sway, level), so
    over ground it moves at U [cos ψ, sin ψ] + [c_N, c_E]. To stay on the track χ, the part of
    the current across the track, c_⊥ = −c_N sin χ + c_E cos χ, must be cancelled:
    U sin(ψ − χ) = −c_⊥, so ψ = χ − asin(c_⊥/U) (the vehicle "crabs" into the current), and the
    speed over ground is U cos(ψ − χ) + c_∥ = √(U² − c_⊥²) + c_N cos χ + c_E sin χ.

    Parameters
    ----------
    speed : float
        Speed through the water [m/s], > 0.
    current : (2,) or (3,) array_like
        The current in NED [m/s] (a down component is ignored).
    track : float
        The course over ground to hold [rad], 0 = north, pi/2 = east.

    Returns
    -------
    answer : (2,) ndarray
        ``[heading, ground_speed]``, the heading wrapped into [−π, π).

    Raises
    ------
    ConfigurationError
        If ``speed`` is not > 0, ``current`` has not 2 or 3 entries, or the cross-track current
        is as fast as the vehicle (|c_⊥| >= U: the track cannot be held).
    """
    U = float(speed)
    c = np.asarray(current, dtype=float).ravel()
    if not (U > 0.0 and math.isfinite(U)):
        raise ConfigurationError(f"speed: expected a speed > 0, got {speed!r}")
    if c.size not in (2, 3):
        raise ConfigurationError(f"current: expected 2 or 3 entries (NED), got {c.size}")
    chi = float(track)
    cross = -c[0] * math.sin(chi) + c[1] * math.cos(chi)
    along = c[0] * math.cos(chi) + c[1] * math.sin(chi)
    if abs(cross) >= U:
        raise ConfigurationError(
            f"current: its cross-track part {abs(cross):.3g} m/s is not below the speed {U:g} m/s"
        )
    heading = float(wrap_to_pi(chi - math.asin(cross / U)))
    return np.array([heading, math.sqrt(U * U - cross * cross) + along])
