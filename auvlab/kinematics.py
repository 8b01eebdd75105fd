"""Kinematics of a marine craft: zyx Euler angles, J1 = R, J2 = T and the 6×6 J(η).

The paper's eqs. (1)–(3) (Ghenaati & Aghaei 2016), which follow Fossen (2011), *Handbook of Marine
Craft Hydrodynamics and Motion Control*, eqs. (2.18), (2.28)–(2.29) and (2.40)::

    ṗ = R(Θ) v      (linear velocity in NED = R · body velocity)
    Θ̇ = T(Θ) ω      (Euler-angle rates = T · body rates)

Erratum: the paper's eq. (2) prints ``cos φ sec θ`` in row 3, column 2 of J2. The correct entry is
``sin φ sec θ`` (Fossen 2011, eq. 2.29). :func:`euler_rate_matrix` implements the correct form.

Examples
--------
>>> import numpy as np, auvlab as auv
>>> R = auv.rotation_zyx(0.1, 0.2, 0.3)
>>> bool(np.allclose(R @ R.T, np.eye(3)))
True
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ._validation import as_array, as_vector
from .exceptions import SingularityError

__all__ = [
    "THETA_SINGULARITY_MARGIN",
    "euler_rate_matrix",
    "kinematics_jacobian",
    "rotation_zyx",
    "skew",
    "wrap_to_pi",
]

THETA_SINGULARITY_MARGIN = 1e-6
"""How close (rad) to θ = ±90° :func:`euler_rate_matrix` refuses to evaluate."""


def _angle(value: float, name: str) -> float:
    return float(as_vector(value, name, 1)[0])


def rotation_zyx(phi: float, theta: float, psi: float) -> np.ndarray:
    """Rotation matrix J1 = R_zyx(φ, θ, ψ) from the body frame to NED (paper eq. 1).

    Parameters
    ----------
    phi, theta, psi : float
        Roll, pitch and yaw [rad].

    Returns
    -------
    R : (3, 3) ndarray
        R = R_z(ψ) R_y(θ) R_x(φ); ``R @ v_body`` is the velocity in NED.

    Notes
    -----
    Ghenaati & Aghaei (2016), eq. (1); Fossen (2011), eq. (2.18).

    Examples
    --------
    >>> R = rotation_zyx(0.0, 0.0, np.pi / 2)
    >>> np.round(R @ [1.0, 0.0, 0.0], 12)   # surge points east when ψ = 90°
    array([0., 1., 0.])
    """
    phi, theta, psi = _angle(phi, "phi"), _angle(theta, "theta"), _angle(psi, "psi")
    cphi, sphi = np.cos(phi), np.sin(phi)
    cth, sth = np.cos(theta), np.sin(theta)
    cpsi, spsi = np.cos(psi), np.sin(psi)
    return np.array(
        [
            [cpsi * cth, -spsi * cphi + cpsi * sth * sphi, spsi * sphi + cpsi * cphi * sth],
            [spsi * cth, cpsi * cphi + sphi * sth * spsi, -cpsi * sphi + sth * spsi * cphi],
            [-sth, cth * sphi, cth * cphi],
        ]
    )


def euler_rate_matrix(phi: float, theta: float) -> np.ndarray:
    """Euler-angle rate matrix J2 = T(Θ), with Θ̇ = T(Θ) ω (paper eq. 2, corrected).

    Parameters
    ----------
    phi, theta : float
        Roll and pitch [rad]. T is undefined at θ = ±π/2 (gimbal lock).

    Returns
    -------
    T : (3, 3) ndarray

    Raises
    ------
    SingularityError
        If ``|cos θ| < THETA_SINGULARITY_MARGIN`` (θ within about 1e-6 rad of ±90°).

    Notes
    -----
    Fossen (2011), eq. (2.29)::

        T = [[1, sφ tθ, cφ tθ],
             [0, cφ,    −sφ  ],
             [0, sφ/cθ, cφ/cθ]]

    The paper's eq. (2) prints cφ/cθ in row 3, column 2 — a typo.

    Examples
    --------
    >>> T = euler_rate_matrix(0.0, 0.0)
    >>> bool(np.allclose(T, np.eye(3)))
    True
    """
    phi, theta = _angle(phi, "phi"), _angle(theta, "theta")
    cth = np.cos(theta)
    if abs(cth) < THETA_SINGULARITY_MARGIN:
        raise SingularityError(
            f"theta: expected |theta| away from pi/2 (zyx Euler angles are singular there), "
            f"got {theta!r} rad ({np.rad2deg(theta):.6g} deg)"
        )
    cphi, sphi = np.cos(phi), np.sin(phi)
    tth = np.tan(theta)
    return np.array(
        [
            [1.0, sphi * tth, cphi * tth],
            [0.0, cphi, -sphi],
            [0.0, sphi / cth, cphi / cth],
        ]
    )


def kinematics_jacobian(eta: ArrayLike) -> np.ndarray:
    """The 6×6 kinematic transformation J(η) = blockdiag(R(Θ), T(Θ)), with η̇ = J(η) ν (eq. 3).

    Parameters
    ----------
    eta : (6,) array_like
        Pose [x, y, z, φ, θ, ψ] in m and rad (only the angles are used).

    Returns
    -------
    J : (6, 6) ndarray

    Examples
    --------
    >>> J = kinematics_jacobian([0, 0, 10, 0, 0, 0])
    >>> bool(np.allclose(J, np.eye(6)))
    True
    """
    eta = as_vector(eta, "eta", 6)
    J = np.zeros((6, 6))
    J[:3, :3] = rotation_zyx(eta[3], eta[4], eta[5])
    J[3:, 3:] = euler_rate_matrix(eta[3], eta[4])
    return J


def skew(a: ArrayLike) -> np.ndarray:
    """Skew-symmetric cross-product matrix S(a), with S(a) b = a × b.

    Parameters
    ----------
    a : (3,) array_like

    Returns
    -------
    S : (3, 3) ndarray

    Notes
    -----
    Fossen (2011), eq. (2.10).

    Examples
    --------
    >>> skew([1.0, 2.0, 3.0]) @ [4.0, 5.0, 6.0]
    array([-3.,  6., -3.])
    """
    a1, a2, a3 = as_vector(a, "a", 3)
    return np.array([[0.0, -a3, a2], [a3, 0.0, -a1], [-a2, a1, 0.0]])


def wrap_to_pi(angle: ArrayLike) -> np.ndarray | float:
    """Wrap angles [rad] into [−π, π).

    Raises
    ------
    NonFiniteError
        ``angle`` holds NaN or inf (an angle that is not a number has no wrapped value).
    DimensionError
        ``angle`` is not real (complex or text).

    Examples
    --------
    >>> round(wrap_to_pi(3 * np.pi / 2), 12)
    -1.570796326795
    """
    arr = as_array(angle, "angle")
    out = (arr + np.pi) % (2.0 * np.pi) - np.pi
    return float(out) if out.ndim == 0 else out
