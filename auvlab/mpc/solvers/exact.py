"""The exact fallbacks: active-set QP solvers (DAQP, quadprog) driven through their own APIs.

Exact up to round-off, they answer when ProxQP fails or its answer cannot be certified
(:class:`~auvlab.mpc.solvers.QPSolver` ``fallback=``). Calling them directly instead of through
:mod:`qpsolvers` halves the call overhead and keeps qpsolvers (and every backend it imports) out
of the controllers' path. On large QPs (:data:`SCREEN_MIN_SIZE`) DAQP is given the rows as
they are found violated, which gives the same minimizer at a fraction of the cost
(:func:`solve_exact_dual`). On the cold-start route (:class:`~auvlab.mpc.solvers.QPSolver`
``cold_start="daqp"``), a QP from :data:`NEWTON_MIN_SIZE` entries first gets a few active-set
Newton iterations, whose answer is used only when the KKT certificate of
:func:`~auvlab.mpc.solvers.polish.polish_with_duals` accepts it (:func:`solve_newton`).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from ..qp import CondensedQP
from .polish import polish_with_duals

__all__ = [
    "EXACT_BACKENDS",
    "NEWTON_MIN_SIZE",
    "newton_applies",
    "solve_cold",
    "solve_exact_dual",
    "solve_newton",
]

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
    qp: CondensedQP,
    name: str,
    *,
    screen: bool | None = None,
    start: tuple[np.ndarray, np.ndarray] | None = None,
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
    start : (rows, working) or None
        DAQP only, screened: the first screen (sorted row indices) and DAQP's first working set
        (its flags on the bounds and those rows), as :func:`solve_newton` leaves them, instead
        of the rows violated at the bounds-clipped unconstrained minimizer and an empty set.
        Ignored without screening.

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
                return _daqp_screened(qp, G, h, start)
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


NEWTON_MIN_SIZE = 80_000
"""From this many entries of ``G`` (Np = Nc ≥ 80 on the paper's loop; no equality rows) the
cold-start route first runs active-set Newton iterations (:func:`solve_newton`). At Np = 40 they
converge on every cold QP of the loop but are no faster than screened DAQP (1.1 ms each)."""

_NEWTON_ITERATIONS = 6
"""Active-set Newton iterations at most before DAQP takes over from the last active set. On
cold QPs of the paper's loop at Np = Nc = 160 half to nearly all converge in 1-6 (depending on
the states); the others trade one row for one bound per iteration for 15 or more (a chain of
input rows giving way to rate bounds, stopped after two such iterations: :func:`_newton`),
which DAQP finishes faster."""


def newton_applies(qp: CondensedQP, name: str) -> bool:
    """Whether the cold-start route tries active-set Newton iterations on ``qp`` first.

    So it does with DAQP as its exact solver, rows ``G`` of at least :data:`NEWTON_MIN_SIZE`
    entries and no equality rows.
    """
    G = qp.G
    return (
        name == "daqp"
        and qp.A is None
        and G is not None
        and qp.h is not None
        and G.shape[0] > 0
        and G.size >= NEWTON_MIN_SIZE
    )


def solve_newton(
    qp: CondensedQP,
) -> tuple[
    tuple[np.ndarray, str, tuple[np.ndarray, np.ndarray], int] | None,
    tuple[np.ndarray, np.ndarray] | None,
    int,
]:
    """Active-set Newton iterations on ``qp``, certified: ``(answer, start, iterations)``.

    Up to ``_NEWTON_ITERATIONS`` primal-dual active-set iterations (:func:`_newton`). When the
    active set stops changing, :func:`~auvlab.mpc.solvers.polish.polish_with_duals` solves its
    KKT system again and checks every KKT condition (the certificate ProxQP's answers get):
    ``answer`` is then ``(z, "solved", (lam_in, lam_box), iterations)`` as
    :func:`solve_exact_dual` returns it. Otherwise ``answer`` is None and ``start`` is where
    DAQP may begin (``solve_exact_dual(..., start=start)``): the rows of the last active set
    and those its iterate violates, and its active constraints as DAQP's first working set
    (None when a factorization failed). Measured in ``docs/design/solver.md``.
    """
    assert qp.G is not None
    try:
        guess = _newton(qp, _NEWTON_ITERATIONS)
    except (np.linalg.LinAlgError, ValueError):  # P not positive definite, ...: DAQP decides
        guess = None
    if guess is None:
        return None, None, 0
    lam_in, lam_box, violated, converged, iters = guess
    if converged:
        cert = polish_with_duals(qp, lam_in, lam_box)
        if cert is not None:
            z, rows, box = cert
            return (z, "solved", (rows, box), iters), None, iters
    keep = np.union1d(np.flatnonzero(lam_in > 0), violated).astype(np.intp)
    working = _working_set(np.concatenate([lam_box, lam_in[keep]]), keep, keep, qp.n)
    return None, (keep, working), iters


def solve_cold(
    qp: CondensedQP, name: str
) -> tuple[np.ndarray | None, str, tuple[np.ndarray, np.ndarray] | None, int | None, str]:
    """The cold-start route's exact answer: Newton first where it applies, then ``name``.

    :func:`solve_newton` when :func:`newton_applies`, and :func:`solve_exact_dual` (from
    Newton's last active set) when Newton does not certify an answer. Returns the four values of
    :func:`solve_exact_dual` and the method that answered: "newton" or ``name``.
    """
    start = None
    spent = 0
    if newton_applies(qp, name):
        answer, start, spent = solve_newton(qp)
        if answer is not None:
            return (*answer, "newton")
    z, status, duals, iters = solve_exact_dual(qp, name, start=start)
    return z, status, duals, None if iters is None else iters + spent, name


def _newton(
    qp: CondensedQP, max_iter: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool, int] | None:
    """Primal-dual active-set iterations on ``qp`` (bounds and rows ``G z <= h``).

    From the minimizer of the cost clipped to the bounds, each iteration fixes the variables
    at the bounds of the current guess, solves the cost on the rest with the guessed rows as
    equalities (a Cholesky factor of the free block of P and one of the rows' Schur
    complement), and takes as the next guess every constraint whose multiplier plus violation
    is positive: bound i at its upper side when ``λ_i + (z_i − ub_i) > 0``, row j when
    ``μ_j + (G_j z − h_j) > 0`` (Hintermüller, Ito and Kunisch 2003, "The primal-dual active
    set strategy as a semismooth Newton method", SIAM J. Optim. 13(3)). Rows that are zero on
    the free variables are left out of a solve (their constraint is decided by the bounds).

    The iterations stop early, unconverged, when two running each trade one row of the guess
    for one bound: a chain of rows that gives way one per iteration (on the paper's first QP at
    Np = Nc = 160 the input rows of the propeller after step 104, 52 iterations to converge).

    Returns ``(lam_in, lam_box, violated, converged, iterations)`` of the last guess, in
    ProxQP's sign convention, with the rows that iterate violates; ``converged`` when the guess
    stopped changing (the caller certifies it), or None when a factorization fails.
    """
    P, q, G, h, lb, ub = qp.P, qp.q, qp.G, qp.h, qp.lb, qp.ub
    assert G is not None and h is not None
    n, m = q.size, h.size
    cho = scipy.linalg.cho_factor(P, lower=True, check_finite=False)
    z = scipy.linalg.cho_solve(cho, -q, check_finite=False)
    up, lo = z > ub, z < lb
    z = np.clip(z, lb, ub)
    r = G @ z - h
    rows = r > _PRIMAL_TOL
    mu = np.zeros(m)
    lam = np.zeros(n)
    crawled = False
    for it in range(1, max_iter + 1):
        fixed = up | lo
        free = ~fixed
        z = np.where(up, ub, np.where(lo, lb, 0.0))
        zb = z[fixed]
        rhs = -(q[free] + P[np.ix_(free, fixed)] @ zb)
        try:
            L = scipy.linalg.cholesky(P[np.ix_(free, free)], lower=True, check_finite=False)
        except np.linalg.LinAlgError:
            return None
        act = np.flatnonzero(rows)
        Gf = G[np.ix_(act, free)]
        if act.size:
            alive = np.abs(Gf).max(axis=1, initial=0.0) > 0.0
            act, Gf = act[alive], Gf[alive]
        mu = np.zeros(m)
        zf = scipy.linalg.cho_solve((L, True), rhs, check_finite=False)
        if act.size:
            Y = scipy.linalg.solve_triangular(L, Gf.T, lower=True, check_finite=False)
            b = Gf @ zf - (h[act] - G[np.ix_(act, fixed)] @ zb)
            S = Y.T @ Y
            try:
                mu_a = scipy.linalg.cho_solve(
                    scipy.linalg.cho_factor(S, lower=True, check_finite=False),
                    b,
                    check_finite=False,
                )
            except np.linalg.LinAlgError:  # dependent active rows: one of their multiplier sets
                mu_a = np.linalg.lstsq(S, b, rcond=None)[0]
            mu[act] = mu_a
            zf = scipy.linalg.cho_solve((L, True), rhs - Gf.T @ mu_a, check_finite=False)
        z[free] = zf
        grad = P @ z + q + G.T @ mu
        lam = np.where(fixed, -grad, 0.0)  # > 0 at an upper bound, < 0 at a lower one
        r = G @ z - h
        up2 = lam + (z - ub) > 0.0
        lo2 = (lam + (z - lb) < 0.0) & ~up2
        rows2 = mu + r > 0.0
        bounds_in = int(((up2 | lo2) & ~fixed).sum())
        bounds_changed = int((up2 != up).sum() + (lo2 != lo).sum())
        rows_changed = int((rows2 != rows).sum())
        if bounds_changed == 0 and rows_changed == 0:
            return mu, lam, np.flatnonzero(r > _PRIMAL_TOL), True, it
        # one bound in for one row out, twice running: a chain of rows giving way to bounds one
        # at a time (52 iterations on the paper's first QP at Np = 160), left to DAQP
        step = bounds_changed == bounds_in == 1 and rows_changed == int((rows & ~rows2).sum()) == 1
        if step and crawled:
            return mu, lam, np.flatnonzero(r > _PRIMAL_TOL), False, it
        crawled = step
        up, lo, rows = up2, lo2, rows2
    return mu, lam, np.flatnonzero(r > _PRIMAL_TOL), False, max_iter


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
    qp: CondensedQP,
    G: np.ndarray,
    h: np.ndarray,
    start: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray | None, str, tuple[np.ndarray, np.ndarray] | None, int | None]:
    """:func:`solve_exact_dual` with DAQP on screened rows (its Notes).

    ``start = (rows, working)``: the first screen (sorted row indices) and DAQP's flags on the
    bounds and those rows to start from (:func:`solve_cold`), instead of the rows violated at
    the clipped unconstrained minimizer and an empty working set.
    """
    n, m = qp.n, G.shape[0]
    empty = np.zeros(0)
    working: np.ndarray | None = None
    if start is not None:
        keep, working = start
    else:
        try:
            z0 = np.linalg.solve(qp.P, -qp.q)
        except np.linalg.LinAlgError:
            z0 = np.zeros(n)
        z0 = np.clip(z0, qp.lb, qp.ub)
        keep = np.flatnonzero(G @ z0 - h > _PRIMAL_TOL) if np.isfinite(z0).all() else empty
    keep = keep.astype(np.intp)
    iterations = rounds = 0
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
