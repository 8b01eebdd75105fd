"""Solving condensed MPC QPs: ProxQP with reused workspaces, certified answers, exact fallbacks.

:class:`QPSolver` solves a :class:`~auvlab.mpc.qp.CondensedQP` with ProxQP (one solver object per
problem size, updated and warm-started at every call), or with any :mod:`qpsolvers` backend for
cross-checks. A ProxQP answer whose duality gap is not tiny is *polished*: the active set read
off ProxQP's multipliers is solved exactly (one KKT system) and the result is accepted only if it
satisfies every constraint and every multiplier sign, which certifies it as the exact minimizer
of the (strictly convex) QP. When ProxQP fails or its answer cannot be certified, an optional
exact fallback backend (``fallback="daqp"``, a dual active-set method) solves the same QP.

By default (``polish="auto"``) an answer whose duality gap is at most ``polish_gap`` is used as
ProxQP returned it; every other "solved" answer is polished, and ``polish=True`` polishes (and
so certifies) every answer. The measurements behind these settings are in
``docs/design/solver.md``.

Examples
--------
>>> from auvlab.mpc import build_condensed_qp
>>> qp = build_condensed_qp([1.0, 1.0], [[1.0], [1.0]], [0.0], Q=[1.0], R=[1.0],
...                         du_min=[-0.5], du_max=[0.5])
>>> res = QPSolver(polish=True).solve(qp)
>>> res.status, res.polished, float(res.du[0])   # unconstrained -2/3, rate limit 0.5
('solved', True, -0.5)
"""

from __future__ import annotations

import importlib.util
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..._validation import check_int, check_positive
from ...exceptions import ConfigurationError
from ..qp import CondensedQP
from . import exact
from .crosscheck import solve_qpsolvers
from .exact import EXACT_BACKENDS
from .proxqp import ProxQP

__all__ = ["QPResult", "QPSolver"]


@dataclass(frozen=True)
class QPResult:
    """Outcome of one QP solve.

    Attributes
    ----------
    z : (n,) ndarray
        Returned solution (scaled variables); NaN-filled when the backend returned nothing.
    status : str
        "solved", "max_iter", "infeasible", "dual_infeasible", "closest_feasible", "inaccurate"
        (ProxQP said solved, but its answer could not be certified, or it violates the
        constraints by more than ``feasibility_tol``), "failed" (a qpsolvers backend found no
        solution) or "error".
    success : bool
        ``status == "solved"``.
    iterations : int or None
        ProxQP iterations, including its inner iterations; the exact solver's iterations when
        the cold-start route answered (None for the qpsolvers backends).
    objective : float
        ``½ zᵀ P z + qᵀ z + constant`` at the returned z (inf without a solution).
    max_violation : float
        Largest violation of the QP's own constraints at the returned z, computed here
        (:meth:`CondensedQP.max_violation`).
    solve_time : float
        Wall-clock time of the whole solve, fallback included [s].
    du : (n_du,) ndarray
        Unscaled moves ΔU.
    slack : float
        Slack of the soft state bounds (0.0 without).
    solver : str
        Backend whose answer is returned ("proxsuite", the cold start's or the fallback's name;
        "newton" for the cold start's active-set Newton answer on a large QP,
        :func:`~auvlab.mpc.solvers.exact.solve_cold`).
    polished : bool
        The answer is ProxQP's, certified and made exact by :func:`polish` (False for an
        answer used as ProxQP returned it, see ``QPSolver(polish=...)``).
    primary_status : str or None
        When the fallback answered: what ProxQP reported ("max_iter", "inaccurate", "error",
        ...). When no fallback finds a solution either, the result is ProxQP's, with its status.
    error : str or None
        ``"TypeName: message"`` of an exception a backend raised (ProxSuite itself included),
        which :meth:`QPSolver.solve` turned into the status "error" (None when nothing raised).
    route : str
        Which route answered: "proxsuite" (ProxQP, warm or cold), "cold_start" (the exact
        ``cold_start`` solver, because ProxQP had no warm workspace for this size), "fallback"
        (an exact fallback after ProxQP failed), or "qpsolvers" (a cross-check backend).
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
    polished: bool = False
    primary_status: str | None = None
    error: str | None = None
    route: str = "proxsuite"


class QPSolver:
    """Solve :class:`~auvlab.mpc.qp.CondensedQP` problems with ProxSuite or qpsolvers.

    Parameters
    ----------
    solver : str, default "proxsuite"
        "proxsuite" for ProxSuite's dense ProxQP driven directly, or any :mod:`qpsolvers`
        backend name ("daqp", "quadprog", "osqp", "clarabel", "piqp", "proxqp", …), routed through
        ``qpsolvers.solve_problem`` (one-shot, for cross-checks).
    eps_abs : float, default 1e-9
        ProxQP absolute tolerance (``eps_rel`` is 0).
    max_iter : int, default 1000
        ProxQP cap on its outer iterations: a (nearly) infeasible QP fails fast instead of
        running 10,000 iterations.
    max_iter_in : int, default 1500
        ProxQP cap on the inner iterations of each outer one (ProxSuite's default). A failing
        solve runs at most ``max_iter · max_iter_in`` iterations.
    warm_start : bool, default True
        ProxQP: start from the previous result of the same problem size
        (``WARM_START_WITH_PREVIOUS_RESULT``, set before ``init``).
    shift_warm_start : bool or "auto", default "auto"
        ProxQP, with ``warm_start``: when the QP is the next sample of a receding horizon
        (:attr:`CondensedQP.shift <auvlab.mpc.CondensedQP>` is set, as the builder does),
        start from the previous answer and multipliers shifted one sample (move j from move
        j + 1, the last move from 0; each bound row from the row of the next step), not from
        the previous answer as it is. "auto" shifts where that was measured to save ProxQP
        iterations (:data:`~auvlab.mpc.solvers.proxqp.SHIFT_MIN_MOVES`: long control horizons
        covering at least half the prediction horizon). The same QP solved again starts
        unshifted.
    check_duality_gap : bool, default True
        ProxQP: also require a small duality gap before reporting success.
    feasibility_tol : float, default 1e-6
        A "solved" answer whose :attr:`QPResult.max_violation` exceeds this is reported as
        "inaccurate" (success False).
    eps_infeasible : float, default 1e-12
        ProxQP's primal and dual infeasibility tolerances (ProxSuite's default 1e-4 declares
        some feasible exact-penalty QPs infeasible); a truly infeasible QP ends at ``max_iter``.
    polish : {"auto", True, False}, default "auto"
        ProxQP: certify and refine a "solved" answer with :func:`polish` — always (True), never
        (False), or when ProxQP's duality gap exceeds ``polish_gap`` ("auto"). An answer that
        does not certify is "inaccurate" (and goes to the fallback, if any).
    polish_gap : float, default 1e-6
        With ``polish="auto"``: the largest |duality gap| (objective units) at which ProxQP's
        answer is used without polishing.
    fallback : str, sequence of str, or None, default None
        Exact active-set qpsolvers backends ("daqp", "quadprog"), tried in order when ProxQP
        fails or its answer does not certify (the controllers use ("daqp", "quadprog")).
    cold_start : str or None, default None
        An exact active-set backend ("daqp" or "quadprog") that answers a QP for which ProxQP
        has no workspace of this size (the first QP of a run, after :meth:`reset`, and after a
        failure, which drops the workspace) and seeds the workspace with its solution and
        multipliers (``ProxQP.seed``), so that ProxQP's cold path is not run at full cost (on
        the paper's loop, 90-330 iterations, 0.04-7 s at Np = 40-160); the first ProxQP answer
        from a seeded workspace is always polished (``docs/design/solver.md``, where the
        alternatives after a failure are measured). Falls through to ProxQP when the exact
        solver fails. The controllers use "daqp" (:func:`~auvlab.mpc.horizon.default_solver`);
        with "daqp", a large QP gets active-set Newton iterations first, and DAQP runs only when
        they do not end in a certified answer (:func:`~auvlab.mpc.solvers.exact.solve_cold`).
        Ignored without ``warm_start``.
    **solver_options
        Extra keyword arguments for the qpsolvers backend (override auvlab's tight defaults).

    Notes
    -----
    The ProxSuite traps handled are listed in :mod:`auvlab.mpc.solvers.proxqp`.

    Examples
    --------
    >>> import numpy as np
    >>> from auvlab.mpc import build_condensed_qp
    >>> qp = build_condensed_qp([1.0, 1.0], [[1.0], [1.0]], [0.0], Q=[1.0], R=[1.0])
    >>> res = QPSolver().solve(qp)
    >>> res.status, round(float(res.du[0]), 6)   # min (1+d)²·2 + d² -> d = -2/3
    ('solved', -0.666667)
    >>> QPSolver(max_iter=1, fallback="daqp").solve(qp).solver   # ProxQP stops, DAQP answers
    'daqp'
    """

    def __init__(
        self,
        solver: str = "proxsuite",
        *,
        eps_abs: float = 1e-9,
        max_iter: int = 1000,
        max_iter_in: int = 1500,
        warm_start: bool = True,
        shift_warm_start: bool | str = "auto",
        check_duality_gap: bool = True,
        feasibility_tol: float = 1e-6,
        eps_infeasible: float = 1e-12,
        polish: bool | str = "auto",
        polish_gap: float = 1e-6,
        fallback: str | Sequence[str] | None = None,
        cold_start: str | None = None,
        **solver_options: object,
    ) -> None:
        if not isinstance(solver, str):
            raise ConfigurationError(f"solver: expected a solver name, got {solver!r}")
        self.solver = solver
        self.eps_abs = check_positive(eps_abs, "eps_abs")
        self.max_iter = check_int(max_iter, "max_iter", minimum=1)
        self.max_iter_in = check_int(max_iter_in, "max_iter_in", minimum=1)
        for flag, value in (("warm_start", warm_start), ("check_duality_gap", check_duality_gap)):
            if not isinstance(value, (bool, np.bool_)):
                raise ConfigurationError(f"{flag}: expected True or False, got {value!r}")
        if shift_warm_start not in (True, False, "auto"):
            raise ConfigurationError(
                f'shift_warm_start: expected True, False or "auto", got {shift_warm_start!r}'
            )
        self.warm_start = bool(warm_start)
        self.shift_warm_start: bool | str = shift_warm_start
        self.check_duality_gap = bool(check_duality_gap)
        self.feasibility_tol = check_positive(feasibility_tol, "feasibility_tol")
        self.eps_infeasible = check_positive(eps_infeasible, "eps_infeasible")
        if polish not in (True, False, "auto"):
            raise ConfigurationError(f'polish: expected True, False or "auto", got {polish!r}')
        self.polish: bool | str = polish
        self.polish_gap = check_positive(polish_gap, "polish_gap")
        self.solver_options = dict(solver_options)
        self._proxqp: ProxQP | None = None
        if solver == "proxsuite" and solver_options:
            raise ConfigurationError(
                f"{next(iter(solver_options))}: not an option of QPSolver('proxsuite'); "
                "expected eps_abs, max_iter, max_iter_in, warm_start, shift_warm_start, "
                "check_duality_gap, "
                "feasibility_tol, eps_infeasible, polish, polish_gap or fallback (extra keyword "
                "options are passed to qpsolvers backends only)"
            )
        if solver == "proxsuite":
            self._proxqp = ProxQP(self)
        else:
            import qpsolvers

            self._qpsolvers = qpsolvers
            if solver not in qpsolvers.available_solvers:
                raise ConfigurationError(
                    f"solver: expected 'proxsuite' or one of {qpsolvers.available_solvers}, "
                    f"got {solver!r}"
                )
        chain = () if fallback is None else (fallback,) if isinstance(fallback, str) else fallback
        chain = tuple(chain)
        installed = [name for name in EXACT_BACKENDS if importlib.util.find_spec(name)]
        for name in chain:
            if name not in installed:
                raise ConfigurationError(
                    f"fallback: expected None or installed exact active-set backends from "
                    f"{installed}, got {fallback!r}"
                )
        self.fallback: tuple[str, ...] = chain
        if cold_start is not None and cold_start not in installed:
            raise ConfigurationError(
                f"cold_start: expected None or an installed exact active-set backend from "
                f"{installed}, got {cold_start!r}"
            )
        self.cold_start: str | None = cold_start

    def reset(self) -> None:
        """Forget every ProxQP workspace (the next solve of each size starts cold)."""
        if self._proxqp is not None:
            self._proxqp.reset()

    def prepare(self, n: int, G: np.ndarray | None) -> None:
        """Do now the set-up that the QPs of one controller share: ``n`` variables, rows like ``G``.

        The controllers call it when they are built (and when a solver is assigned), with
        their constant rows, so that the first step costs what a later cold step does: ProxQP
        pairs the two sides of the input bounds into two-sided rows once
        (:meth:`~auvlab.mpc.solvers.proxqp.ProxQP.prepare_rows`). Nothing else changes; a
        qpsolvers backend ignores it.
        """
        if self._proxqp is not None and G is not None and G.ndim == 2 and G.shape[0]:
            self._proxqp.prepare_rows(n, G)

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
        t0 = time.perf_counter()
        polished = False
        primary: str | None = None
        error: str | None = None
        used = self.solver
        iters: int | None = None
        route = "proxsuite"
        # Any exception of a backend (ProxSuite's own included) is a failed solve, so that the
        # exact fallbacks, and then the controller's shifted plan or hold, still get their turn.
        if self._proxqp is not None:
            answered = False
            if (
                self.cold_start is not None
                and self.warm_start
                and qp.A is None
                and self._proxqp.is_fresh(qp)
            ):
                try:
                    zc, sc, vc, ic, method = self._exact(qp, self.cold_start, seed=True)
                except Exception as exc:  # ProxQP gets its turn
                    sc, error = "error", f"{self.cold_start}: {type(exc).__name__}: {exc}"
                if sc == "solved":
                    answered, used, route, z, status, viol, iters = (
                        True, method, "cold_start", zc, sc, vc, ic,
                    )  # fmt: skip
            if not answered:
                zp: np.ndarray | None
                try:
                    zp, status, iters, polished = self._proxqp.solve(qp)
                except Exception as exc:
                    zp, status, error = None, "error", f"{type(exc).__name__}: {exc}"
                z, status, viol = self._checked(qp, zp, status)
            if status != "solved" and self.fallback:
                for name in self.fallback:
                    try:
                        zf, sf, vf, _, _ = self._exact(qp, name, seed=False)
                    except Exception as exc:
                        error = error or f"{name}: {type(exc).__name__}: {exc}"
                        continue
                    if sf == "solved":
                        primary, used, z, status, viol = status, name, zf, sf, vf
                        route = "fallback"
                        break
                # else: no backend has a solution (an infeasible QP): ProxQP's status stands
        else:
            route = "qpsolvers"
            zq: np.ndarray | None
            try:
                zq, status, iters = solve_qpsolvers(
                    self._qpsolvers, qp, self.solver, self.solver_options
                )
            except Exception as exc:
                zq, status, error = None, "error", f"{type(exc).__name__}: {exc}"
            z, status, viol = self._checked(qp, zq, status)
        finite = viol < np.inf
        t = time.perf_counter() - t0
        return QPResult(
            z=z,
            status=status,
            success=status == "solved",
            iterations=iters,
            objective=qp.objective(z) if finite else float("inf"),
            max_violation=viol,
            solve_time=t,
            du=qp.delta_u(z),
            slack=qp.slack(z) if finite else 0.0,
            solver=used,
            polished=polished and primary is None,
            primary_status=primary,
            error=error,
            route=route,
        )

    def _exact(
        self, qp: CondensedQP, name: str, *, seed: bool
    ) -> tuple[np.ndarray, str, float, int | None, str]:
        """Solve ``qp`` with the exact backend ``name`` (checked); with ``seed``, seed ProxQP.

        With ``seed`` (the cold-start route) a large QP gets active-set Newton iterations
        first (:func:`~auvlab.mpc.solvers.exact.solve_cold`; DAQP then starts from their last
        active set when they do not certify an answer). Returns (z, status, max
        violation, iterations, method: "newton" or ``name``). Raises what the backend raises
        (the callers turn it into a status).
        """
        if seed:
            zf, sf, duals, iters, method = exact.solve_cold(qp, name)
        else:
            (zf, sf, duals, iters), method = exact.solve_exact_dual(qp, name), name
        zf, sf, vf = self._checked(qp, zf, sf)
        if seed and sf == "solved" and duals is not None and self._proxqp is not None:
            try:
                self._proxqp.seed(qp, zf, *duals)
            except Exception:  # a workspace that cannot be made: the next solve starts cold
                self._proxqp.reset()
        return zf, sf, vf, iters, method

    def _checked(
        self, qp: CondensedQP, z: np.ndarray | None, status: str
    ) -> tuple[np.ndarray, str, float]:
        """NaN-fill a missing answer; a "solved" one that violates the constraints is inaccurate.

        Returns the answer, its status and its :meth:`CondensedQP.max_violation` (inf without
        an answer).
        """
        if z is not None:
            z = np.asarray(z, dtype=float)
        if z is None or z.shape != (qp.n,) or not np.isfinite(z).all():
            return np.full(qp.n, np.nan), ("error" if status == "solved" else status), np.inf
        viol = qp._violation(z)  # z is a finite (n,) float array here
        if status == "solved" and viol > self.feasibility_tol:
            status = "inaccurate"
        return z, status, viol
