"""The receding-horizon step shared by the MPC controllers: QP, move check, fallbacks.

:class:`RecedingHorizon` holds one problem's :class:`~auvlab.mpc.qp.CondensedQPBuilder`, its
:class:`~auvlab.mpc.solvers.QPSolver`, the reference and the previous plan. Given one sample's
prediction ``X = X_free + S ΔU`` it builds and solves the QP of eq. (15), checks the first move
against the hard limits and applies it, and records a :class:`~auvlab.mpc.info.StepInfo`. The
controllers of :mod:`auvlab.mpc.controller` hold one and differ only in how they predict.

When the QP fails — its status is not "solved"; its answer is non-finite or of the wrong length
(status "invalid_answer"); the solver raised (status "error", :attr:`StepInfo.error` says what;
inside :class:`~auvlab.mpc.solvers.QPSolver` the exact backends DAQP then quadprog are tried
first) — or its first move breaks a hard limit by more than :data:`MOVE_TOL` (1e-6) of
the input's per-step rate limit, the controller applies the next move of the previous plan if
that move satisfies the input and rate limits from u_{k−1} ("shifted_plan"), else holds u_{k−1}
("hold"; moved toward the input bounds at the maximum rate if u_{k−1} lies outside them).
:attr:`StepInfo.fallback` says which; never a silent wrong input.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from .._validation import as_vector
from ..exceptions import ConfigurationError, SolverError
from .info import StepInfo
from .penalty import exact_penalty_check
from .problem import MPCProblem
from .qp import CondensedQP, CondensedQPBuilder
from .solvers import QPResult, QPSolver
from .terminal import (
    TerminalCost,
    cost_relevant_states,
    delta_u_terminal_cost,
    terminal_cost_terms,
)

__all__ = ["MOVE_TOL", "RecedingHorizon", "default_solver"]

MOVE_TOL = 1e-6
"""A solver move outside a hard limit by more than this fraction of the input's per-step rate
limit (the QP variable scale) is a failure; smaller excursions are clipped away, so the applied
input always meets the limits exactly. 1e-6 is the accuracy asked of the QP's first move (and its
feasibility tolerance; measurements in ``docs/design/solver.md``)."""


def default_solver(solver: str | QPSolver) -> QPSolver:
    """The controllers' solver: a QPSolver as given, or one built from a backend name.

    ``"proxsuite"`` is ProxQP with ``polish="auto"``, a small iteration budget (30 outer × 10 inner
    iterations), the exact fallbacks DAQP then quadprog, and DAQP for the cold QPs (the first of
    a run, after :meth:`reset` or after a failure), whose answer seeds ProxQP's workspace
    (``cold_start="daqp"``, :class:`~auvlab.mpc.solvers.QPSolver`; why:
    ``docs/design/solver.md``). Any other name is used alone.

    Examples
    --------
    >>> s = default_solver("proxsuite")
    >>> s.fallback, s.cold_start, s.max_iter, default_solver("daqp").fallback
    (('daqp', 'quadprog'), 'daqp', 30, ())
    """
    if isinstance(solver, QPSolver):
        return solver
    if solver == "proxsuite":
        return QPSolver(
            solver, max_iter=30, max_iter_in=10, fallback=("daqp", "quadprog"), cold_start="daqp"
        )
    return QPSolver(solver)


def _failed(status: str, n_du: int, solver: str) -> QPResult:
    """A failed QPResult (no answer) with ``status``."""
    return QPResult(
        z=np.full(0, np.nan), status=status, success=False, iterations=None,
        objective=float("inf"), max_violation=float("inf"), solve_time=0.0,
        du=np.full(n_du, np.nan), slack=float("nan"), solver=str(solver),
    )  # fmt: skip


class RecedingHorizon:
    """One problem's QP builder, solver, reference and previous plan; the step they share.

    Parameters
    ----------
    problem : MPCProblem
        The validated problem.
    x_ref : (nx,) array_like
        State reference X_M.
    solver : str or QPSolver
        A backend name or a configured solver (:func:`default_solver`).
    nx, nu : int
        The controller's state and input counts, checked against the problem's weights.
    labels : sequence of str, optional
        State names for the messages of :meth:`set_reference` (default: indices).

    Raises
    ------
    ConfigurationError
        The weights do not match ``nx`` and ``nu``.
    """

    def __init__(
        self,
        problem: MPCProblem,
        x_ref: ArrayLike,
        solver: str | QPSolver,
        *,
        nx: int,
        nu: int,
        labels: Sequence[str] | None = None,
    ) -> None:
        if problem.nx != nx or problem.nu != nu:
            raise ConfigurationError(
                f"Q, R: expected weights for {nx} states and {nu} inputs, got "
                f"{problem.nx} and {problem.nu}"
            )
        self.problem = problem
        self.labels = labels
        self.x_ref = as_vector(x_ref, "x_ref", nx)
        self.builder = CondensedQPBuilder.from_problem(problem)
        self.solver = default_solver(solver)  # (prepared for this builder's rows: the setter)
        self._ref_stacked = self.builder.stacked_reference(self.x_ref)  # once, not per step
        self._plan: np.ndarray | None = None  # remaining moves (m, nu) after the applied one
        self.terminal_cost: TerminalCost | None = None  # the last P="lqr" terminal cost
        self._terminal_error: str | None = None  # what the DARE raised this step, if anything

    @property
    def solver(self) -> QPSolver:
        """The QP solver; one assigned is prepared for this builder's rows (QPSolver.prepare)."""
        return self._solver

    @solver.setter
    def solver(self, solver: QPSolver) -> None:
        prepare = getattr(solver, "prepare", None)  # any object with solve() and reset() will do
        if callable(prepare):
            prepare(self.builder.n, self.builder._G0)
        self._solver = solver

    def set_reference(self, x_ref: ArrayLike) -> None:
        """Replace the reference X_M (nx,); the weights, limits, workspace and plan stay."""
        ref = as_vector(x_ref, "x_ref", self.problem.nx, labels=self.labels)
        self._ref_stacked = self.builder.stacked_reference(ref)
        self.x_ref = ref

    def reset(self) -> None:
        """Forget the previous plan and the solver's warm start."""
        self._plan = None
        self.solver.reset()

    def terminal(self, F: np.ndarray, G: np.ndarray) -> tuple[np.ndarray | None, str]:
        """Terminal weight of this step and its name: None (the builder's P) or the DARE one."""
        if self.problem.terminal == "lqr":  # needs a target: see solve()
            return None, "Q (no target)"
        if self.problem.terminal != "dare":
            return None, self.problem.terminal
        b = self.problem
        sub = cost_relevant_states(F, b.Q)
        Fs, Gs, Qs = F[np.ix_(sub, sub)], G[sub], b.Q[np.ix_(sub, sub)]
        self._terminal_error = None
        try:
            with np.errstate(all="ignore"):
                Ps = np.asarray(scipy.linalg.solve_discrete_are(Fs, Gs, Qs, b.R), dtype=float)
            if Ps.shape != Qs.shape:
                raise ValueError(f"expected a {Qs.shape} solution, got {Ps.shape}")
            Ps = 0.5 * (Ps + Ps.T)
            if not np.all(np.isfinite(Ps)) or np.linalg.eigvalsh(Ps).min() < -1e-8 * max(
                1.0, float(np.abs(Ps).max())
            ):
                return None, "Q (dare failed)"
        except Exception as exc:  # LinAlgError, ValueError, RuntimeError, ...: P = Q this step
            self._terminal_error = f"dare: {type(exc).__name__}: {exc}"
            return None, "Q (dare failed)"
        Pd = np.zeros_like(b.Q)
        Pd[np.ix_(sub, sub)] = Ps
        return Pd, "dare"

    def solve(
        self,
        X_free: np.ndarray,
        S: np.ndarray,
        u_prev: np.ndarray,
        F: np.ndarray,
        G: np.ndarray,
        timings: dict[str, float],
        target: tuple[np.ndarray, np.ndarray] | None = None,
        *,
        toeplitz: bool = False,
    ) -> tuple[np.ndarray, StepInfo]:
        """Build and solve this sample's QP, check and apply its first move, or fall back.

        ``X_free`` (Np·nx,) and ``S`` (Np·nx, Nc·nu) are the prediction ``X = X_free + S ΔU``,
        ``u_prev`` (nu,) the controlled inputs u_{k−1}, ``F``, ``G`` the discrete model (for a
        DARE terminal weight), ``timings`` the dict the StepInfo reports (filled in here with
        "build" and "qp"). Returns the new controlled input (nu,) and the StepInfo.

        ``target = (x_s, u_s)``, a steady-state target (:mod:`auvlab.mpc.target`), replaces the
        reference X_M in the stage cost; with ``P="lqr"`` the terminal cost is then
        z_Npᵀ P_z z_Np, z = [x_Np − x_s; u_{Np−1} − u_s], with P_z the DARE of the Δu-augmented
        (F, G) (:func:`~auvlab.mpc.terminal.delta_u_terminal_cost`; "Q (lqr failed)" when it has
        no stabilizing solution).

        ``toeplitz=True`` says that ``S`` is block-Toeplitz (block (i, j) depends on i − j only:
        a time-invariant model over the horizon, as :func:`auvlab.state_prediction` gives), so
        the builder may build the Hessian from its first column block
        (:func:`~auvlab.mpc.qp.toeplitz_hessian`); a time-varying S must leave it False.
        """
        nu, Nc, Np = self.problem.nu, self.problem.Nc, self.problem.Np
        t0 = time.perf_counter()
        ref = self._ref_stacked if target is None else np.tile(target[0], Np)
        if self.problem.terminal == "lqr" and target is not None:
            qp, terminal = self._assemble_lqr(X_free, S, ref, u_prev, F, G, target, toeplitz)
        else:
            Pk, terminal = self.terminal(F, G)
            qp = self.builder.assemble(X_free, S, ref, u_prev, Pk, toeplitz=toeplitz)
        lo, hi = self.builder.move_bounds(u_prev)
        b = self.builder
        relaxed = bool(((u_prev > b.u_max) | (u_prev < b.u_min)).any())
        tol = MOVE_TOL * b.scale_u
        t1 = time.perf_counter()
        res, error = self._solve(qp, Nc * nu)
        t2 = time.perf_counter()
        timings["build"] = t1 - t0
        timings["qp"] = t2 - t1
        if self.problem.terminal == "dare" and self._terminal_error:
            error = self._terminal_error if error is None else f"{self._terminal_error}; {error}"

        status = res.status
        fallback: str | None = None
        du_plan: np.ndarray
        if res.success:
            du_plan = res.du.reshape(Nc, nu)
            move = du_plan[0]
            if (move < lo - tol).any() or (move > hi + tol).any():
                status = "move_violates_limits"
            else:
                du_plan = du_plan.copy()
                du_plan[0] = np.minimum(np.maximum(move, lo), hi)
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
        slacks: tuple[float, ...] = ()
        margin: float | None = None
        exact: bool | None = None
        z_sol = getattr(res, "z", None)
        if success and qp.n_slack and z_sol is not None and np.shape(z_sol) == (qp.n,):
            slacks = tuple(qp.slacks(z_sol).tolist())
            chk = exact_penalty_check(qp, z_sol, self.builder._x_output, self.problem.penalty)
            margin, exact = chk.margin, chk.exact
        u_new = u_prev + du_plan[0]
        dU = du_plan.reshape(-1)
        X = (X_free + S @ dU).reshape(Np, -1).T
        U = np.cumsum(du_plan, axis=0).T + u_prev[:, None]  # (nu, Nc)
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
            qp_route=getattr(res, "route", "proxsuite"),
            slacks=slacks,
            penalty_margin=margin,
            penalty_exact=exact,
            error=error,
            input_bounds_relaxed=relaxed,
        )
        return u_new, info

    def _assemble_lqr(
        self,
        X_free: np.ndarray,
        S: np.ndarray,
        ref: np.ndarray,
        u_prev: np.ndarray,
        F: np.ndarray,
        G: np.ndarray,
        target: tuple[np.ndarray, np.ndarray],
        toeplitz: bool = False,
    ) -> tuple[CondensedQP, str]:
        """The QP with the terminal cost of the Δu-augmented model around ``target``."""
        p = self.problem
        try:
            tc = delta_u_terminal_cost(F, G, p.Q, p.R)
        except SolverError:
            qp = self.builder.assemble(X_free, S, ref, u_prev, None, toeplitz=toeplitz)
            return qp, "Q (lqr failed)"
        nx = p.nx
        x_s, u_s = target
        qp = self.builder.assemble(X_free, S, ref, u_prev, np.zeros((nx, nx)), toeplitz=toeplitz)
        Ht, gt, c = terminal_cost_terms(S[-nx:], X_free[-nx:] - x_s, u_prev - u_s, tc.P, p.Nc)
        D, nd = qp.scale, qp.n_du
        P, q = qp.P.copy(), qp.q.copy()
        P[:nd, :nd] += 2.0 * (D[:, None] * Ht * D[None, :])  # objective ½zᵀPz: 2× the cost
        q[:nd] += 2.0 * D * gt
        self.terminal_cost = tc
        return dataclasses.replace(qp, P=P, q=q, constant=qp.constant + c), "lqr"

    def _solve(self, qp: CondensedQP, n_du: int) -> tuple[QPResult, str | None]:
        """The solver's result, or a failed one: never raises, never passes on a bad answer.

        A result whose moves are not ``n_du`` finite numbers becomes status "invalid_answer"
        (NaN compares False with every limit, so the move check alone would let it through).
        """
        try:
            res = self.solver.solve(qp)
        except Exception as exc:
            return _failed("error", n_du, getattr(self.solver, "solver", "?")), (
                f"{type(exc).__name__}: {exc}"
            )
        error = getattr(res, "error", None)
        try:
            du = np.asarray(res.du, dtype=float)
            ok_answer = du.shape == (n_du,) and bool(np.isfinite(du).all())
            success = res.success is True or res.success is np.True_
        except Exception as exc:  # not even an array of numbers
            return _failed("invalid_answer", n_du, getattr(res, "solver", "?")), (
                f"{type(exc).__name__}: {exc}"
            )
        if success and not ok_answer:
            what = f"moves of shape {du.shape}, expected ({n_du},) finite values"
            return _failed("invalid_answer", n_du, res.solver), error or f"solver answer: {what}"
        slack = float(res.slack) if success else float("nan")
        if success and not np.isfinite(slack):
            return _failed("invalid_answer", n_du, res.solver), error or "solver answer: slack"
        return res, error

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
