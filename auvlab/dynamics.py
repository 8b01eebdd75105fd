"""The 12-state equations of motion ẋ = f(x, u) of a vehicle.

::

    ν̇ = M⁻¹ τ(x, u)         (kinetics, τ from the vehicle's force model)
    η̇ = J(η) ν             (kinematics, the paper's eq. (3))

with x = [η; ν] = [x, y, z, φ, θ, ψ, u, v, w, p, q, r] and u = [δ_r, δ_s, δ_bp, δ_bs, n]. M⁻¹ is
computed once per vehicle (a cached property of the frozen parameter dataclass).

:func:`state_derivative` is the validated public entry point; :func:`state_derivative_batch`
evaluates many (x, u) pairs at once without checks (vectorized Jacobians, RK4 plants).

Examples
--------
>>> import numpy as np, auvlab as auv
>>> x = auv.state_vector(u=1.0, z=10.0)
>>> xdot = auv.state_derivative(x, auv.input_vector(n=60 / (2 * np.pi) / 0.012))
>>> float(xdot[0]), bool(np.allclose(xdot[1:], 0.0, atol=1e-12))
(1.0, True)
"""

from __future__ import annotations

import numpy as np

from ._validation import as_vector
from .conventions import INPUTS, N_INPUTS, N_STATES, STATES
from .exceptions import ConfigurationError
from .kinematics import kinematics_jacobian
from .vehicles.npsauv import NPSAUV, forces

__all__ = ["check_vehicle", "state_derivative", "state_derivative_batch"]


def check_vehicle(vehicle: object, name: str = "vehicle") -> NPSAUV:
    """Return ``vehicle``, or the default :class:`~auvlab.vehicles.NPSAUV` for ``None``.

    Raises
    ------
    ConfigurationError
        If ``vehicle`` is not a vehicle parameter object.

    Examples
    --------
    >>> check_vehicle(None).variant
    'corrected'
    """
    if vehicle is None:
        return NPSAUV()
    if not isinstance(vehicle, NPSAUV):
        raise ConfigurationError(
            f"{name}: expected an auvlab vehicle such as auvlab.NPSAUV(), got "
            f"{type(vehicle).__name__}"
        )
    return vehicle


def state_derivative(x: object, u: object, vehicle: NPSAUV | None = None) -> np.ndarray:
    """Time derivative of the vehicle state, ẋ = f(x, u).

    Parameters
    ----------
    x : (12,) array_like
        State [x, y, z, φ, θ, ψ, u, v, w, p, q, r] in m, rad, m/s, rad/s (NED, zyx Euler angles).
    u : (5,) array_like
        Inputs [δ_r, δ_s, δ_bp, δ_bs] in rad and propeller speed n in RPM.
    vehicle : NPSAUV, optional
        Vehicle parameters; default ``NPSAUV()`` (variant ``"corrected"``).

    Returns
    -------
    xdot : (12,) ndarray
        [η̇; ν̇] in m/s, rad/s, m/s², rad/s².

    Raises
    ------
    DimensionError
        ``x`` or ``u`` has the wrong shape.
    NonFiniteError
        ``x`` or ``u`` contains NaN or inf (the message names the signal).
    SingularityError
        θ within about 1e-6 rad of ±90° (the Euler-angle rates are undefined there).
    ConfigurationError
        ``vehicle`` is not a vehicle.

    Notes
    -----
    ν̇ = M⁻¹ (τ_control + τ_h + τ_crossflow + τ_hs), η̇ = J(η) ν: MSS ``npsauv.m`` (Fossen) for the
    forces, the paper's eqs. (1)–(3) corrected for the kinematics.

    Examples
    --------
    >>> import auvlab as auv
    >>> xdot = state_derivative(auv.state_vector(), auv.input_vector(n=800.0))
    >>> round(float(xdot[auv.StateIdx.U]), 6)   # thrust from rest (variant "corrected")
    0.009303
    """
    vehicle = check_vehicle(vehicle)
    x = as_vector(x, "x", N_STATES, labels=STATES)
    u = as_vector(u, "u", N_INPUTS, labels=INPUTS)
    J = kinematics_jacobian(x[:6])
    nu_dot = vehicle.inverse_mass_matrix @ forces(vehicle, x, u)
    return np.concatenate([J @ x[6:], nu_dot])


def state_derivative_batch(X: np.ndarray, U: np.ndarray, vehicle: NPSAUV) -> np.ndarray:
    """ẋ = f(x, u) for N states and inputs at once, without validation.

    Parameters
    ----------
    X : (12, N) ndarray
        States, one per column.
    U : (5, N) ndarray
        Inputs, one per column (broadcasting against ``X`` is allowed, e.g. (5, 1)).
    vehicle : NPSAUV

    Returns
    -------
    Xdot : (12, N) ndarray

    Notes
    -----
    Same equations as :func:`state_derivative`; θ = ±90° gives inf/NaN instead of an error.

    Examples
    --------
    >>> import auvlab as auv
    >>> X = np.tile(auv.state_vector(u=1.0)[:, None], (1, 3))
    >>> U = np.tile(auv.input_vector(n=800.0)[:, None], (1, 3))
    >>> state_derivative_batch(X, U, auv.NPSAUV()).shape
    (12, 3)
    """
    X = np.asarray(X, dtype=float)
    phi, theta, psi = X[3], X[4], X[5]
    nu = X[6:]
    u, v, w, p, q, r = nu
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    cp, sp = np.cos(psi), np.sin(psi)
    xdot = np.empty(np.broadcast_shapes(X.shape, (N_STATES, *np.shape(U)[1:])))
    xdot[0] = cp * ct * u + (-sp * cf + cp * st * sf) * v + (sp * sf + cp * cf * st) * w
    xdot[1] = sp * ct * u + (cp * cf + sf * st * sp) * v + (-cp * sf + st * sp * cf) * w
    xdot[2] = -st * u + ct * sf * v + ct * cf * w
    tt = st / ct
    xdot[3] = p + sf * tt * q + cf * tt * r
    xdot[4] = cf * q - sf * r
    xdot[5] = (sf * q + cf * r) / ct
    xdot[6:] = vehicle.inverse_mass_matrix @ forces(vehicle, X, U)
    return xdot
