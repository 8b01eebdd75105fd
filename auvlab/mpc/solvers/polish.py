"""Certifying an approximate QP answer: solve its guessed active set exactly, check the KKT signs.

:func:`polish` is what makes :class:`~auvlab.mpc.solvers.QPSolver`'s ProxQP answers exact: ProxQP's
multipliers name the active constraints, one KKT system gives the minimizer on them, and the
primal and dual sign checks certify it (or reject the guess).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg.lapack import dgesv

from ..qp import CondensedQP

__all__ = ["polish", "polish_with_duals"]


def polish(
    qp: CondensedQP,
    lam_in: np.ndarray,
    lam_box: np.ndarray,
    *,
    tol: float = 1e-9,
) -> np.ndarray | None:
    r"""The exact minimizer for the active set guessed from multipliers, if it certifies.

    Parameters
    ----------
    qp : CondensedQP
        Without equality rows (``qp.A is None``).
    lam_in : (m,) ndarray
        Approximate multipliers of the rows ``G z <= h`` (> 0: active).
    lam_box : (n,) ndarray
        Approximate multipliers of ``lb <= z <= ub`` (> 0: upper bound active, < 0: lower).
    tol : float
        Relative tolerance of the certificate (primal, dual and KKT residuals).

    Returns
    -------
    (n,) ndarray or None
        The solution, or None when the guess does not certify (wrong or degenerate active set).

    Notes
    -----
    With the active rows ``G_A`` and the variables ``F`` fixed at an active bound (value v),
    solve the equality-constrained KKT system in the free variables f,

    .. math:: \begin{bmatrix} P_{ff} & G_{Af}^T \\ G_{Af} & 0 \end{bmatrix}
              \begin{bmatrix} z_f \\ λ_A \end{bmatrix} =
              \begin{bmatrix} -q_f - P_{fF} v \\ h_A - G_{AF} v \end{bmatrix},

    then accept z if ``G z <= h`` and ``lb <= z <= ub`` (to ``tol`` relative to each row's size),
    ``λ_A >= 0`` and the bound multipliers ``−(P z + q + G_Aᵀ λ_A)_F`` have the right sign (to
    ``tol`` relative to the multipliers' size). These are the KKT conditions, so for a strictly
    convex QP the accepted z is its unique minimizer, whatever the accuracy of the multipliers
    the guess came from. This is OSQP's "solution polishing" (Stellato et al. 2020, "OSQP: an
    operator splitting solver for quadratic programs", Math. Prog. Comp. 12, sec. 4), used here
    as a certificate.

    Examples
    --------
    >>> import numpy as np
    >>> from auvlab.mpc import CondensedQP
    >>> qp = CondensedQP(P=np.eye(1), q=np.array([-2.0]), G=None, h=None, A=None, b=None,
    ...                  lb=np.array([-1.0]), ub=np.array([1.0]), n_du=1, n_slack=0,
    ...                  scale=np.ones(1))
    >>> polish(qp, np.zeros(0), np.array([0.9]))   # upper bound active: z = 1
    array([1.])
    >>> polish(qp, np.zeros(0), np.array([0.0])) is None   # interior guess z = 2 breaks ub
    True
    """
    out = polish_with_duals(qp, lam_in, lam_box, tol=tol)
    return None if out is None else out[0]


def polish_with_duals(
    qp: CondensedQP,
    lam_in: np.ndarray,
    lam_box: np.ndarray,
    *,
    tol: float = 1e-9,
) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """:func:`polish`, with the multipliers that certify the answer: ``(z, lam_in, lam_box)``.

    ``lam_in`` (m,) >= 0 for the rows, ``lam_box`` (n,) > 0 at an upper bound and < 0 at a
    lower one (ProxQP's convention, as the exact backends return them for a seed). None when the
    guess does not certify.
    """
    P, q, lb, ub = qp.P, qp.q, qp.lb, qp.ub
    n = q.shape[0]
    # Fewest numpy calls: this runs at every MPC step, where each call costs about a microsecond.
    thr_box = 1e-10 * max(1.0, float(np.abs(lam_box).max())) if n else 1e-10
    upper = (lam_box > thr_box) & (ub < np.inf)
    lower = (lam_box < -thr_box) & (lb > -np.inf)
    v = np.where(upper, ub, np.where(lower, lb, 0.0))  # the fixed values (0 on the free set)
    G, h = qp.G, qp.h
    if G is not None and h is not None and G.shape[0]:
        act = np.flatnonzero(lam_in > 1e-10 * max(1.0, float(lam_in.max())))
    else:
        G, h = np.zeros((0, n)), np.zeros(0)
        act = np.zeros(0, dtype=np.intp)
    GA = G[act]
    na = act.size
    free = np.flatnonzero(~(upper | lower))
    nf = free.size
    z = v
    lam = np.zeros(na)
    if nf:
        K = np.zeros((nf + na, nf + na))
        K[:nf, :nf] = P[free][:, free]
        GAf = GA[:, free]
        K[nf:, :nf] = GAf
        K[:nf, nf:] = GAf.T
        rhs = np.empty(nf + na)
        rhs[:nf] = -(q + P @ v)[free]
        rhs[nf:] = h[act] - GA @ v
        sol = _kkt_solve(K, rhs, tol)
        if sol is None:
            return None
        z = v.copy()
        z[free] = sol[:nf]
        lam = sol[nf:]
    elif na and (np.abs(GA @ z - h[act]) > tol * (1.0 + np.abs(h[act]))).any():
        return None
    grad = P @ z + q
    if na:
        grad += GA.T @ lam
    mu = np.where(upper, -grad, np.where(lower, grad, 0.0))  # bound multipliers, must be >= 0
    lam_max = float(np.abs(lam).max()) if na else 0.0
    scale_d = 1.0 + max(lam_max, float(np.abs(mu).max()), float(np.abs(q).max()))
    dtol = 1e-3 * tol * scale_d
    if (na and float(lam.min()) < -dtol) or float(mu.min()) < -dtol:
        # Degenerate active sets (a row and a bound pinning the same move) have many multiplier
        # splits; look for a non-negative one: min ‖Nᵀ y + P z + q‖, y >= 0 (NNLS).
        from scipy.optimize import nnls  # rare: not imported with auvlab

        N = np.vstack([GA, np.eye(n)[upper], -np.eye(n)[lower]])
        y, rnorm = nnls(N.T, -(P @ z + q))
        if rnorm > 1e-3 * tol * scale_d * np.sqrt(n):
            return None
        n_up = int(upper.sum())
        lam = y[:na]
        mu = np.zeros(n)
        mu[upper] = y[na : na + n_up]
        mu[lower] = y[na + n_up :]
    if G.shape[0] and float(((G @ z - h) / (1.0 + np.abs(h))).max()) > tol:
        return None
    b_unit = 1.0 + np.abs(np.where(ub < np.inf, ub, 0.0))
    if float(((z - ub) / b_unit).max()) > tol or float(((lb - z) / b_unit).max()) > tol:
        return None
    rows = np.zeros(G.shape[0])
    rows[act] = np.maximum(lam, 0.0)
    box = np.where(upper, np.maximum(mu, 0.0), np.where(lower, -np.maximum(mu, 0.0), 0.0))
    return z, rows, box


def _kkt_solve(K: np.ndarray, rhs: np.ndarray, tol: float) -> np.ndarray | None:
    """Solve the KKT system; least squares when it is singular (dependent active rows)."""
    bound = tol * (1.0 + float(np.abs(rhs).max()))
    _, _, sol, info = dgesv(K, rhs)  # LAPACK directly: a third of np.linalg.solve's overhead
    if info == 0 and np.isfinite(sol).all() and float(np.abs(K @ sol - rhs).max()) <= bound:
        return sol
    sol = np.linalg.lstsq(K, rhs, rcond=None)[0]
    if not np.isfinite(sol).all() or float(np.abs(K @ sol - rhs).max()) > bound:
        return None  # inconsistent: the guessed active rows cannot all hold
    return sol
