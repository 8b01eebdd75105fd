"""The steady-state target of offset-free MPC.

**Target calculation** (Muske & Rawlings 1993; Muske & Badgwell 2002; Rawlings, Mayne & Diehl
2017, sec. 1.5). The controller's model at sample k is the affine ZOH model around
(x_k, u_{k−1}) — drift and disturbance estimate included in h,

    x⁺ = x_k + F (x − x_k) + G (u − u_{k−1}) + h.

:func:`steady_state_target` finds the pair (x_s, u_s) of that model that is stationary on the
``steady`` rows, puts the ``tracked`` states at their references, and respects the input limits:

    min ½‖x_s − x_ref‖²_W + ½‖u_s − u_ref‖²_{R_s}
    s.t. [(I − F)(x_s − x_k) − G (u_s − u_{k−1})]_steady = h_steady,
         x_s[tracked] = r,   u_min ≤ u_s ≤ u_max.

It is solved exactly: the KKT system of the equality-constrained problem, and if that answer
breaks an input limit, the bounded QP by DAQP (an exact active-set solver). When no pair meets
the references within the limits, the target is **not** silently clipped: the tracking equalities
are relaxed (least squares, weight ``relax_weight``), the answer is returned with status
``"unreachable"`` and the residual, or :class:`~auvlab.exceptions.InfeasibleError` is raised with
``strict=True``.

Examples
--------
A first-order lag, target at x = 1:

>>> import numpy as np
>>> F, G = np.array([[0.9]]), np.array([[0.1]])
>>> t = steady_state_target(F, G, np.zeros(1), [0.0], [0.0], tracked=[0], reference=[1.0])
>>> t.status, round(float(t.x_s[0]), 12), round(float(t.u_s[0]), 12)
('optimal', 1.0, 1.0)
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .._validation import (
    as_matrix,
    as_vector,
    bound_vector,
    check_indices,
    check_int,
    check_order,
    check_positive,
    weight_matrix,
)
from ..conventions import INPUTS, N_INPUTS, N_STATES, StateIdx
from ..dynamics import state_derivative
from ..exceptions import InfeasibleError, SolverError
from ..linearization import jacobian
from ..model import trim
from ..vehicles.npsauv import NPSAUV

__all__ = ["SteadyStateTarget", "SteadyStateTracker", "steady_state_target"]


# ---------------------------------------------------------------------------------------------
# Target calculation


@dataclass(frozen=True)
class SteadyStateTarget:
    """The steady-state target (x_s, u_s) of one sample.

    Attributes
    ----------
    x_s : (nx,) ndarray
        Target state.
    u_s : (nu,) ndarray
        Target input.
    status : str
        ``"optimal"`` (the references are met within the input limits) or ``"unreachable"``
        (no stationary pair meets them within the limits; the tracking error is minimized).
    residual : float
        max |x_s[tracked] − r| (0 up to round-off when optimal).
    active : (nu,) ndarray of int
        −1 / +1 where u_s sits at its lower / upper limit, else 0.
    """

    x_s: np.ndarray
    u_s: np.ndarray
    status: str
    residual: float
    active: np.ndarray

    @property
    def feasible(self) -> bool:
        """True when the references are met within the input limits."""
        return self.status == "optimal"


def steady_state_target(
    F: ArrayLike,
    G: ArrayLike,
    h: ArrayLike,
    x_lin: ArrayLike,
    u_lin: ArrayLike,
    *,
    tracked: Sequence[int] | np.ndarray,
    reference: ArrayLike,
    steady: Sequence[int] | np.ndarray | None = None,
    u_min: ArrayLike | None = None,
    u_max: ArrayLike | None = None,
    x_ref: ArrayLike | None = None,
    W: ArrayLike | None = None,
    u_ref: ArrayLike | None = None,
    R_s: ArrayLike | None = None,
    relax_weight: float = 1e8,
    strict: bool = False,
) -> SteadyStateTarget:
    """The stationary (x_s, u_s) of the affine model that meets the references (module docs).

    Parameters
    ----------
    F : (nx, nx) array_like
    G : (nx, nu) array_like
    h : (nx,) array_like
        The sample's affine model ``x⁺ = x_lin + F(x − x_lin) + G(u − u_lin) + h``.
    x_lin : (nx,) array_like
    u_lin : (nu,) array_like
        Its operating point (the current state estimate and u_{k−1}).
    tracked : sequence of int
        States to put at their reference.
    reference : (len(tracked),) array_like
        Their references.
    steady : sequence of int, optional
        Rows that must be stationary (default all).
    u_min, u_max : (nu,) array_like, optional
        Input limits (±inf: none).
    x_ref : (nx,) array_like, optional
        Preferred state, for the directions the equalities leave free (default x_lin with the
        tracked entries at their references).
    W : (nx,) or (nx, nx) array_like, optional
        Its weight (default I). A small multiple of I is added so the problem is strictly convex.
    u_ref : (nu,) array_like, optional
        Preferred input (default u_lin); R_s its weight (default 1e-9·max|W|·I, a tie-break
        for the inputs that the equalities and W leave free; relative to W, so that scaling W
        does not move the target).
    relax_weight : float
        Weight of the tracking error when the references are unreachable (relative to W).
    strict : bool
        Raise :class:`~auvlab.exceptions.InfeasibleError` instead of returning ``"unreachable"``.

    Returns
    -------
    SteadyStateTarget

    Raises
    ------
    InfeasibleError
        With ``strict``, when the references cannot be met within the limits; always, when
        even the stationarity equations cannot hold within the limits.
    DimensionError, ConfigurationError
        Wrong shapes, bad indices, crossed limits.
    """
    Fm = as_matrix(F, "F", (None, None))
    nx = Fm.shape[0]
    Fm = as_matrix(F, "F", (nx, nx))
    Gm = as_matrix(G, "G", (nx, None))
    nu = Gm.shape[1]
    hv = as_vector(h, "h", nx)
    xl = as_vector(x_lin, "x_lin", nx)
    ul = as_vector(u_lin, "u_lin", nu)
    t_idx = check_indices(tracked, nx, "tracked")
    r = as_vector(reference, "reference", t_idx.size)
    s_idx = np.arange(nx) if steady is None else check_indices(steady, nx, "steady")
    lo = bound_vector(u_min, "u_min", nu, -np.inf)
    hi = bound_vector(u_max, "u_max", nu, np.inf)
    check_order(lo, hi, "u_min", "u_max")
    if x_ref is None:
        xr = xl.copy()
        xr[t_idx] = r
    else:
        xr = as_vector(x_ref, "x_ref", nx)
    Wm = np.eye(nx) if W is None else weight_matrix(W, "W", nx)
    w_max = float(np.abs(Wm).max()) or 1.0
    ur = ul.copy() if u_ref is None else as_vector(u_ref, "u_ref", nu)
    # the default R_s only breaks ties (inputs the equalities and W leave free), relative to W
    # so that the target does not change when W is scaled: an absolute 1e-6 moved an exactly
    # reachable target by 1e-6 / W (1 % at W = 1e-4)
    Rm = 1e-9 * w_max * np.eye(nu) if R_s is None else weight_matrix(R_s, "R_s", nu)
    relax_weight = check_positive(relax_weight, "relax_weight")
    eps = 1e-9 * w_max
    Wm = Wm + eps * np.eye(nx)
    Rm = Rm + 1e-12 * max(w_max, float(np.abs(Rm).max())) * np.eye(nu)

    # Variables v = [δx; δu] = [x_s − x_lin; u_s − u_lin].
    n = nx + nu
    H = np.zeros((nx + nu, nx + nu))
    H[:nx, :nx], H[nx:, nx:] = Wm, Rm
    g = -np.concatenate([Wm @ (xr - xl), Rm @ (ur - ul)])
    A_ss = np.hstack([np.eye(nx)[s_idx] - Fm[s_idx], -Gm[s_idx]])
    b_ss = hv[s_idx]
    A_tr = np.zeros((t_idx.size, n))
    A_tr[np.arange(t_idx.size), t_idx] = 1.0
    b_tr = r - xl[t_idx]
    A_eq = np.vstack([A_ss, A_tr])
    b_eq = np.concatenate([b_ss, b_tr])
    lb = np.concatenate([np.full(nx, -np.inf), lo - ul])
    ub = np.concatenate([np.full(nx, np.inf), hi - ul])

    v = _equality_qp(H, g, A_eq, b_eq)
    scale_eq = 1e-9 * max(1.0, float(np.abs(b_eq).max()), float(np.abs(A_eq).max()))
    ok = v is not None and float(np.abs(A_eq @ v - b_eq).max(initial=0.0)) <= scale_eq
    tol_u = 1e-9 * np.maximum(1.0, np.abs(ul))
    if (
        ok
        and v is not None
        and (np.any(v[nx:] < lb[nx:] - tol_u) or np.any(v[nx:] > ub[nx:] + tol_u))
    ):
        v = _bounded_qp(H, g, A_eq, b_eq, lb, ub)
        ok = v is not None
    status = "optimal"
    if not ok:
        # Relax the tracking equalities: least-squares tracking within the limits.
        Wt = relax_weight * max(1.0, float(np.abs(Wm).max()))
        H2 = H + Wt * A_tr.T @ A_tr
        g2 = g - Wt * A_tr.T @ b_tr
        v = _bounded_qp(H2, g2, A_ss, b_ss, lb, ub)
        if v is None:
            raise InfeasibleError(
                "steady_state_target: no stationary state exists within the input limits "
                f"[{lo.tolist()}, {hi.tolist()}] for this model"
            )
        status = "unreachable"
    assert v is not None
    x_s = xl + v[:nx]
    u_s = np.clip(ul + v[nx:], lo, hi)  # removes round-off only: v already meets the bounds
    residual = float(np.abs(x_s[t_idx] - r).max(initial=0.0))
    if status == "unreachable" and strict:
        raise InfeasibleError(
            f"steady_state_target: the references {r.tolist()} of states {t_idx.tolist()} "
            f"cannot be met at steady state within the input limits (closest: "
            f"{x_s[t_idx].tolist()}, inputs {u_s.tolist()})"
        )
    span = np.maximum(1e-9 * np.maximum(1.0, np.abs(u_s)), 0.0)
    active = np.where(u_s <= lo + span, -1, np.where(u_s >= hi - span, 1, 0))
    return SteadyStateTarget(x_s=x_s, u_s=u_s, status=status, residual=residual, active=active)


def _equality_qp(H: np.ndarray, g: np.ndarray, A: np.ndarray, b: np.ndarray) -> np.ndarray | None:
    """Argmin ½vᵀHv + gᵀv s.t. Av = b, by the KKT system (least squares if A is rank deficient)."""
    n, m = H.shape[0], A.shape[0]
    K = np.zeros((n + m, n + m))
    K[:n, :n] = H
    K[:n, n:] = A.T
    K[n:, :n] = A
    rhs = np.concatenate([-g, b])
    try:
        sol = np.linalg.solve(K, rhs)
    except np.linalg.LinAlgError:  # A rank deficient: the least-squares solution
        try:
            sol = np.linalg.lstsq(K, rhs, rcond=None)[0]
        except np.linalg.LinAlgError:
            return None
    return sol[:n] if np.all(np.isfinite(sol)) else None


def _bounded_qp(
    H: np.ndarray, g: np.ndarray, A: np.ndarray, b: np.ndarray, lb: np.ndarray, ub: np.ndarray
) -> np.ndarray | None:
    """The bounded QP by DAQP, else quadprog (both exact active set); None when infeasible.

    DAQP alone is not enough: with a preference weight W near zero (the Hessian's condition
    number ~1e9) it returns no answer for a feasible problem, which would be reported as an
    unreachable target; quadprog (Goldfarb–Idnani) solves the same QP.
    """
    import qpsolvers

    lo = np.where(np.isfinite(lb), lb, -1e20)
    hi = np.where(np.isfinite(ub), ub, 1e20)
    scale = 1e-7 * max(1.0, float(np.abs(b).max(initial=0.0)))
    for solver in ("daqp", "quadprog"):
        try:
            v = qpsolvers.solve_qp(H, g, A=A, b=b, lb=lo, ub=hi, solver=solver)
        except Exception as exc:  # qpsolvers' and the backend's errors become ours
            raise SolverError(
                f"steady_state_target: {solver} failed ({type(exc).__name__})"
            ) from None
        if v is not None and float(np.abs(A @ v - b).max(initial=0.0)) <= scale:
            return np.asarray(v, dtype=float)
    return None


# ---------------------------------------------------------------------------------------------
# The nonlinear target of the vehicle


class SteadyStateTracker:
    """The nonlinear steady-state target of the vehicle for a disturbance estimate.

    Parameters
    ----------
    vehicle : NPSAUV
    inputs : sequence of str
        Controlled inputs (the others are held at their value in ``u_hold``).
    steady : sequence of int
        Rows of ẋ that must vanish.
    tracked : sequence of int
        States put at their reference.
    u_min, u_max : (nu,) ndarray
        Input limits of the controlled inputs.
    W : (12, 12) ndarray
        Preference weight for the free directions (the stage weight Q).
    newton_steps : int
        At most this many Newton steps per call (stops earlier when a step moves the target by
        less than 1e-10).
    """

    def __init__(
        self,
        vehicle: NPSAUV | None,
        inputs: Sequence[str],
        *,
        steady: Sequence[int] | np.ndarray,
        tracked: Sequence[int] | np.ndarray,
        u_min: np.ndarray,
        u_max: np.ndarray,
        W: np.ndarray,
        newton_steps: int = 1,
    ) -> None:
        self.vehicle = vehicle
        self.inputs = tuple(inputs)
        self.idx = np.array([INPUTS.index(n) for n in self.inputs])
        self.steady = np.asarray(steady, dtype=int)
        self.tracked = np.asarray(tracked, dtype=int)
        self.u_min, self.u_max, self.W = u_min, u_max, W
        self.newton_steps = check_int(newton_steps, "newton_steps", minimum=1)
        self._x: np.ndarray | None = None
        self._u: np.ndarray | None = None
        self.last: SteadyStateTarget | None = None

    def reset(self) -> None:
        """Forget the previous target (the next call starts again from the trim)."""
        self._x = self._u = None
        self.last = None

    def _start(self, x_ref: np.ndarray, u_hold: np.ndarray) -> None:
        speed = float(x_ref[StateIdx.U])
        try:
            x_t, u_t = trim(self.vehicle, speed if speed > 0 else 1.0, float(x_ref[StateIdx.Z]))
        except Exception:  # no still-water trim at this speed: start from the reference
            x_t, u_t = x_ref.copy(), u_hold.copy()
        u = u_hold.copy()
        u[self.idx] = np.clip(u_t[self.idx], self.u_min, self.u_max)
        x = x_ref.copy()
        rel = np.r_[self.steady, self.tracked]
        x[rel] = x_t[rel]
        x[self.tracked] = x_ref[self.tracked]
        self._x, self._u = x, u

    def update(
        self, x_ref: np.ndarray, disturbance: np.ndarray, u_hold: np.ndarray
    ) -> SteadyStateTarget:
        """Newton steps on f(x_s, u_s) + disturbance = 0 (steady rows), x_s[tracked] = r.

        Parameters
        ----------
        x_ref : (12,) ndarray
            Reference (its tracked entries are the targets; the rest is the preference).
        disturbance : (12,) ndarray
            E d̂, added to the state derivative.
        u_hold : (5,) ndarray
            Values of the inputs that are not controlled.

        Returns
        -------
        SteadyStateTarget
            On the controlled inputs; status "failed" (previous target kept) when no stationary
            state exists within the limits at this iterate.
        """
        if self._x is None:
            self._start(x_ref, u_hold)
        assert self._x is not None and self._u is not None
        x, u = self._x, self._u.copy()
        u[[i for i in range(N_INPUTS) if i not in self.idx]] = u_hold[
            [i for i in range(N_INPUTS) if i not in self.idx]
        ]
        target = self.last
        I = np.eye(N_STATES)
        for _ in range(self.newton_steps):
            A, B = jacobian(x, u, self.vehicle, list(self.inputs))
            f = state_derivative(x, u, self.vehicle) + disturbance
            try:
                # continuous stationarity A δx + B δu + f = 0 is the target's (I − F) form with
                # F = I + A, G = B, h = f
                t = steady_state_target(
                    I + A,
                    B,
                    f,
                    x,
                    u[self.idx],
                    tracked=self.tracked,
                    reference=x_ref[self.tracked],
                    steady=self.steady,
                    u_min=self.u_min,
                    u_max=self.u_max,
                    x_ref=x_ref,
                    W=self.W,
                )
            except (InfeasibleError, SolverError):
                if target is None:
                    raise
                target = dataclasses.replace(target, status="failed")
                break
            moved = float(np.abs(t.x_s - x).max()) + float(
                np.abs((t.u_s - u[self.idx]) / np.maximum(1.0, np.abs(u[self.idx]))).max()
            )
            x = t.x_s
            u = u.copy()
            u[self.idx] = t.u_s
            target = t
            if moved < 1e-10:
                break
        self._x, self._u = x, u
        self.last = target
        assert target is not None
        return target
