"""Exercise 10 — offset-free MPC from measurements: the steady-state target that meets the
reference within the input limits, one step of the extended Kalman filter of the vehicle with
its disturbance states, and (part 2) the disturbance that filter settles at in a current. The
task is in README.md.

WHAT TO EDIT: only the lines between ``# BEGIN YOUR CODE`` and ``# END YOUR CODE`` inside each
function below (replace the ``raise NotImplementedError(...)`` line with your code). Do not
rename the functions or change their arguments, and do not edit ``test_ex10_offset_free.py``.
Use numpy and scipy (``scipy.linalg.expm`` for the matrix exponential); the vehicle model
(``state_derivative``), its exact Jacobian (``jacobian``), the still-water trim (``trim``), the
vehicle's parameters (``NPSAUV``) and the exception to raise for an unreachable target
(``InfeasibleError``) are given. Do not import anything else from auvlab: the library is the
answer key.

HOW TO CHECK: from the repository (any folder inside it) run::

    auvlab grade ex10

or, in a notebook, ``import auvlab as auv; auv.grading.check("ex10")``. Unfinished functions
read "not attempted"; wrong answers say which inputs and which entry are off. For full
tracebacks run ``pytest exercises/ex10_offset_free``.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from auvlab.dynamics import state_derivative  # given: still-water xdot = f(x, u, vehicle), (12,)
from auvlab.exceptions import InfeasibleError  # given: raise it for an unreachable target
from auvlab.jacobians import jacobian  # given: exact (df/dx (12, 12), df/du (12, m)) at (x, u)
from auvlab.model import trim  # given: still-water trim (x, u) at a speed and depth
from auvlab.vehicles.npsauv import NPSAUV  # given: the vehicle's parameters


def target_calculation(A, B, Bd, d_hat, tracked, reference, u_min, u_max, u_ref=None):
    """The steady-state target (x_s, u_s) of offset-free MPC, within the input limits.

    Solve the small QP (Muske & Rawlings 1993)::

        min  ‖u_s − u_ref‖²
        s.t. x_s = A x_s + B u_s + Bd d_hat      (a steady state of the disturbed model)
             x_s[tracked] = reference             (that meets the references)
             u_min <= u_s <= u_max                (and respects the input limits)

    Parameters
    ----------
    A : (n, n) array_like
        Discrete state matrix; I − A is invertible in every test.
    B : (n, m) array_like
        Input matrix.
    Bd : (n, nd) array_like
        Where the disturbance enters.
    d_hat : (nd,) array_like
        The disturbance estimate.
    tracked : sequence of int
        Indices of the states that must sit at their references.
    reference : (len(tracked),) array_like
        Their references.
    u_min, u_max : (m,) array_like
        Input limits.
    u_ref : (m,) array_like, optional
        Preferred input; None means zeros.

    Returns
    -------
    x_s : (n,) ndarray
    u_s : (m,) ndarray

    Raises
    ------
    InfeasibleError
        When no steady state meets the references within the limits (never clip).
    """
    # BEGIN YOUR CODE
    raise NotImplementedError("target_calculation: the steady-state target QP")
    # END YOUR CODE


def ekf_step(xi, P, u, y, C, Q, R, dt, vehicle=None):
    """One cycle of the EKF of the vehicle with six acceleration biases: predict, then update.

    The model is ξ = [x; d] (18,), ẋ = f(x, u) + E d with E = [0; I₆] (d on the rows of
    u, v, w, p, q, r), ḋ = 0; the measurement is y = C ξ + v, v ~ N(0, R).

    Parameters
    ----------
    xi : (18,) array_like
        The updated estimate ξ̂_{k−1|k−1}.
    P : (18, 18) array_like
        Its covariance P_{k−1|k−1}.
    u : (5,) array_like
        The input held on [t_{k−1}, t_k): [δ_r, δ_s, δ_bp, δ_bs, n] (rad, RPM).
    y : (ny,) array_like
        The measurement y_k.
    C : (ny, 18) array_like
        Measurement matrix.
    Q : (18, 18) array_like
        Process-noise covariance per sample (added in the prediction).
    R : (ny, ny) array_like
        Measurement-noise covariance.
    dt : float
        Sample time Δt [s].
    vehicle : NPSAUV, optional
        Default ``NPSAUV()``.

    Returns
    -------
    xi_new : (18,) ndarray
        ξ̂_{k|k}.
    P_new : (18, 18) ndarray
        P_{k|k}.
    """
    # BEGIN YOUR CODE
    raise NotImplementedError("ekf_step: linearize, discretize, predict, update")
    # END YOUR CODE


# --- Part 2 (understanding): the disturbance the filter settles at; see README.md ------------


def settled_disturbance(speed, current_north, depth=10.0):
    """The acceleration biases d = [d_u, d_v, d_w, d_p, d_q, d_r] the filter settles at.

    Parameters
    ----------
    speed : float
        Speed over ground [m/s] the offset-free loop holds, level, heading north.
    current_north : float
        North component of a current constant in NED [m/s] (negative: a head current).
    depth : float
        Depth [m].

    Returns
    -------
    d : (6,) ndarray
        In m/s² and rad/s².
    """
    # BEGIN YOUR CODE
    raise NotImplementedError("settled_disturbance: the model's error at the true steady state")
    # END YOUR CODE
