"""Ocean current: the vehicle's equations of motion with the relative velocity ν_r = ν − ν_c.

The hydrodynamic forces — added-mass inertia and Coriolis, damping, cross-flow drag, the
propeller's advance speed, the fin lift — depend on the motion of the vehicle **through the
water**; the rigid-body inertia and the kinematics on its motion **over ground**. With a current
of velocity v_c^n (the water's velocity in NED, m/s; uniform in space, irrotational) the body-frame
current velocity is

    ν_c = [R(Θ)ᵀ v_c^n; 0₃],     ν_r = ν − ν_c,

and Fossen's relative-velocity model (Fossen 2011, sec. 8.3; 2nd ed. 2021, sec. 10.3) is

    M_RB ν̇ + C_RB(ν) ν + M_A ν̇_r + C_A(ν_r) ν_r + D(ν_r) ν_r + g(η) = τ(ν_r, u),
    η̇ = J(η) ν.

The state keeps the velocity over ground ν (what a navigation system with a DVL in bottom track
measures). :func:`current_plant` makes a plant ``(t, x, u) -> ẋ`` of this model for
:func:`auvlab.simulate_closed_loop` and :func:`auvlab.simulate_open_loop` (their ``current=``
keyword builds one); :func:`state_derivative_in_current` is the validated single evaluation.

Examples
--------
>>> import numpy as np, auvlab as auv
>>> x0, u0 = auv.trim(speed=1.0, depth=10.0)   # heading north
>>> xdot = auv.state_derivative_in_current(x0, u0, [-0.2, 0.0, 0.0])   # 0.2 m/s head current
>>> round(float(xdot[auv.StateIdx.X]), 6), bool(xdot[auv.StateIdx.U] < 0)   # drag at u_r = 1.2
(1.0, True)
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike

from ._fast import CurrentModel, FastModel
from ._validation import (
    as_vector,
    check_finite_result,
)
from .dynamics import check_state_input, check_vehicle, overflow_cause
from .exceptions import ConfigurationError
from .vehicles.npsauv import NPSAUV

__all__ = [
    "CURRENT_RATE_STEP",
    "Current",
    "CurrentPlant",
    "current_plant",
    "state_derivative_in_current",
]

CURRENT_RATE_STEP = 1e-4
"""Time step [s] of the central difference that gives dv_c^n/dt of a time-varying current."""

_ZERO3 = np.zeros(3)

MAX_CURRENT = 10.0
"""Largest current component [m/s] accepted: the strongest ocean currents are about 2.5 m/s
(the Gulf Stream); beyond 10 m/s the number is a typo or a unit slip (knots, cm/s)."""

_NED = ("north", "east", "down")

Current = ArrayLike | Callable[[float], ArrayLike]
"""An ocean current: its NED velocity (3,) [m/s], or a function of the time t [s] returning it."""


def _checked_current(value: ArrayLike, name: str) -> np.ndarray:
    vc = as_vector(value, name, 3, labels=_NED)
    i = int(np.argmax(np.abs(vc)))
    if abs(vc[i]) > MAX_CURRENT:
        raise ConfigurationError(
            f"{name}: expected an ocean current of at most {MAX_CURRENT:g} m/s per component, got "
            f"{vc[i]:g} m/s {_NED[i]} (cm/s or knots where m/s are expected?)"
        )
    return vc


class CurrentPlant:
    """The plant ``(t, x, u) -> ẋ`` of a vehicle in an ocean current (see :func:`current_plant`).

    Attributes
    ----------
    vehicle : NPSAUV
    current : (3,) ndarray or callable
        The current's NED velocity [m/s], or a function ``t -> (3,)``.
    """

    def __init__(self, current: Current, vehicle: NPSAUV | None = None) -> None:
        self.vehicle = check_vehicle(vehicle)
        self._model = CurrentModel(FastModel.of(self.vehicle))
        if callable(current):
            self.current: np.ndarray | Callable[[float], ArrayLike] = current
            self._constant = None
            self.velocity(0.0)  # fail now, naming the argument, not inside the integration
        else:
            self._constant = _checked_current(current, "current")
            self._constant.flags.writeable = False
            self.current = self._constant

    def velocity(self, t: float) -> np.ndarray:
        """The current's NED velocity v_c^n(t) (3,) [m/s], checked."""
        if self._constant is not None:
            return self._constant
        func = self.current
        assert callable(func)  # a constant current returned above
        return _checked_current(func(t), f"current({t:g})")

    def rate(self, t: float) -> np.ndarray:
        """dv_c^n/dt (3,) [m/s²]: zero for a constant current, else a central difference."""
        if self._constant is not None:
            return _ZERO3
        h = CURRENT_RATE_STEP
        return (self.velocity(t + h) - self.velocity(t - h)) / (2.0 * h)

    def __call__(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """ẋ (12,) at time ``t`` [s], state ``x`` (12,) (ν over ground), input ``u`` (5,)."""
        return self._model.derivative(
            np.asarray(x, dtype=float), np.asarray(u, dtype=float), self.velocity(t), self.rate(t)
        )

    def __repr__(self) -> str:
        what = self.current if self._constant is None else self._constant.tolist()
        return f"CurrentPlant(current={what!r}, variant={self.vehicle.variant!r})"


def current_plant(current: Current, vehicle: NPSAUV | None = None) -> CurrentPlant:
    """A plant ``(t, x, u) -> ẋ`` of the vehicle in an ocean current.

    Parameters
    ----------
    current : (3,) array_like or callable
        The water's velocity over ground in NED, v_c^n = [north, east, down] [m/s]: constant, or
        a function ``t -> (3,)`` of the time t [s] for a current that changes slowly with time
        (uniform in space).
    vehicle : NPSAUV, optional
        Default ``NPSAUV()``.

    Returns
    -------
    CurrentPlant
        Callable ``plant(t, x, u) -> (12,)`` for the ``plant=`` keyword of
        :func:`auvlab.simulate_closed_loop` / :func:`auvlab.simulate_open_loop`; the state ``x``
        holds the velocity over ground ν.

    Raises
    ------
    DimensionError, NonFiniteError
        ``current`` (or ``current(0)``) is not a finite (3,) vector; the message names it.
    ConfigurationError
        ``vehicle`` is not a vehicle.

    Notes
    -----
    With ν_c = [Rᵀ v_c^n; 0] and ν_r = ν − ν_c, Fossen's model (module docstring) is solved for
    the acceleration over ground::

        M ν̇ = τ(η, ν_r, u) + C_RB(ν_r) ν_r − C_RB(ν) ν + M_A ν̇_c + τ_FK,
        ν̇_c = [−ω × Rᵀ v_c^n + Rᵀ v̇_c^n; 0],      η̇ = J(η) ν,

    where τ(η, ν_r, u) is the vehicle's still-water force model (:func:`auvlab.forces`, which
    contains −C_RB(ν_r)ν_r; the rigid-body term is moved back to ν) at the relative velocity,
    and M = M_RB + M_A. For a current constant in NED this is exactly the still-water model in
    ν_r plus the rotation of ν_c (for an irrotational current M_RB ν̇ + C_RB(ν)ν = M_RB ν̇_r +
    C_RB(ν_r)ν_r, Fossen 2011, sec. 8.3), and zero current gives :func:`auvlab.state_derivative`
    to round-off. For a time-varying current v̇_c^n comes from a central difference (step
    :data:`CURRENT_RATE_STEP`), and the ambient pressure gradient of the accelerating water,
    the Froude–Krylov force τ_FK = ρ∇ [a_c; r_b × a_c] with a_c = Rᵀ v̇_c^n (Newman 1977,
    *Marine Hydrodynamics*, ch. 4), is added — Fossen's equation assumes v̇_c^n ≈ 0, where
    τ_FK vanishes. With it a neutrally buoyant body with r_g = r_b at rest in the water moves
    with the water.

    Examples
    --------
    >>> import numpy as np, auvlab as auv
    >>> plant = auv.current_plant([0.0, 0.3, 0.0])   # 0.3 m/s towards east
    >>> x = auv.state_vector(z=10.0, v=0.3)          # at rest in the water, heading north
    >>> xdot = plant(0.0, x, auv.input_vector())
    >>> np.round(xdot[:3], 12) + 0.0, bool(np.allclose(xdot[3:], 0.0, atol=1e-12))
    (array([0. , 0.3, 0. ]), True)
    """
    return CurrentPlant(current, vehicle)


def state_derivative_in_current(
    x: ArrayLike,
    u: ArrayLike,
    current: ArrayLike,
    current_rate: ArrayLike | None = None,
    vehicle: NPSAUV | None = None,
) -> np.ndarray:
    """ẋ of the vehicle in an ocean current, validated (one evaluation of :func:`current_plant`).

    Parameters
    ----------
    x : (12,) array_like
        State [η; ν] with ν the velocity over ground (SI, rad).
    u : (5,) array_like
        Inputs (planes in rad, n in RPM).
    current : (3,) array_like
        The current's NED velocity v_c^n [m/s].
    current_rate : (3,) array_like, optional
        Its time derivative dv_c^n/dt [m/s²] (default zero).
    vehicle : NPSAUV, optional
        Default ``NPSAUV()``.

    Returns
    -------
    xdot : (12,) ndarray

    Raises
    ------
    DimensionError, NonFiniteError
        A wrong shape or a NaN/inf; the message names the argument.
    SingularityError
        θ within about 1e-6 rad of ±90°.
    UnitError
        |θ| >= π/2 or a plane angle beyond ±π/2 (degrees where radians are expected).
    ConfigurationError
        A current component beyond ``MAX_CURRENT`` m/s.

    Notes
    -----
    The equations are those of :func:`current_plant`.

    Examples
    --------
    >>> import numpy as np, auvlab as auv
    >>> x, u = auv.trim(speed=1.0, depth=10.0)
    >>> still = auv.state_derivative(x, u)
    >>> bool(np.allclose(auv.state_derivative_in_current(x, u, [0, 0, 0]), still, atol=1e-14))
    True
    """
    vehicle = check_vehicle(vehicle)
    xv, uv = check_state_input(x, u)
    vc = _checked_current(current, "current")
    if current_rate is None:
        ac = _ZERO3
    else:
        ac = as_vector(current_rate, "current_rate", 3, labels=("north", "east", "down"))
    with np.errstate(over="ignore", invalid="ignore"):
        xdot = CurrentModel(FastModel.of(vehicle)).derivative(xv, uv, vc, ac)
    return check_finite_result(xdot, "state_derivative_in_current", overflow_cause(xv, uv))
