"""Solving condensed MPC QPs: ProxSuite's dense ProxQP with reused workspaces, certified answers.

:class:`QPSolver` solves a :class:`~auvlab.qp.CondensedQP` with ProxQP (one solver object per
problem size, updated and warm-started at every call), or with any :mod:`qpsolvers` backend for
cross-checks. A ProxQP answer whose duality gap is not tiny is *polished*: the active set read
off ProxQP's multipliers is solved exactly (one KKT system) and the result is accepted only if it
satisfies every constraint and every multiplier sign, which certifies it as the exact minimizer
of the (strictly convex) QP. When ProxQP fails or its answer cannot be certified, an optional
exact fallback backend (``fallback="daqp"``, a dual active-set method) solves the same QP.

Why this is needed: the soft state bounds carry an exact-penalty weight (ρ = 1e5) that is
10³–10⁵ times the curvature of the move cost. The multiplier of ``s >= 0`` (or those of the
state bounds, when the slack is active) is then ≈ ρ, and ProxQP's stopping test, an absolute
1e-9 on the residuals and 1e-4 on the duality gap, either never passes (status "max_iter" after
1000+ iterations, up to 0.5 s) or passes at a point whose moves are off by up to 7e-3 of the rate
limit (on the paper's alternative weight readings, 266 of 960 steps at Np = 10). Tightening the
gap tolerance only turns wrong answers into "max_iter". Polishing recovers the exact answer from
the approximate one; the fallback covers the rest.

Every wrong "solved" answer seen had a duality gap above 1e-6, and no answer with a gap at or
below 1e-6 was off by more than 2.5e-8 of a rate limit (5,760 QPs of the paper's loops at three
weight readings, against DAQP). So by default (``polish="auto"``) an answer with
``|gap| <= polish_gap`` = 1e-6 is taken as ProxQP returned it, without the polishing step that
costs about as much again as the ProxQP call; every other "solved" answer is polished.
``polish=True`` polishes (and so certifies) every answer.

Examples
--------
>>> from auvlab.qp import build_condensed_qp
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

from ._validation import check_int, check_positive
from .exceptions import ConfigurationError, SolverError
from .qp import CondensedQP
from .qp_polish import polish

__all__ = ["PROXSUITE_STATUS", "QPResult", "QPSolver", "polish"]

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
    # DAQP's default primal_tol (1e-6) returned moves off by up to 7e-3 of the rate limit on
    # QPs with the 1e5 slack penalty (they violated a state bound by 7e-7 to gain 3e-5 of cost).
    "daqp": {"primal_tol": 1e-10, "dual_tol": 1e-12},
    "osqp": {"eps_abs": 1e-9, "eps_rel": 0.0, "max_iter": 200000, "polish": True},
    "proxqp": {"eps_abs": 1e-9, "eps_rel": 0.0},
    "piqp": {"eps_abs": 1e-10, "eps_rel": 0.0},
}

_EXACT_BACKENDS = ("daqp", "quadprog")
"""Active-set solvers (exact up to round-off), driven through their own APIs: valid fallbacks."""

_NO_BOUND = 1e30
"""DAQP's "no bound" (its own convention for an infinite side)."""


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
        ProxQP iterations, including its inner iterations (None for other backends).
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
        Backend whose answer is returned ("proxsuite", or the fallback's name).
    polished : bool
        The answer is ProxQP's, certified and made exact by :func:`polish` (False for an
        answer used as ProxQP returned it, see ``QPSolver(polish=...)``).
    primary_status : str or None
        When the fallback answered: what ProxQP reported ("max_iter", "inaccurate", ...). When
        no fallback finds a solution either, the result is ProxQP's, with its status.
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


class QPSolver:
    """Solve :class:`~auvlab.qp.CondensedQP` problems with ProxSuite or qpsolvers.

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
        ProxQP cap on the inner iterations of each outer one (ProxSuite's default). The
        iteration count of a failing solve is bounded by ``max_iter · max_iter_in``: one solve
        with max_iter = 1000 ran 584,060 iterations (128 s) on an exact-penalty QP.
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
    polish : {"auto", True, False}, default "auto"
        ProxQP: certify and refine a "solved" answer with :func:`polish` — always (True), never
        (False), or when ProxQP's duality gap exceeds ``polish_gap`` ("auto"). An answer that
        does not certify is "inaccurate" (and goes to the fallback, if any).
    polish_gap : float, default 1e-6
        With ``polish="auto"``: the largest |duality gap| (objective units) at which ProxQP's
        answer is used without polishing (module docstring: the measurements behind 1e-6).
    fallback : str, sequence of str, or None, default None
        Exact active-set qpsolvers backends ("daqp", "quadprog"), tried in order when ProxQP
        fails or its answer does not certify. The controllers use ("daqp", "quadprog"): DAQP
        at tight tolerances failed one of the 11,520 QPs of the paper's loops that quadprog
        solved.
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
    >>> from auvlab.qp import build_condensed_qp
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
        check_duality_gap: bool = True,
        feasibility_tol: float = 1e-6,
        eps_infeasible: float = 1e-12,
        polish: bool | str = "auto",
        polish_gap: float = 1e-6,
        fallback: str | Sequence[str] | None = None,
        **solver_options: object,
    ) -> None:
        if not isinstance(solver, str):
            raise ConfigurationError(f"solver: expected a solver name, got {solver!r}")
        self.solver = solver
        self.eps_abs = check_positive(eps_abs, "eps_abs")
        self.max_iter = check_int(max_iter, "max_iter", minimum=1)
        self.max_iter_in = check_int(max_iter_in, "max_iter_in", minimum=1)
        self.warm_start = bool(warm_start)
        self.check_duality_gap = bool(check_duality_gap)
        self.feasibility_tol = check_positive(feasibility_tol, "feasibility_tol")
        self.eps_infeasible = check_positive(eps_infeasible, "eps_infeasible")
        if polish not in (True, False, "auto"):
            raise ConfigurationError(f'polish: expected True, False or "auto", got {polish!r}')
        self.polish: bool | str = polish
        self.polish_gap = check_positive(polish_gap, "polish_gap")
        self.solver_options = dict(solver_options)
        self._workspaces: dict[tuple[int, int, int], tuple[object, np.ndarray | None]] = {}
        if solver == "proxsuite":
            import proxsuite

            self._proxqp = proxsuite.proxqp
        if solver != "proxsuite":
            import qpsolvers

            self._qpsolvers = qpsolvers
            if solver not in qpsolvers.available_solvers:
                raise ConfigurationError(
                    f"solver: expected 'proxsuite' or one of {qpsolvers.available_solvers}, "
                    f"got {solver!r}"
                )
        chain = () if fallback is None else (fallback,) if isinstance(fallback, str) else fallback
        chain = tuple(chain)
        installed = [name for name in _EXACT_BACKENDS if importlib.util.find_spec(name)]
        for name in chain:
            if name not in installed:
                raise ConfigurationError(
                    f"fallback: expected None or installed exact active-set backends from "
                    f"{installed}, got {fallback!r}"
                )
        self.fallback: tuple[str, ...] = chain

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
        t0 = time.perf_counter()
        polished = False
        primary: str | None = None
        used = self.solver
        if self.solver == "proxsuite":
            z, status, iters, polished = self._solve_proxsuite(qp)
            z, status, viol = self._checked(qp, z, status)
            if status != "solved" and self.fallback:
                for name in self.fallback:
                    zf, sf = _solve_exact(qp, name)
                    zf, sf, vf = self._checked(qp, zf, sf)
                    if sf == "solved":
                        primary, used, z, status, viol = status, name, zf, sf, vf
                        break
                # else: no backend has a solution (an infeasible QP): ProxQP's status stands
        else:
            z, status, iters = self._solve_qpsolvers(qp, self.solver)
            z, status, viol = self._checked(qp, z, status)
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
        )

    def _checked(
        self, qp: CondensedQP, z: np.ndarray | None, status: str
    ) -> tuple[np.ndarray, str, float]:
        """NaN-fill a missing answer; a "solved" one that violates the constraints is inaccurate.

        Returns the answer, its status and its :meth:`CondensedQP.max_violation` (inf without
        an answer).
        """
        if z is None or z.shape != (qp.n,) or not np.isfinite(z).all():
            return np.full(qp.n, np.nan), ("error" if status == "solved" else status), np.inf
        viol = qp._violation(z)  # = qp.max_violation(z), z checked above
        if status == "solved" and viol > self.feasibility_tol:
            status = "inaccurate"
        return z, status, viol

    def _solve_proxsuite(self, qp: CondensedQP) -> tuple[np.ndarray | None, str, int, bool]:
        pq = self._proxqp
        n_eq = 0 if qp.A is None else int(qp.A.shape[0])
        n_in = 0 if qp.G is None else int(qp.G.shape[0])
        key = (qp.n, n_eq, n_in)
        ws, lo = self._workspaces.get(key, (None, None))
        try:
            if ws is None:
                lo = None if qp.G is None else np.full(n_in, -np.inf)  # one-sided rows
                ws = pq.dense.QP(qp.n, n_eq, n_in, True)
                st = ws.settings
                st.eps_abs = self.eps_abs
                st.eps_rel = 0.0
                st.max_iter = self.max_iter
                st.max_iter_in = self.max_iter_in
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
                    qp.P, qp.q, qp.A, qp.b, qp.G, lo, qp.h, qp.lb, qp.ub,
                    compute_preconditioner=False,
                )  # fmt: skip
                self._workspaces[key] = (ws, lo)
            else:
                ws.update(
                    qp.P, qp.q, qp.A, qp.b, qp.G, lo, qp.h, qp.lb, qp.ub,
                    update_preconditioner=False,
                )  # fmt: skip
            ws.solve()
        except (ValueError, RuntimeError, TypeError) as exc:  # pragma: no cover - defensive
            self._workspaces.pop(key, None)
            raise SolverError(f"proxsuite: solve failed with {exc}") from exc
        info = ws.results.info
        status = PROXSUITE_STATUS.get(info.status.name, "error")
        z = np.array(ws.results.x, dtype=float)
        polished = False
        if (
            status == "solved"
            and n_eq == 0
            and (self.polish is True or (self.polish and abs(info.duality_gap) > self.polish_gap))
        ):
            lam = np.asarray(ws.results.z, dtype=float)
            zp = polish(qp, lam[:n_in], lam[n_in:])
            if zp is None:
                status = "inaccurate"
            else:
                z, polished = zp, True
        if status != "solved":
            self._workspaces.pop(key, None)
        return z, status, int(info.iter), polished

    def _solve_qpsolvers(
        self, qp: CondensedQP, solver: str
    ) -> tuple[np.ndarray | None, str, int | None]:
        qps = self._qpsolvers
        opts = dict(_QPSOLVERS_DEFAULTS.get(solver, {}))
        if solver == self.solver:
            opts.update(self.solver_options)
        big = 1e20
        lb = np.where(np.isfinite(qp.lb), qp.lb, -big)
        ub = np.where(np.isfinite(qp.ub), qp.ub, big)
        P, G, A = qp.P, qp.G, qp.A
        if solver not in qps.dense_solvers:  # sparse-only backends (clarabel, osqp)
            import scipy.sparse as sp

            P = sp.csc_matrix(P)
            G = None if G is None else sp.csc_matrix(G)
            A = None if A is None else sp.csc_matrix(A)
        problem = qps.Problem(P, qp.q, G, qp.h, A, qp.b, lb, ub)
        try:
            sol = qps.solve_problem(problem, solver=solver, **opts)
        except Exception:  # any backend failure is reported as a status, not raised
            return None, "error", None
        if not sol.found or sol.x is None:
            return None, "failed", None
        return np.asarray(sol.x, dtype=float), "solved", None


def _solve_exact(qp: CondensedQP, name: str) -> tuple[np.ndarray | None, str]:
    """Solve ``qp`` with an exact active-set solver through its own API: (z or None, status).

    DAQP (``daqp.solve``, its first n constraint rows are the variable bounds) at the same
    tolerances as through qpsolvers (primal 1e-10, dual 1e-12); quadprog (``solve_qp``: minimize
    ½xᵀGx − aᵀx subject to Cᵀx ≥ b, equality columns first) with the bounds written as rows.
    Calling them directly instead of through :mod:`qpsolvers` halves the call overhead and keeps
    qpsolvers (and every backend it imports) out of the controllers' path.
    """
    n = qp.n
    G = np.zeros((0, n)) if qp.G is None else qp.G
    h = np.zeros(0) if qp.h is None else qp.h
    A = np.zeros((0, n)) if qp.A is None else qp.A
    b = np.zeros(0) if qp.b is None else qp.b
    try:
        if name == "daqp":
            from ctypes import c_int

            import daqp

            m, meq = G.shape[0], A.shape[0]
            upper = np.concatenate([np.minimum(qp.ub, _NO_BOUND), h, b])
            lower = np.concatenate([np.maximum(qp.lb, -_NO_BOUND), np.full(m, -_NO_BOUND), b])
            sense = np.zeros(n + m + meq, dtype=c_int)
            sense[n + m :] = 5  # equality rows: active and immutable
            x, _, flag, _ = daqp.solve(
                qp.P, qp.q, np.vstack([G, A]), upper, lower, sense,
                primal_tol=1e-10, dual_tol=1e-12,
            )  # fmt: skip
            return (np.asarray(x, dtype=float), "solved") if flag > 0 else (None, "failed")
        import quadprog

        lo, hi = np.isfinite(qp.lb), np.isfinite(qp.ub)
        eye = np.eye(n)
        C = np.vstack([A, -G, eye[lo], -eye[hi]]).T
        rhs = np.concatenate([b, -h, qp.lb[lo], -qp.ub[hi]])
        x = quadprog.solve_qp(0.5 * (qp.P + qp.P.T), -qp.q, C, rhs, A.shape[0])[0]
        return np.asarray(x, dtype=float), "solved"
    except ValueError:  # quadprog: "constraints are inconsistent" / "matrix G is not PD"
        return None, "failed"
    except Exception:  # any other backend failure is reported as a status, not raised
        return None, "error"
