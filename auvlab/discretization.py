"""Exact zero-order-hold discretization of an affine model with one matrix exponential.

The continuous affine model (deviation coordinates around an operating point (x0, u0), which need
not be an equilibrium)::

    x̃̇ = A x̃ + B ũ + d,        d = f(x0, u0)

with the input held constant over each sample of length Δt becomes exactly::

    x̃_{k+1} = F x̃_k + G ũ_k + h,
    F = e^{AΔt},   G = ∫₀^Δt e^{Aτ} dτ · B,   h = ∫₀^Δt e^{Aτ} dτ · d.

All three blocks come from one matrix exponential (Van Loan 1978)::

    expm([[A, B, d], [0, 0, 0], [0, 0, 0]] · Δt) = [[F, G, h], [0, I, 0], [0, 0, 1]].

This is the paper's eq. (12) (Ghenaati & Aghaei 2016) plus the affine term h that its eq. (11)
drops; it needs no inverse of A, so it also holds for singular A (the AUV's position states are
pure integrators). F and G agree with ``control.sample_system(sys, dt, method="zoh")``.

Examples
--------
>>> import numpy as np, auvlab as auv
>>> dm = auv.discretize([[-1.0]], [[1.0]], 0.5, drift=[2.0])
>>> np.round([dm.F[0, 0], dm.G[0, 0], dm.h[0]], 6).tolist()
[0.606531, 0.393469, 0.786939]
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, TypeAlias

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from ._validation import (
    as_matrix,
    as_vector,
    check_finite_result,
    check_positive,
    is_control_instance,
    plain_system,
)
from .exceptions import ConfigurationError, DimensionError

if TYPE_CHECKING:
    import control as ct

    from .linearization import AffineModel

    Model: TypeAlias = ArrayLike | AffineModel | ct.StateSpace
    """A continuous model: the matrix A (with B), an AffineModel or a control.StateSpace."""

__all__ = ["DiscreteAffineModel", "discretize", "euler_discretize", "zoh"]


@dataclass(frozen=True)
class DiscreteAffineModel:
    """Discrete-time affine model ``x_{k+1} = F x_k + G u_k + h`` (deviation coordinates).

    Attributes
    ----------
    F : (nx, nx) ndarray
        State transition matrix e^{AΔt}.
    G : (nx, nu) ndarray
        Input matrix ∫₀^Δt e^{Aτ}dτ · B.
    h : (nx,) ndarray
        Affine term ∫₀^Δt e^{Aτ}dτ · d: the state change over one sample caused by the drift
        d = f(x0, u0) when x̃ = 0 and ũ = 0.
    dt : float
        Sample time Δt [s].
    C : (ny, nx) ndarray or None
        Output matrix carried over from the continuous model (``None`` if there was none).
    D : (ny, nu) ndarray or None
        Feed-through matrix (unchanged by ZOH).
    x0, u0 : ndarray or None
        The operating point of the continuous model, if known (deviation coordinates are around it).
    state_names, input_names, output_names : tuple of str
        Signal labels (empty if unknown).
    """

    F: np.ndarray
    G: np.ndarray
    h: np.ndarray
    dt: float
    C: np.ndarray | None = None
    D: np.ndarray | None = None
    x0: np.ndarray | None = None
    u0: np.ndarray | None = None
    state_names: tuple[str, ...] = field(default=())
    input_names: tuple[str, ...] = field(default=())
    output_names: tuple[str, ...] = field(default=())

    @property
    def nx(self) -> int:
        """Number of states."""
        return self.F.shape[0]

    @property
    def nu(self) -> int:
        """Number of inputs."""
        return self.G.shape[1]

    def step(self, x: ArrayLike, u: ArrayLike) -> np.ndarray:
        """Return ``F x + G u + h`` for one state (nx,) and input (nu,) (deviation coordinates)."""
        xv = as_vector(x, "x", self.nx)
        uv = as_vector(u, "u", self.nu)
        return self.F @ xv + self.G @ uv + self.h

    def to_statespace(self) -> ct.StateSpace:
        """Return the linear part as a labelled discrete ``control.StateSpace`` (h is dropped)."""
        C = self.C if self.C is not None else np.eye(self.nx)
        D = self.D if self.D is not None else np.zeros((C.shape[0], self.nu))
        kw: dict[str, object] = {}
        if self.state_names:
            kw["states"] = list(self.state_names)
        if self.input_names:
            kw["inputs"] = list(self.input_names)
        if self.output_names and len(self.output_names) == C.shape[0]:
            kw["outputs"] = list(self.output_names)
        import control as ct

        return ct.ss(self.F, self.G, C, D, self.dt, **kw)


def _unpack(A: Any, B: ArrayLike | None, drift: ArrayLike | None) -> dict[str, Any]:
    """Turn the accepted argument forms into matrices plus the metadata to carry over."""
    meta: dict[str, Any] = {}
    if is_control_instance(A, "StateSpace"):
        if not A.isctime():
            raise ConfigurationError(
                f"A: expected a continuous-time control.StateSpace (dt = 0), got dt = {A.dt}"
            )
        if B is not None:
            raise ConfigurationError("B: must be None when A is a control.StateSpace")
        meta.update(
            A=A.A,
            B=A.B,
            C=np.asarray(A.C, dtype=float),
            D=np.asarray(A.D, dtype=float),
            state_names=tuple(A.state_labels),
            input_names=tuple(A.input_labels),
            output_names=tuple(A.output_labels),
            drift=drift,
        )
        return meta
    if hasattr(A, "A") and hasattr(A, "B") and hasattr(A, "drift"):  # an AffineModel
        if B is not None:
            raise ConfigurationError("B: must be None when A is an AffineModel")
        meta.update(
            A=A.A,
            B=A.B,
            C=getattr(A, "C", None),
            x0=getattr(A, "x0", None),
            u0=getattr(A, "u0", None),
            state_names=tuple(getattr(A, "state_names", ())),
            input_names=tuple(getattr(A, "input_names", ())),
            output_names=tuple(getattr(A, "output_names", ())),
            drift=A.drift if drift is None else drift,
        )
        return meta
    if B is None:
        raise ConfigurationError(
            "B: expected an (nx, nu) input matrix, or an AffineModel / control.StateSpace as A"
        )
    meta.update(A=A, B=B, drift=drift)
    return meta


def _validated(
    A: Model, B: ArrayLike | None, dt: float | None, drift: ArrayLike | None
) -> tuple[np.ndarray, np.ndarray, float, np.ndarray, dict[str, Any]]:
    is_model = is_control_instance(A, "StateSpace") or hasattr(A, "drift")
    if is_model and dt is None and isinstance(B, numbers.Real) and not isinstance(B, bool):
        B, dt = None, B  # discretize(model, 0.25): the sample time given positionally
    meta = _unpack(A, B, drift)
    Am = as_matrix(meta.pop("A"), "A")
    nx = Am.shape[0]
    if Am.shape != (nx, nx):
        raise DimensionError(f"A: expected a square (nx, nx) matrix, got shape {Am.shape}")
    Bm = as_matrix(meta.pop("B"), "B", (nx, None))
    if dt is None:
        raise ConfigurationError("dt: expected a sample time > 0 [s], got None")
    dtf = check_positive(dt, "dt")
    d = meta.pop("drift")
    dv = np.zeros(nx) if d is None else as_vector(d, "drift", nx)
    return Am, Bm, dtf, dv, meta


def discretize(
    A: Model,
    B: ArrayLike | None = None,
    dt: float | None = None,
    drift: ArrayLike | None = None,
) -> DiscreteAffineModel:
    """Exact zero-order-hold discretization of ``x̃̇ = A x̃ + B ũ + d``.

    Parameters
    ----------
    A : (nx, nx) array_like, AffineModel or control.StateSpace
        Continuous state matrix, or a whole continuous model (then ``B`` must be ``None``; an
        AffineModel also supplies ``drift``, a StateSpace has none unless ``drift`` is given).
    B : (nx, nu) array_like, optional
        Continuous input matrix (required when ``A`` is a matrix).
    dt : float
        Sample time Δt [s], > 0.
    drift : (nx,) array_like, optional
        Affine term d = f(x0, u0) [state units / s]; default zero (or the AffineModel's drift).

    Returns
    -------
    DiscreteAffineModel
        ``F``, ``G``, ``h`` and ``dt`` (plus C, names and operating point when known).

    Raises
    ------
    DimensionError
        If A is not square, or B / drift do not match its size.
    NonFiniteError
        If any entry is NaN or infinite.
    ConfigurationError
        If ``dt`` is not > 0, or a StateSpace is discrete-time.

    Notes
    -----
    One ``scipy.linalg.expm`` of the (nx+nu+1)-square matrix [[A, B, d], [0, 0, 0], [0, 0, 0]]·Δt
    (Van Loan 1978, "Computing integrals involving the matrix exponential", IEEE TAC 23(3)).
    The paper's eq. (12) writes G = e^{AΔt} ∫₀^Δt e^{−Aτ} dτ B, which is the same integral.

    Examples
    --------
    >>> import numpy as np, control as ct, auvlab as auv
    >>> A = np.array([[0.0, 1.0], [0.0, -0.5]]); B = np.array([[0.0], [1.0]])
    >>> dm = auv.discretize(A, B, 0.25)
    >>> sd = ct.sample_system(ct.ss(A, B, np.eye(2), 0), 0.25, method="zoh")
    >>> bool(np.allclose(dm.F, sd.A) and np.allclose(dm.G, sd.B))
    True

    A linearized AUV (an :class:`~auvlab.linearize.AffineModel`) brings its own drift:

    >>> x0, u0 = auv.trim()
    >>> dm = auv.discretize(auv.linearize(None, x0, u0, inputs=["n", "delta_s"]), dt=0.25)
    >>> dm.G.shape, round(float(dm.h[0]), 6)   # x advances 0.25 m in one sample at 1 m/s
    ((12, 2), 0.25)
    """
    plain = plain_system(A, B, drift) if isinstance(dt, float) and 0.0 < dt < np.inf else None
    meta: dict[str, Any] = {}
    if plain is not None and dt is not None:  # the common call: nothing to convert
        (Am, Bm, dv), dtf = plain, dt
    else:
        Am, Bm, dtf, dv, meta = _validated(A, B, dt, drift)
    F, G, h = zoh(Am, Bm, dtf, dv)
    return DiscreteAffineModel(F=F, G=G, h=h, dt=dtf, **meta)


def _check_zoh(
    F: np.ndarray, G: np.ndarray, h: np.ndarray, A: ArrayLike, B: ArrayLike, dt: float
) -> None:
    """Raise NonFiniteError (naming dt and the largest |A|) when the exponential overflowed."""
    if np.isfinite(F).all() and np.isfinite(G).all() and np.isfinite(h).all():
        return
    a = float(np.max(np.abs(A))) if np.size(A) else 0.0
    check_finite_result(
        np.array([np.nan]),
        "discretize",
        f"e^(A dt) overflows with dt = {dt:g} s and largest |A| entry {a:g} (|A| dt = {a * dt:g}; "
        "expected a sample time and a model whose product is moderate, e.g. dt = 0.25 s)",
    )


def zoh(
    A: np.ndarray, B: np.ndarray, dt: float, drift: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(F, G, h) of the exact ZOH of float arrays, without converting or checking them.

    The core of :func:`discretize` (one expm of the Van Loan matrix), for a caller that
    validated ``A`` (nx, nx), ``B`` (nx, nu), ``dt`` > 0 and ``drift`` (nx,) once, such as a
    controller discretizing its own linearization at every step.

    Raises
    ------
    NonFiniteError
        The exponential overflowed (naming ``dt`` and the largest ``|A|`` entry).
    """
    nx, nu = B.shape
    M = np.zeros((nx + nu + 1, nx + nu + 1))
    M[:nx, :nx] = A
    M[:nx, nx : nx + nu] = B
    M[:nx, -1] = drift
    M *= dt
    with np.errstate(all="ignore"):
        E = scipy.linalg.expm(M)
    if not np.isfinite(E[:nx]).all():  # F, G and h are these rows
        _check_zoh(E[:nx, :nx], E[:nx, nx : nx + nu], E[:nx, -1], A, B, dt)
    return E[:nx, :nx].copy(), E[:nx, nx : nx + nu].copy(), E[:nx, -1].copy()


def euler_discretize(
    A: Model,
    B: ArrayLike | None = None,
    dt: float | None = None,
    drift: ArrayLike | None = None,
) -> DiscreteAffineModel:
    """Forward-Euler discretization ``F = I + AΔt, G = BΔt, h = dΔt`` (for comparison only).

    Same arguments and checks as :func:`discretize`. The error per step is O(Δt²); the exact
    :func:`discretize` is what the MPC uses. Useful to show in a notebook how far the two drift
    apart for the AUV at Δt = 0.25 s.

    Examples
    --------
    >>> import auvlab as auv
    >>> dm = auv.euler_discretize([[-1.0]], [[1.0]], 0.5, drift=[2.0])
    >>> [float(dm.F[0, 0]), float(dm.G[0, 0]), float(dm.h[0])]
    [0.5, 0.5, 1.0]
    """
    Am, Bm, dtf, dv, meta = _validated(A, B, dt, drift)
    return DiscreteAffineModel(
        F=np.eye(Am.shape[0]) + Am * dtf,
        G=Bm * dtf,
        h=dv * dtf,
        dt=dtf,
        **meta,
    )
