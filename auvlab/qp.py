"""Condensed MPC quadratic programs in ΔU, and a ProxSuite solver that reuses its workspace.

The MPC of Ghenaati & Aghaei (2016), eq. (15), is a quadratic program in the stacked input moves
ΔU = [Δu_0; …; Δu_{Nc−1}] once the predicted states are written as ``X = X_free + S ΔU``
(:func:`auvlab.prediction.state_prediction`). :func:`build_condensed_qp` (or a reusable
:class:`CondensedQPBuilder`) turns the prediction, the weights and the Table 2 limits into a
:class:`CondensedQP` in qpsolvers' names::

    minimize    ½ zᵀ P z + qᵀ z (+ constant)
    subject to  G z ≤ h,   A z = b,   lb ≤ z ≤ ub

and :class:`QPSolver` solves it with ProxSuite's dense ProxQP (one solver object per problem size,
updated and warm-started at every call), or with any :mod:`qpsolvers` backend for cross-checks.

Variables are scaled, ``z_du = ΔU / scale``: by default the scale is the per-step rate limit of
each input, so every scaled move lies in [−1, 1]. This is what makes ProxQP's answers exact to
1e-8 on the paper's loop (raw RPM-and-radian variables gave wrong "solved" answers).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ._validation import as_matrix, as_vector, check_choice, check_int, check_positive
from .exceptions import ConfigurationError, DimensionError, InfeasibleError, SolverError

__all__ = [
    "PROXSUITE_STATUS",
    "CondensedQP",
    "CondensedQPBuilder",
    "QPResult",
    "QPSolver",
    "build_condensed_qp",
]


@dataclass(frozen=True)
class CondensedQP:
    """A condensed MPC quadratic program in qpsolvers' names.

    ``minimize ½ zᵀ P z + qᵀ z + constant  s.t.  G z ≤ h,  A z = b,  lb ≤ z ≤ ub``, with
    ``z = [ΔU / scale; s]``: the scaled input moves (time-major) followed by ``n_slack`` slack
    variables of the soft state bounds.

    Attributes
    ----------
    P : (n, n) ndarray
        Hessian (symmetric positive semidefinite; positive definite when R ≻ 0).
    q : (n,) ndarray
        Linear term.
    G, h : (m, n) ndarray and (m,) ndarray, or None
        One-sided inequality rows (absolute input bounds, state bounds); physical units per row.
    A, b : (p, n) ndarray and (p,) ndarray, or None
        Equality rows (unused by the MPC, kept for completeness).
    lb, ub : (n,) ndarray
        Variable bounds: the scaled per-step rate limits, and ``0 ≤ s`` for the slack.
    n_du : int
        Number of ΔU variables, ``Nc · nu``.
    n_slack : int
        Number of slack variables (0 or 1).
    scale : (n_du,) ndarray
        ``ΔU = scale · z[:n_du]`` (in the inputs' units per step).
    constant : float
        Constant term, so that the objective equals the MPC cost (15) (plus the slack penalty).
    """

    P: np.ndarray
    q: np.ndarray
    G: np.ndarray | None
    h: np.ndarray | None
    A: np.ndarray | None
    b: np.ndarray | None
    lb: np.ndarray
    ub: np.ndarray
    n_du: int
    n_slack: int
    scale: np.ndarray
    constant: float = 0.0

    @property
    def n(self) -> int:
        """Number of variables."""
        return int(self.q.shape[0])

    def delta_u(self, z: np.ndarray) -> np.ndarray:
        """Return the unscaled moves ΔU (n_du,) of a solution ``z`` (n,)."""
        return np.asarray(z)[: self.n_du] * self.scale

    def slack(self, z: np.ndarray) -> float:
        """Return the slack of a solution, >= 0 (0.0 when the QP has no slack variable).

        A solver may return a slack a round-off below zero; that is reported as 0.0 (it still
        counts in :meth:`max_violation`).
        """
        return max(0.0, float(np.asarray(z)[self.n_du])) if self.n_slack else 0.0

    def objective(self, z: np.ndarray) -> float:
        """Return ``½ zᵀ P z + qᵀ z + constant``."""
        z = np.asarray(z)
        return float(0.5 * z @ (self.P @ z) + self.q @ z + self.constant)

    def max_violation(self, z: np.ndarray) -> float:
        """Largest violation of the constraints by ``z``, each in its physical unit.

        Rows of ``G`` and ``A`` are in the units of the bounded quantity (input or state); the
        variable bounds are measured on ΔU = scale · z (inputs' units), the slack as it is.
        Returns 0.0 when every constraint holds.
        """
        z = np.asarray(z, dtype=float)
        if z.shape != (self.n,) or not np.all(np.isfinite(z)):
            return float("inf")
        unit = np.ones(self.n)
        unit[: self.n_du] = self.scale
        viol = [0.0]
        viol.append(float(np.max(np.maximum(self.lb - z, 0.0) * unit, initial=0.0)))
        viol.append(float(np.max(np.maximum(z - self.ub, 0.0) * unit, initial=0.0)))
        if self.G is not None and self.G.shape[0]:
            viol.append(float(np.max(self.G @ z - self.h, initial=0.0)))
        if self.A is not None and self.A.shape[0]:
            viol.append(float(np.max(np.abs(self.A @ z - self.b), initial=0.0)))
        return max(viol)


def _weight_matrix(value: object, name: str, size: int) -> np.ndarray:
    """A (size, size) symmetric PSD weight from a vector (diagonal) or a matrix."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim <= 1:
        w = as_vector(value, name, size)
        if np.any(w < 0):
            i = int(np.flatnonzero(w < 0)[0])
            raise ConfigurationError(
                f"{name}: expected non-negative weights (PSD), got {w[i]:g} at index {i}"
            )
        return np.diag(w)
    mat = as_matrix(value, name, (size, size))
    if not np.allclose(mat, mat.T, rtol=1e-10, atol=1e-12 * max(1.0, np.abs(mat).max())):
        raise ConfigurationError(f"{name}: expected a symmetric matrix, got an asymmetric one")
    mat = 0.5 * (mat + mat.T)
    lam = float(np.linalg.eigvalsh(mat).min()) if size else 0.0
    if lam < -1e-10 * max(1.0, np.abs(mat).max()):
        raise ConfigurationError(
            f"{name}: expected a positive semidefinite matrix, got smallest eigenvalue {lam:.3g}"
        )
    return mat


def _bound_vector(value: object, name: str, size: int, default: float) -> np.ndarray:
    if value is None:
        return np.full(size, default)
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(size, float(arr))
    vec = as_vector(arr, name, size, finite=False)
    if np.any(np.isnan(vec)):
        raise ConfigurationError(f"{name}: expected numbers or ±inf, got NaN")
    return vec


def _check_order(lo: np.ndarray, hi: np.ndarray, lo_name: str, hi_name: str) -> None:
    bad = np.flatnonzero(lo > hi)
    if bad.size:
        i = int(bad[0])
        raise InfeasibleError(
            f"{lo_name}/{hi_name}: expected {lo_name} <= {hi_name}, got {lo_name}[{i}] = "
            f"{lo[i]:g} > {hi_name}[{i}] = {hi[i]:g}"
        )


class CondensedQPBuilder:
    """Assemble condensed MPC QPs of one fixed structure, many times.

    Everything that does not change from one sample to the next (stacked weights, the cumulative-sum
    matrix of the input bounds, index arrays, the scaling) is computed once here; :meth:`build`
    only does the per-sample products.

    Parameters
    ----------
    Np, Nc : int
        Prediction and control horizons, ``1 <= Nc <= Np``.
    Q : (nx,) or (nx, nx) array_like
        State weight on the predicted states 1 … Np−1 (a vector means a diagonal matrix).
    R : (nu,) or (nu, nu) array_like
        Weight on each move Δu_j, j = 0 … Nc−1.
    P : (nx,) or (nx, nx) array_like, optional
        Terminal weight on the state at step Np (default ``Q``).
    u_min, u_max : (nu,) array_like, optional
        Absolute input bounds (±inf or None for none), in the inputs' units.
    du_min, du_max : (nu,) array_like, optional
        Bounds on each move Δu_j, per step (not per second), with ``du_min <= 0 <= du_max``.
    state_index : sequence of int, optional
        Indices of the states with bounds, applied to the predicted states 1 … Np.
    x_min, x_max : (len(state_index),) array_like, optional
        Bounds on those states (±inf for a one-sided bound), in the coordinates of ``X_free``.
    soft : bool, default False
        Soften the state bounds with one slack ``s >= 0``: ``x_min − σ s <= X <= x_max + σ s``.
    penalty : float, default 1e4
        Exact-penalty (linear) weight ρ on the slack; must exceed the multipliers of the state
        bounds for the soft QP to return ``s = 0`` whenever the hard one is feasible.
    slack_quadratic : float, default 1.0
        Small quadratic weight on the slack (keeps the Hessian positive definite).
    slack_scale : (len(state_index),) array_like, optional
        σ: how much one unit of slack relaxes each bounded state (default 1 in its own unit).
    scale : "rate", "none" or (nu,) array_like, default "rate"
        Variable scaling ``z = ΔU / scale``; "rate" uses ``max(|du_min|, du_max)`` where finite
        and positive, else 1.

    Notes
    -----
    With ``X = X_free + S ΔU`` (stacked time-major over steps 1 … Np) and the reference ``r``,
    the cost (15) of Ghenaati & Aghaei (2016) is

    .. math:: J = (X - r)^T \\bar Q (X - r) + ΔU^T \\bar R ΔU,\\quad
              \\bar Q = \\mathrm{diag}(Q, …, Q, P),\\ \\bar R = \\mathrm{diag}(R, …, R)

    (the paper's i = 0 term does not depend on ΔU), so that with ``D = diag(scale)``,
    ``P_qp = 2 D (Sᵀ Q̄ S + R̄) D``, ``q_qp = 2 D Sᵀ Q̄ (X_free − r)``.

    The absolute input bounds apply to ``u_j = u_{−1} + Σ_{i≤j} Δu_i`` for j = 0 … Nc−1; beyond
    Nc the input is held, so the row of step Nc−1 covers the rest of the horizon.

    If ``u_{−1}`` lies outside ``[u_min, u_max]`` (e.g. after the bounds were changed), the
    bound it violates is replaced, step by step, by "move toward the bound at the maximum rate":
    ``u_j <= max(u_max, u_{−1} + (j+1)·du_min)`` (and symmetrically below), which keeps the QP
    feasible and reaches the bound as fast as the rate limits allow. If the rate limit toward the
    bound is zero, no move can recover and :class:`~auvlab.exceptions.InfeasibleError` is raised.

    Examples
    --------
    >>> import numpy as np
    >>> b = CondensedQPBuilder(2, 1, Q=[1.0], R=[0.1], du_min=[-1.0], du_max=[1.0])
    >>> qp = b.build(X_free=[0.0, 0.0], S=[[1.0], [2.0]], reference=[1.0], u_prev=[0.0])
    >>> qp.P.shape, qp.lb, qp.ub
    ((1, 1), array([-1.]), array([1.]))
    """

    def __init__(
        self,
        Np: int,
        Nc: int,
        Q: object,
        R: object,
        P: object | None = None,
        *,
        u_min: object | None = None,
        u_max: object | None = None,
        du_min: object | None = None,
        du_max: object | None = None,
        state_index: Sequence[int] = (),
        x_min: object | None = None,
        x_max: object | None = None,
        soft: bool = False,
        penalty: float = 1e4,
        slack_quadratic: float = 1.0,
        slack_scale: object | None = None,
        scale: str | object = "rate",
    ) -> None:
        self.Np = check_int(Np, "Np", minimum=1)
        self.Nc = check_int(Nc, "Nc", minimum=1)
        if self.Nc > self.Np:
            raise ConfigurationError(f"Nc: expected 1 <= Nc <= Np = {self.Np}, got {self.Nc}")
        q_arr = np.asarray(Q, dtype=float)
        r_arr = np.asarray(R, dtype=float)
        self.nx = int(q_arr.shape[0]) if q_arr.ndim >= 1 else 1
        self.nu = int(r_arr.shape[0]) if r_arr.ndim >= 1 else 1
        nx, nu, Np, Nc = self.nx, self.nu, self.Np, self.Nc
        self.Q = _weight_matrix(Q, "Q", nx)
        self.R = _weight_matrix(R, "R", nu)
        self.P = self.Q if P is None else _weight_matrix(P, "P", nx)

        self.u_min = _bound_vector(u_min, "u_min", nu, -np.inf)
        self.u_max = _bound_vector(u_max, "u_max", nu, np.inf)
        self.du_min = _bound_vector(du_min, "du_min", nu, -np.inf)
        self.du_max = _bound_vector(du_max, "du_max", nu, np.inf)
        _check_order(self.u_min, self.u_max, "u_min", "u_max")
        _check_order(self.du_min, self.du_max, "du_min", "du_max")
        for name, bad in (("du_max", self.du_max < 0), ("du_min", self.du_min > 0)):
            if np.any(bad):
                i = int(np.flatnonzero(bad)[0])
                val = getattr(self, name)[i]
                rel = ">= 0" if name == "du_max" else "<= 0"
                raise InfeasibleError(
                    f"{name}: expected a rate bound {rel} (holding the input must be allowed), "
                    f"got {name}[{i}] = {val:g}"
                )

        idx = np.asarray(state_index, dtype=int).reshape(-1)
        if np.any((idx < 0) | (idx >= nx)):
            raise ConfigurationError(f"state_index: expected indices in [0, {nx}), got {idx}")
        if np.unique(idx).size != idx.size:
            raise ConfigurationError(f"state_index: expected distinct indices, got {idx}")
        nb = idx.size
        self.state_index = idx
        self.x_min = _bound_vector(x_min, "x_min", nb, -np.inf)
        self.x_max = _bound_vector(x_max, "x_max", nb, np.inf)
        _check_order(self.x_min, self.x_max, "x_min", "x_max")
        self.soft = (
            bool(soft)
            and nb > 0
            and bool(np.any(np.isfinite(self.x_min) | np.isfinite(self.x_max)))
        )
        self.penalty = check_positive(penalty, "penalty")
        self.slack_quadratic = check_positive(slack_quadratic, "slack_quadratic")
        self.slack_scale = (
            np.ones(nb) if slack_scale is None else as_vector(slack_scale, "slack_scale", nb)
        )
        if np.any(self.slack_scale <= 0):
            raise ConfigurationError(
                f"slack_scale: expected positive values, got {self.slack_scale}"
            )

        if isinstance(scale, str):
            check_choice(scale, "scale", ("rate", "none"))
            if scale == "rate":
                mag = np.where(np.isfinite(self.du_min), np.abs(self.du_min), 0.0)
                mag = np.maximum(mag, np.where(np.isfinite(self.du_max), self.du_max, 0.0))
                s_u = np.where(mag > 0, mag, 1.0)
            else:
                s_u = np.ones(nu)
        else:
            s_u = as_vector(scale, "scale", nu)
            if np.any(s_u <= 0):
                raise ConfigurationError(f"scale: expected positive values, got {s_u}")
        self.scale_u = s_u
        self.scale = np.tile(s_u, Nc)

        # --- structure computed once -------------------------------------------------------
        self.n_du = Nc * nu
        self.n_slack = 1 if self.soft else 0
        self.n = self.n_du + self.n_slack
        # Weighted states: only these rows of S enter the cost.
        support = np.flatnonzero(
            np.any(self.Q != 0, axis=0)
            | np.any(self.Q != 0, axis=1)
            | np.any(self.P != 0, axis=0)
            | np.any(self.P != 0, axis=1)
        )
        self._w_idx = support
        self._Qw = self.Q[np.ix_(support, support)]
        self._Pw = self.P[np.ix_(support, support)]
        self._diag = _is_diag(self._Qw) and _is_diag(self._Pw)
        self._Rbar_diag = np.tile(np.diag(self.R), Nc) if _is_diag(self.R) else None
        self._Rbar = np.kron(np.eye(Nc), self.R)
        # Input-bound rows: u_j - u_{-1} = (L D z)_j, one row per finite bound.
        L = np.kron(np.tril(np.ones((Nc, Nc))), np.eye(nu)) * self.scale[None, :]
        up_rows = np.flatnonzero(np.tile(np.isfinite(self.u_max), Nc))
        lo_rows = np.flatnonzero(np.tile(np.isfinite(self.u_min), Nc))
        self._u_up_rows, self._u_lo_rows = up_rows, lo_rows
        self._G_u = np.vstack([L[up_rows], -L[lo_rows]])
        # State-bound rows (time-major over steps 1..Np, then bounded state).
        up_b = np.tile(np.isfinite(self.x_max), Np)
        lo_b = np.tile(np.isfinite(self.x_min), Np)
        self._x_up_sel, self._x_lo_sel = np.flatnonzero(up_b), np.flatnonzero(lo_b)
        self._x_rows = (np.arange(Np)[:, None] * nx + idx[None, :]).reshape(-1)
        self._x_max_st = np.tile(self.x_max, Np)[self._x_up_sel]
        self._x_min_st = np.tile(self.x_min, Np)[self._x_lo_sel]
        sig = np.tile(self.slack_scale, Np)
        self._sig_up, self._sig_lo = sig[self._x_up_sel], sig[self._x_lo_sel]
        lb = np.concatenate([np.tile(self.du_min, Nc) / self.scale, np.zeros(self.n_slack)])
        ub = np.concatenate([np.tile(self.du_max, Nc) / self.scale, np.full(self.n_slack, np.inf)])
        self._lb, self._ub = lb, ub
        self._j1 = np.repeat(np.arange(1, Nc + 1), nu).astype(float)

    def first_move_bounds(self, u_prev: object) -> tuple[np.ndarray, np.ndarray]:
        """Bounds (lo, hi) (nu,) on the first move Δu_0 from ``u_prev``: rate and input limits.

        The input bounds are relaxed as in the class Notes when ``u_prev`` lies outside them.
        """
        up = as_vector(u_prev, "u_prev", self.nu)
        hi, lo = self._input_bounds(up)
        return np.maximum(lo[: self.nu], self.du_min), np.minimum(hi[: self.nu], self.du_max)

    # ------------------------------------------------------------------------------------------
    def _input_bounds(self, u_prev: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per-step (Nc·nu,) upper/lower input bounds, relaxed when u_prev is outside."""
        nu, Nc = self.nu, self.Nc
        hi = np.tile(self.u_max, Nc)
        lo = np.tile(self.u_min, Nc)
        up_prev = np.tile(u_prev, Nc)
        above = u_prev > self.u_max
        below = u_prev < self.u_min
        if np.any(above | below):
            for i in np.flatnonzero(above | below):
                toward = self.du_min[i] if above[i] else self.du_max[i]
                if toward == 0:
                    side = "u_max" if above[i] else "u_min"
                    raise InfeasibleError(
                        f"u_prev: input {i} = {u_prev[i]:g} is outside [{self.u_min[i]:g}, "
                        f"{self.u_max[i]:g}] and its rate limit toward {side} is 0, so no move "
                        "can recover"
                    )
            reach = up_prev + self._j1 * np.tile(np.where(above, self.du_min, self.du_max), Nc)
            ab = np.tile(above, Nc)
            be = np.tile(below, Nc)
            hi = np.where(ab, np.maximum(hi, reach), hi)
            lo = np.where(be, np.minimum(lo, reach), lo)
        del nu
        return hi - up_prev, lo - up_prev

    def build(
        self,
        X_free: object,
        S: object,
        reference: object,
        u_prev: object | None = None,
        *,
        P: object | None = None,
    ) -> CondensedQP:
        """Assemble the QP for one sample.

        Parameters
        ----------
        X_free : (Np·nx,) array_like
            Predicted states 1 … Np with ΔU = 0 (the free response), time-major.
        S : (Np·nx, Nc·nu) array_like
            Sensitivity of the predicted states to ΔU.
        reference : (nx,) or (Np·nx,) array_like
            Reference X_M (held over the horizon) or a stacked reference trajectory.
        u_prev : (nu,) array_like, optional
            The last applied input u_{−1} (default zero), same coordinates as the input bounds.
        P : (nx,) or (nx, nx) array_like, optional
            Terminal weight for this sample only (default: the builder's).

        Returns
        -------
        CondensedQP
        """
        Np, Nc, nx, nu = self.Np, self.Nc, self.nx, self.nu
        Xf = as_vector(X_free, "X_free", Np * nx)
        S = as_matrix(S, "S", (Np * nx, Nc * nu))
        ref = as_vector(reference, "reference")
        if ref.shape[0] == nx:
            ref = np.tile(ref, Np)
        elif ref.shape[0] != Np * nx:
            raise DimensionError(
                f"reference: expected shape ({nx},) or ({Np * nx},), got {ref.shape}"
            )
        up = np.zeros(nu) if u_prev is None else as_vector(u_prev, "u_prev", nu)
        w, Qw = self._w_idx, self._Qw
        if P is None:
            Pw, diag = self._Pw, self._diag
        else:
            Pm = _weight_matrix(P, "P", nx)
            p_support = np.flatnonzero(np.any(Pm != 0, axis=0) | np.any(Pm != 0, axis=1))
            if not np.all(np.isin(p_support, w)):
                # A terminal weight on more states than Q (e.g. a DARE solution).
                w = np.union1d(w, p_support)
                Qw = self.Q[np.ix_(w, w)]
            Pw = Pm[np.ix_(w, w)]
            diag = _is_diag(Qw) and _is_diag(Pw)

        k = w.size
        S3 = S.reshape(Np, nx, Nc * nu)
        Sw = S3[:, w, :] * self.scale[None, None, :]  # (Np, k, n_du), scaled columns
        E = (Xf - ref).reshape(Np, nx)[:, w]  # (Np, k)
        if diag:
            qd = np.diag(Qw)
            W = np.vstack([np.tile(qd, (Np - 1, 1)), np.diag(Pw)[None, :]])  # (Np, k)
            WS = Sw * W[:, :, None]
            WE = E * W
        else:
            WS = np.empty_like(Sw)
            WS[:-1] = np.einsum("ij,tjm->tim", Qw, Sw[:-1])
            WS[-1] = Pw @ Sw[-1]
            WE = np.empty_like(E)
            WE[:-1] = E[:-1] @ Qw.T
            WE[-1] = Pw @ E[-1]
        Sf = Sw.reshape(Np * k, -1)
        Huu = Sf.T @ WS.reshape(Np * k, -1)
        if self._Rbar_diag is not None:
            Huu[np.diag_indices_from(Huu)] += self._Rbar_diag * self.scale**2
        else:
            Huu += self.scale[:, None] * self._Rbar * self.scale[None, :]
        gu = Sf.T @ WE.reshape(-1)
        const = float(E.reshape(-1) @ WE.reshape(-1))

        n, ndu = self.n, self.n_du
        Hqp = np.zeros((n, n))
        Hqp[:ndu, :ndu] = 2.0 * Huu
        Hqp[:ndu, :ndu] = 0.5 * (Hqp[:ndu, :ndu] + Hqp[:ndu, :ndu].T)
        gqp = np.zeros(n)
        gqp[:ndu] = 2.0 * gu
        if self.n_slack:
            Hqp[ndu, ndu] = self.slack_quadratic
            gqp[ndu] = self.penalty

        # Inequalities.
        hi, lo = self._input_bounds(up)
        h_u = np.concatenate([hi[self._u_up_rows], -lo[self._u_lo_rows]])
        Sx = S[self._x_rows] * self.scale[None, :]  # (Np*nb, n_du)
        Xb = Xf[self._x_rows]
        G_x_up = Sx[self._x_up_sel]
        G_x_lo = -Sx[self._x_lo_sel]
        h_x = np.concatenate(
            [self._x_max_st - Xb[self._x_up_sel], -(self._x_min_st - Xb[self._x_lo_sel])]
        )
        G_x = np.vstack([G_x_up, G_x_lo])
        if self.n_slack:
            G_x = np.hstack([G_x, -np.concatenate([self._sig_up, self._sig_lo])[:, None]])
            G_u = np.hstack([self._G_u, np.zeros((self._G_u.shape[0], 1))])
        else:
            G_u = self._G_u
        G = np.vstack([G_u, G_x])
        h = np.concatenate([h_u, h_x])
        return CondensedQP(
            P=Hqp,
            q=gqp,
            G=G if G.shape[0] else None,
            h=h if G.shape[0] else None,
            A=None,
            b=None,
            lb=self._lb.copy(),
            ub=self._ub.copy(),
            n_du=ndu,
            n_slack=self.n_slack,
            scale=self.scale.copy(),
            constant=const,
        )


def _is_diag(mat: np.ndarray) -> bool:
    return bool(np.count_nonzero(mat - np.diag(np.diagonal(mat))) == 0)


def build_condensed_qp(
    X_free: object,
    S: object,
    reference: object,
    Q: object,
    R: object,
    *,
    P: object | None = None,
    u_prev: object | None = None,
    u_min: object | None = None,
    u_max: object | None = None,
    du_min: object | None = None,
    du_max: object | None = None,
    state_index: Sequence[int] = (),
    x_min: object | None = None,
    x_max: object | None = None,
    soft: bool = False,
    penalty: float = 1e4,
    slack_quadratic: float = 1.0,
    slack_scale: object | None = None,
    scale: str | object = "rate",
) -> CondensedQP:
    """Build the condensed QP of one MPC sample (a one-shot :class:`CondensedQPBuilder`).

    The horizons follow from the shapes: ``nx`` from ``Q``, ``nu`` from ``R``,
    ``Np = len(X_free) / nx`` and ``Nc = S.shape[1] / nu``. See :class:`CondensedQPBuilder` for
    the meaning of every argument, the cost and the constraints.

    Parameters
    ----------
    X_free : (Np·nx,) array_like
        Free response (ΔU = 0) over steps 1 … Np.
    S : (Np·nx, Nc·nu) array_like
        ΔU sensitivity, ``X = X_free + S ΔU``.
    reference : (nx,) or (Np·nx,) array_like
        X_M, held over the horizon, or a stacked reference.
    Q, R : array_like
        Weights ((nx,) / (nx, nx) and (nu,) / (nu, nu)).
    P, u_prev, u_min, u_max, du_min, du_max, state_index, x_min, x_max, soft, penalty, \
slack_quadratic, slack_scale, scale
        As in :class:`CondensedQPBuilder` and :meth:`CondensedQPBuilder.build`.

    Returns
    -------
    CondensedQP

    Raises
    ------
    InfeasibleError
        Contradictory bounds (a lower bound above its upper bound, ``du_max < 0``,
        ``du_min > 0``, or ``u_prev`` outside the input bounds with a zero rate limit toward them).

    Examples
    --------
    >>> import numpy as np
    >>> qp = build_condensed_qp([0.5, 0.5], [[1.0], [1.0]], [0.0], Q=[1.0], R=[0.0],
    ...                         du_min=[-0.2], du_max=[0.2])
    >>> QPSolver().solve(qp).z.round(6)   # wants ΔU = -0.5, rate limit 0.2 -> z = -1
    array([-1.])
    """
    q_arr = np.asarray(Q, dtype=float)
    r_arr = np.asarray(R, dtype=float)
    nx = int(q_arr.shape[0]) if q_arr.ndim >= 1 else 1
    nu = int(r_arr.shape[0]) if r_arr.ndim >= 1 else 1
    Xf = as_vector(X_free, "X_free")
    S_arr = as_matrix(S, "S")
    if Xf.shape[0] % nx or S_arr.shape[1] % nu or Xf.shape[0] == 0 or S_arr.shape[1] == 0:
        raise DimensionError(
            f"X_free, S: expected lengths that are multiples of nx = {nx} and nu = {nu}, got "
            f"X_free {Xf.shape} and S {S_arr.shape}"
        )
    builder = CondensedQPBuilder(
        Xf.shape[0] // nx,
        S_arr.shape[1] // nu,
        Q,
        R,
        P,
        u_min=u_min,
        u_max=u_max,
        du_min=du_min,
        du_max=du_max,
        state_index=state_index,
        x_min=x_min,
        x_max=x_max,
        soft=soft,
        penalty=penalty,
        slack_quadratic=slack_quadratic,
        slack_scale=slack_scale,
        scale=scale,
    )
    return builder.build(Xf, S_arr, reference, u_prev)


# ---------------------------------------------------------------------------------------------
# Solver
# ---------------------------------------------------------------------------------------------

PROXSUITE_STATUS: dict[str, str] = {
    "PROXQP_SOLVED": "solved",
    "PROXQP_MAX_ITER_REACHED": "max_iter",
    "PROXQP_PRIMAL_INFEASIBLE": "infeasible",
    "PROXQP_DUAL_INFEASIBLE": "dual_infeasible",
    "PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE": "closest_feasible",
    "PROXQP_NOT_RUN": "not_run",
}
"""ProxSuite status names -> auvlab status strings."""

_QPSOLVERS_DEFAULTS: dict[str, dict[str, float | int | bool]] = {
    "clarabel": {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10},
    "osqp": {"eps_abs": 1e-9, "eps_rel": 0.0, "max_iter": 200000, "polish": True},
    "proxqp": {"eps_abs": 1e-9, "eps_rel": 0.0},
    "piqp": {"eps_abs": 1e-10, "eps_rel": 0.0},
}


@dataclass(frozen=True)
class QPResult:
    """Outcome of one QP solve.

    Attributes
    ----------
    z : (n,) ndarray
        Returned solution (scaled variables); NaN-filled when the backend returned nothing.
    status : str
        "solved", "max_iter", "infeasible", "dual_infeasible", "closest_feasible", "inaccurate"
        (solved, but violating the constraints by more than the solver's feasibility
        tolerance), "failed" (a qpsolvers backend found no solution) or "error".
    success : bool
        ``status == "solved"``.
    iterations : int or None
        Solver iterations (None when the backend does not report them).
    objective : float
        ``½ zᵀ P z + qᵀ z + constant`` at the returned z (inf without a solution).
    max_violation : float
        Largest violation of the QP's own constraints at the returned z, computed here
        (:meth:`CondensedQP.max_violation`).
    solve_time : float
        Wall-clock time of the backend call [s].
    du : (n_du,) ndarray
        Unscaled moves ΔU.
    slack : float
        Slack of the soft state bounds (0.0 without).
    solver : str
        Backend name.
    """

    z: np.ndarray
    status: str
    success: bool
    iterations: int | None
    objective: float
    max_violation: float
    solve_time: float
    du: np.ndarray = field(default_factory=lambda: np.zeros(0))
    slack: float = 0.0
    solver: str = "proxsuite"


class QPSolver:
    """Solve :class:`CondensedQP` problems with ProxSuite (reused workspaces) or qpsolvers.

    Parameters
    ----------
    solver : str, default "proxsuite"
        "proxsuite" for ProxSuite's dense ProxQP driven directly, or any :mod:`qpsolvers`
        backend name ("daqp", "quadprog", "osqp", "clarabel", "piqp", "proxqp", …), routed through
        ``qpsolvers.solve_problem`` (one-shot, for cross-checks).
    eps_abs : float, default 1e-9
        ProxQP absolute tolerance (``eps_rel`` is 0).
    max_iter : int, default 1000
        ProxQP iteration cap: a (nearly) infeasible QP fails fast instead of running 10,000
        iterations.
    warm_start : bool, default True
        ProxQP: start from the previous result of the same problem size
        (``WARM_START_WITH_PREVIOUS_RESULT``, set before ``init``).
    check_duality_gap : bool, default True
        ProxQP: also require a small duality gap before reporting success.
    feasibility_tol : float, default 1e-6
        A "solved" answer whose :attr:`QPResult.max_violation` exceeds this is reported as
        "inaccurate" (success False).
    eps_infeasible : float, default 1e-12
        ProxQP's primal and dual infeasibility tolerances. ProxSuite's default (1e-4) declared
        feasible soft-constrained QPs with a large exact penalty (ρ ≥ 1e4) infeasible; at 1e-12
        those solve, and a truly infeasible QP ends at ``max_iter`` instead (status "max_iter").
    **solver_options
        Extra keyword arguments for the qpsolvers backend (override auvlab's tight defaults).

    Notes
    -----
    ProxSuite 0.8.0 traps handled here: the initial-guess mode is set before ``init`` (setting it
    after ``init`` and before the first ``solve`` crashes the interpreter); every solve is
    preceded by ``init`` (new size) or ``update`` (a second ``solve`` without ``update`` on a
    box-constrained problem returned a wrong answer); Ruiz preconditioning is off (it increased
    iterations on this problem); the duality gap is checked (default tolerances returned wrong
    "solved" answers). After a failed solve the workspace is dropped, so the next solve of that
    size starts cold instead of from a bad iterate.

    Examples
    --------
    >>> import numpy as np
    >>> qp = build_condensed_qp([1.0, 1.0], [[1.0], [1.0]], [0.0], Q=[1.0], R=[1.0])
    >>> res = QPSolver().solve(qp)
    >>> res.status, round(float(res.du[0]), 6)   # min (1+d)²·2 + d² -> d = -2/3
    ('solved', -0.666667)
    """

    def __init__(
        self,
        solver: str = "proxsuite",
        *,
        eps_abs: float = 1e-9,
        max_iter: int = 1000,
        warm_start: bool = True,
        check_duality_gap: bool = True,
        feasibility_tol: float = 1e-6,
        eps_infeasible: float = 1e-12,
        **solver_options: object,
    ) -> None:
        if not isinstance(solver, str):
            raise ConfigurationError(f"solver: expected a solver name, got {solver!r}")
        self.solver = solver
        self.eps_abs = check_positive(eps_abs, "eps_abs")
        self.max_iter = check_int(max_iter, "max_iter", minimum=1)
        self.warm_start = bool(warm_start)
        self.check_duality_gap = bool(check_duality_gap)
        self.feasibility_tol = check_positive(feasibility_tol, "feasibility_tol")
        self.eps_infeasible = check_positive(eps_infeasible, "eps_infeasible")
        self.solver_options = dict(solver_options)
        self._workspaces: dict[tuple[int, int, int], object] = {}
        if solver == "proxsuite":
            import proxsuite

            self._proxqp = proxsuite.proxqp
        else:
            import qpsolvers

            if solver not in qpsolvers.available_solvers:
                raise ConfigurationError(
                    f"solver: expected 'proxsuite' or one of {qpsolvers.available_solvers}, "
                    f"got {solver!r}"
                )
            self._qpsolvers = qpsolvers

    def reset(self) -> None:
        """Forget every ProxQP workspace (the next solve of each size starts cold)."""
        self._workspaces.clear()

    def solve(self, qp: CondensedQP) -> QPResult:
        """Solve ``qp``; never raises for a solver failure (check :attr:`QPResult.success`).

        Parameters
        ----------
        qp : CondensedQP

        Returns
        -------
        QPResult
        """
        if not isinstance(qp, CondensedQP):
            raise ConfigurationError(f"qp: expected a CondensedQP, got {type(qp).__name__}")
        if self.solver == "proxsuite":
            z, status, iters, t = self._solve_proxsuite(qp)
        else:
            z, status, iters, t = self._solve_qpsolvers(qp)
        if z is None or not np.all(np.isfinite(z)):
            z = np.full(qp.n, np.nan)
            if status == "solved":
                status = "error"
            viol, obj = float("inf"), float("inf")
        else:
            viol = qp.max_violation(z)
            obj = qp.objective(z)
            if status == "solved" and viol > self.feasibility_tol:
                status = "inaccurate"
        success = status == "solved"
        return QPResult(
            z=z,
            status=status,
            success=success,
            iterations=iters,
            objective=obj,
            max_violation=viol,
            solve_time=t,
            du=qp.delta_u(z),
            slack=qp.slack(z),
            solver=self.solver,
        )

    def _solve_proxsuite(self, qp: CondensedQP) -> tuple[np.ndarray | None, str, int | None, float]:
        pq = self._proxqp
        n_eq = 0 if qp.A is None else int(qp.A.shape[0])
        n_in = 0 if qp.G is None else int(qp.G.shape[0])
        key = (qp.n, n_eq, n_in)
        C = qp.G
        u = qp.h
        lo = None if qp.G is None else np.full(n_in, -np.inf)
        t0 = time.perf_counter()
        ws = self._workspaces.get(key)
        try:
            if ws is None:
                ws = pq.dense.QP(qp.n, n_eq, n_in, True)
                st = ws.settings
                st.eps_abs = self.eps_abs
                st.eps_rel = 0.0
                st.max_iter = self.max_iter
                st.check_duality_gap = self.check_duality_gap
                # Trap: at the default 1e-4, a feasible soft-bounded QP with a large exact
                # penalty was declared PRIMAL_INFEASIBLE (3 of 16 test problems).
                st.eps_primal_inf = self.eps_infeasible
                st.eps_dual_inf = self.eps_infeasible
                st.verbose = False
                # Trap: the initial-guess mode must be set BEFORE init (else a segfault).
                st.initial_guess = (
                    pq.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
                    if self.warm_start
                    else pq.InitialGuess.NO_INITIAL_GUESS
                )
                ws.init(
                    qp.P, qp.q, qp.A, qp.b, C, lo, u, qp.lb, qp.ub, compute_preconditioner=False
                )
                self._workspaces[key] = ws
            else:
                ws.update(
                    qp.P, qp.q, qp.A, qp.b, C, lo, u, qp.lb, qp.ub, update_preconditioner=False
                )
            ws.solve()
        except (ValueError, RuntimeError, TypeError) as exc:  # pragma: no cover - defensive
            self._workspaces.pop(key, None)
            raise SolverError(f"proxsuite: solve failed with {exc}") from exc
        t = time.perf_counter() - t0
        info = ws.results.info
        status = PROXSUITE_STATUS.get(info.status.name, "error")
        z = np.array(ws.results.x, dtype=float)
        if status != "solved":
            self._workspaces.pop(key, None)
        return z, status, int(info.iter), t

    def _solve_qpsolvers(self, qp: CondensedQP) -> tuple[np.ndarray | None, str, int | None, float]:
        qps = self._qpsolvers
        opts = dict(_QPSOLVERS_DEFAULTS.get(self.solver, {}))
        opts.update(self.solver_options)
        lb = qp.lb.copy()
        ub = qp.ub.copy()
        big = 1e20
        lb[~np.isfinite(lb)] = -big
        ub[~np.isfinite(ub)] = big
        P, G, A = qp.P, qp.G, qp.A
        if self.solver not in qps.dense_solvers:  # sparse-only backends (clarabel, osqp)
            import scipy.sparse as sp

            P = sp.csc_matrix(P)
            G = None if G is None else sp.csc_matrix(G)
            A = None if A is None else sp.csc_matrix(A)
        problem = qps.Problem(P, qp.q, G, qp.h, A, qp.b, lb, ub)
        t0 = time.perf_counter()
        try:
            sol = qps.solve_problem(problem, solver=self.solver, **opts)
        except Exception:  # any backend failure is reported as a status, not raised
            return None, "error", None, time.perf_counter() - t0
        t = time.perf_counter() - t0
        if not sol.found or sol.x is None:
            return None, "failed", None, t
        return np.asarray(sol.x, dtype=float), "solved", None, t
