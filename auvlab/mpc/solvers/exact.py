"""The exact fallbacks: active-set QP solvers (DAQP, quadprog) driven through their own APIs.

Exact up to round-off, they answer when ProxQP fails or its answer cannot be certified
(:class:`~auvlab.mpc.solvers.QPSolver` ``fallback=``). Calling them directly instead of through
:mod:`qpsolvers` halves the call overhead and keeps qpsolvers (and every backend it imports) out
of the controllers' path. On large QPs (:data:`SCREEN_MIN_SIZE`) DAQP is given the rows as
they are found violated, which gives the same minimizer at a fraction of the cost
(:func:`solve_exact_dual`).
"""

from __future__ import annotations

import numpy as np

from ..qp import CondensedQP

__all__ = ["EXACT_BACKENDS", "solve_exact_dual"]

EXACT_BACKENDS = ("daqp", "quadprog")
"""Active-set solvers (exact up to round-off), driven through their own APIs: valid fallbacks."""

_NO_BOUND = 1e30
"""DAQP's "no bound" (its own convention for an infinite side)."""


SCREEN_MIN_SIZE = 20_000
"""From this many entries of ``G`` (rows × variables; Np = Nc ≥ 40 on the paper's loop), DAQP
solves with screened rows (:func:`solve_exact_dual`)."""

_SCREEN_ROUNDS = 8
"""Rounds of row screening before DAQP gets every row at once."""

_ACTIVE, _LOWER = 1, 2
"""DAQP's constraint flags (``sense``): in the working set; at its lower side."""

_PRIMAL_TOL = 1e-10
"""DAQP's primal tolerance (as through qpsolvers); also the violation that brings a row in."""


def solve_exact_dual(
    qp: CondensedQP, name: str, *, screen: bool | None = None
) -> tuple[np.ndarray | None, str, tuple[np.ndarray, np.ndarray] | None, int | None]:
    """Solve ``qp`` with an exact active-set solver through its own API, with the multipliers.

    DAQP (``daqp.solve``, its first n constraint rows are the variable bounds) at the same
    tolerances as through qpsolvers (primal 1e-10, dual 1e-12); quadprog (``solve_qp``: minimize
    ½xᵀGx − aᵀx subject to Cᵀx ≥ b, equality columns first) with the bounds written as rows.
    Never raises for a solver failure: the status is "failed" or "error".

    Parameters
    ----------
    qp : CondensedQP
    name : {"daqp", "quadprog"}
    screen : bool or None, default None
        DAQP only: solve with a subset of the rows ``G z <= h`` and add the violated ones until
        none is (see Notes). None: screen from :data:`SCREEN_MIN_SIZE` entries of ``G``, without
        equality rows.

    Returns
    -------
    tuple
        (z or None, status, (lam_in, lam_box) or None, iterations or None). ``lam_in`` (m,) are
        the multipliers of the rows ``G z <= h`` (>= 0), ``lam_box`` (n,) those of the bounds,
        > 0 where the upper bound is active and < 0 where the lower one is (ProxQP's
        convention, so that they can seed its workspace: :meth:`ProxQP.seed`). None with
        equality rows or without a solution. With screening the iterations are summed over the
        rounds.

    Notes
    -----
    DAQP's set-up and each of its iterations cost in proportion to the rows it holds, and on a
    long horizon only a few of the state and input rows are active (6 of 1,120 at the first QP
    of Np = 160). Screening starts from the rows violated at the bounds-clipped unconstrained
    minimizer, solves, adds every row the answer violates by more than DAQP's primal tolerance,
    and repeats. The answer it returns satisfies every row and is the exact minimizer of a QP
    whose feasible set contains the full one, so it is the full QP's minimizer (the rows left
    out get zero multipliers); an infeasible QP stays infeasible. After
    ``_SCREEN_ROUNDS`` rounds the remaining rows are all added. Measured in
    ``docs/design/solver.md``.
    """
    n = qp.n
    G = np.zeros((0, n)) if qp.G is None else qp.G
    h = np.zeros(0) if qp.h is None else qp.h
    A = np.zeros((0, n)) if qp.A is None else qp.A
    b = np.zeros(0) if qp.b is None else qp.b
    m, meq = G.shape[0], A.shape[0]
    try:
        if name == "daqp":
            if screen is None:
                screen = meq == 0 and m * n >= SCREEN_MIN_SIZE
            if screen and meq == 0 and m:
                return _daqp_screened(qp, G, h)
            x, lam, flag, iters = _daqp(qp, np.vstack([G, A]) if meq else G, h, b)
            if flag <= 0:
                return None, "failed", None, None
            duals = (lam[n : n + m], lam[:n]) if meq == 0 and lam.shape == (n + m,) else None
            return x, "solved", duals, iters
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


def _daqp(
    qp: CondensedQP,
    rows: np.ndarray,
    h: np.ndarray,
    b: np.ndarray,
    working: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, int, int]:
    """DAQP on ``qp``'s bounds and ``rows`` (inequalities ``h``, then equalities ``b``).

    ``working``: DAQP's flags of the bounds and inequality rows (n + m,) to start from (the
    constraints flagged ``_ACTIVE`` form its initial working set), else an empty one.
    Returns (x, lam, exit flag, iterations): lam has the bounds' multipliers first.
    """
    import daqp

    n, m, meq = qp.n, h.shape[0], b.shape[0]
    upper = np.concatenate([np.minimum(qp.ub, _NO_BOUND), h, b])
    lower = np.concatenate([np.maximum(qp.lb, -_NO_BOUND), np.full(m, -_NO_BOUND), b])
    sense = np.zeros(n + m + meq, dtype=np.intc)  # C int (dtype=ctypes.c_int: 3 µs more)
    if working is not None:
        sense[: n + m] = working
    sense[n + m :] = 5  # equality rows: active and immutable
    x, _, flag, info = daqp.solve(
        qp.P, qp.q, rows, upper, lower, sense, primal_tol=_PRIMAL_TOL, dual_tol=1e-12
    )
    lam = np.asarray(info["lam"], dtype=float)
    return np.asarray(x, dtype=float), lam, int(flag), int(info["iterations"])


def _daqp_screened(
    qp: CondensedQP, G: np.ndarray, h: np.ndarray
) -> tuple[np.ndarray | None, str, tuple[np.ndarray, np.ndarray] | None, int | None]:
    """:func:`solve_exact_dual` with DAQP on screened rows (its Notes)."""
    n, m = qp.n, G.shape[0]
    try:
        z0 = np.linalg.solve(qp.P, -qp.q)
    except np.linalg.LinAlgError:
        z0 = np.zeros(n)
    z0 = np.clip(z0, qp.lb, qp.ub)
    empty = np.zeros(0)
    keep = np.flatnonzero(G @ z0 - h > _PRIMAL_TOL) if np.isfinite(z0).all() else empty
    keep = keep.astype(np.intp)
    iterations = rounds = 0
    working = None
    while True:
        x, lam, flag, iters = _daqp(qp, G[keep], h[keep], empty, working)
        if flag <= 0 and working is not None:  # not from that working set: from an empty one
            iterations += iters
            x, lam, flag, iters = _daqp(qp, G[keep], h[keep], empty)
        iterations += iters
        rounds += 1
        if flag <= 0:
            return None, "failed", None, None
        new = np.setdiff1d(np.flatnonzero(G @ x - h > _PRIMAL_TOL), keep, assume_unique=True)
        if new.size == 0:  # (always so once every row is kept)
            lam_in = np.zeros(m)
            lam_in[keep] = lam[n:]
            return x, "solved", (lam_in, lam[:n].copy()), iterations
        grown = np.arange(m) if rounds == _SCREEN_ROUNDS else np.union1d(keep, new)
        working = _working_set(lam, keep, grown, n) if _HOT_ROUNDS else None
        keep = grown


_HOT_ROUNDS = True
"""Start each screening round after the first from the working set the round before ended
with (its constraints with a non-zero multiplier; the rows added are outside it), instead of an
empty one: a second round of the first QP at Np = Nc = 160 then took 8 DAQP iterations instead
of 162 (its first 155), the same answer to 2e-14; the solve 15 % faster (28 against 33 ms: DAQP's
set-up still adds the working set's ~150 constraints one by one)."""


def _working_set(lam: np.ndarray, keep: np.ndarray, grown: np.ndarray, n: int) -> np.ndarray:
    """DAQP's flags on the bounds and the rows ``grown`` for the active set of a round.

    ``lam`` are that round's multipliers (bounds first: > 0 upper side, < 0 lower side; then
    the rows ``keep``, a subset of ``grown``, both sorted).
    """
    working = np.zeros(n + grown.size, dtype=np.intc)
    box = lam[:n]
    working[:n][box > 0] = _ACTIVE
    working[:n][box < 0] = _ACTIVE | _LOWER
    rows = keep[lam[n:] > 0]
    working[n + np.searchsorted(grown, rows)] = _ACTIVE
    return working
