"""The reusable assembler of condensed MPC QPs (eq. 15 with the Table 2 limits).

:class:`CondensedQPBuilder` computes everything that does not change between samples once, and
:meth:`CondensedQPBuilder.build` turns one sample's prediction ``X = X_free + S ΔU`` into a
:class:`~auvlab.qp.CondensedQP`. The one-shot :func:`auvlab.qp.build_condensed_qp` wraps it.

The Table 2 limits as plain (unscaled) matrices, for teaching and checking, are
:func:`rate_bounds_per_step` (box bounds on ΔU), :func:`input_constraints` (absolute input bounds
through the cumulative sum and u_{−1}) and :func:`state_constraints` (state bounds as rows of the
prediction): the builder's rows are these, scaled (``tests/test_constraints_public.py``).

Variables are scaled, ``z_du = ΔU / scale``: by default the scale is the per-step rate limit of
each input, so every scaled move lies in [−1, 1] (raw RPM-and-radian variables gave ProxQP wrong
"solved" answers, ``reference/proxsuite_notes.md``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ._validation import as_matrix, as_vector, check_choice, check_int, check_positive
from .exceptions import ConfigurationError, DimensionError, InfeasibleError
from .mpc_arguments import bound_vector, check_order, weight_matrix
from .qp import CondensedQP

__all__ = ["CondensedQPBuilder", "input_constraints", "rate_bounds_per_step", "state_constraints"]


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
        self.Q = weight_matrix(Q, "Q", nx)
        self.R = weight_matrix(R, "R", nu)
        self.P = self.Q if P is None else weight_matrix(P, "P", nx)

        self.u_min = bound_vector(u_min, "u_min", nu, -np.inf)
        self.u_max = bound_vector(u_max, "u_max", nu, np.inf)
        self.du_min = bound_vector(du_min, "du_min", nu, -np.inf)
        self.du_max = bound_vector(du_max, "du_max", nu, np.inf)
        check_order(self.u_min, self.u_max, "u_min", "u_max")
        check_order(self.du_min, self.du_max, "du_min", "du_max")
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
        self.x_min = bound_vector(x_min, "x_min", nb, -np.inf)
        self.x_max = bound_vector(x_max, "x_max", nb, np.inf)
        check_order(self.x_min, self.x_max, "x_min", "x_max")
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
        self._u_max_st, self._u_min_st = np.tile(self.u_max, Nc), np.tile(self.u_min, Nc)
        self._W = _stage_weights(self._Qw, self._Pw, Np) if self._diag else None
        self._G_u_ext = (
            np.hstack([self._G_u, np.zeros((self._G_u.shape[0], 1))]) if self.n_slack else self._G_u
        )
        sig = np.concatenate([self._sig_up, self._sig_lo])
        self._G_slack_col = -sig[:, None]

    def first_move_bounds(self, u_prev: object) -> tuple[np.ndarray, np.ndarray]:
        """Bounds (lo, hi) (nu,) on the first move Δu_0 from ``u_prev``: rate and input limits.

        The input bounds are relaxed as in the class Notes when ``u_prev`` lies outside them.
        """
        return self._first_move_bounds(as_vector(u_prev, "u_prev", self.nu))

    def stacked_reference(self, reference: object) -> np.ndarray:
        """The reference over steps 1 … Np, (Np·nx,): X_M held, or a stacked one checked."""
        ref = as_vector(reference, "reference")
        if ref.shape[0] == self.nx:
            return np.tile(ref, self.Np)
        if ref.shape[0] != self.Np * self.nx:
            raise DimensionError(
                f"reference: expected shape ({self.nx},) or ({self.Np * self.nx},), got {ref.shape}"
            )
        return ref

    # ------------------------------------------------------------------------------------------
    def _first_move_bounds(self, up: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        hi, lo = self._input_bounds(up)
        return np.maximum(lo[: self.nu], self.du_min), np.minimum(hi[: self.nu], self.du_max)

    def _input_bounds(self, u_prev: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per-step (Nc·nu,) upper/lower bounds on u_j − u_{−1}, relaxed when u_prev is outside."""
        Nc = self.Nc
        above = u_prev > self.u_max
        below = u_prev < self.u_min
        if not np.any(above | below):  # the usual case: no per-step tiling needed
            return self._u_max_st - np.tile(u_prev, Nc), self._u_min_st - np.tile(u_prev, Nc)
        for i in np.flatnonzero(above | below):
            toward = self.du_min[i] if above[i] else self.du_max[i]
            if toward == 0:
                side = "u_max" if above[i] else "u_min"
                raise InfeasibleError(
                    f"u_prev: input {i} = {u_prev[i]:g} is outside [{self.u_min[i]:g}, "
                    f"{self.u_max[i]:g}] and its rate limit toward {side} is 0, so no move "
                    "can recover"
                )
        up_prev = np.tile(u_prev, Nc)
        reach = up_prev + self._j1 * np.tile(np.where(above, self.du_min, self.du_max), Nc)
        hi = np.where(np.tile(above, Nc), np.maximum(self._u_max_st, reach), self._u_max_st)
        lo = np.where(np.tile(below, Nc), np.minimum(self._u_min_st, reach), self._u_min_st)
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
        S_m = as_matrix(S, "S", (Np * nx, Nc * nu))
        ref = self.stacked_reference(reference)
        up = np.zeros(nu) if u_prev is None else as_vector(u_prev, "u_prev", nu)
        Pm = None if P is None else weight_matrix(P, "P", nx)
        return self._build(Xf, S_m, ref, up, Pm)

    def _build(
        self,
        Xf: np.ndarray,
        S: np.ndarray,
        ref: np.ndarray,
        up: np.ndarray,
        Pm: np.ndarray | None = None,
    ) -> CondensedQP:
        """:meth:`build` on arrays already validated (the controllers' per-sample path)."""
        Np, Nc, nx, nu = self.Np, self.Nc, self.nx, self.nu
        w, Qw = self._w_idx, self._Qw
        if Pm is None:
            Pw, diag, W = self._Pw, self._diag, self._W
        else:
            p_support = np.flatnonzero(np.any(Pm != 0, axis=0) | np.any(Pm != 0, axis=1))
            if not np.all(np.isin(p_support, w)):
                # A terminal weight on more states than Q (e.g. a DARE solution).
                w = np.union1d(w, p_support)
                Qw = self.Q[np.ix_(w, w)]
            Pw = Pm[np.ix_(w, w)]
            diag = _is_diag(Qw) and _is_diag(Pw)
            W = _stage_weights(Qw, Pw, Np) if diag else None

        k = w.size
        S3 = S.reshape(Np, nx, Nc * nu)
        Sw = S3[:, w, :] * self.scale[None, None, :]  # (Np, k, n_du), scaled columns
        E = (Xf - ref).reshape(Np, nx)[:, w]  # (Np, k)
        if diag:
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
            G_x = np.hstack([G_x, self._G_slack_col])
        G = np.vstack([self._G_u_ext, G_x])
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


# ---------------------------------------------------------------------------------------------
# Table 2 as plain matrices


def _bound(value: object, name: str, size: int | None) -> np.ndarray:
    """A bound vector with ±inf allowed (no NaN); a scalar is one entry."""
    vec = as_vector(value, name, size, finite=False)
    if np.any(np.isnan(vec)):
        i = int(np.flatnonzero(np.isnan(vec))[0])
        raise ConfigurationError(f"{name}: expected numbers or ±inf, got NaN at index {i}")
    return vec


def rate_bounds_per_step(rate_per_s: object, dt: float, Nc: int) -> tuple[np.ndarray, np.ndarray]:
    """Box bounds ``lb <= ΔU <= ub`` on the Nc moves from rate limits per second.

    Parameters
    ----------
    rate_per_s : (nu,) array_like
        Limit on |u̇| of each input per second (RPM/s, rad/s), >= 0; ``inf`` for none.
    dt : float
        Sample time [s], > 0.
    Nc : int
        Control horizon, >= 1.

    Returns
    -------
    lb, ub : (Nc·nu,) ndarray
        ``∓ rate_per_s · dt`` repeated for each move Δu_0 … Δu_{Nc−1} (time-major).

    Raises
    ------
    ConfigurationError
        A negative or NaN limit, ``dt <= 0`` or ``Nc < 1``.

    Notes
    -----
    Ghenaati & Aghaei (2016), Table 2, gives the rate limits per second; a move Δu_j acts for one
    sample, so its bound is the limit times Δt (40 RPM/s → 10 RPM per 0.25 s step).

    Examples
    --------
    >>> import numpy as np
    >>> lb, ub = rate_bounds_per_step([40.0, np.deg2rad(4.0)], 0.25, 2)
    >>> ub.round(4).tolist()
    [10.0, 0.0175, 10.0, 0.0175]
    """
    rate = _bound(rate_per_s, "rate_per_s", None)
    if np.any(rate < 0):
        i = int(np.flatnonzero(rate < 0)[0])
        raise ConfigurationError(
            f"rate_per_s: expected limits >= 0 (magnitudes), got {rate[i]:g} at index {i}"
        )
    step = np.tile(rate * check_positive(dt, "dt"), check_int(Nc, "Nc", minimum=1))
    return -step, step


def input_constraints(
    u_prev: object, u_min: object, u_max: object, Nc: int
) -> tuple[np.ndarray, np.ndarray]:
    """Rows ``G ΔU <= h`` of the absolute input bounds over the control horizon.

    Parameters
    ----------
    u_prev : (nu,) array_like
        The last applied input u_{−1}.
    u_min, u_max : (nu,) array_like
        Absolute bounds, ``-inf`` / ``inf`` where an input has none (no row).
    Nc : int
        Control horizon, >= 1.

    Returns
    -------
    G : (m, Nc·nu) ndarray
    h : (m,) ndarray
        First one row ``(L ΔU)_j,i <= u_max,i − u_{−1},i`` per step j and input i with a finite
        upper bound, then one row ``−(L ΔU)_j,i <= −(u_min,i − u_{−1},i)`` per finite lower bound;
        each block time-major (step, then input).

    Raises
    ------
    DimensionError
        Vectors of different lengths.
    InfeasibleError
        ``u_min > u_max`` somewhere.

    Notes
    -----
    Ghenaati & Aghaei (2016), Table 2, through eq. (14): u_j = u_{−1} + Σ_{m≤j} Δu_m =
    u_{−1} + (L ΔU)_j with the cumulative-sum matrix L = tril(1_{Nc×Nc}) ⊗ I_nu. After Nc the input
    is held, so the rows of step Nc−1 also cover the rest of the prediction horizon. These are the
    rows :class:`~auvlab.qp.CondensedQPBuilder` builds (there in scaled variables, and relaxed
    when u_{−1} lies outside the bounds; with u_{−1} outside, these rows exclude ΔU = 0).

    Examples
    --------
    >>> G, h = input_constraints([1.0], [0.0], [2.0], 2)
    >>> G.tolist(), h.tolist()
    ([[1.0, 0.0], [1.0, 1.0], [-1.0, 0.0], [-1.0, -1.0]], [1.0, 1.0, 1.0, 1.0])
    """
    up = as_vector(u_prev, "u_prev")
    nu = up.size
    lo = _bound(u_min, "u_min", nu)
    hi = _bound(u_max, "u_max", nu)
    check_order(lo, hi, "u_min", "u_max")
    Nc = check_int(Nc, "Nc", minimum=1)
    L = np.kron(np.tril(np.ones((Nc, Nc))), np.eye(nu))
    rows_hi = np.tile(np.isfinite(hi), Nc)
    rows_lo = np.tile(np.isfinite(lo), Nc)
    G = np.vstack([L[rows_hi], 0.0 - L[rows_lo]])  # 0.0 - L: no -0.0 entries
    h = np.concatenate([np.tile(hi - up, Nc)[rows_hi], -np.tile(lo - up, Nc)[rows_lo]])
    return G, h


def state_constraints(
    X_free: object,
    S: object,
    nx: int,
    state_index: Sequence[int],
    x_min: object,
    x_max: object,
) -> tuple[np.ndarray, np.ndarray]:
    """Rows ``G ΔU <= h`` of bounds on chosen states over the prediction horizon.

    Parameters
    ----------
    X_free : (Np·nx,) array_like
        Predicted states 1 … Np with ΔU = 0 (time-major).
    S : (Np·nx, Nc·nu) array_like
        Sensitivity, ``X = X_free + S ΔU``.
    nx : int
        Number of states.
    state_index : sequence of int
        The bounded states (distinct indices in [0, nx)).
    x_min, x_max : (len(state_index),) array_like
        Their bounds, ``-inf`` / ``inf`` for a side without one (no row).

    Returns
    -------
    G : (m, Nc·nu) ndarray
    h : (m,) ndarray
        First the upper rows ``S_r ΔU <= x_max − X_free,r``, then the lower rows
        ``−S_r ΔU <= −(x_min − X_free,r)``, each block time-major (step 1 … Np, then the bounded
        states in ``state_index`` order), one row per finite bound.

    Raises
    ------
    DimensionError
        Inconsistent shapes.
    ConfigurationError
        An index outside [0, nx) or repeated.
    InfeasibleError
        ``x_min > x_max`` somewhere.

    Notes
    -----
    Ghenaati & Aghaei (2016), Table 2 (pitch within ±30°, depth "interaction" 11 m) applied to the
    predicted states of eq. (14). These are the hard rows of
    :class:`~auvlab.qp.CondensedQPBuilder` (unscaled, without the slack column of soft bounds).

    Examples
    --------
    >>> G, h = state_constraints([0.5, 2.0, 0.7, 2.5], [[1.0], [0.0], [2.0], [1.0]], 2, [0],
    ...                          [-1.0], [1.0])
    >>> G.ravel().tolist(), h.round(6).tolist()
    ([1.0, 2.0, -1.0, -2.0], [0.5, 0.3, 1.5, 1.7])
    """
    nx = check_int(nx, "nx", minimum=1)
    Xf = as_vector(X_free, "X_free")
    if Xf.size % nx:
        raise DimensionError(
            f"X_free: expected a length that is a multiple of nx = {nx}, got {Xf.shape}"
        )
    Np = Xf.size // nx
    Sm = as_matrix(S, "S", (Np * nx, None))
    idx = np.asarray(state_index, dtype=int).reshape(-1)
    if np.any((idx < 0) | (idx >= nx)) or np.unique(idx).size != idx.size:
        raise ConfigurationError(
            f"state_index: expected distinct indices in [0, {nx}), got {idx.tolist()}"
        )
    lo = _bound(x_min, "x_min", idx.size)
    hi = _bound(x_max, "x_max", idx.size)
    check_order(lo, hi, "x_min", "x_max")
    rows = (np.arange(Np)[:, None] * nx + idx[None, :]).reshape(-1)
    hi_t, lo_t = np.tile(hi, Np), np.tile(lo, Np)
    up, dn = np.isfinite(hi_t), np.isfinite(lo_t)
    S_r, X_r = Sm[rows], Xf[rows]
    G = np.vstack([S_r[up], -S_r[dn]])
    h = np.concatenate([hi_t[up] - X_r[up], -(lo_t[dn] - X_r[dn])])
    return G, h


def _is_diag(mat: np.ndarray) -> bool:
    return bool(np.count_nonzero(mat - np.diag(np.diagonal(mat))) == 0)


def _stage_weights(Qw: np.ndarray, Pw: np.ndarray, Np: int) -> np.ndarray:
    """(Np, k) diagonal weights of steps 1 … Np: Q's diagonal, then P's at step Np."""
    return np.vstack([np.tile(np.diag(Qw), (Np - 1, 1)), np.diag(Pw)[None, :]])
