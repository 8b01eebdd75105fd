"""The exact fallbacks: active-set QP solvers (DAQP, quadprog) driven through their own APIs.

Exact up to round-off, they answer when ProxQP fails or its answer cannot be certified
(:class:`~auvlab.mpc.solvers.QPSolver` ``fallback=``). Calling them directly instead of through
:mod:`qpsolvers` halves the call overhead and keeps qpsolvers (and every backend it imports) out
of the controllers' path.
"""

from __future__ import annotations

import numpy as np

from ..qp import CondensedQP

__all__ = ["EXACT_BACKENDS", "solve_exact_dual"]

EXACT_BACKENDS = ("daqp", "quadprog")
"""Active-set solvers (exact up to round-off), driven through their own APIs: valid fallbacks."""

_NO_BOUND = 1e30
"""DAQP's "no bound" (its own convention for an infinite side)."""


def solve_exact_dual(
    qp: CondensedQP, name: str
) -> tuple[np.ndarray | None, str, tuple[np.ndarray, np.ndarray] | None, int | None]:
    """Solve ``qp`` with an exact active-set solver through its own API, with the multipliers.

    DAQP (``daqp.solve``, its first n constraint rows are the variable bounds) at the same
    tolerances as through qpsolvers (primal 1e-10, dual 1e-12); quadprog (``solve_qp``: minimize
    ½xᵀGx − aᵀx subject to Cᵀx ≥ b, equality columns first) with the bounds written as rows.
    Never raises for a solver failure: the status is "failed" or "error".

    Returns (z or None, status, (lam_in, lam_box) or None, iterations or None).

    ``lam_in`` (m,) are those of the rows ``G z <= h`` (>= 0), ``lam_box`` (n,) those of the
    bounds, > 0 where the upper bound is active and < 0 where the lower one is (ProxQP's
    convention, so that they can seed its workspace: :meth:`ProxQP.seed`). None with equality
    rows or without a solution.
    """
    n = qp.n
    G = np.zeros((0, n)) if qp.G is None else qp.G
    h = np.zeros(0) if qp.h is None else qp.h
    A = np.zeros((0, n)) if qp.A is None else qp.A
    b = np.zeros(0) if qp.b is None else qp.b
    m, meq = G.shape[0], A.shape[0]
    try:
        if name == "daqp":
            from ctypes import c_int

            import daqp

            upper = np.concatenate([np.minimum(qp.ub, _NO_BOUND), h, b])
            lower = np.concatenate([np.maximum(qp.lb, -_NO_BOUND), np.full(m, -_NO_BOUND), b])
            sense = np.zeros(n + m + meq, dtype=c_int)
            sense[n + m :] = 5  # equality rows: active and immutable
            x, _, flag, info = daqp.solve(
                qp.P, qp.q, np.vstack([G, A]), upper, lower, sense,
                primal_tol=1e-10, dual_tol=1e-12,
            )  # fmt: skip
            if flag <= 0:
                return None, "failed", None, None
            lam = np.asarray(info["lam"], dtype=float)
            duals = (lam[n : n + m], lam[:n]) if meq == 0 and lam.shape == (n + m,) else None
            return np.asarray(x, dtype=float), "solved", duals, int(info["iterations"])
        import quadprog

        lo, hi = np.isfinite(qp.lb), np.isfinite(qp.ub)
        eye = np.eye(n)
        C = np.vstack([A, -G, eye[lo], -eye[hi]]).T
        rhs = np.concatenate([b, -h, qp.lb[lo], -qp.ub[hi]])
        out = quadprog.solve_qp(0.5 * (qp.P + qp.P.T), -qp.q, C, rhs, meq)
        x, lagr, iters = out[0], np.asarray(out[4], dtype=float), int(out[3][0])
        duals = None
        if meq == 0:
            lam_box = np.zeros(n)
            n_lo = int(lo.sum())
            lam_box[lo] -= lagr[m : m + n_lo]
            lam_box[hi] += lagr[m + n_lo :]
            duals = (lagr[:m].copy(), lam_box)
        return np.asarray(x, dtype=float), "solved", duals, iters
    except ValueError:  # quadprog: "constraints are inconsistent" / "matrix G is not PD"
        return None, "failed", None, None
    except Exception:  # any other backend failure is reported as a status, not raised
        return None, "error", None, None
