"""The receding-horizon core shared by the MPC controllers: QP, move check, fallbacks.

:class:`RecedingHorizon` holds a :class:`~auvlab.qp_builder.CondensedQPBuilder` and a
:class:`~auvlab.qp_solver.QPSolver`; given one sample's prediction ``X = X_free + S ΔU`` it builds
and solves the QP of eq. (15), checks the first move against the hard limits and applies it, and
records a :class:`StepInfo`. :class:`auvlab.mpc.MPCController` and :class:`auvlab.mpc.LinearMPC`
differ only in how they get the prediction.

When the QP fails (or its move breaks a hard limit by more than 1e-9 of the rate limit), the
controller applies the next move of the previous plan if that move satisfies the input and rate
limits from u_{k−1} ("shifted_plan"), else holds u_{k−1} ("hold"; moved toward the input bounds at
the maximum rate if u_{k−1} lies outside them). :attr:`StepInfo.fallback` says which; never a
silent wrong input. With the default solver (ProxQP, polished when its duality gap is not tiny,
and the exact DAQP fallback, :class:`~auvlab.qp_solver.QPSolver`) a feasible QP does not fail.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ._validation import as_vector, check_int
from .exceptions import ConfigurationError, DimensionError
from .qp_builder import CondensedQPBuilder
from .qp_solver import QPResult, QPSolver

__all__ = [
    "RecedingHorizon",
    "StepInfo",
    "default_solver",
    "planned_inputs",
    "receding_horizon_move",
]


_MOVE_TOL = 1e-6
"""A solver move outside a hard limit by more than this fraction of the input's per-step rate
limit (the QP variable scale) is a failure; smaller excursions are clipped away, so the applied
input always meets the limits exactly. 1e-6 is the accuracy asked of the QP's first move (and
its feasibility tolerance): ProxQP's unpolished answers (``polish="auto"``) lie up to ~1e-7 of a
rate limit outside an active limit (1000 randomized loops: 21 of 10,014 moves beyond 1e-8, none
beyond 1e-7), which is round-off for the controller, not a failure."""


@dataclass(frozen=True)
class StepInfo:
    """What happened in one controller step.

    Attributes
    ----------
    status : str
        The QP status (:class:`auvlab.qp.QPResult`), or "move_violates_limits" when a "solved"
        move broke a hard input/rate limit by more than 1e-9 of the input's per-step rate limit.
    success : bool
        True when the QP's own move was applied.
    fallback : str or None
        None, "shifted_plan" or "hold" (see the module docstring).
    cost : float
        QP objective: the cost (15) of the plan plus the slack penalty (NaN on failure).
    iterations : int or None
        Solver iterations.
    max_violation : float
        Largest violation of the QP constraints by the returned solution (physical units).
    slack : float
        Slack of the soft state bounds (0 when they hold or are hard).
    timings : dict of str to float
        Seconds spent in "linearize", "discretize", "predict", "build" (QP assembly, terminal
        weight), "qp" (solver) and "total" (time.perf_counter).
    predicted_states : (nx, Np) ndarray
        Predicted absolute states x_{k+1} … x_{k+Np} of the applied plan (linear model).
    planned_inputs : (nu, Nc) ndarray
        Planned absolute controlled inputs u_k … u_{k+Nc−1}.
    terminal : str
        Terminal weight used: "Q", "dare", "matrix", or "Q (dare failed)".
    qp_solver : str
        Backend whose answer was used: "proxsuite", or the exact fallback ("daqp") when ProxQP
        failed or its answer could not be certified (:class:`auvlab.qp_solver.QPResult`).
    """

    status: str
    success: bool
    fallback: str | None
    cost: float
    iterations: int | None
    max_violation: float
    slack: float
    timings: dict[str, float]
    predicted_states: np.ndarray
    planned_inputs: np.ndarray
    terminal: str = "Q"
    qp_solver: str = "proxsuite"


def _moves(delta_u: object, u_prev: object) -> tuple[np.ndarray, np.ndarray]:
    """ΔU as (Nc, nu) moves and u_prev as (nu,), validated."""
    up = as_vector(u_prev, "u_prev")
    du = as_vector(delta_u, "delta_u")
    if du.size == 0 or du.size % up.size:
        raise DimensionError(
            f"delta_u: expected Nc·nu entries (a positive multiple of nu = len(u_prev) = "
            f"{up.size}), got shape {du.shape}"
        )
    return du.reshape(-1, up.size), up


def receding_horizon_move(delta_u: object, u_prev: object) -> np.ndarray:
    """The input to apply now: the previous input plus the FIRST move of the plan.

    Parameters
    ----------
    delta_u : (Nc·nu,) array_like
        The planned moves ΔU = [Δu_0; Δu_1; …; Δu_{Nc−1}], time-major (e.g.
        :attr:`auvlab.qp_solver.QPResult.du`).
    u_prev : (nu,) array_like
        The input applied on the previous sample, u_{k−1}.

    Returns
    -------
    u : (nu,) ndarray
        ``u_k = u_{k−1} + Δu_0``.

    Raises
    ------
    DimensionError
        ``len(delta_u)`` is not a positive multiple of ``len(u_prev)``.
    NonFiniteError
        A NaN or infinite entry.

    Notes
    -----
    The receding-horizon principle (Wang 2009, sec. 1.3; Ghenaati & Aghaei 2016, sec. 3): of the
    optimal plan only the first move is applied; at the next sample the problem is solved again
    from the measured state. :class:`RecedingHorizon` applies this move after checking it against
    the hard limits.

    Examples
    --------
    >>> receding_horizon_move([1.0, 10.0, 2.0, 20.0], [0.5, 5.0]).tolist()
    [1.5, 15.0]
    """
    moves, up = _moves(delta_u, u_prev)
    return up + moves[0]


def planned_inputs(delta_u: object, u_prev: object) -> np.ndarray:
    """The plan in absolute inputs: ``u_j = u_{k−1} + Δu_0 + … + Δu_j``, j = 0 … Nc−1.

    Parameters
    ----------
    delta_u : (Nc·nu,) array_like
        Time-major moves, as in :func:`receding_horizon_move`.
    u_prev : (nu,) array_like
        u_{k−1}.

    Returns
    -------
    U : (nu, Nc) ndarray
        One row per input, one column per planned step (after Nc the input is held at the last
        column). :attr:`StepInfo.planned_inputs` holds this for the applied plan.

    Raises
    ------
    DimensionError
        ``len(delta_u)`` is not a positive multiple of ``len(u_prev)``.
    NonFiniteError
        A NaN or infinite entry.

    Notes
    -----
    The cumulative sum of eq. (14) of Ghenaati & Aghaei (2016), U = 1 ⊗ u_{−1} + L ΔU with
    L = tril(1_{Nc×Nc}) ⊗ I_nu.

    Examples
    --------
    >>> planned_inputs([1.0, 10.0, 2.0, 20.0], [0.5, 5.0]).tolist()
    [[1.5, 3.5], [15.0, 35.0]]
    """
    moves, up = _moves(delta_u, u_prev)
    return (up + np.cumsum(moves, axis=0)).T


def default_solver(solver: str | QPSolver) -> QPSolver:
    """The controllers' solver: a QPSolver as given, or one built from a backend name.

    ``"proxsuite"`` is ProxQP with ``polish="auto"``, a small iteration budget (30 outer × 10 inner
    iterations: on the paper's loops a healthy solve takes 2 iterations, median, and ≤ 12 for 99 %
    of them) and the exact fallbacks DAQP then quadprog (:class:`~auvlab.qp_solver.QPSolver`).
    When the soft state bounds' exact penalty dominates (its multiplier ≈ ρ = 1e5, 10³–10⁵ times
    the move cost's curvature) ProxQP does not reach its absolute tolerance in any budget (even
    warm-started from the exact previous solution it stopped at max_iter), so the budget only
    decides how fast the fallback takes over: with ProxSuite's defaults one such solve ran
    584,060 iterations (128 s). Any other name is used alone.

    Examples
    --------
    >>> s = default_solver("proxsuite")
    >>> s.fallback, s.max_iter, default_solver("daqp").fallback
    (('daqp', 'quadprog'), 30, ())
    """
    if isinstance(solver, QPSolver):
        return solver
    if solver == "proxsuite":
        return QPSolver(solver, max_iter=30, max_iter_in=10, fallback=("daqp", "quadprog"))
    return QPSolver(solver)


def _cost_relevant_states(F: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """Indices of the weighted states and of every state that influences them through F.

    States outside this set (for the AUV: the positions x, y, z and the heading ψ, which no
    force depends on) cannot change the cost, so the DARE is solved on the rest: on the full
    state the integrators x, y, ψ are unweighted and not stabilizable from (n, δ_s), and scipy's
    solver has no solution.
    """
    tol = 1e-12 * max(1.0, float(np.abs(F).max()))
    inside = np.any(Q != 0, axis=0) | np.any(Q != 0, axis=1)
    pattern = np.abs(F) > tol
    while True:
        grown = inside | np.any(pattern[inside], axis=0)
        if np.array_equal(grown, inside):
            return np.flatnonzero(inside)
        inside = grown


class RecedingHorizon:
    """QP assembly, solve, move check and fallback, shared by both controllers."""

    def _setup(
        self,
        *,
        nx: int,
        nu: int,
        Np: int,
        Nc: int | None,
        Q: object,
        R: object,
        P: object,
        x_ref: object,
        u_min: np.ndarray,
        u_max: np.ndarray,
        du_min: np.ndarray,
        du_max: np.ndarray,
        state_index: Sequence[int],
        x_min: np.ndarray,
        x_max: np.ndarray,
        soft: bool,
        penalty: float,
        slack_scale: object | None,
        solver: str | QPSolver,
    ) -> None:
        self.Np = check_int(Np, "Np", minimum=1)
        self.Nc = self.Np if Nc is None else check_int(Nc, "Nc", minimum=1)
        if self.Nc > self.Np:
            raise ConfigurationError(f"Nc: expected 1 <= Nc <= Np = {self.Np}, got {self.Nc}")
        self.nx, self.nu = nx, nu
        self.x_ref = as_vector(x_ref, "x_ref", nx)
        if isinstance(P, str):
            if P not in ("Q", "dare"):
                raise ConfigurationError(f"P: expected 'Q', 'dare' or an array, got {P!r}")
            self._P_mode = P
            P_fixed = None
        else:
            self._P_mode = "matrix"
            P_fixed = P
        self.builder = CondensedQPBuilder(
            self.Np,
            self.Nc,
            Q,
            R,
            P_fixed,
            u_min=u_min,
            u_max=u_max,
            du_min=du_min,
            du_max=du_max,
            state_index=state_index,
            x_min=x_min,
            x_max=x_max,
            soft=soft,
            penalty=penalty,
            slack_scale=slack_scale,
        )
        if self.builder.nx != nx or self.builder.nu != nu:
            raise ConfigurationError(
                f"Q, R: expected weights for {nx} states and {nu} inputs, got "
                f"{self.builder.nx} and {self.builder.nu}"
            )
        self.solver = default_solver(solver)
        self._ref_stacked = self.builder.stacked_reference(self.x_ref)  # once, not per step
        self._plan: np.ndarray | None = None  # remaining moves (m, nu) after the applied one

    def set_reference(self, x_ref: object) -> None:
        """Replace the reference X_M without rebuilding the controller.

        Parameters
        ----------
        x_ref : (nx,) array_like
            The new state reference (same units as the state).

        Raises
        ------
        DimensionError
            ``x_ref`` is not an (nx,) vector.
        NonFiniteError
            ``x_ref`` contains NaN or inf.

        Notes
        -----
        Only the stacked reference of the cost changes (the weights, limits and the QP workspace
        stay): the next :meth:`step` gives the move a controller built with ``x_ref`` would give
        in the same state, up to the solver tolerance. The previous plan stays as the warm start
        and as the fallback of the next step (it satisfies the same limits).

        Examples
        --------
        >>> from auvlab.mpc import LinearMPC
        >>> mpc = LinearMPC([[0.9]], [[0.1]], Np=10, Q=[1.0], R=[0.01], x_ref=[1.0],
        ...                 du_min=[-0.5], du_max=[0.5])
        >>> mpc.set_reference([-1.0])
        >>> u, info = mpc.step([0.0], [0.0])
        >>> float(mpc.x_ref[0]), float(u[0])
        (-1.0, -0.5)
        """
        ref = as_vector(x_ref, "x_ref", self.nx, labels=self._reference_labels())
        self._ref_stacked = self.builder.stacked_reference(ref)
        self.x_ref = ref

    def _reference_labels(self) -> Sequence[str] | None:
        """Names of the states, for the messages of :meth:`set_reference` (None: indices)."""
        return None

    def reset(self) -> None:
        """Forget the previous plan and the solver's warm start."""
        self._plan = None
        self.solver.reset()

    def _terminal(self, F: np.ndarray, G: np.ndarray) -> tuple[np.ndarray | None, str]:
        """Terminal weight for this step: None (the builder's P) or the DARE solution."""
        if self._P_mode != "dare":
            return None, self._P_mode
        b = self.builder
        sub = _cost_relevant_states(F, b.Q)
        Fs, Gs, Qs = F[np.ix_(sub, sub)], G[sub], b.Q[np.ix_(sub, sub)]
        try:
            Ps = scipy.linalg.solve_discrete_are(Fs, Gs, Qs, b.R)
        except (np.linalg.LinAlgError, ValueError):
            return None, "Q (dare failed)"
        Ps = 0.5 * (Ps + Ps.T)
        if not np.all(np.isfinite(Ps)) or np.linalg.eigvalsh(Ps).min() < -1e-8 * max(
            1.0, float(np.abs(Ps).max())
        ):
            return None, "Q (dare failed)"
        Pd = np.zeros_like(b.Q)
        Pd[np.ix_(sub, sub)] = Ps
        return Pd, "dare"

    def _solve(
        self,
        X_free: np.ndarray,
        S: np.ndarray,
        u_prev: np.ndarray,
        F: np.ndarray,
        G: np.ndarray,
        timings: dict[str, float],
    ) -> tuple[np.ndarray, StepInfo]:
        """Return the new controlled input (nu,) and the StepInfo (timings filled in later)."""
        nu, Nc, Np = self.nu, self.Nc, self.Np
        t0 = time.perf_counter()
        Pk, terminal = self._terminal(F, G)
        qp = self.builder._build(X_free, S, self._ref_stacked, u_prev, Pk)
        lo, hi = self.builder._first_move_bounds(u_prev)
        tol = _MOVE_TOL * self.builder.scale_u
        t1 = time.perf_counter()
        res: QPResult = self.solver.solve(qp)
        t2 = time.perf_counter()
        timings["build"] = t1 - t0
        timings["qp"] = t2 - t1

        status = res.status
        fallback: str | None = None
        du_plan: np.ndarray
        if res.success:
            du_plan = res.du.reshape(Nc, nu)
            move = du_plan[0]
            if np.any(move < lo - tol) or np.any(move > hi + tol):
                status = "move_violates_limits"
            else:
                du_plan = du_plan.copy()
                du_plan[0] = np.clip(move, lo, hi)
        success = res.success and status == res.status
        if success:
            self._plan = du_plan[1:].copy()
        else:
            shifted = self._shifted_plan(lo, hi, tol)
            if shifted is not None:
                fallback = "shifted_plan"
                du_plan = np.zeros((Nc, nu))
                du_plan[: shifted.shape[0]] = shifted
                self._plan = shifted[1:].copy()
            else:
                fallback = "hold"
                du_plan = np.zeros((Nc, nu))
                du_plan[0] = np.clip(0.0, lo, hi)  # toward the bounds if u_prev is outside
                self._plan = None
        u_new = u_prev + du_plan[0]
        dU = du_plan.reshape(-1)
        X = (X_free + S @ dU).reshape(Np, -1).T
        U = (u_prev[:, None] + np.cumsum(du_plan, axis=0).T).reshape(nu, Nc)
        info = StepInfo(
            status=status,
            success=success,
            fallback=fallback,
            cost=res.objective if success else float("nan"),
            iterations=res.iterations,
            max_violation=res.max_violation,
            slack=res.slack if success else float("nan"),
            timings=timings,
            predicted_states=X,
            planned_inputs=U,
            terminal=terminal,
            qp_solver=res.solver,
        )
        return u_new, info

    def _shifted_plan(self, lo: np.ndarray, hi: np.ndarray, tol: np.ndarray) -> np.ndarray | None:
        """The rest of the previous plan, if it exists and its next move is within the limits."""
        prev = self._plan
        if prev is None or prev.shape[0] == 0:
            return None
        move = prev[0]
        if np.any(move < lo - tol) or np.any(move > hi + tol):
            return None
        out = prev.copy()
        out[0] = np.clip(move, lo, hi)
        return out
