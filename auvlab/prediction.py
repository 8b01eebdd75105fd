"""Prediction matrices for MPC: Wang's Δu-augmented model and the paper's eq. (14) state form.

Two equivalent ways to predict over a horizon of Np samples with Nc ≤ Np input moves
ΔU = [Δu_0; Δu_1; …; Δu_{Nc−1}] (time-major; Δu_j = 0 for j ≥ Nc, i.e. the input is held):

* **Wang (2009), ch. 1** — augment the model x_{k+1} = A x_k + B u_k, y_k = C x_k with the output,
  x_e = [Δx; y], so that the input enters as Δu (:func:`augment_delta_u`); then
  ``Y = F x_e + Φ ΔU`` (:func:`prediction_matrices`) and the unconstrained optimum is
  ``ΔU = (ΦᵀΦ + R̄)⁻¹ Φᵀ (R_s r − F x_e)`` (:func:`unconstrained_delta_u`,
  :func:`receding_horizon_gains`).
* **The paper's eq. (14)**, corrected (its blocks G·F^i must read F^i·G) and extended with the
  affine term h of a linearization away from equilibrium — states directly:
  ``X = Sx x_0 + Su u_{−1} + Sdu ΔU + c`` (:func:`state_prediction`).

All matrices are built by block recursion (the powers F^l by doubling, one matrix product per
doubling), never by separate matrix powers.
The function examples reproduce Wang's Example 1.2 (A = 0.8, B = 0.1, C = 1, Np = 10, Nc = 4).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike

from ._validation import (
    as_matrix,
    as_vector,
    check_finite_result,
    check_horizons,
    check_int,
    check_work_size,
    plain_system,
)
from .exceptions import ConfigurationError, DimensionError, SingularityError

__all__ = [
    "StatePrediction",
    "augment_delta_u",
    "move_prediction",
    "prediction_matrices",
    "prepare_move_prediction",
    "receding_horizon_gains",
    "state_prediction",
    "unconstrained_delta_u",
]


def _system(
    A: ArrayLike, B: ArrayLike, C: ArrayLike | None = None, names: tuple[str, str] = ("A", "B")
) -> tuple[np.ndarray, ...]:
    a, b = names
    Am = as_matrix(A, a)
    n = Am.shape[0]
    if Am.shape != (n, n):
        raise DimensionError(f"{a}: expected a square (n, n) matrix, got shape {Am.shape}")
    Bm = as_matrix(B, b, (n, None))
    if C is None:
        return Am, Bm
    return Am, Bm, as_matrix(C, "C", (None, n))


def augment_delta_u(
    A: ArrayLike, B: ArrayLike, C: ArrayLike
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Wang's augmented model with state x_e = [Δx; y] and input Δu.

    Parameters
    ----------
    A : (nx, nx) array_like
    B : (nx, nu) array_like
    C : (ny, nx) array_like
        Discrete model x_{k+1} = A x_k + B u_k, y_k = C x_k.

    Returns
    -------
    A_e : (nx+ny, nx+ny) ndarray
        [[A, 0], [C A, I]].
    B_e : (nx+ny, nu) ndarray
        [B; C B].
    C_e : (ny, nx+ny) ndarray
        [0, I].

    Notes
    -----
    Wang (2009), *Model Predictive Control System Design and Implementation Using MATLAB*, sec. 1.2,
    eq. (1.4). The augmented model has ny integrators (eigenvalues 1), which give offset-free
    tracking of constant references.

    Examples
    --------
    >>> import auvlab as auv
    >>> Ae, Be, Ce = auv.augment_delta_u([[0.8]], [[0.1]], [[1.0]])
    >>> Ae.tolist(), Be.ravel().tolist(), Ce.tolist()
    ([[0.8, 0.0], [0.8, 1.0]], [0.1, 0.1], [[0.0, 1.0]])
    """
    Am, Bm, Cm = _system(A, B, C)
    nx, ny = Am.shape[0], Cm.shape[0]
    A_e = np.block([[Am, np.zeros((nx, ny))], [Cm @ Am, np.eye(ny)]])
    B_e = np.vstack([Bm, Cm @ Bm])
    C_e = np.hstack([np.zeros((ny, nx)), np.eye(ny)])
    return A_e, B_e, C_e


def prediction_matrices(
    A_e: ArrayLike, B_e: ArrayLike, C_e: ArrayLike, Np: int, Nc: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Output prediction ``Y = F x_e + Φ ΔU`` over Np samples with Nc moves.

    Parameters
    ----------
    A_e : (n, n) array_like
    B_e : (n, nu) array_like
    C_e : (ny, n) array_like
        Any model x_{k+1} = A_e x_k + B_e Δu_k, y_k = C_e x_k (typically from
        :func:`augment_delta_u`).
    Np : int
        Prediction horizon, >= 1.
    Nc : int, optional
        Control horizon, 1 <= Nc <= Np (default Np). Δu_j = 0 for j >= Nc.

    Returns
    -------
    F : (Np*ny, n) ndarray
        Row blocks C_e A_e^i, i = 1..Np.
    Phi : (Np*ny, Nc*nu) ndarray
        Block (i, j) = C_e A_e^{i−j} B_e for i >= j (0-based: i = 0..Np−1 is y(k+i+1)), else 0.

    Notes
    -----
    Wang (2009), sec. 1.2, eq. (1.7); Y = [y(k+1); …; y(k+Np)], ΔU = [Δu(k); …; Δu(k+Nc−1)].

    Examples
    --------
    >>> import numpy as np, auvlab as auv
    >>> Ae, Be, Ce = auv.augment_delta_u([[0.8]], [[0.1]], [[1.0]])
    >>> F, Phi = auv.prediction_matrices(Ae, Be, Ce, Np=10, Nc=4)
    >>> F.shape, Phi.shape
    ((10, 2), (10, 4))
    >>> np.round((Phi.T @ F)[0], 4).tolist()
    [9.2325, 3.2147]
    """
    Am, Bm, Cm = _system(A_e, B_e, C_e)
    Np_i, Nc_i = check_horizons(Np, Nc)
    ny, nu = Cm.shape[0], Bm.shape[1]
    check_work_size("Np", Np, 8.0 * Np_i * ny * (Am.shape[0] + Nc_i * nu + nu))
    with np.errstate(over="ignore", invalid="ignore"):
        CA = _power_blocks(Am.T, Cm.T, Np_i + 1).transpose(0, 2, 1)  # C A^i, i = 0 … Np
        F = CA[1:].reshape(Np_i * ny, Am.shape[0])
        Phi = _gather(CA[:-1] @ Bm, Np_i, Nc_i)  # block (i, j): C A^{i−j} B, i >= j
    cause = f"A_e^i overflows over Np = {Np_i} steps (largest |A_e| entry {np.max(np.abs(Am)):g})"
    check_finite_result(F, "prediction_matrices (F)", cause)
    return F, check_finite_result(Phi, "prediction_matrices (Phi)", cause)


@dataclass(frozen=True)
class StatePrediction:
    """Stacked state prediction ``X = Sx x_0 + Su u_{−1} + Sdu ΔU + c`` (the paper's eq. 14).

    Attributes
    ----------
    Sx : (Np*nx, nx) ndarray
        Row blocks F^i, i = 1..Np.
    Su : (Np*nx, nu) ndarray
        Row blocks Σ_{l<i} F^l G: the response to the previous input held over the horizon.
    Sdu : (Np*nx, Nc*nu) ndarray
        Block (i, j) = Σ_{l ≤ i−j} F^l G for i >= j (0-based), else 0: input moves, held after Nc.
    Sh : (Np*nx, nx) ndarray
        Row blocks Σ_{l<i} F^l, so that ``c = Sh @ h``.
    c : (Np*nx,) ndarray
        The stacked affine term Sh h (zeros if no h was given).
    Np, Nc, nx, nu : int
        Horizons and sizes.
    """

    Sx: np.ndarray
    Su: np.ndarray
    Sdu: np.ndarray
    Sh: np.ndarray
    c: np.ndarray
    Np: int
    Nc: int
    nx: int
    nu: int

    def predict(self, x0: ArrayLike, u_prev: ArrayLike, delta_u: ArrayLike) -> np.ndarray:
        """Return the predicted states as an (nx, Np) array (column i is X_{i+1})."""
        x = as_vector(x0, "x0", self.nx)
        u = as_vector(u_prev, "u_prev", self.nu)
        du = as_vector(delta_u, "delta_u", self.Nc * self.nu)
        X = self.Sx @ x + self.Su @ u + self.Sdu @ du + self.c
        return X.reshape(self.Np, self.nx).T


def state_prediction(
    F: ArrayLike, G: ArrayLike, Np: int, Nc: int | None = None, h: ArrayLike | None = None
) -> StatePrediction:
    """State prediction of ``x_{k+1} = F x_k + G u_k + h`` with u_j = u_{−1} + Σ_{m≤j} Δu_m.

    Parameters
    ----------
    F : (nx, nx) array_like
    G : (nx, nu) array_like
        Discrete model, e.g. from :func:`auvlab.discretize`.
    Np : int
        Prediction horizon, >= 1.
    Nc : int, optional
        Control horizon, 1 <= Nc <= Np (default Np); the input is held after Nc moves.
    h : (nx,) array_like, optional
        Affine term of the discretized linearization (default zero).

    Returns
    -------
    StatePrediction

    Notes
    -----
    Ghenaati & Aghaei (2016), eq. (14), with two corrections: the blocks are F^i·G (the paper
    prints G·F^i, which is not even defined dimensionally unless nu = nx), and the affine term
    c = [h; (I+F)h; …; Σ_{l<Np} F^l h] that comes from linearizing at a non-equilibrium point
    (the drift the paper's eq. (11) drops). With Nc = Np this is the paper's form exactly.

    Examples
    --------
    >>> import numpy as np, auvlab as auv
    >>> pred = auv.state_prediction([[1.0]], [[0.5]], Np=3, Nc=2, h=[0.1])
    >>> pred.predict([0.0], [0.0], [1.0, 1.0]).round(3).tolist()
    [[0.6, 1.7, 2.8]]
    """
    fast = plain_system(F, G, h)
    if fast is None:
        Fm, Gm = _system(F, G, names=("F", "G"))
        hv = np.zeros(Gm.shape[0]) if h is None else as_vector(h, "h", Gm.shape[0])
    else:
        Fm, Gm, hv = fast
    Np_i, Nc_i = check_horizons(Np, Nc)
    nx, nu = Gm.shape
    check_work_size("Np", Np, 8.0 * Np_i * nx * (3 * nx + nu + Nc_i * nu + 1))
    B = np.concatenate([np.eye(nx), Gm, hv[:, None]], axis=1)
    Y, cum = _prediction_blocks(Fm, B, Np_i, 1)  # F^l [I, G, h] (l <= Np) and Σ_{l<i}
    Su = cum[:, :, nx : nx + nu]
    return StatePrediction(
        Y[1:, :, :nx].reshape(Np_i * nx, nx), Su.reshape(Np_i * nx, nu), _gather(Su, Np_i, Nc_i),
        cum[:, :, :nx].reshape(Np_i * nx, nx), cum[:, :, -1].ravel(), Np_i, Nc_i, nx, nu,
    )  # fmt: skip


@lru_cache(maxsize=32)
def _move_index(Np: int, Nc: int, nx: int, nu: int) -> np.ndarray:
    """Flat indices into [Su.ravel(), 0] that place block i−j of Su at block (i, j) of Sdu."""
    i = np.arange(Np)[:, None, None, None]
    a = np.arange(nx)[None, :, None, None]
    j = np.arange(Nc)[None, None, :, None]
    b = np.arange(nu)[None, None, None, :]
    idx = ((i - j) * nx + a) * nu + b
    idx = np.where(i >= j, idx, Np * nx * nu)  # the appended zero
    idx = idx.reshape(Np * nx, Nc * nu)
    idx.flags.writeable = False
    return idx


def _power_blocks(F: np.ndarray, B: np.ndarray, N: int) -> np.ndarray:
    """(N, nx, k): F^l B for l = 0 … N−1, by doubling: [F^n B … F^{2n−1} B] = F^n [B … F^{n−1} B].

    One matrix product per doubling (and one squaring F^n → F^2n), log2 N of each, instead of
    N small products; equal to the step-by-step recursion to round-off (tested to 1e-12).
    """
    nx, k = B.shape
    Y = np.empty((nx, N, k))
    Y[:, 0] = B
    n, Fn = 1, F
    while n < N:
        m = min(n, N - n)
        Y[:, n : n + m] = (Fn @ Y[:, :m].reshape(nx, m * k)).reshape(nx, m, k)
        n += m
        if n < N:
            Fn = Fn @ Fn
    return Y.transpose(1, 0, 2)


def _gather(Su: np.ndarray, Np: int, Nc: int) -> np.ndarray:
    """Sdu (Np·nx, Nc·nu) from the blocks Su (Np, nx, nu): block (i, j) is Su[i − j], or 0."""
    _, nx, nu = Su.shape
    ext = np.empty(Np * nx * nu + 1)
    ext[:-1].reshape(Np, nx, nu)[...] = Su
    ext[-1] = 0.0
    return ext[_move_index(Np, Nc, nx, nu)]


def _prediction_blocks(
    F: np.ndarray, B: np.ndarray, Np: int, extra: int
) -> tuple[np.ndarray, np.ndarray]:
    """F^l B for l < Np + extra, and Σ_{l<i} F^l B for i = 1 … Np (summed in order).

    Raises NonFiniteError when F^i overflows: the last blocks are non-finite whenever any block
    is (an overflow never comes back).
    """
    with np.errstate(over="ignore", invalid="ignore"):
        Y = _power_blocks(F, B, Np + extra)
        cum = np.cumsum(Y[:Np], axis=0)
    if not (np.isfinite(Y[-1]).all() and np.isfinite(cum[-1]).all()):
        check_finite_result(
            np.array([np.nan]),
            "state_prediction",
            f"F^i overflows over Np = {Np} steps: largest |F| entry {np.max(np.abs(F)):g} "
            "(expected a discretized model, e.g. from auvlab.discretize)",
        )
    return Y, cum


def prepare_move_prediction(Np: int, Nc: int, nx: int, nu: int) -> None:
    """Build the index table of :func:`move_prediction` for these sizes now.

    The table (which block of the powers goes where in Sdu) is made once per size and kept;
    a controller builds it when it is constructed, so that its first step costs what the
    others do (18 ms of a first step at Np = Nc = 160 otherwise).
    """
    _move_index(Np, Nc, nx, nu)


def move_prediction(
    F: np.ndarray, G: np.ndarray, h: np.ndarray, Np: int, Nc: int
) -> tuple[np.ndarray, np.ndarray]:
    """``(Sdu, c)`` of :func:`state_prediction` for float arrays and checked horizons.

    The controllers' per-sample path: only the two matrices the deviation prediction
    ``X̃ = Sdu ΔU + c`` needs, from the powers F^l [G, h] by doubling (no Sx, no Sh), without
    re-validating the arrays (a discretized model: (nx, nx), (nx, nu), (nx,)).

    Raises
    ------
    NonFiniteError
        F^i overflows over the horizon (as :func:`state_prediction`).

    Examples
    --------
    >>> import numpy as np, auvlab as auv
    >>> F, G, h = np.array([[1.0]]), np.array([[0.5]]), np.array([0.1])
    >>> Sdu, c = move_prediction(F, G, h, 3, 2)
    >>> p = auv.state_prediction(F, G, 3, 2, h)
    >>> bool(np.allclose(Sdu, p.Sdu) and np.allclose(c, p.c))
    True
    """
    nu = G.shape[1]
    cum = _prediction_blocks(F, np.column_stack([G, h]), Np, 0)[1]
    return _gather(cum[:, :, :nu], Np, Nc), cum[:, :, nu].ravel()


def _check_F_Phi(F: ArrayLike, Phi: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    Fm = as_matrix(F, "F")
    Pm = as_matrix(Phi, "Phi", (Fm.shape[0], None))
    return Fm, Pm


def _check_nu(n_inputs: int, Phi: np.ndarray) -> int:
    nu = check_int(n_inputs, "n_inputs", minimum=1)
    if Phi.shape[1] % nu:
        raise DimensionError(
            f"n_inputs: Phi has {Phi.shape[1]} columns, not a multiple of n_inputs = {nu}"
        )
    return nu


def _weight_matrix(r_w: ArrayLike, n: int, nu: int | None = None) -> np.ndarray:
    arr = np.asarray(r_w, dtype=float)
    if arr.ndim == 2:
        return as_matrix(arr, "r_w", (n, n))
    v = as_vector(arr, "r_w")
    if v.size == 1:
        v = np.full(n, v[0])
    elif v.size != n and nu is not None and v.size == nu:
        v = np.tile(v, n // nu)
    if v.size != n:
        raise DimensionError(
            f"r_w: expected a scalar, ({nu if nu else 'nu'},) per input, ({n},) or ({n}, {n}), "
            f"got shape {arr.shape}"
        )
    if np.any(v < 0):
        raise ConfigurationError(f"r_w: expected non-negative weights, got {v.min()}")
    return np.diag(v)


def _solve_gain(Phi: np.ndarray, Rbar: np.ndarray) -> np.ndarray:
    """(ΦᵀΦ + R̄)⁻¹ Φᵀ by a linear solve."""
    H = Phi.T @ Phi + Rbar
    try:
        K = np.linalg.solve(H, Phi.T)
    except np.linalg.LinAlgError:
        raise SingularityError(
            "Phi, r_w: ΦᵀΦ + R̄ is singular; use r_w > 0 or a control horizon with full rank"
        ) from None
    if not np.all(np.isfinite(K)) or np.linalg.cond(H) > 1e14:
        raise SingularityError(
            f"Phi, r_w: ΦᵀΦ + R̄ is ill-conditioned (cond = {np.linalg.cond(H):.3g})"
        )
    return K


def unconstrained_delta_u(
    F: ArrayLike,
    Phi: ArrayLike,
    x_e: ArrayLike,
    r: ArrayLike,
    r_w: ArrayLike,
    *,
    n_inputs: int | None = None,
) -> np.ndarray:
    """Unconstrained optimal ``ΔU = (ΦᵀΦ + R̄)⁻¹ Φᵀ (R_s r − F x_e)``.

    Parameters
    ----------
    F : (Np*ny, n) array_like
    Phi : (Np*ny, Nc*nu) array_like
        From :func:`prediction_matrices`.
    x_e : (n,) array_like
        Augmented state [Δx(k); y(k)].
    r : float, (ny,) or (Np*ny,) array_like
        Set point held over the horizon (scalar: the same for every output), or a stacked
        time-major reference trajectory.
    r_w : float, (nu,), (Nc*nu,) or (Nc*nu, Nc*nu) array_like
        Move weight: R̄ = r_w I, a diagonal repeated per step (needs ``n_inputs``), a diagonal over
        the whole horizon, or the full matrix.
    n_inputs : int, optional
        nu; needed only to repeat a per-input ``r_w`` over the Nc moves.

    Returns
    -------
    delta_u : (Nc*nu,) ndarray
        Time-major ΔU minimizing J = (R_s r − Y)ᵀ(R_s r − Y) + ΔUᵀ R̄ ΔU.

    Notes
    -----
    Wang (2009), sec. 1.2, eqs. (1.8)–(1.9).

    Examples
    --------
    >>> import numpy as np, auvlab as auv
    >>> Ae, Be, Ce = auv.augment_delta_u([[0.8]], [[0.1]], [[1.0]])
    >>> F, Phi = auv.prediction_matrices(Ae, Be, Ce, Np=10, Nc=4)
    >>> np.round(auv.unconstrained_delta_u(F, Phi, [0.1, 0.2], 1.0, 0.0), 4).tolist()
    [7.2, -6.4, 0.0, 0.0]
    >>> np.round(auv.unconstrained_delta_u(F, Phi, [0.1, 0.2], 1.0, 10.0), 4).tolist()
    [0.1269, 0.1034, 0.0829, 0.065]
    """
    Fm, Pm = _check_F_Phi(F, Phi)
    xe = as_vector(x_e, "x_e", Fm.shape[1])
    rows = Fm.shape[0]
    rv = as_vector(r, "r")
    if rv.size != rows:
        if rv.size == 0 or rows % rv.size:
            raise DimensionError(
                f"r: expected a scalar, (ny,) or ({rows},) stacked reference, got shape {rv.shape}"
            )
        rv = np.tile(rv, rows // rv.size)
    nu = None if n_inputs is None else _check_nu(n_inputs, Pm)
    K = _solve_gain(Pm, _weight_matrix(r_w, Pm.shape[1], nu))
    return K @ (rv - Fm @ xe)


def receding_horizon_gains(
    F: ArrayLike, Phi: ArrayLike, r_w: ArrayLike, n_inputs: int, n_outputs: int
) -> tuple[np.ndarray, np.ndarray]:
    """State-feedback gains of the unconstrained receding-horizon law ``Δu = K_y r − K_mpc x_e``.

    Parameters
    ----------
    F : (Np*ny, n) array_like
    Phi : (Np*ny, Nc*nu) array_like
        From :func:`prediction_matrices`.
    r_w : float or array_like
        Move weight, as in :func:`unconstrained_delta_u`.
    n_inputs : int
        nu, the number of inputs (so the first move is the first nu entries of ΔU).
    n_outputs : int
        ny, the number of outputs (a constant set point r (ny,) is stacked Np times).

    Returns
    -------
    K_y : (nu, ny) ndarray
        Reference gain: the first nu rows of (ΦᵀΦ + R̄)⁻¹ Φᵀ R_s, R_s = [I; I; …; I].
    K_mpc : (nu, n) ndarray
        State gain: the first nu rows of (ΦᵀΦ + R̄)⁻¹ Φᵀ F.

    Notes
    -----
    Wang (2009), sec. 1.3, eq. (1.10); the closed loop of the augmented model is
    A_e − B_e K_mpc. Only the first move is applied, then the optimization repeats.

    Examples
    --------
    >>> import numpy as np, auvlab as auv
    >>> Ae, Be, Ce = auv.augment_delta_u([[0.8]], [[0.1]], [[1.0]])
    >>> F, Phi = auv.prediction_matrices(Ae, Be, Ce, Np=10, Nc=4)
    >>> Ky, Kmpc = auv.receding_horizon_gains(F, Phi, 0.0, 1, 1)
    >>> np.round(Ky, 4).tolist(), np.round(Kmpc, 4).tolist()
    ([[10.0]], [[8.0, 10.0]])
    """
    Fm, Pm = _check_F_Phi(F, Phi)
    nu = _check_nu(n_inputs, Pm)
    ny = check_int(n_outputs, "n_outputs", minimum=1)
    if Fm.shape[0] % ny:
        raise DimensionError(
            f"n_outputs: F has {Fm.shape[0]} rows, not a multiple of n_outputs = {ny}"
        )
    K = _solve_gain(Pm, _weight_matrix(r_w, Pm.shape[1], nu))[:nu]
    Rs = np.tile(np.eye(ny), (Fm.shape[0] // ny, 1))
    return K @ Rs, K @ Fm
