"""Weights and limits as the MPC needs them: validated arrays from vectors, matrices and names.

The controllers accept weights and limits in the forms a user writes them (a diagonal vector, a
full matrix, ``{"theta": (-0.52, 0.52)}``); the functions here turn those into validated float
arrays once, at construction, and raise an auvlab exception that names the argument otherwise.
Nothing here runs per sample.

Examples
--------
>>> weight_matrix([1.0, 2.0], "Q", 2)
array([[1., 0.],
       [0., 2.]])
>>> bounds_by_name({"z": (None, 11.0)}, ("x", "z"), "state_bounds", {}, symmetric_scalar=False)
(array([-inf, -inf]), array([inf, 11.]))
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ._validation import as_matrix, as_vector, check_radians
from .exceptions import ConfigurationError, InfeasibleError

__all__ = [
    "bound_pair",
    "bound_vector",
    "bounds_by_name",
    "check_order",
    "named_weights",
    "weight_matrix",
]


def weight_matrix(value: object, name: str, size: int) -> np.ndarray:
    """A (size, size) symmetric positive semidefinite weight from a vector or a matrix.

    Parameters
    ----------
    value : (size,) or (size, size) array_like
        Diagonal weights, or a full symmetric matrix.
    name : str
        Argument name for error messages.
    size : int
        Expected dimension.

    Returns
    -------
    (size, size) ndarray

    Raises
    ------
    ConfigurationError
        A negative diagonal weight, an asymmetric matrix or a negative eigenvalue.
    DimensionError
        Wrong shape.
    """
    arr = np.asarray(value, dtype=float)
    if arr.ndim <= 1:
        w = as_vector(value, name, size)
        if np.any(w < 0):
            i = int(np.flatnonzero(w < 0)[0])
            raise ConfigurationError(
                f"{name}: expected non-negative weights (PSD), got {w[i]:g} at index {i}"
            )
        return np.diag(w)
    mat = as_matrix(value, name, (size, size))
    if not np.allclose(mat, mat.T, rtol=1e-10, atol=1e-12 * max(1.0, np.abs(mat).max())):
        raise ConfigurationError(f"{name}: expected a symmetric matrix, got an asymmetric one")
    mat = 0.5 * (mat + mat.T)
    lam = float(np.linalg.eigvalsh(mat).min()) if size else 0.0
    if lam < -1e-10 * max(1.0, np.abs(mat).max()):
        raise ConfigurationError(
            f"{name}: expected a positive semidefinite matrix, got smallest eigenvalue {lam:.3g}"
        )
    return mat


def bound_vector(value: object, name: str, size: int, default: float) -> np.ndarray:
    """A (size,) bound vector: None -> ``default`` everywhere, a scalar is broadcast, ±inf allowed.

    Raises
    ------
    ConfigurationError
        A NaN entry.
    DimensionError
        Wrong length.
    """
    if value is None:
        return np.full(size, default)
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(size, float(arr))
    vec = as_vector(arr, name, size, finite=False)
    if np.any(np.isnan(vec)):
        raise ConfigurationError(f"{name}: expected numbers or ±inf, got NaN")
    return vec


def check_order(lo: np.ndarray, hi: np.ndarray, lo_name: str, hi_name: str) -> None:
    """Raise :class:`~auvlab.exceptions.InfeasibleError` if some ``lo[i] > hi[i]``."""
    bad = np.flatnonzero(lo > hi)
    if bad.size:
        i = int(bad[0])
        raise InfeasibleError(
            f"{lo_name}/{hi_name}: expected {lo_name} <= {hi_name}, got {lo_name}[{i}] = "
            f"{lo[i]:g} > {hi_name}[{i}] = {hi[i]:g}"
        )


def named_weights(value: object, names: Sequence[str], what: str) -> object:
    """A weight given as ``{name: w}`` becomes the diagonal vector over ``names``.

    Arrays pass through unchanged (they are validated by :func:`weight_matrix`).

    Examples
    --------
    >>> named_weights({"b": 2.0}, ("a", "b"), "Q")
    array([0., 2.])
    """
    if isinstance(value, Mapping):
        vec = np.zeros(len(names))
        for key, w in value.items():
            if key not in names:
                raise ConfigurationError(
                    f"{what}: unknown name {key!r}; expected one of {list(names)}"
                )
            vec[list(names).index(key)] = float(w)
        return vec
    return value


def bound_pair(value: object, what: str) -> tuple[float, float]:
    """(lo, hi) from a pair (None = unbounded side) or a magnitude (symmetric ±).

    Examples
    --------
    >>> bound_pair(2.0, "rate"), bound_pair((None, 1.0), "z")
    ((-2.0, 2.0), (-inf, 1.0))
    """
    if np.ndim(value) == 0:
        v = float(value)  # type: ignore[arg-type]
        if v < 0:
            raise ConfigurationError(
                f"{what}: expected a magnitude >= 0 or a (lo, hi) pair, got {v}"
            )
        return -v, v
    try:
        lo, hi = value  # type: ignore[misc]
    except (TypeError, ValueError):
        raise ConfigurationError(f"{what}: expected a (lo, hi) pair, got {value!r}") from None
    lo = -np.inf if lo is None else float(lo)
    hi = np.inf if hi is None else float(hi)
    if np.isnan(lo) or np.isnan(hi):
        raise ConfigurationError(f"{what}: expected numbers or None, got {value!r}")
    return lo, hi


def bounds_by_name(
    spec: Mapping[str, object] | None,
    names: Sequence[str],
    what: str,
    units: Mapping[str, str],
    *,
    symmetric_scalar: bool,
) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bound vectors over ``names`` from ``{name: (lo, hi)}``.

    Parameters
    ----------
    spec : dict {name: (lo, hi) or magnitude}, or None
        The bounds given; names not listed are unbounded.
    names : sequence of str
        The signal names, in vector order.
    what : str
        Argument name for error messages.
    units : dict {name: unit}
        Units of the signals; a bound on a signal whose unit starts with "rad" must look like
        radians (:func:`auvlab._validation.check_radians`).
    symmetric_scalar : bool
        Accept a bare magnitude ``m`` as ``(-m, m)`` (rate limits); else a pair is required.

    Returns
    -------
    lo, hi : (len(names),) ndarray
        ±inf where unbounded.
    """
    lo = np.full(len(names), -np.inf)
    hi = np.full(len(names), np.inf)
    if spec is None:
        return lo, hi
    if not isinstance(spec, Mapping):
        raise ConfigurationError(f"{what}: expected a dict {{name: (lo, hi)}}, got {spec!r}")
    for key, val in spec.items():
        if key not in names:
            raise ConfigurationError(f"{what}: unknown name {key!r}; expected one of {list(names)}")
        if not symmetric_scalar and np.ndim(val) == 0:
            raise ConfigurationError(f"{what}[{key!r}]: expected a (lo, hi) pair, got {val!r}")
        a, b = bound_pair(val, f"{what}[{key!r}]")
        if units.get(key, "").startswith("rad"):
            for v in (a, b):
                if np.isfinite(v):
                    check_radians(v, f"{what}[{key!r}]")
        i = list(names).index(key)
        lo[i], hi[i] = a, b
    return lo, hi
