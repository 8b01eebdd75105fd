"""Answer key of exercise 10: the target calculation, one EKF step and the settled disturbance.

The first two are the library's own routines behind the stub signatures of the exercise
(:func:`auvlab.mpc.target.steady_state_target`, :class:`auvlab.estimation.ExtendedKalmanFilter`
on :class:`auvlab.estimation.DisturbanceModel`); the third is the understanding part.

Examples
--------
>>> import numpy as np
>>> x_s, u_s = target_calculation([[0.5]], [[0.5]], [[1.0]], [0.1], [0], [1.0], [-2.0], [2.0])
>>> round(float(x_s[0]), 9), round(float(u_s[0]), 9)
(1.0, 0.8)
>>> d = settled_disturbance(1.0, -0.2)
>>> bool(d[0] < 0), round(float(d[0]), 5)
(True, -0.00405)
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from ...conventions import N_STATES, StateIdx
from ...dynamics import state_derivative
from ...estimation import DisturbanceModel, ExtendedKalmanFilter
from ...exceptions import ConfigurationError
from ...model import trim
from ...mpc.target import steady_state_target
from ...vehicles.npsauv import NPSAUV

__all__ = ["ekf_step", "settled_disturbance", "target_calculation"]


def target_calculation(
    A: ArrayLike,
    B: ArrayLike,
    Bd: ArrayLike,
    d_hat: ArrayLike,
    tracked: Sequence[int],
    reference: ArrayLike,
    u_min: ArrayLike,
    u_max: ArrayLike,
    u_ref: ArrayLike | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The steady-state target of offset-free MPC (Muske & Rawlings 1993).

    Solves ``min ‖u_s − u_ref‖²`` subject to ``x_s = A x_s + B u_s + B_d d̂``,
    ``x_s[tracked] = reference`` and ``u_min ≤ u_s ≤ u_max``.

    Parameters
    ----------
    A : (n, n) array_like
        Discrete state matrix (I − A invertible).
    B : (n, m) array_like
        Input matrix.
    Bd : (n, nd) array_like
        Where the disturbance enters.
    d_hat : (nd,) array_like
        Disturbance estimate.
    tracked : sequence of int
        States put at their references.
    reference : (len(tracked),) array_like
        Their references.
    u_min, u_max : (m,) array_like
        Input limits.
    u_ref : (m,) array_like, optional
        Preferred input (default 0).

    Returns
    -------
    x_s : (n,) ndarray
    u_s : (m,) ndarray

    Raises
    ------
    InfeasibleError
        When no steady state meets the references within the limits.
    """
    Am = np.asarray(A, dtype=float)
    Bm = np.asarray(B, dtype=float)
    n, m = Bm.shape
    h = np.asarray(Bd, dtype=float) @ np.asarray(d_hat, dtype=float)
    t = steady_state_target(
        Am,
        Bm,
        h,
        np.zeros(n),
        np.zeros(m),
        tracked=list(tracked),
        reference=reference,
        u_min=u_min,
        u_max=u_max,
        W=np.zeros(n),
        u_ref=np.zeros(m) if u_ref is None else u_ref,
        R_s=np.ones(m),
        strict=True,
    )
    return t.x_s, t.u_s


def ekf_step(
    xi: ArrayLike,
    P: ArrayLike,
    u: ArrayLike,
    y: ArrayLike,
    C: ArrayLike,
    Q: ArrayLike,
    R: ArrayLike,
    dt: float,
    vehicle: NPSAUV | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """One EKF cycle of the disturbance-augmented vehicle: predict over ``dt``, then update.

    Parameters
    ----------
    xi : (18,) array_like
        Updated estimate [x̂; d̂]_{k−1|k−1} (the 12 states and the six acceleration biases).
    P : (18, 18) array_like
        Its covariance.
    u : (5,) array_like
        The input applied on [t_{k−1}, t_k) (held).
    y : (ny,) array_like
        The measurement at t_k.
    C : (ny, 18) array_like
        Measurement matrix.
    Q : (18, 18) array_like
        Process-noise covariance per sample.
    R : (ny, ny) array_like
        Measurement-noise covariance.
    dt : float
        Sample time [s].
    vehicle : NPSAUV, optional
        Default ``NPSAUV()``.

    Returns
    -------
    xi : (18,) ndarray
        x̂_{k|k}.
    P : (18, 18) ndarray
        P_{k|k}.
    """
    model = DisturbanceModel(vehicle)
    ekf = ExtendedKalmanFilter(model.ekf_model, x0=xi, P0=P, Q=Q, C=C, R=R, dt=dt)
    ekf.predict(u)
    ekf.update(y)
    return ekf.x.copy(), ekf.P.copy()


def settled_disturbance(speed: float, current_north: float, depth: float = 10.0) -> np.ndarray:
    """The acceleration biases d an offset-free EKF settles at in a head or tail current.

    The vehicle holds ``speed`` over ground, level, heading north, in a current ``current_north``
    (NED, m/s; negative: a head current). Through the water it moves at u_r = speed −
    current_north, and in a uniform constant current the relative-velocity dynamics are the
    still-water ones in ν_r (Fossen 2011, sec. 8.3): the plant's steady state is the still-water
    trim at u_r — its pitch and its inputs — with u = speed over ground. There the plant does
    not accelerate, while the still-water model, which sees the ground speed, does:
    d = −f_ν(x_ss, u_ss).

    Parameters
    ----------
    speed : float
        Speed over ground [m/s], > 0.
    current_north : float
        North component of the current [m/s], with speed − current_north > 0.
    depth : float
        Depth [m].

    Returns
    -------
    d : (6,) ndarray
        [d_u, d_v, d_w, d_p, d_q, d_r] in m/s² and rad/s².
    """
    if not speed > 0 or not speed - current_north > 0:
        raise ConfigurationError(
            f"speed, current_north: expected speed > 0 and a positive speed through the water, "
            f"got speed={speed!r}, current_north={current_north!r}"
        )
    x_ss, u_ss = trim(NPSAUV(), speed - current_north, depth)
    x_ss[StateIdx.U] = speed
    return -state_derivative(x_ss, u_ss)[6:N_STATES]
