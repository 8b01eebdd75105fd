"""The exact-penalty check of soft output bounds, at run time.

With one slack s_j ≥ 0 per soft output j (scaled by its bound σ_j, :mod:`auvlab.mpc.qp`) and the
linear penalty ρ Σ_j s_j, the soft QP has the hard QP's solution whenever the hard QP is feasible
iff ρ exceeds the dual norm of the hard problem's multipliers: for each output, ρ > σ_j Σ_t λ_{j,t}
(the ℓ∞ dual of the ℓ1 penalty, summed over the horizon rows of that output; Fletcher 1987,
"Practical Methods of Optimization", sec. 14.3; Kerrigan & Maciejowski 2000, "Soft constraints
and exact penalty functions in model predictive control").

:func:`exact_penalty_check` evaluates it from a solution: the multipliers of the active rows come
from the stationarity condition (least squares on the active set), and

- an output with s_j = 0 has the margin m_j = 1 − σ_j Σ_t λ_{j,t} / ρ (≥ 0 at a KKT point; near 0:
  the penalty is barely exact there);
- an output with s_j > 0 is relaxed: either its hard bound is infeasible (the slack is needed) or
  ρ is too small. The check solves the QP with that output's slack fixed at 0 (the other slacks
  free) with DAQP to tell which.

Examples
--------
>>> import numpy as np
>>> from auvlab.mpc.qp import CondensedQP
>>> qp = CondensedQP(P=np.diag([2.0, 1.0]), q=np.array([-4.0, 10.0]), G=np.array([[1.0, -1.0]]),
...                  h=np.array([1.0]), A=None, b=None, lb=np.array([-10.0, 0.0]),
...                  ub=np.array([10.0, np.inf]), n_du=1, n_slack=1, scale=np.ones(1),
...                  constant=0.0)
>>> chk = exact_penalty_check(qp, np.array([1.0, 0.0]), np.array([0]), 10.0)
>>> chk.exact, round(chk.margin, 6)   # multiplier 2 of the bound z <= 1, ρ = 10: margin 0.8
(True, 0.8)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .qp import CondensedQP

__all__ = ["PenaltyCheck", "exact_penalty_check"]

_ACTIVE = 1e-7
"""A row (or variable bound) within this of its bound (physical units) counts as active."""


@dataclass(frozen=True)
class PenaltyCheck:
    """The outcome of :func:`exact_penalty_check`.

    Attributes
    ----------
    margin : float
        min over the outputs with zero slack of 1 − σ_j Σλ_j / ρ (1.0 when none is active).
    relaxed : tuple of int
        Outputs whose slack is positive.
    exact : bool
        False when a slack is positive although the hard QP is feasible (ρ too small).
    """

    margin: float
    relaxed: tuple[int, ...]
    exact: bool


def exact_penalty_check(
    qp: CondensedQP, z: np.ndarray, row_output: np.ndarray, penalty: float
) -> PenaltyCheck:
    """Check ρ against the multipliers of the soft rows at the solution ``z`` (module docs).

    Parameters
    ----------
    qp : CondensedQP
        The soft QP (slack columns after the moves).
    z : (n,) ndarray
        Its solution.
    row_output : (m_x,) ndarray of int
        For each of the last m_x rows of ``qp.G`` (the state rows), the soft output it bounds.
    penalty : float
        ρ.
    """
    nd, ns = qp.n_du, qp.n_slack
    if ns == 0 or qp.G is None or qp.h is None:
        return PenaltyCheck(1.0, (), True)
    s = np.asarray(z)[nd : nd + ns]
    relaxed = tuple(np.flatnonzero(s > 1e-9).tolist())
    G, h = qp.G, qp.h
    m_x = row_output.size
    first = G.shape[0] - m_x  # the soft (state) rows are the last m_x
    margin = 1.0
    # the multipliers only when a soft row is active (at every step: the state rows alone first)
    if m_x and bool((h[first:] - G[first:] @ z <= _ACTIVE).any()):
        slack_rows = np.arange(first, G.shape[0])
        active = np.flatnonzero(h - G @ z <= _ACTIVE)
        lb_act = np.flatnonzero(z - qp.lb <= _ACTIVE / np.maximum(qp._unit, 1e-300))
        ub_act = np.flatnonzero(qp.ub - z <= _ACTIVE / np.maximum(qp._unit, 1e-300))
        n = z.size
        cols = [G[active].T]
        if lb_act.size:
            cols.append(-np.eye(n)[:, lb_act])
        if ub_act.size:
            cols.append(np.eye(n)[:, ub_act])
        J = np.hstack(cols)
        grad = qp.P @ z + qp.q
        mult = np.linalg.lstsq(J, -grad, rcond=None)[0]
        lam = np.zeros(G.shape[0])
        lam[active] = mult[: active.size]
        lam_x = lam[slack_rows]
        for j in range(ns):
            if j in relaxed:
                continue
            rows = row_output == j
            sig = -G[slack_rows[rows], nd + j]
            dual = float(np.sum(sig * lam_x[rows]))
            margin = min(margin, 1.0 - dual / penalty)
    exact = not any(_hard_feasible(qp, j) for j in relaxed)
    return PenaltyCheck(margin, relaxed, exact)


def _hard_feasible(qp: CondensedQP, j: int) -> bool:
    """Whether the QP stays feasible with output j's slack fixed at zero (the others free)."""
    import qpsolvers

    ub = qp.ub.copy()
    ub[qp.n_du + j] = 0.0
    ub = np.where(np.isfinite(ub), ub, 1e20)
    lb = np.where(np.isfinite(qp.lb), qp.lb, -1e20)
    try:
        z = qpsolvers.solve_qp(qp.P, qp.q, G=qp.G, h=qp.h, lb=lb, ub=ub, solver="daqp")
    except Exception:  # a backend error: undecided, report the slack as needed
        return False
    if z is None:
        return False
    return bool(float((qp.G @ z - qp.h).max(initial=0.0)) <= 1e-7)
