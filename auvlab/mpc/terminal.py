"""The terminal cost that completes the Δu-MPC cost: the DARE of the Δu-augmented model.

**Terminal cost** (:func:`delta_u_terminal_cost`). The MPC cost (15) sums (x_i − x_s)ᵀQ(x_i − x_s)
over i = 1 … Np and Δu_jᵀRΔu_j over j = 0 … Nc−1. Its state is really

    z = [x − x_s; u_{−1} − u_s],   z⁺ = [[F, G], [0, I]] z + [G; I] Δu,

with stage cost zᵀ blkdiag(Q, 0) z + ΔuᵀRΔu. The terminal weight that completes this cost is
the DARE solution P_z of (A_z, B_z, blkdiag(Q, 0), R) on z_Np = [x_Np − x_s; u_{Np−1} − u_s]:
then, by dynamic programming, with Nc = Np and no constraint active the MPC's plan is the
infinite-horizon LQR's, Δu_j = −K z_j, for **every** Np ≥ 1. A DARE on (F, G) with R on the input
deviation (the old ``P="dare"``) completes a different cost.

The DARE is solved on the **cost-relevant subspace** (:func:`cost_relevant_states`): the weighted
states and every state that influences them through F. The others (for the AUV: x, y, z and ψ,
which no force depends on and Q does not weight) cannot change the cost; on the full state they
are unweighted integrators that (n, δ_s) cannot stabilize, and the DARE has no solution. Their
rows and columns of P_z are zero, which is exact: they never enter the cost.

Examples
--------
>>> import numpy as np
>>> tc = delta_u_terminal_cost([[0.9]], [[0.1]], [[1.0]], [[0.01]])
>>> tc.P.shape, tc.K.shape
((2, 2), (1, 2))
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from .._validation import as_matrix, as_vector, check_indices, weight_matrix
from ..exceptions import ConfigurationError, SolverError

__all__ = ["TerminalCost", "cost_relevant_states", "delta_u_terminal_cost", "terminal_cost_terms"]


# ---------------------------------------------------------------------------------------------
# Terminal cost


def cost_relevant_states(F: ArrayLike, Q: ArrayLike) -> np.ndarray:
    """Indices of the weighted states and of every state that influences them through F.

    Parameters
    ----------
    F : (nx, nx) array_like
        Discrete state matrix.
    Q : (nx, nx) array_like
        State weight.

    Returns
    -------
    (k,) ndarray of int
        Sorted; rows of F in this set depend only on columns in it (it is closed).

    Examples
    --------
    >>> F = [[1.0, 0.5, 0.0], [0.0, 0.9, 0.0], [0.0, 0.1, 1.0]]   # x0, x2 integrate x1
    >>> cost_relevant_states(F, [[0, 0, 0], [0, 1, 0], [0, 0, 0]]).tolist()
    [1]
    """
    Fm = as_matrix(F, "F", (None, None))
    nx = Fm.shape[0]
    Qm = as_matrix(Q, "Q", (nx, nx))
    tol = 1e-12 * max(1.0, float(np.abs(Fm).max()))
    inside = np.any(Qm != 0, axis=0) | np.any(Qm != 0, axis=1)
    pattern = np.abs(Fm) > tol
    while True:
        grown = inside | np.any(pattern[inside], axis=0)
        if np.array_equal(grown, inside):
            return np.flatnonzero(inside)
        inside = grown


@dataclass(frozen=True)
class TerminalCost:
    """The DARE terminal weight of the Δu-augmented model and its LQR gain.

    Attributes
    ----------
    P : (nx + nu, nx + nu) ndarray
        Weight on z_Np = [x_Np − x_s; u_{Np−1} − u_s] (zero outside the cost-relevant states).
    K : (nu, nx + nu) ndarray
        Infinite-horizon LQR gain of the augmented model: Δu = −K z.
    index : (k,) ndarray of int
        The cost-relevant states the DARE was solved on.
    """

    P: np.ndarray
    K: np.ndarray
    index: np.ndarray

    @property
    def Pxx(self) -> np.ndarray:
        """The (nx, nx) state block of :attr:`P`."""
        nx = self.P.shape[0] - self.K.shape[0]
        return self.P[:nx, :nx]


def delta_u_terminal_cost(
    F: ArrayLike,
    G: ArrayLike,
    Q: ArrayLike,
    R: ArrayLike,
    *,
    index: Sequence[int] | None = None,
) -> TerminalCost:
    """DARE of ``z⁺ = [[F, G], [0, I]] z + [G; I] Δu`` with weights blkdiag(Q, 0) and R.

    Parameters
    ----------
    F : (nx, nx) array_like
    G : (nx, nu) array_like
        Discrete model.
    Q : (nx, nx) array_like
        The stage cost's state weight; R : (nu, nu) array_like, its move weight.
    index : sequence of int, optional
        Solve on these states (default :func:`cost_relevant_states`).

    Returns
    -------
    TerminalCost

    Raises
    ------
    SolverError
        The augmented pair has no stabilizing DARE solution (not stabilizable on the
        cost-relevant states, or a weighted mode that no input reaches on the unit circle).
    """
    Fm = as_matrix(F, "F", (None, None))
    nx = Fm.shape[0]
    Gm = as_matrix(G, "G", (nx, None))
    nu = Gm.shape[1]
    Qm = weight_matrix(Q, "Q", nx)
    Rm = weight_matrix(R, "R", nu)
    if np.linalg.eigvalsh(Rm).min() <= 0:
        raise ConfigurationError("R: expected a positive definite move weight")
    sub = cost_relevant_states(Fm, Qm) if index is None else check_indices(index, nx, "index")
    k = sub.size
    Az = np.zeros((k + nu, k + nu))
    Az[:k, :k] = Fm[np.ix_(sub, sub)]
    Az[:k, k:] = Gm[sub]
    Az[k:, k:] = np.eye(nu)
    Bz = np.vstack([Gm[sub], np.eye(nu)])
    Qz = np.zeros((k + nu, k + nu))
    Qz[:k, :k] = Qm[np.ix_(sub, sub)]
    Pz = _dare_doubling(Az, Bz, Qz, Rm)
    if Pz is None:  # no convergence: the Schur method, which also diagnoses why
        try:
            Pz = scipy.linalg.solve_discrete_are(Az, Bz, Qz, Rm)
        except (np.linalg.LinAlgError, ValueError) as exc:
            raise SolverError(
                "delta_u_terminal_cost: the Δu-augmented model has no stabilizing DARE solution "
                f"on states {sub.tolist()} ({type(exc).__name__}); is (F, G) stabilizable there?"
            ) from None
    Pz = 0.5 * (Pz + Pz.T)
    Kz = np.linalg.solve(Rm + Bz.T @ Pz @ Bz, Bz.T @ Pz @ Az)
    if not np.all(np.isfinite(Pz)) or np.abs(np.linalg.eigvals(Az - Bz @ Kz)).max() >= 1.0:
        raise SolverError("delta_u_terminal_cost: the DARE solution is not stabilizing")
    full = np.concatenate([sub, nx + np.arange(nu)])
    P = np.zeros((nx + nu, nx + nu))
    P[np.ix_(full, full)] = Pz
    K = np.zeros((nu, nx + nu))
    K[:, full] = Kz
    return TerminalCost(P=P, K=K, index=sub)


def _dare_doubling(
    A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, max_iter: int = 60
) -> np.ndarray | None:
    """Stabilizing DARE solution by the structure-preserving doubling algorithm, or None.

    Chu, Fan, Lin & Wang (2004), "Structure-preserving algorithms for periodic discrete-time
    algebraic Riccati equations", Int. J. Control 77(8): with A_0 = A, G_0 = B R⁻¹ Bᵀ, H_0 = Q,

        W = I + G_k H_k,  A_{k+1} = A_k W⁻¹ A_k,  G_{k+1} = G_k + A_k W⁻¹ G_k A_kᵀ,
        H_{k+1} = H_k + A_kᵀ H_k W⁻¹ A_k,

    H_k converges quadratically to the stabilizing solution (the number of steps grows only
    with log log of the closed loop's slowest mode). About ten times faster than the Schur
    method of ``scipy.linalg.solve_discrete_are`` on the AUV's 10-state augmented model; the
    answer is accepted only if its Riccati residual is at round-off level.
    """
    n = A.shape[0]
    I = np.eye(n)
    Ak, Gk, Hk = A.copy(), B @ np.linalg.solve(R, B.T), Q.copy()
    with np.errstate(over="ignore", invalid="ignore"):
        return _doubling_steps(A, B, Q, R, Ak, Gk, Hk, I, max_iter)


def _doubling_steps(
    A: np.ndarray,
    B: np.ndarray,
    Q: np.ndarray,
    R: np.ndarray,
    Ak: np.ndarray,
    Gk: np.ndarray,
    Hk: np.ndarray,
    I: np.ndarray,
    max_iter: int,
) -> np.ndarray | None:
    for _ in range(max_iter):
        W = I + Gk @ Hk
        try:
            WA = np.linalg.solve(W, Ak)
            WG = np.linalg.solve(W, Gk)
        except np.linalg.LinAlgError:
            return None
        H_new = Hk + Ak.T @ Hk @ WA
        Gk = Gk + Ak @ WG @ Ak.T
        Ak = Ak @ WA
        done = np.abs(H_new - Hk).max() <= 1e-14 * max(1.0, float(np.abs(H_new).max()))
        Hk = 0.5 * (H_new + H_new.T)
        if not np.all(np.isfinite(Hk)):
            return None
        if done:
            break
    BtP = B.T @ Hk
    if not np.all(np.isfinite(BtP)):
        return None
    res = A.T @ Hk @ A - Hk + Q - (BtP @ A).T @ np.linalg.solve(R + BtP @ B, BtP @ A)
    if np.abs(res).max() > 1e-9 * max(1.0, float(np.abs(Hk).max())):
        return None
    return Hk


def terminal_cost_terms(
    S_last: ArrayLike, e_x: ArrayLike, e_u: ArrayLike, P: ArrayLike, Nc: int
) -> tuple[np.ndarray, np.ndarray, float]:
    """The terminal cost z_Npᵀ P z_Np as a quadratic in the stacked moves ΔU.

    Parameters
    ----------
    S_last : (nx, Nc·nu) array_like
        Sensitivity of x_Np to ΔU (the last nx rows of the prediction's S).
    e_x : (nx,) array_like
        x_Np − x_s with ΔU = 0 (the free response minus the target).
    e_u : (nu,) array_like
        u_{−1} − u_s.
    P : (nx + nu, nx + nu) array_like
        :attr:`TerminalCost.P`.
    Nc : int
        Control horizon (u_{Np−1} = u_{−1} + Σ_j Δu_j).

    Returns
    -------
    H : (Nc·nu, Nc·nu) ndarray
    g : (Nc·nu,) ndarray
    c : float
        ``z_Npᵀ P z_Np = ΔUᵀ H ΔU + 2 gᵀ ΔU + c``.
    """
    ex = as_vector(e_x, "e_x")
    eu = as_vector(e_u, "e_u")
    nx, nu = ex.size, eu.size
    S = as_matrix(S_last, "S_last", (nx, Nc * nu))
    Pm = as_matrix(P, "P", (nx + nu, nx + nu))
    M = np.vstack([S, np.tile(np.eye(nu), (1, Nc))])
    e = np.concatenate([ex, eu])
    PM = Pm @ M
    return M.T @ PM, PM.T @ e, float(e @ Pm @ e)
