"""One object per vehicle holding everything that exists only for speed: :class:`FastModel`.

The readable equations are :func:`auvlab.dynamics.state_derivative` (and the forces of
:mod:`auvlab.vehicles`); a :class:`FastModel` evaluates the same f, and its exact Jacobian,
through the compiled form of the forces (:mod:`auvlab._fast.compiled`,
:mod:`auvlab._fast.jacobian`), falling back to the explicit forces and central differences for
a vehicle without one. The controller and the simulator each hold one, built once.
``tests/test_fast_model.py`` checks it against the readable path.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from ..dynamics import state_derivative_batch
from ..exceptions import DimensionError, NonFiniteError
from ..vehicles.npsauv import NPSAUV
from .compiled import f_batch, f_one, fit, single_point
from .jacobian import exact_jacobian, jacobian_data

__all__ = ["REL_STEP", "FastModel", "Linearization", "finite_differences"]

REL_STEP = {"central": np.finfo(float).eps ** (1 / 3), "forward": np.finfo(float).eps ** 0.5}
"""Finite-difference steps relative to max(|z|, 1) (Nocedal & Wright 2006, sec. 8.1)."""


class Linearization(NamedTuple):
    """ẋ ≈ A (x − x0) + B (u − u0) + d about (x0, u0)."""

    A: np.ndarray
    """(12, 12) ∂f/∂x."""
    B: np.ndarray
    """(12, n_inputs) ∂f/∂u of the selected inputs."""
    d: np.ndarray
    """(12,) the drift f(x0, u0)."""


_SHARED: dict[int, tuple[weakref.ref[NPSAUV], FastModel]] = {}


class FastModel:
    """The fast evaluators of one vehicle's ẋ = f(x, u), built once (no argument checks).

    Parameters
    ----------
    vehicle : NPSAUV
        The vehicle; the compiled form of its forces is fitted here (about 20 ms).

    Attributes
    ----------
    vehicle : NPSAUV
    exact : bool
        The vehicle has a compiled form: :meth:`linearize` is exact, else central differences.
    """

    def __init__(self, vehicle: NPSAUV) -> None:
        self.vehicle = vehicle
        self._compiled = fit(vehicle)
        self._single = single_point(vehicle, self._compiled)
        self._jacobian = jacobian_data(vehicle, self._compiled)
        self._columns: dict[tuple[int, ...], tuple[np.ndarray, np.ndarray]] = {}
        self._check_against_the_readable_model()
        self.exact = self._jacobian is not None

    def _check_against_the_readable_model(self) -> None:
        """Drop a fast path that does not reproduce :func:`auvlab.state_derivative_batch`.

        The single-point form and the exact Jacobian carry hand-written copies of the propeller
        law and the cross-flow strips; if the vehicle's force model changes and they do not,
        they disagree with the readable f at these check points (to more than 1e-9 of f), and
        the model falls back to the compiled batch form and to central differences.
        """
        rng = np.random.default_rng(13)
        X = np.zeros((12, 6))
        X[3:6] = rng.uniform(-0.8, 0.8, (3, 6))
        X[6] = rng.uniform(0.3, 2.0, 6)
        X[7:] = rng.uniform(-0.5, 0.5, (5, 6))
        U = np.vstack([rng.uniform(-0.4, 0.4, (4, 6)), rng.uniform(200.0, 1500.0, 6)])
        ref = state_derivative_batch(X, U, self.vehicle)
        tol = 1e-9 * np.abs(ref).max(axis=1) + 1e-300
        every = range(X.shape[1])
        with np.errstate(all="ignore"):
            if self._single is not None:
                got = np.stack([f_one(self._single, X[:, k], U[:, k]) for k in every], axis=1)
                if not np.all(np.abs(got - ref) <= tol[:, None]):
                    self._single = None
            if self._jacobian is not None:
                cols = np.arange(12, 17)
                try:
                    got = np.stack(
                        [exact_jacobian(self._jacobian, X[:, k], U[:, k], cols)[2] for k in every],
                        axis=1,
                    )
                except NonFiniteError:
                    got = np.full_like(ref, np.nan)
                if not np.all(np.abs(got - ref) <= tol[:, None]):
                    self._jacobian = None

    @classmethod
    def of(cls, vehicle: NPSAUV) -> FastModel:
        """The shared model of ``vehicle``, built on first use and kept while the vehicle lives.

        For the one-shot public calls (:func:`auvlab.jacobian`, :func:`auvlab.rk4_step`, ...):
        keyed by ``id`` with a weak reference, so the entry goes with the vehicle.
        """
        key = id(vehicle)
        entry = _SHARED.get(key)
        if entry is None or entry[0]() is not vehicle:

            def forget(_: weakref.ref[NPSAUV], k: int = key) -> None:
                _SHARED.pop(k, None)

            entry = (weakref.ref(vehicle, forget), cls(vehicle))
            _SHARED[key] = entry
        return entry[1]

    def f(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """ẋ (12,) for one validated (12,) state and (5,) input."""
        if self._single is None:
            return self.f_batch(x[:, None], u[:, None])[:, 0]
        return f_one(self._single, x, u)

    def f_batch(self, X: np.ndarray, U: np.ndarray) -> np.ndarray:
        """ẋ (12, N) for (12, N) states and (5, N) inputs (broadcast against each other)."""
        return f_batch(self.vehicle, self._compiled, X, U)

    def linearize(self, x: np.ndarray, u: np.ndarray, inputs: tuple[int, ...]) -> Linearization:
        """(A, B, d) at validated (x, u); B has the columns of the input indices ``inputs``.

        Raises
        ------
        NonFiniteError
            f or its Jacobian is not finite at (x, u).
        """
        cols = self._columns.get(inputs)
        if cols is None:
            idx = np.asarray(inputs, dtype=int)
            cols = (x.size + idx, np.concatenate([np.arange(x.size), x.size + idx]))
            self._columns[inputs] = cols
        if self._jacobian is not None:
            return Linearization(*exact_jacobian(self._jacobian, x, u, cols[0]))
        return Linearization(*finite_differences(self.f_batch, x, u, cols[1]))


def finite_differences(
    fbatch: Callable[[np.ndarray, np.ndarray], np.ndarray],
    x: np.ndarray,
    u: np.ndarray,
    rows: np.ndarray,
    method: str = "central",
    f0: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, drift) by finite differences of ``fbatch`` in the variables ``rows`` of [x; u].

    One batch evaluation ``fbatch(X (nx, m), U (nu, m)) -> (nx, m)`` of the points z ± h e_j
    ("central") or z + h e_j ("forward", with ``f0`` = f(x, u) given), h_j = c·max(|z_j|, 1)
    with c = ε^{1/3} or ε^{1/2} (Nocedal & Wright 2006, *Numerical Optimization*, sec. 8.1).
    Without ``f0`` the unperturbed point is the batch's first column, and its value the drift.

    Raises
    ------
    DimensionError
        ``fbatch`` returned another shape.
    NonFiniteError
        f(x, u) or the Jacobian is not finite.
    """
    nx, nz = x.size, rows.size
    xu0 = np.concatenate([x, u])
    z0 = xu0[rows]
    step = REL_STEP[method] * np.maximum(np.abs(z0), 1.0)
    zp = z0 + step
    zm = z0 - step if method == "central" else z0
    lead, sides = (1 if f0 is None else 0), (2 if method == "central" else 1)
    XU = np.empty((xu0.size, lead + sides * nz))
    XU[:] = xu0[:, None]  # column lead + j perturbs variable j only
    cols = lead + np.arange(nz)
    XU[rows, cols] = zp
    if sides == 2:
        XU[rows, cols + nz] = zm
    fz = fbatch(XU[:nx], XU[nx:])
    if fz.shape != (nx, XU.shape[1]):
        raise DimensionError(
            f"vehicle_or_sys: the model returned shape {fz.shape}, expected {(nx, XU.shape[1])}"
        )
    drift = fz[:, 0] if f0 is None else f0
    if not np.isfinite(drift).all():
        raise NonFiniteError(f"linearize: f(x0, u0) is not a finite ({nx},) vector: {drift}")
    lower = fz[:, lead + nz :] if sides == 2 else drift[:, None]
    J = (fz[:, lead : lead + nz] - lower) / (zp - zm)  # divided by the steps actually taken
    if not np.isfinite(J).all():
        raise NonFiniteError("linearize: the Jacobian has non-finite entries at this (x0, u0)")
    return J[:, :nx], J[:, nx:], drift
