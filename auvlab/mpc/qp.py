"""Condensed MPC quadratic programs in ΔU: the problem data, the builder, the Table 2 rows.

The MPC of Ghenaati & Aghaei (2016), eq. (15), is a quadratic program in the stacked input moves
ΔU = [Δu_0; …; Δu_{Nc−1}] once the predicted states are written as ``X = X_free + S ΔU``
(:func:`auvlab.prediction.state_prediction`). :class:`CondensedQPBuilder` (built once from an
:class:`~auvlab.mpc.problem.MPCProblem`) or the one-shot :func:`build_condensed_qp` turn the
prediction, the weights and the Table 2 limits into a :class:`CondensedQP` in qpsolvers' names::

    minimize    ½ zᵀ P z + qᵀ z (+ constant)
    subject to  G z ≤ h,   A z = b,   lb ≤ z ≤ ub

which :class:`~auvlab.mpc.solvers.QPSolver` solves. Variables are scaled, ``z_du = ΔU / scale``:
by default the scale is the per-step rate limit of each input, so every scaled move lies in
[−1, 1] and the tolerances mean the same for every input (ProxQP's settings, not the scaling,
decide whether its answers are exact on the paper's loop: ``docs/solver_notes.md``).

The Table 2 limits as plain (unscaled) matrices, for teaching and checking, are
:func:`rate_bounds_per_step` (box bounds on ΔU), :func:`input_constraints` (absolute input bounds
through the cumulative sum and u_{−1}) and :func:`state_constraints` (state bounds as rows of the
prediction). Each row family is coded once (``_input_rows``, ``_state_rows``, ``_rate_box``): the
public functions evaluate them unscaled, the builder once in scaled variables (and relaxes the
input bounds when u_{−1} lies outside them), so its rows are the public ones, scaled.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property, lru_cache
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from .._validation import (
    as_matrix,
    as_vector,
    bound_vector,
    check_int,
    check_order,
    check_positive,
    weight_matrix,
    weight_size,
)
from ..exceptions import ConfigurationError, DimensionError, InfeasibleError
from .problem import MPCProblem, ProblemOptions, state_indices

if TYPE_CHECKING:
    from typing_extensions import Unpack

__all__ = [
    "CondensedQP",
    "CondensedQPBuilder",
    "SampleShift",
    "build_condensed_qp",
    "input_constraints",
    "rate_bounds_per_step",
    "state_constraints",
]


class SampleShift(NamedTuple):
    """How the variables and rows of one sample's QP continue those of the sample before.

    Receding horizon: at sample k + 1 the move ``Δu_j`` is the move ``Δu_{j+1}`` planned at
    sample k, and the bound row of step j is the row of step j + 1 of the QP before. Entry i of
    ``variables`` (``rows``) is the index, in the previous sample's QP, of the variable (row) that
    variable (row) i continues, or −1 where none does (the last move; the rows of the last step):
    there the shifted warm start is 0. A solver warm-starts from the previous answer shifted this
    way (``x_i = x_prev[variables[i]]``, and the same for the multipliers), the start that
    receding-horizon MPC prescribes, instead of the unshifted previous answer.

    Examples
    --------
    >>> b = CondensedQPBuilder(3, 2, Q=[1.0], R=[0.1], u_min=[-1.0], u_max=[1.0])
    >>> b.shift.variables.tolist()            # Δu_0 <- Δu_1, Δu_1 <- none
    [1, -1]
    >>> b.shift.rows.tolist()                 # rows: u_0 <= , u_1 <= , -u_0 <= , -u_1 <=
    [1, -1, 3, -1]
    """

    variables: np.ndarray
    """(n,) int: the previous sample's variable each variable continues, −1 for none."""
    rows: np.ndarray
    """(m,) int: the previous sample's row of ``G`` each row continues, −1 for none."""
    Np: int
    """Prediction horizon of the QPs."""
    Nc: int
    """Control horizon (planned moves per input)."""
    nu: int
    """Inputs (the QP has ``Nc · nu`` moves)."""

    def of_variables(self, v: np.ndarray) -> np.ndarray:
        """A vector over the previous sample's variables (n,), shifted (primal, box multipliers)."""
        return np.append(v, 0.0)[self.variables]

    def of_rows(self, lam: np.ndarray) -> np.ndarray:
        """A vector over the previous sample's rows of ``G`` (m,), shifted (their multipliers)."""
        return np.append(lam, 0.0)[self.rows]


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
        Number of slack variables: 0, or one per bounded (soft) state.
    scale : (n_du,) ndarray
        ``ΔU = scale · z[:n_du]`` (in the inputs' units per step).
    constant : float
        Constant term, so that the objective equals the MPC cost (15) (plus the slack penalty).
    shift : SampleShift or None
        How this QP's variables and rows continue those of the previous sample's QP (the
        builder's :attr:`CondensedQPBuilder.shift`), for a shifted warm start; None for a QP
        that is not one of a receding-horizon sequence.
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
    shift: SampleShift | None = None

    @property
    def n(self) -> int:
        """Number of variables."""
        return int(self.q.shape[0])

    def delta_u(self, z: np.ndarray) -> np.ndarray:
        """Return the unscaled moves ΔU (n_du,) of a solution ``z`` (n,)."""
        return np.asarray(z)[: self.n_du] * self.scale

    def slack(self, z: np.ndarray) -> float:
        """Return the largest slack of a solution, >= 0 (0.0 when the QP has no slack variable).

        A solver may return a slack a round-off below zero; that is reported as 0.0 (it still
        counts in :meth:`max_violation`).
        """
        return float(self.slacks(z).max(initial=0.0))

    def slacks(self, z: np.ndarray) -> np.ndarray:
        """Return the slack of each soft output (n_slack,), >= 0: fractions of its bound scale."""
        zs = np.asarray(z, dtype=float)[self.n_du : self.n_du + self.n_slack]
        return np.maximum(zs, 0.0)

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
        if z.shape != (self.q.shape[0],) or not np.isfinite(z).all():
            return float("inf")
        return self._violation(z)

    def _violation(self, z: np.ndarray) -> float:
        """:meth:`max_violation` of a finite float (n,) array (the solvers' checked answers)."""
        worst = max(0.0, float((np.maximum(self.lb - z, z - self.ub) * self._unit).max()))
        if self.G is not None and self.G.shape[0]:
            worst = max(worst, float((self.G @ z - self.h).max()))
        if self.A is not None and self.A.shape[0]:
            worst = max(worst, float(np.abs(self.A @ z - self.b).max()))
        return worst

    @cached_property
    def _unit(self) -> np.ndarray:
        """Per-variable unit of the bound violations: ``scale`` on ΔU, 1 on the slack."""
        unit = np.ones(self.q.shape[0])
        unit[: self.n_du] = self.scale
        return unit


def build_condensed_qp(
    X_free: ArrayLike,
    S: ArrayLike,
    reference: ArrayLike,
    Q: ArrayLike,
    R: ArrayLike,
    *,
    P: ArrayLike | None = None,
    u_prev: ArrayLike | None = None,
    **options: Unpack[ProblemOptions],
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
    P, u_prev : array_like, optional
        As in :meth:`CondensedQPBuilder.build`.
    **options
        The limits and slack settings of :class:`CondensedQPBuilder`
        (:class:`~auvlab.mpc.problem.ProblemOptions`).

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
    >>> from auvlab.mpc import QPSolver
    >>> QPSolver().solve(qp).z.round(6)   # wants ΔU = -0.5, rate limit 0.2 -> z = -1
    array([-1.])
    """
    nx, nu = weight_size(Q, "Q"), weight_size(R, "R")
    Xf = as_vector(X_free, "X_free")
    S_arr = as_matrix(S, "S")
    if Xf.shape[0] % nx or S_arr.shape[1] % nu or Xf.shape[0] == 0 or S_arr.shape[1] == 0:
        raise DimensionError(
            f"X_free, S: expected lengths that are multiples of nx = {nx} and nu = {nu}, got "
            f"X_free {Xf.shape} and S {S_arr.shape}"
        )
    builder = CondensedQPBuilder(Xf.shape[0] // nx, S_arr.shape[1] // nu, Q, R, P, **options)
    return builder.build(Xf, S_arr, reference, u_prev)


class CondensedQPBuilder:
    r"""Assemble condensed MPC QPs of one fixed structure, many times.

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
        Soften the state bounds with one slack per bounded state, ``s_j >= 0``:
        ``x_min,j − σ_j s_j <= X_j <= x_max,j + σ_j s_j`` at every step of the horizon.
    penalty : float, default 1e5
        Exact-penalty (linear) weight ρ on the slack; must exceed the multipliers of the state
        bounds for the soft QP to return ``s = 0`` whenever the hard one is feasible.
    slack_quadratic : float, default 1.0
        Small quadratic weight on the slack (keeps the Hessian positive definite).
    slack_scale : (len(state_index),) array_like, optional
        σ: how much one unit of slack relaxes each bounded state (default: its bound,
        max(|x_min|, |x_max|) over the finite ones, or 1 for a zero bound), so that each slack is
        the fraction of its own bound by which it is relaxed.
    scale : "rate", "none" or (nu,) array_like, default "rate"
        Variable scaling ``z = ΔU / scale``; "rate" uses ``max(|du_min|, du_max)`` where finite
        and positive, else 1.

    Notes
    -----
    With ``X = X_free + S ΔU`` (stacked time-major over steps 1 … Np) and the reference ``r``,
    the cost (15) of Ghenaati & Aghaei (2016) is

    .. math:: J = (X - r)^T \bar Q (X - r) + ΔU^T \bar R ΔU,\quad
              \bar Q = \mathrm{diag}(Q, …, Q, P),\ \bar R = \mathrm{diag}(R, …, R)

    (the paper's i = 0 term does not depend on ΔU), so that with ``D = diag(scale)``,
    ``P_qp = 2 D (Sᵀ Q̄ S + R̄) D``, ``q_qp = 2 D Sᵀ Q̄ (X_free − r)``.

    The absolute input bounds apply to ``u_j = u_{−1} + Σ_{i≤j} Δu_i`` for j = 0 … Nc−1; beyond
    Nc the input is held, so the row of step Nc−1 covers the rest of the horizon. These rows,
    the state rows and the rate box are those of :func:`input_constraints`,
    :func:`state_constraints` and :func:`rate_bounds_per_step` (the same private helpers), in the
    scaled variables; the input and slack parts of ``G`` are computed once, at construction.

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
        Q: ArrayLike,
        R: ArrayLike,
        P: ArrayLike | None = None,
        **options: Unpack[ProblemOptions],
    ) -> None:
        self._prepare(MPCProblem.create(Np, Nc, Q, R, P, **options))

    @classmethod
    def from_problem(cls, problem: MPCProblem) -> CondensedQPBuilder:
        """The builder of a validated :class:`~auvlab.mpc.problem.MPCProblem` (no re-checks)."""
        builder = cls.__new__(cls)
        builder._prepare(problem)
        return builder

    def _prepare(self, problem: MPCProblem) -> None:
        """Everything that does not change between samples, computed once."""
        p = self.problem = problem
        self.Np, self.Nc, self.nx, self.nu = p.Np, p.Nc, p.nx, p.nu
        Np, Nc, nx, nu = p.Np, p.Nc, p.nx, p.nu
        self.Q, self.R, self.P = p.Q, p.R, p.P
        self.u_min, self.u_max, self.du_min, self.du_max = p.u_min, p.u_max, p.du_min, p.du_max
        self.state_index, self.x_min, self.x_max = p.state_index, p.x_min, p.x_max
        self.soft, self.penalty, self.slack_quadratic = p.soft, p.penalty, p.slack_quadratic
        self.slack_scale, self.scale_u = p.slack_scale, p.scale_u
        self.scale = np.tile(p.scale_u, Nc)
        idx = p.state_index

        # --- structure computed once -------------------------------------------------------
        self.n_du = Nc * nu
        self.n_slack = idx.size if self.soft else 0  # one slack per soft output
        self.n = self.n_du + self.n_slack
        # Weighted states: only these rows of S enter the cost.
        support = np.flatnonzero(
            np.any(self.Q != 0, axis=0)
            | np.any(self.Q != 0, axis=1)
            | np.any(self.P != 0, axis=0)
            | np.any(self.P != 0, axis=1)
        )
        self._w_idx = support
        self._w_rows = _stacked_rows(support, Np, nx)
        self._Qw = self.Q[np.ix_(support, support)]
        self._Pw = self.P[np.ix_(support, support)]
        self._diag = _is_diag(self._Qw) and _is_diag(self._Pw)
        self._W = _stage_weights(self._Qw, self._Pw, Np).reshape(-1) if self._diag else None
        if self.n_du >= TOEPLITZ_MIN_MOVES:  # its index table now, not at the first sample
            _toeplitz_gather(Nc, nu)
        self._R_diag: np.ndarray | None
        self._R_full: np.ndarray | None
        if _is_diag(self.R):  # D R̄ D, added to the diagonal of Sᵀ Q̄ S only
            self._R_diag = np.tile(np.diag(self.R), Nc) * self.scale**2
            self._R_full = None
        else:
            self._R_diag = None
            self._R_full = self.scale[:, None] * np.kron(np.eye(Nc), self.R) * self.scale[None, :]
        # Table 2 rows, from the helpers behind the public functions, in scaled variables:
        # input rows (L D z)_j <= u_max − u_{−1}, then state rows (S D z)_r <= x_max − X_free,r
        # (lower bounds negated), and the box of the per-step rate limits.
        self._u_rows, G_u = _input_rows(self.u_min, self.u_max, Nc, self.scale)
        self._x_rows = _state_rows(Np, nx, idx, self.x_min, self.x_max)
        self._m_u = self._u_rows.src.size
        rows = _Rows.stack(self._u_rows, self._x_rows, offset=nu)  # source [u_{−1}; X_free]
        self._rows = rows
        m = rows.src.size
        # G's rows that do not depend on the sample (the input rows, the slack column), once;
        # the state rows S[r] · (±scale) are filled in per sample.
        self._G0 = np.zeros((m, self.n))
        self._G0[: self._m_u, : self.n_du] = G_u
        self._x_output = self._x_rows.pos % max(idx.size, 1)  # which bounded state a row bounds
        if self.n_slack:
            rows_x = np.arange(self._m_u, m)
            self._G0[rows_x, self.n_du + self._x_output] = -self.slack_scale[self._x_output]
        self._x_coef = self._x_rows.sign[:, None] * self.scale[None, :]
        du_lo, du_hi = _rate_box(self.du_min, self.du_max, Nc)
        self._lb = np.concatenate([du_lo / self.scale, np.zeros(self.n_slack)])
        self._ub = np.concatenate([du_hi / self.scale, np.full(self.n_slack, np.inf)])
        self.shift = _sample_shift(self._u_rows, self._x_rows, nu, idx.size, Nc, Np, self.n)
        """The :class:`SampleShift` of this builder's QPs (set on each QP it assembles)."""
        self._j1 = np.repeat(np.arange(1, Nc + 1), nu).astype(float)
        self._u_max_st, self._u_min_st = np.tile(self.u_max, Nc), np.tile(self.u_min, Nc)

    def first_move_bounds(self, u_prev: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Bounds (lo, hi) (nu,) on the first move Δu_0 from ``u_prev``: rate and input limits.

        The input bounds are relaxed as in the class Notes when ``u_prev`` lies outside them.
        """
        return self.move_bounds(as_vector(u_prev, "u_prev", self.nu))

    def stacked_reference(self, reference: ArrayLike) -> np.ndarray:
        """The reference over steps 1 … Np, (Np·nx,): X_M held, or a stacked one checked."""
        ref = as_vector(reference, "reference")
        if ref.shape[0] == self.nx:
            return np.tile(ref, self.Np)
        if ref.shape[0] != self.Np * self.nx:
            raise DimensionError(
                f"reference: expected shape ({self.nx},) or ({self.Np * self.nx},), got {ref.shape}"
            )
        return ref

    def move_bounds(self, up: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`first_move_bounds` of a validated (nu,) float array (the controllers' path)."""
        relaxed = self._relaxed_input_bounds(up)
        if relaxed is None:
            hi, lo = self.u_max - up, self.u_min - up
        else:
            hi, lo = relaxed[0][: self.nu] - up, relaxed[1][: self.nu] - up
        return np.maximum(lo, self.du_min), np.minimum(hi, self.du_max)

    def _relaxed_input_bounds(self, u_prev: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """Per-step (Nc·nu,) absolute bounds (hi, lo) on u_j when u_prev is outside, else None.

        The one place of the relaxation of the class Notes: for an input above ``u_max``, the
        upper bound of step j becomes ``max(u_max, u_{−1} + (j+1)·du_min)`` (below ``u_min``,
        symmetrically ``min(u_min, u_{−1} + (j+1)·du_max)``); the other bounds are unchanged.
        Raises InfeasibleError when the rate limit toward the violated bound is zero.
        """
        above = u_prev > self.u_max
        below = u_prev < self.u_min
        outside = above | below
        if not outside.any():  # the usual case
            return None
        for i in np.flatnonzero(outside):
            toward = self.du_min[i] if above[i] else self.du_max[i]
            if toward == 0:
                side = "u_max" if above[i] else "u_min"
                raise InfeasibleError(
                    f"u_prev: input {i} = {u_prev[i]:g} is outside [{self.u_min[i]:g}, "
                    f"{self.u_max[i]:g}] and its rate limit toward {side} is 0, so no move "
                    "can recover"
                )
        Nc = self.Nc
        up_prev = np.tile(u_prev, Nc)
        reach = up_prev + self._j1 * np.tile(np.where(above, self.du_min, self.du_max), Nc)
        hi = np.where(np.tile(above, Nc), np.maximum(self._u_max_st, reach), self._u_max_st)
        lo = np.where(np.tile(below, Nc), np.minimum(self._u_min_st, reach), self._u_min_st)
        return hi, lo

    def build(
        self,
        X_free: ArrayLike,
        S: ArrayLike,
        reference: ArrayLike,
        u_prev: ArrayLike | None = None,
        *,
        P: ArrayLike | None = None,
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
        return self.assemble(Xf, S_m, ref, up, Pm)

    def assemble(
        self,
        Xf: np.ndarray,
        S: np.ndarray,
        ref: np.ndarray,
        up: np.ndarray,
        Pm: np.ndarray | None = None,
        *,
        toeplitz: bool = False,
    ) -> CondensedQP:
        """Assemble the QP from validated arrays (the controllers' per-sample path, no checks).

        ``ref`` is the stacked (Np·nx,) reference (:meth:`stacked_reference`), ``Pm`` the
        (nx, nx) terminal weight of this sample or None; otherwise as :meth:`build`.
        ``toeplitz=True`` promises that ``S`` is block-Toeplitz (block (i, j) depends on i − j
        only: a time-invariant prediction, :func:`auvlab.state_prediction`); from
        :data:`TOEPLITZ_MIN_MOVES` moves the Hessian is then built by :func:`toeplitz_hessian`.
        """
        Np, nx = self.Np, self.nx
        ndu, scale = self.n_du, self.scale
        if Pm is None:
            w_rows, Qw, Pw, diag, W = self._w_rows, self._Qw, self._Pw, self._diag, self._W
        else:
            w = self._w_idx
            p_support = np.flatnonzero(np.any(Pm != 0, axis=0) | np.any(Pm != 0, axis=1))
            Qw = self._Qw
            if not np.all(np.isin(p_support, w)):
                # A terminal weight on more states than Q (e.g. a DARE solution).
                w = np.union1d(w, p_support)
                Qw = self.Q[np.ix_(w, w)]
            w_rows = _stacked_rows(w, Np, nx)
            Pw = Pm[np.ix_(w, w)]
            diag = _is_diag(Qw) and _is_diag(Pw)
            W = _stage_weights(Qw, Pw, Np).reshape(-1) if diag else None

        E = (Xf - ref)[w_rows]  # (Np·k,)
        if W is not None and toeplitz and ndu >= TOEPLITZ_MIN_MOVES:
            # S is block-Toeplitz (a time-invariant prediction): the Hessian from its first
            # column block, without forming the weighted rows of S (see toeplitz_hessian).
            k = w_rows.size // Np
            nu = self.nu
            M = S[w_rows, :nu].reshape(Np, k, nu) * self.scale_u
            Huu = toeplitz_hessian(M, W[:k], W[-k:], self.Nc)
            WE = E * W
            v = np.zeros(Np * nx)
            v[w_rows] = WE
            gu = (v @ S) * scale
            return self._finish(Huu, gu, float(E @ WE), S, Xf, up)
        # Weighted rows only, time-major (step, then weighted state); scaled columns.
        Sf = S[w_rows] * scale  # (Np·k, n_du)
        if W is not None:  # diagonal weights
            WS = Sf * W[:, None]
            WE = E * W
        else:
            k = w_rows.size // Np
            Sw, E2 = Sf.reshape(Np, k, ndu), E.reshape(Np, k)
            WS3 = np.empty_like(Sw)
            WS3[:-1] = np.einsum("ij,tjm->tim", Qw, Sw[:-1])
            WS3[-1] = Pw @ Sw[-1]
            WE2 = np.empty_like(E2)
            WE2[:-1] = E2[:-1] @ Qw.T
            WE2[-1] = Pw @ E2[-1]
            WS, WE = WS3.reshape(Np * k, ndu), WE2.reshape(-1)
        Huu = Sf.T @ WS
        return self._finish(Huu, Sf.T @ WE, float(E @ WE), S, Xf, up)

    def _finish(
        self,
        Huu: np.ndarray,
        gu: np.ndarray,
        const: float,
        S: np.ndarray,
        Xf: np.ndarray,
        up: np.ndarray,
    ) -> CondensedQP:
        """The QP from ``Sᵀ Q̄ S`` (scaled, ``Huu``), ``Sᵀ Q̄ (X_free − r)`` and the rows."""
        n, ndu, scale = self.n, self.n_du, self.scale
        if self._R_diag is not None:
            Huu.reshape(-1)[:: ndu + 1] += self._R_diag
        else:
            Huu += self._R_full

        # P_qp = 2·Huu symmetrized: (2 Huu + (2 Huu)ᵀ) / 2 = Huu + Huuᵀ exactly.
        if self.n_slack:
            Hqp = np.zeros((n, n))
            np.add(Huu, Huu.T, out=Hqp[:ndu, :ndu])
            Hqp.reshape(-1)[ndu * (n + 1) :: n + 1] = self.slack_quadratic
            gqp = np.empty(n)
            np.multiply(gu, 2.0, out=gqp[:ndu])
            gqp[ndu:] = self.penalty
        else:
            Hqp = Huu + Huu.T
            gqp = 2.0 * gu

        # Inequalities: the input rows (constant), then the state rows of this sample.
        rows = self._rows
        G: np.ndarray | None = None
        h: np.ndarray | None = None
        if rows.src.size:
            G = self._G0.copy()
            if self._x_rows.src.size:
                self._x_rows.lhs(S, self._x_coef, out=G[self._m_u :, :ndu])
            relaxed = self._relaxed_input_bounds(up)
            bound = None
            if relaxed is not None:
                bound = np.concatenate([self._u_rows.bounds_of(*relaxed), self._x_rows.bound])
            h = rows.rhs(np.concatenate([up, Xf]), bound)
        return CondensedQP(
            P=Hqp,
            q=gqp,
            G=G,
            h=h,
            A=None,
            b=None,
            lb=self._lb.copy(),
            ub=self._ub.copy(),
            n_du=ndu,
            n_slack=self.n_slack,
            scale=scale.copy(),
            constant=const,
            shift=self.shift,
        )


# ---------------------------------------------------------------------------------------------
# Table 2 rows: one coding, used by the public functions below and by CondensedQPBuilder


class _Rows(NamedTuple):
    """One-sided bound rows ``sign · (row of the prediction) <= sign · (bound − source[src])``.

    Upper-bound rows (``sign = +1``) first, then lower-bound rows (``sign = −1``), each in the
    order of the stacked per-step bound vectors, one row per finite bound.
    """

    pos: np.ndarray
    """(m,) int: position of each row's bound in the stacked per-step bound vector."""
    src: np.ndarray
    """(m,) int: the entry of the source vector (u_{−1}, or X_free) the row bounds."""
    sign: np.ndarray
    """(m,) float: +1 for an upper bound, −1 for a lower bound."""
    bound: np.ndarray
    """(m,) float: the bound of each row (upper or lower value, as given)."""

    @classmethod
    def of(cls, lo_st: np.ndarray, hi_st: np.ndarray, src_st: np.ndarray) -> _Rows:
        """Rows of the finite entries of the stacked bounds (lo_st, hi_st) on ``source[src_st]``."""
        up, dn = np.flatnonzero(np.isfinite(hi_st)), np.flatnonzero(np.isfinite(lo_st))
        pos = np.concatenate([up, dn])
        sign = np.concatenate([np.ones(up.size), -np.ones(dn.size)])
        return cls(pos, src_st[pos], sign, np.concatenate([hi_st[up], lo_st[dn]]))

    @classmethod
    def stack(cls, first: _Rows, second: _Rows, offset: int) -> _Rows:
        """Stack ``first``'s rows, then ``second``'s, on the source ``[source_1; source_2]``.

        ``source_1`` has ``offset`` entries (``pos`` is then only meaningful per part).
        """
        return cls(
            np.concatenate([first.pos, second.pos]),
            np.concatenate([first.src, second.src + offset]),
            np.concatenate([first.sign, second.sign]),
            np.concatenate([first.bound, second.bound]),
        )

    def bounds_of(self, hi_st: np.ndarray, lo_st: np.ndarray) -> np.ndarray:
        """The rows' bounds taken from other stacked bounds (the builder's relaxed ones)."""
        return np.where(self.sign > 0, hi_st[self.pos], lo_st[self.pos])

    def rhs(self, source: np.ndarray, bound: np.ndarray | None = None) -> np.ndarray:
        """``h = sign · (bound − source[src])``: ``x_max − x`` and ``−(x_min − x)``."""
        return self.sign * ((self.bound if bound is None else bound) - source[self.src])

    def lhs(
        self, M: np.ndarray, coef: np.ndarray | None = None, out: np.ndarray | None = None
    ) -> np.ndarray:
        """Return ``G = M[src] · coef``; by default ``coef = sign``.

        That is the rows of M, lower ones negated; the builder passes ``sign ⊗ scale`` for
        scaled columns.
        """
        return np.multiply(M[self.src], self.sign[:, None] if coef is None else coef, out=out)


def _next_rows(rows: _Rows, k: int, size: int, offset: int) -> np.ndarray:
    """For each of ``rows``, the row of the same bound one step later (−1 past the horizon).

    ``k`` bounds per step, ``size`` entries of the stacked bound vector, ``offset`` the index of
    the first of ``rows`` in ``G``.
    """
    side = (rows.sign < 0).astype(np.intp)
    table = np.full((2, size + k), -1, dtype=np.intp)  # (side, position) -> row; -1 past the end
    table[side, rows.pos] = np.arange(rows.pos.size) + offset
    return table[side, rows.pos + k]


def _sample_shift(
    u_rows: _Rows, x_rows: _Rows, nu: int, n_x: int, Nc: int, Np: int, n: int
) -> SampleShift:
    """The :class:`SampleShift` of the builder's variables and rows (input rows, then state)."""
    n_du = Nc * nu
    variables = np.arange(n, dtype=np.intp)  # the slacks continue themselves
    variables[:n_du] = np.arange(nu, n_du + nu)
    variables[n_du - nu : n_du] = -1
    rows = np.concatenate(
        [
            _next_rows(u_rows, nu, Nc * nu, 0),
            _next_rows(x_rows, max(n_x, 1), Np * n_x, u_rows.pos.size),
        ]
    )
    return SampleShift(variables, rows, Np, Nc, nu)


def _stacked_rows(index: np.ndarray, Np: int, nx: int) -> np.ndarray:
    """Rows of the states ``index`` at steps 1 … Np in a time-major (Np·nx,) prediction."""
    return (np.arange(Np)[:, None] * nx + index[None, :]).reshape(-1)


def _input_rows(
    u_min: np.ndarray, u_max: np.ndarray, Nc: int, col_scale: np.ndarray | None = None
) -> tuple[_Rows, np.ndarray]:
    """The absolute input-bound rows over Nc moves and their constant matrix G (m, Nc·nu).

    Row of step j, input i: ``±(L ΔU)_{j,i} <= ±(bound_i − u_{−1},i)`` with the cumulative-sum
    matrix ``L = tril(1_{Nc×Nc}) ⊗ I_nu``, columns multiplied by ``col_scale`` (the builder's
    variable scaling) when given.
    """
    nu = u_min.size
    rows = _Rows.of(np.tile(u_min, Nc), np.tile(u_max, Nc), np.tile(np.arange(nu), Nc))
    L = np.kron(np.tril(np.ones((Nc, Nc))), np.eye(nu))
    if col_scale is not None:
        L = L * col_scale[None, :]
    G = L[rows.pos] * rows.sign[:, None] + 0.0  # + 0.0: no -0.0 entries
    return rows, G


def _state_rows(Np: int, nx: int, index: np.ndarray, x_min: np.ndarray, x_max: np.ndarray) -> _Rows:
    """The rows of bounds on the states ``index`` at steps 1 … Np of a time-major prediction."""
    return _Rows.of(np.tile(x_min, Np), np.tile(x_max, Np), _stacked_rows(index, Np, nx))


def _rate_box(du_min: np.ndarray, du_max: np.ndarray, Nc: int) -> tuple[np.ndarray, np.ndarray]:
    """Per-step move bounds repeated over the Nc moves (time-major)."""
    return np.tile(du_min, Nc), np.tile(du_max, Nc)


# ---------------------------------------------------------------------------------------------
# Table 2 as plain matrices


def rate_bounds_per_step(
    rate_per_s: ArrayLike, dt: float, Nc: int
) -> tuple[np.ndarray, np.ndarray]:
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
    rate = bound_vector(rate_per_s, "rate_per_s", None)
    if np.any(rate < 0):
        i = int(np.flatnonzero(rate < 0)[0])
        raise ConfigurationError(
            f"rate_per_s: expected limits >= 0 (magnitudes), got {rate[i]:g} at index {i}"
        )
    step = rate * check_positive(dt, "dt")
    return _rate_box(-step, step, check_int(Nc, "Nc", minimum=1))


def input_constraints(
    u_prev: ArrayLike, u_min: ArrayLike, u_max: ArrayLike, Nc: int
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
    is held, so the rows of step Nc−1 also cover the rest of the prediction horizon. The same
    helper gives the rows of :class:`CondensedQPBuilder` (there in scaled variables,
    and relaxed when u_{−1} lies outside the bounds; with u_{−1} outside, these rows exclude
    ΔU = 0).

    Examples
    --------
    >>> G, h = input_constraints([1.0], [0.0], [2.0], 2)
    >>> G.tolist(), h.tolist()
    ([[1.0, 0.0], [1.0, 1.0], [-1.0, 0.0], [-1.0, -1.0]], [1.0, 1.0, 1.0, 1.0])
    """
    up = as_vector(u_prev, "u_prev")
    nu = up.size
    lo = bound_vector(u_min, "u_min", nu)
    hi = bound_vector(u_max, "u_max", nu)
    check_order(lo, hi, "u_min", "u_max")
    Nc = check_int(Nc, "Nc", minimum=1)
    rows, G = _input_rows(lo, hi, Nc)
    return G, rows.rhs(up)


def state_constraints(
    X_free: ArrayLike,
    S: ArrayLike,
    nx: int,
    state_index: Sequence[int],
    x_min: ArrayLike,
    x_max: ArrayLike,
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
    predicted states of eq. (14). The same helper gives the state rows of
    :class:`CondensedQPBuilder` (there scaled, with the slack column of soft bounds).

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
    idx = state_indices(state_index, nx)
    lo = bound_vector(x_min, "x_min", idx.size)
    hi = bound_vector(x_max, "x_max", idx.size)
    check_order(lo, hi, "x_min", "x_max")
    rows = _state_rows(Np, nx, idx, lo, hi)
    return rows.lhs(Sm), rows.rhs(Xf)


TOEPLITZ_MIN_MOVES = 120
"""Fewest moves (Nc·nu) from which :class:`CondensedQPBuilder` builds the Hessian of a
block-Toeplitz S with :func:`toeplitz_hessian` rather than one matrix product: 1.4× faster at
Nc·nu = 160, 1.7× at 320; 1.4× slower at 80 and below (``benchmarks/RESULTS.md``)."""


@lru_cache(maxsize=16)
def _toeplitz_gather(Nc: int, nu: int) -> np.ndarray:
    """Flat indices of the (Nc·nu)² Hessian into the blocks Hb[j, d] = H_{j, j+d}."""
    J = np.arange(Nc)[:, None, None, None]
    L = np.arange(Nc)[None, None, :, None]
    a = np.arange(nu)[None, :, None, None]
    b = np.arange(nu)[None, None, None, :]
    upper = J <= L
    jj, dd = np.where(upper, J, L), np.abs(L - J)
    aa, bb = np.where(upper, a, b), np.where(upper, b, a)
    idx = ((jj * Nc + dd) * nu + aa) * nu + bb
    out = np.broadcast_to(idx, (Nc, nu, Nc, nu)).reshape(Nc * nu, Nc * nu).copy()
    out.flags.writeable = False
    return out


def _block_diagonals(g: np.ndarray, rows: int, Nc: int, nu: int, start: int) -> np.ndarray:
    """View V[t, d] = block (t, start + t − d) of ``g`` (rows·nu × cols·nu), no copy."""
    r, c = g.strides
    return np.lib.stride_tricks.as_strided(
        g[:, start * nu :], shape=(rows, Nc, nu, nu), strides=(r * nu + c * nu, -c * nu, r, c),
        writeable=False,
    )  # fmt: skip


def toeplitz_hessian(M: np.ndarray, wQ: np.ndarray, wP: np.ndarray, Nc: int) -> np.ndarray:
    r"""``Sᵀ W̄ S`` for a block-Toeplitz S from its first column block, with diagonal weights.

    Parameters
    ----------
    M : (Np, k, nu) ndarray
        The blocks M_t (rows of the weighted states) of S's first column: block (i, j) of S is
        M_{i−j} for i >= j, else 0 (a Δu-prediction of a time-invariant model).
    wQ, wP : (k,) ndarray
        Diagonal weights of steps 1 … Np−1 and of step Np.
    Nc : int
        Column blocks of S.

    Returns
    -------
    (Nc·nu, Nc·nu) ndarray

    Notes
    -----
    Block (j, j+d) is :math:`\sum_{t=d}^{N_p-1-j} M_t^T W_{t+j} M_{t-d}`: with the Gram blocks
    :math:`\Gamma_{t,s} = M_t^T \mathrm{diag}(w_Q) M_s` (one product of Np·nu rows and k columns)
    it is a cumulative sum, over t, of the block diagonals :math:`\Gamma_{t,t-d}` read at
    t = Np − 1 − j, plus the terminal step's :math:`M_T^T \mathrm{diag}(w_P - w_Q) M_{T-d}`. This
    costs O(Np² nu² k + Np Nc nu²) instead of the O(Np k (Nc nu)²) of one matrix product.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> M = rng.standard_normal((4, 2, 1))
    >>> S = np.zeros((8, 3))
    >>> for i in range(4):
    ...     for j in range(min(i + 1, 3)):
    ...         S[2 * i : 2 * i + 2, j] = M[i - j, :, 0]
    >>> W = np.array([1.0, 2.0] * 3 + [3.0, 4.0])
    >>> bool(np.allclose(toeplitz_hessian(M, W[:2], W[-2:], 3), S.T @ (W[:, None] * S)))
    True
    """
    Np, k, nu = M.shape
    Mt = np.ascontiguousarray(np.swapaxes(M, 1, 2)).reshape(Np * nu, k)  # rows (t, a)
    g = np.zeros((Np * nu, (Nc + Np) * nu))  # Γ_{t,s} at column block Nc + s; zeros left of it
    np.matmul(Mt * wQ, Mt.T, out=g[:, Nc * nu :])
    Hb = np.cumsum(_block_diagonals(g, Np, Nc, nu, Nc), axis=0)[Np - Nc :]
    gt = np.zeros((Nc * nu, (Nc + Np) * nu))  # the terminal step, rows T = Np−Nc … Np−1
    np.matmul(Mt[(Np - Nc) * nu :] * (wP - wQ), Mt.T, out=gt[:, Nc * nu :])
    Hb = (Hb + _block_diagonals(gt, Nc, Nc, nu, Np))[::-1]  # Hb[j] at T = Np−1−j
    return np.ascontiguousarray(Hb).reshape(-1)[_toeplitz_gather(Nc, nu)]


def _is_diag(mat: np.ndarray) -> bool:
    return bool(np.count_nonzero(mat - np.diag(np.diagonal(mat))) == 0)


def _stage_weights(Qw: np.ndarray, Pw: np.ndarray, Np: int) -> np.ndarray:
    """(Np, k) diagonal weights of steps 1 … Np: Q's diagonal, then P's at step Np."""
    return np.vstack([np.tile(np.diag(Qw), (Np - 1, 1)), np.diag(Pw)[None, :]])
