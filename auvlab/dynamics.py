"""The 12-state equations of motion ẋ = f(x, u) of a vehicle (the readable reference).

::

    ν̇ = M⁻¹ τ(x, u)         (kinetics, τ from the vehicle's force model)
    η̇ = J(η) ν             (kinematics, the paper's eq. (3))

with x = [η; ν] = [x, y, z, φ, θ, ψ, u, v, w, p, q, r] and u = [δ_r, δ_s, δ_bp, δ_bs, n]. M⁻¹ is
computed once per vehicle (a cached property of the frozen parameter dataclass).

:func:`state_derivative` is the validated public entry point; :func:`state_derivative_batch`
evaluates many (x, u) pairs at once without checks. Both evaluate the explicit force functions
of :mod:`auvlab.vehicles.npsauv`. The controller and the simulator evaluate the same equations
through a faster, compiled form (the private :mod:`auvlab._fast`), which is tested against these.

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
from numpy.typing import ArrayLike

from ._validation import as_vector, check_finite_result, check_pitch, check_plane_angles
from .conventions import INPUTS, N_INPUTS, N_STATES, STATES
from .exceptions import ConfigurationError
from .kinematics import THETA_SINGULARITY_MARGIN, euler_rate_matrix
from .vehicles.npsauv import NPSAUV, forces

__all__ = [
    "check_state_input",
    "check_vehicle",
    "kinematics_rates",
    "state_derivative",
    "state_derivative_batch",
]


def check_vehicle(vehicle: NPSAUV | None, name: str = "vehicle") -> NPSAUV:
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


def state_derivative(x: ArrayLike, u: ArrayLike, vehicle: NPSAUV | None = None) -> np.ndarray:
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
    UnitError
        |θ| > π/2 or a plane angle beyond ±π/2: degrees where radians are expected.
    NonFiniteError
        The derivative overflows (e.g. n = 1e300 RPM): the message names the largest entries.
    ConfigurationError
        ``vehicle`` is not a vehicle.

    Notes
    -----
    ν̇ = M⁻¹ (τ_control + τ_h + τ_crossflow + τ_hs), η̇ = J(η) ν: MSS ``npsauv.m`` (Fossen) for the
    forces, the paper's eqs. (1)–(3) corrected for the kinematics.

    The evaluation is a one-column :func:`state_derivative_batch`.

    Examples
    --------
    >>> import auvlab as auv
    >>> xdot = state_derivative(auv.state_vector(), auv.input_vector(n=800.0))
    >>> round(float(xdot[auv.StateIdx.U]), 6)   # thrust from rest (variant "corrected")
    0.009303
    """
    vehicle = check_vehicle(vehicle)
    x, u = check_state_input(x, u)
    with np.errstate(over="ignore", invalid="ignore"):
        xdot = state_derivative_batch(x[:, None], u[:, None], vehicle)[:, 0]
    return check_finite_result(xdot, "state_derivative", overflow_cause(x, u))


def check_state_input(
    x: ArrayLike, u: ArrayLike, names: tuple[str, str] = ("x", "u"), pitch_limit: float = 2 * np.pi
) -> tuple[np.ndarray, np.ndarray]:
    """A state (12,) and an input (5,) checked as every validated evaluation of f checks them.

    Shapes, finite entries, θ away from ±90° and within ``pitch_limit`` (radians, not degrees),
    control planes within ±90°; the messages name ``names`` (``"x0['theta']"``, ...).

    Raises
    ------
    DimensionError, NonFiniteError, SingularityError, UnitError
    """
    x_name, u_name = names
    xv = as_vector(x, x_name, N_STATES, labels=STATES)
    uv = as_vector(u, u_name, N_INPUTS, labels=INPUTS)
    if abs(np.cos(xv[4])) < THETA_SINGULARITY_MARGIN:
        euler_rate_matrix(xv[3], xv[4])  # raises SingularityError naming theta
    check_pitch(xv[4], f"{x_name}['theta']", limit=pitch_limit)
    check_plane_angles(uv, u_name, INPUTS)
    return xv, uv


def integrator_derivative(x: ArrayLike, u: ArrayLike, vehicle: NPSAUV) -> np.ndarray:
    """ẋ for an adaptive ODE solver: shapes and finiteness checked, no range checks.

    An adaptive integrator (``scipy.integrate.solve_ivp`` inside
    ``control.input_output_response``) evaluates trial states far from the solution and
    rejects the step by its error estimate: those states must get a number (possibly huge or
    non-finite, which makes the solver shrink the step), not the UnitError or overflow error
    that :func:`state_derivative` raises for a caller's own arguments. The ±90° singularity
    still raises.
    """
    xv = as_vector(x, "x", N_STATES, labels=STATES)
    uv = as_vector(u, "u", N_INPUTS, labels=INPUTS)
    if abs(np.cos(xv[4])) < THETA_SINGULARITY_MARGIN:
        euler_rate_matrix(xv[3], xv[4])  # raises SingularityError naming theta
    with np.errstate(over="ignore", invalid="ignore"):
        return state_derivative_batch(xv[:, None], uv[:, None], vehicle)[:, 0]


def overflow_cause(x: np.ndarray, u: np.ndarray) -> str:
    """Name the largest state and input entries (for a message about an overflow)."""
    i, j = int(np.argmax(np.abs(x))), int(np.argmax(np.abs(u)))
    return (
        f"largest entries x[{STATES[i]!r}] = {x[i]:g} and u[{INPUTS[j]!r}] = {u[j]:g}; "
        "expected values of a physical vehicle state and input (SI units, rad, RPM)"
    )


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
    U = np.asarray(U, dtype=float)
    if X.shape[1:] != U.shape[1:]:
        shape = np.broadcast_shapes(X.shape[1:], U.shape[1:])
        X, U = np.broadcast_to(X, (X.shape[0], *shape)), np.broadcast_to(U, (U.shape[0], *shape))
    nu_dot = vehicle.inverse_mass_matrix @ forces(vehicle, X, U)
    return np.concatenate((kinematics_rates(X[:6], X[6:]), nu_dot))


def kinematics_rates(eta: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """η̇ = J(η) ν for (6,) or (6, N) poses and body velocities, without validation.

    Parameters
    ----------
    eta : (6,) or (6, N) ndarray
        [x, y, z, φ, θ, ψ] in m, rad.
    nu : (6,) or (6, N) ndarray
        [u, v, w, p, q, r] in m/s, rad/s.

    Returns
    -------
    (6,) or (6, N) ndarray
        [ṗ; Θ̇] = [R_zyx(Θ) v; T_zyx(Θ) ω] (Fossen 2011, eqs. (2.18), (2.29); the paper's
        eq. (3) corrected), :func:`auvlab.kinematics_jacobian` applied column by column.

    Examples
    --------
    >>> import numpy as np, auvlab as auv
    >>> eta, nu = np.array([0, 0, 0, 0.1, 0.2, 0.3]), np.array([1.0, 0, 0, 0, 0.1, 0])
    >>> bool(np.allclose(kinematics_rates(eta, nu), auv.kinematics_jacobian(eta) @ nu))
    True
    """
    cf, ct, cp = np.cos(eta[3:6])
    sf, st, sp = np.sin(eta[3:6])
    u, v, w, p, q, r = nu
    v1, w1 = cf * v - sf * w, sf * v + cf * w  # R_zyx ν = Rz(ψ) Ry(θ) Rx(φ) ν, right to left
    x2, z2 = ct * u + st * w1, ct * w1 - st * u
    a = sf * q + cf * r
    return np.array(  # = np.stack of equal-shape rows, in one C call
        (cp * x2 - sp * v1, sp * x2 + cp * v1, z2, p + st * a / ct, cf * q - sf * r, a / ct)
    )
