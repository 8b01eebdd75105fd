"""An extended Kalman filter for a continuous model sampled with the input held (ZOH).

The model is ``ẋ = f(x, u)`` with linear measurements ``y = C x + v``, v ~ N(0, R), taken at the
sample instants t_k = kΔt; the input is held over each sample. One filter cycle at instant k is

- **update** with the measurement y_k (a subset of its rows when some sensors have no new
  sample):  e = y_k − C x̂⁻ (angles wrapped to (−π, π]),  S = C P⁻ Cᵀ + R,  K = P⁻ Cᵀ S⁻¹,
  x̂ = x̂⁻ + K e,  P = (I − K C) P⁻ (I − K C)ᵀ + K R Kᵀ (Joseph form, which keeps P symmetric
  positive semi-definite in floating point; Bucy & Joseph 1968; Simon 2006, eq. (5.19));
- **predict** with the input u_k applied on [t_k, t_{k+1}): the model is linearized **at the
  updated estimate** (x̂_{k|k}, u_k), A = ∂f/∂x, d = f(x̂_{k|k}, u_k), and discretized exactly by
  the same one-matrix-exponential ZOH as the controller (:func:`auvlab.discretize`):
  F = e^{AΔt}, h = ∫₀^Δt e^{Aτ}dτ · d. Then

      x̂⁻_{k+1} = x̂_{k|k} + h,      P⁻_{k+1} = F P F ᵀ + Q_d.

  The mean step is the local-linearization (exponential) integrator of f (Jimenez & Ozaki 2003):
  exact for a linear model and at a trimmed steady state, second-order accurate otherwise. For a
  linear model ``f = A x + B u`` the whole filter is therefore exactly the discrete Kalman filter
  of (e^{AΔt}, ∫e^{Aτ}dτ B) — what ``tests/test_estimation.py`` checks against filterpy.

Examples
--------
A scalar random walk measured directly:

>>> import numpy as np
>>> from auvlab.estimation import ExtendedKalmanFilter
>>> ekf = ExtendedKalmanFilter(lambda x, u: (np.zeros((1, 1)), np.zeros((1, 1)), np.zeros(1)),
...                            x0=[0.0], P0=[[1.0]], Q=[[0.0]], C=[[1.0]], R=[[1.0]], dt=0.1)
>>> x = ekf.update([2.0])
>>> float(x[0]), float(ekf.P[0, 0])   # the average of prior and measurement
(1.0, 0.5)
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from .._validation import as_matrix, as_vector, check_positive
from ..discretization import discretize
from ..exceptions import ConfigurationError, DimensionError, NonFiniteError

__all__ = ["ExtendedKalmanFilter", "Linearization"]

Linearization = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]
"""``model(x, u) -> (A, B, f)``: ∂f/∂x (n, n), ∂f/∂u (n, m) and f(x, u) (n,) at (x, u)."""


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def _psd(M: ArrayLike, name: str, n: int) -> np.ndarray:
    """A symmetric positive semi-definite (n, n) matrix, or an auvlab error naming it."""
    A = np.asarray(as_matrix(M, name, (n, n)), dtype=float)
    if not np.allclose(A, A.T, rtol=1e-10, atol=1e-14):
        raise ConfigurationError(f"{name}: expected a symmetric matrix, got an asymmetric one")
    A = 0.5 * (A + A.T)
    if n and np.linalg.eigvalsh(A).min() < -1e-12 * max(1.0, float(np.abs(A).max())):
        raise ConfigurationError(
            f"{name}: expected a positive semi-definite matrix, smallest eigenvalue "
            f"{np.linalg.eigvalsh(A).min():.3g}"
        )
    return A


class ExtendedKalmanFilter:
    """EKF of ``ẋ = f(x, u)``, ``y = C x + v``, sampled every ``dt`` with the input held.

    Parameters
    ----------
    model : callable
        ``model(x, u) -> (A, B, f)`` (see :data:`Linearization`), e.g. the exact Jacobian of the
        vehicle (:func:`auvlab.jacobian`) with f from :func:`auvlab.state_derivative`.
    x0 : (n,) array_like
        Initial estimate x̂⁻_0.
    P0 : (n, n) array_like
        Its covariance.
    Q : (n, n) array_like
        Process-noise covariance per sample, Q_d (added in :meth:`predict`).
    C : (ny, n) array_like
        Measurement matrix.
    R : (ny, ny) array_like
        Measurement-noise covariance (positive definite).
    dt : float
        Sample time Δt [s].
    angle_rows : sequence of int, optional
        Measurement rows that are angles: their innovation is wrapped to (−π, π].

    Notes
    -----
    See the module docstring for the equations. Call :meth:`update` with y_k, then
    :meth:`predict` with the input u_k applied until the next sample.
    """

    def __init__(
        self,
        model: Linearization,
        *,
        x0: ArrayLike,
        P0: ArrayLike,
        Q: ArrayLike,
        C: ArrayLike,
        R: ArrayLike,
        dt: float,
        angle_rows: Sequence[int] = (),
    ) -> None:
        if not callable(model):
            raise ConfigurationError(
                f"model: expected a callable model(x, u) -> (A, B, f), got {type(model).__name__}"
            )
        self.model = model
        self.x = as_vector(x0, "x0")
        n = self.x.size
        self.n = n
        self.P = _psd(P0, "P0", n)
        self.Q = _psd(Q, "Q", n)
        self.C = as_matrix(C, "C", (None, n))
        ny = self.C.shape[0]
        self.R = _psd(R, "R", ny)
        if ny and np.linalg.eigvalsh(self.R).min() <= 0:
            raise ConfigurationError("R: expected a positive definite measurement covariance")
        self.dt = check_positive(dt, "dt")
        rows = np.asarray(angle_rows, dtype=int).reshape(-1)
        if rows.size and (rows.min() < 0 or rows.max() >= ny):
            raise ConfigurationError(
                f"angle_rows: expected measurement rows in [0, {ny}), got {rows.tolist()}"
            )
        self._angle = np.zeros(ny, dtype=bool)
        self._angle[rows] = True
        self._I = np.eye(n)
        self.innovation = np.zeros(ny)
        """The last innovation y − C x̂⁻ (rows not measured: 0)."""

    def update(self, y: ArrayLike, available: ArrayLike | None = None) -> np.ndarray:
        """Measurement update with y_k; returns the updated estimate x̂_{k|k} (a copy).

        Parameters
        ----------
        y : (ny,) array_like
            Measurement (rows in the order of C). Rows not ``available`` are ignored.
        available : (ny,) array_like of bool, optional
            Which rows carry a new sample (default all).
        """
        ny = self.C.shape[0]
        yv = as_vector(y, "y", ny, finite=available is None)
        rows = np.ones(ny, dtype=bool) if available is None else np.asarray(available, bool)
        if rows.shape != (ny,):
            raise DimensionError(f"available: expected shape ({ny},), got {rows.shape}")
        if not np.all(np.isfinite(yv[rows])):
            raise NonFiniteError("y: expected finite values in the available rows")
        self.innovation = np.zeros(ny)
        if not rows.any():
            return self.x.copy()
        C, R = self.C[rows], self.R[np.ix_(rows, rows)]
        e = yv[rows] - C @ self.x
        e[self._angle[rows]] = _wrap(e[self._angle[rows]])
        PCt = self.P @ C.T
        S = C @ PCt + R
        K = scipy.linalg.solve(S, PCt.T, assume_a="pos").T
        self.x = self.x + K @ e
        IKC = self._I - K @ C
        P = IKC @ self.P @ IKC.T + K @ R @ K.T
        self.P = 0.5 * (P + P.T)
        self.innovation[rows] = e
        return self.x.copy()

    def predict(self, u: ArrayLike) -> np.ndarray:
        """Time update over one sample with the input ``u`` held; returns x̂⁻_{k+1} (a copy)."""
        uv = as_vector(u, "u")
        A, B, f = self.model(self.x, uv)
        A = np.asarray(A, dtype=float)
        B = np.asarray(B, dtype=float).reshape(self.n, -1)
        if B.shape[1] == 0:
            B = np.zeros((self.n, 1))
        disc = discretize(A, B, self.dt, np.asarray(f, dtype=float))
        self.F = disc.F
        """The transition matrix of the last prediction, e^{AΔt}."""
        self.x = self.x + disc.h
        P = disc.F @ self.P @ disc.F.T + self.Q
        self.P = 0.5 * (P + P.T)
        return self.x.copy()
