"""Certifying an approximate QP answer: solve its guessed active set exactly, check the KKT signs.

:func:`polish` is what makes :class:`~auvlab.qp_solver.QPSolver`'s ProxQP answers exact: ProxQP's
multipliers name the active constraints, one KKT system gives the minimizer on them, and the
primal and dual sign checks certify it (or reject the guess).
"""

from __future__ import annotations

import numpy as np
import scipy.optimize

from .qp import CondensedQP

__all__ = ["polish"]


def polish(
    qp: CondensedQP,
    lam_in: np.ndarray,
    lam_box: np.ndarray,
    *,
    tol: float = 1e-9,
) -> np.ndarray | None:
    """The exact minimizer for the active set guessed from multipliers, if it certifies.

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

    .. math:: \\begin{bmatrix} P_{ff} & G_{Af}^T \\\\ G_{Af} & 0 \\end{bmatrix}
              \\begin{bmatrix} z_f \\\\ λ_A \\end{bmatrix} =
              \\begin{bmatrix} -q_f - P_{fF} v \\\\ h_A - G_{AF} v \\end{bmatrix},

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
    >>> from auvlab.qp import CondensedQP
    >>> qp = CondensedQP(P=np.eye(1), q=np.array([-2.0]), G=None, h=None, A=None, b=None,
    ...                  lb=np.array([-1.0]), ub=np.array([1.0]), n_du=1, n_slack=0,
    ...                  scale=np.ones(1))
    >>> polish(qp, np.zeros(0), np.array([0.9]))   # upper bound active: z = 1
    array([1.])
    >>> polish(qp, np.zeros(0), np.array([0.0])) is None   # interior guess z = 2 breaks ub
    True
    """
    n = qp.n
    P, q, lb, ub = qp.P, qp.q, qp.lb, qp.ub
    thr_box = 1e-10 * max(1.0, float(np.max(np.abs(lam_box), initial=0.0)))
    upper = (lam_box > thr_box) & np.isfinite(ub)
    lower = (lam_box < -thr_box) & np.isfinite(lb)
    fixed = upper | lower
    free = ~fixed
    v = np.zeros(n)
    v[upper], v[lower] = ub[upper], lb[lower]
    if qp.G is not None and qp.G.shape[0]:
        G, h = qp.G, qp.h
        thr_in = 1e-10 * max(1.0, float(np.max(np.abs(lam_in), initial=0.0)))
        act = np.flatnonzero(lam_in > thr_in)
    else:
        G, h = np.zeros((0, n)), np.zeros(0)
        act = np.zeros(0, dtype=int)
    nf, na = int(free.sum()), act.size
    GA = G[act]
    z = v.copy()
    lam = np.zeros(na)
    if nf:
        Pf, GAf = P[free], GA[:, free]
        K = np.zeros((nf + na, nf + na))
        K[:nf, :nf] = Pf[:, free]
        K[nf:, :nf] = GAf
        K[:nf, nf:] = GAf.T
        rhs = np.concatenate([-q[free] - Pf @ v, h[act] - GA @ v])  # v = 0 on the free set
        sol = _kkt_solve(K, rhs, tol)
        if sol is None:
            return None
        z[free] = sol[:nf]
        lam = sol[nf:]
    elif na and np.any(np.abs(GA @ z - h[act]) > tol * (1.0 + np.abs(h[act]))):
        return None
    grad = P @ z + q + GA.T @ lam
    mu_up, mu_lo = -grad[upper], grad[lower]  # both must be >= 0
    scale_d = 1.0 + max(
        float(np.max(np.abs(lam), initial=0.0)),
        float(np.max(np.abs(grad[fixed]), initial=0.0)),
        float(np.max(np.abs(q), initial=0.0)),
    )
    dtol = 1e-3 * tol * scale_d
    if np.any(lam < -dtol) or np.any(mu_up < -dtol) or np.any(mu_lo < -dtol):
        # Degenerate active sets (a row and a bound pinning the same move) have many multiplier
        # splits; look for a non-negative one: min ‖Nᵀ y + P z + q‖, y >= 0 (NNLS).
        N = np.vstack([GA, np.eye(n)[upper], -np.eye(n)[lower]])
        _, rnorm = scipy.optimize.nnls(N.T, -(P @ z + q))
        if rnorm > 1e-3 * tol * scale_d * np.sqrt(n):
            return None
    ptol = tol * (1.0 + np.abs(h))
    if G.shape[0] and np.any(G @ z - h > ptol):
        return None
    btol = tol * (1.0 + np.abs(np.where(np.isfinite(ub), ub, 0.0)))
    if np.any(z - ub > btol) or np.any(lb - z > btol):
        return None
    return z


def _kkt_solve(K: np.ndarray, rhs: np.ndarray, tol: float) -> np.ndarray | None:
    """Solve the KKT system; least squares when it is singular (dependent active rows)."""
    bound = tol * (1.0 + float(np.max(np.abs(rhs), initial=0.0)))
    try:
        sol = np.linalg.solve(K, rhs)
        if np.all(np.isfinite(sol)) and np.max(np.abs(K @ sol - rhs), initial=0.0) <= bound:
            return sol
    except np.linalg.LinAlgError:
        pass
    sol = np.linalg.lstsq(K, rhs, rcond=None)[0]
    if not np.all(np.isfinite(sol)) or np.max(np.abs(K @ sol - rhs), initial=0.0) > bound:
        return None  # inconsistent: the guessed active rows cannot all hold
    return sol
