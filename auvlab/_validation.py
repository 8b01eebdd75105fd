"""Argument checks shared by every public function (private module).

Each helper raises an :mod:`auvlab.exceptions` error whose message names the argument, the
expected value and the received one, so that a student never sees a numpy traceback from deep
inside the library.
"""

from __future__ import annotations

import numbers
import sys
from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike

from .exceptions import (
    ConfigurationError,
    DimensionError,
    InfeasibleError,
    NonFiniteError,
    UnitError,
)

__all__ = [
    "MAX_WORK_BYTES",
    "as_array",
    "as_matrix",
    "as_vector",
    "bound_vector",
    "check_choice",
    "check_finite_result",
    "check_horizons",
    "check_indices",
    "check_int",
    "check_order",
    "check_pitch",
    "check_plane_angles",
    "check_positive",
    "check_radians",
    "check_real",
    "check_work_size",
    "plain_system",
    "weight_array",
    "weight_matrix",
    "weight_size",
]

MAX_WORK_BYTES = 2 * 1024**3
"""The largest allocation (2 GiB) a public function starts on a caller's behalf.

A larger estimate (a horizon of thousands of steps, a simulation of millions of samples) is
refused before anything is allocated, with the estimate in the message: such a request is almost
always a typo (``t_final=1e6`` for ``1e3``), and an ``out of memory`` after an hour is not an
answer."""

PLANE_LIMIT_RAD = np.pi / 2
"""A control-plane angle beyond ±90° is not a plane angle: it was given in degrees."""


def _describe(value: object) -> str:
    arr = np.asarray(value) if not isinstance(value, str) else None
    if arr is not None and arr.dtype != object:
        return f"shape {arr.shape}"
    return f"{type(value).__name__}"


def _to_float_array(value: object, name: str) -> np.ndarray:
    if isinstance(value, str):
        raise DimensionError(f"{name}: expected a numeric array, got str ({value!r})")
    if _is_complex(value):
        raise DimensionError(
            f"{name}: expected real numbers, got complex values (auvlab does not drop imaginary "
            "parts silently; pass np.real(...) if that is what you mean)"
        )
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise DimensionError(
            f"{name}: expected a numeric array, got {type(value).__name__} ({exc})"
        ) from None
    return arr


def _is_complex(value: object) -> bool:
    if isinstance(value, (complex, np.complexfloating)):
        return True
    if isinstance(value, np.ndarray):
        return value.dtype.kind == "c" or (value.dtype == object and _holds_complex(value.tolist()))
    return _holds_complex(value)


def _holds_complex(value: object) -> bool:
    """Whether a (nested) list or tuple holds a complex number (cheap: stops at the first)."""
    if isinstance(value, (list, tuple)):
        return any(isinstance(v, complex) or _holds_complex(v) for v in value)
    return False


def _check_finite(arr: np.ndarray, name: str) -> None:
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))
        where = tuple(int(i) for i in bad[0]) if bad.size else ()
        raise NonFiniteError(
            f"{name}: expected finite values, got {arr[where] if where else arr} at index {where}"
        )


def as_array(value: object, name: str, *, finite: bool = True) -> np.ndarray:
    """Return ``value`` as a new float array of any shape (real and, by default, finite)."""
    arr = _to_float_array(value, name)
    if finite:
        _check_finite(arr, name)
    return arr


def as_vector(
    value: object,
    name: str,
    size: int | None = None,
    *,
    finite: bool = True,
    labels: Sequence[str] | None = None,
) -> np.ndarray:
    """Return ``value`` as a new 1-D float array, checking its length and finiteness.

    A scalar is accepted when ``size`` is 1. ``labels`` (one per entry) make the non-finite
    message name the signal instead of an index.
    """
    if type(value) is np.ndarray and value.dtype == np.float64 and value.ndim == 1:
        arr = value.copy()  # the common call (a float vector): nothing to convert
    else:
        arr = _to_float_array(value, name)
    if arr.ndim == 0 and size in (None, 1):
        arr = arr.reshape(1)
    if arr.ndim != 1 or (size is not None and arr.shape[0] != size):
        expected = f"({size},)" if size is not None else "a 1-D array"
        raise DimensionError(f"{name}: expected shape {expected}, got {_describe(value)}")
    if finite and not np.all(np.isfinite(arr)):
        i = int(np.flatnonzero(~np.isfinite(arr))[0])
        label = f"{labels[i]!r}" if labels is not None and i < len(labels) else f"index {i}"
        raise NonFiniteError(f"{name}: expected finite values, got {arr[i]} at {label}")
    return arr


def as_matrix(
    value: object,
    name: str,
    shape: tuple[int | None, int | None] | None = None,
    *,
    finite: bool = True,
) -> np.ndarray:
    """Return ``value`` as a new 2-D float array, checking its shape (``None`` = any size)."""
    arr = _to_float_array(value, name)
    if arr.ndim != 2:
        raise DimensionError(
            f"{name}: expected a 2-D array"
            + (f" of shape {_fmt_shape(shape)}" if shape else "")
            + f", got {_describe(value)}"
        )
    if shape is not None:
        for want, got in zip(shape, arr.shape, strict=True):
            if want is not None and want != got:
                raise DimensionError(f"{name}: expected shape {_fmt_shape(shape)}, got {arr.shape}")
    if finite:
        _check_finite(arr, name)
    return arr


def _fmt_shape(shape: tuple[int | None, int | None] | None) -> str:
    if shape is None:
        return "(?, ?)"
    return "(" + ", ".join("?" if s is None else str(s) for s in shape) + ")"


def is_control_instance(obj: object, class_name: str) -> bool:
    """Whether ``obj`` is a ``control.<class_name>``, without importing python-control.

    An object cannot be an instance of a python-control class unless python-control has been
    imported, so the check only looks at an already imported ``control`` module (importing it
    costs about a second, which ``auvlab paper`` does not need to pay).

    Examples
    --------
    >>> is_control_instance(1.0, "StateSpace")
    False
    """
    ct = sys.modules.get("control")
    return ct is not None and isinstance(obj, getattr(ct, class_name))


def check_int(value: object, name: str, *, minimum: int | None = None) -> int:
    """Return ``value`` as an ``int`` (bools rejected), at least ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ConfigurationError(f"{name}: expected an integer, got {value!r}")
    value = int(value)
    if minimum is not None and value < minimum:
        raise ConfigurationError(f"{name}: expected an integer >= {minimum}, got {value}")
    return value


def check_indices(values: Sequence[int] | np.ndarray, n: int, name: str) -> np.ndarray:
    """Return ``values`` as an int array of distinct indices in [0, n)."""
    idx = np.asarray(values, dtype=int).reshape(-1)
    if idx.size and (idx.min() < 0 or idx.max() >= n):
        raise ConfigurationError(f"{name}: expected indices in [0, {n}), got {idx.tolist()}")
    if np.unique(idx).size != idx.size:
        raise ConfigurationError(f"{name}: indices must be distinct, got {idx.tolist()}")
    return idx


def check_horizons(Np: object, Nc: object) -> tuple[int, int]:
    """Return (Np, Nc) as ints with ``1 <= Nc <= Np``; ``Nc=None`` means ``Nc = Np``."""
    Np_i = check_int(Np, "Np", minimum=1)
    Nc_i = Np_i if Nc is None else check_int(Nc, "Nc", minimum=1)
    if Nc_i > Np_i:
        raise ConfigurationError(f"Nc: expected 1 <= Nc <= Np = {Np_i}, got {Nc_i}")
    return Np_i, Nc_i


def check_positive(
    value: object,
    name: str,
    *,
    allow_zero: bool = False,
    maximum: float | None = None,
    unit: str = "",
) -> float:
    """Return ``value`` as a finite float that is > 0 (or >= 0 with ``allow_zero``).

    ``maximum`` (optional) is the largest value that makes physical sense; ``unit`` is appended
    to the numbers in the message.
    """
    value = check_real(value, name)
    if value < 0 or (value == 0 and not allow_zero):
        rel = ">= 0" if allow_zero else "> 0"
        raise ConfigurationError(f"{name}: expected a number {rel}, got {value}")
    if maximum is not None and value > maximum:
        raise ConfigurationError(
            f"{name}: expected a number <= {maximum:g}{unit}, got {value:g}{unit}"
        )
    return value


def check_real(
    value: object,
    name: str,
    *,
    minimum: float | None = None,
    maximum: float | None = None,
    unit: str = "",
) -> float:
    """Return ``value`` as a finite float in ``[minimum, maximum]`` (either end optional).

    Examples
    --------
    >>> check_real(10.0, "depth", minimum=0.0)
    10.0
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ConfigurationError(f"{name}: expected a real number, got {value!r}")
    value = float(value)
    if not np.isfinite(value):
        raise NonFiniteError(f"{name}: expected a finite number, got {value}")
    if (minimum is not None and value < minimum) or (maximum is not None and value > maximum):
        lo = "-inf" if minimum is None else f"{minimum:g}"
        hi = "inf" if maximum is None else f"{maximum:g}"
        raise ConfigurationError(f"{name}: expected a number in [{lo}, {hi}]{unit}, got {value:g}")
    return value


def check_choice(value: object, name: str, choices: Sequence[str]) -> str:
    """Return ``value`` if it is one of ``choices``, else raise with the list of choices."""
    if not isinstance(value, str) or value not in choices:
        raise ConfigurationError(f"{name}: expected one of {list(choices)}, got {value!r}")
    return value


def check_radians(
    value: float, name: str, *, limit: float = 2 * np.pi, per_second: bool = False
) -> float:
    """Reject an angle (or angular rate) beyond ``limit`` rad (rad/s): likely given in degrees."""
    value = float(value)
    if abs(value) > limit:
        what, unit = (
            ("a rate in radians per second", "rad/s")
            if per_second
            else ("an angle in radians", "rad")
        )
        raise UnitError(
            f"{name}: expected {what} with |value| <= {limit:.4g}, got {value:g} "
            f"(did you pass degrees? use np.deg2rad({value:g}) = {np.deg2rad(value):.4g} {unit})"
        )
    return value


def check_pitch(theta: float, name: str, limit: float = np.pi / 2) -> float:
    """Reject a pitch angle with |θ| > ``limit``: outside the zyx Euler range, or given in degrees.

    A state given by the user (an initial condition, a linearization point) has |θ| < π/2; the
    right-hand side of the ODE uses ``limit=2π``, because an adaptive integrator evaluates trial
    stages that may leave the Euler range before the step is rejected, while no value given in
    radians exceeds a full turn. (θ = ±π/2 itself is the singularity, reported by the callers as
    a SingularityError.)

    Examples
    --------
    >>> check_pitch(0.1, "x0['theta']")
    0.1
    """
    theta = float(theta)
    if abs(theta) > limit:
        bound = "pi/2 (zyx Euler angles)" if limit == np.pi / 2 else f"{limit:.4g}"
        raise UnitError(
            f"{name}: expected a pitch angle in radians with |theta| < {bound}, "
            f"got {theta:g} (did you pass degrees? np.deg2rad({theta:g}) = "
            f"{np.deg2rad(theta):.4g} rad)"
        )
    return theta


def check_plane_angles(u: np.ndarray, name: str, labels: Sequence[str]) -> np.ndarray:
    """Reject a control-plane angle (every input but ``n``) beyond ±π/2: degrees, not radians."""
    for i, label in enumerate(labels):
        if label != "n" and abs(u[i]) > PLANE_LIMIT_RAD:
            check_radians(u[i], f"{name}[{label!r}]", limit=PLANE_LIMIT_RAD)
    return u


def check_finite_result(value: np.ndarray, what: str, cause: str) -> np.ndarray:
    """Raise :class:`NonFiniteError` when a computed ``value`` is not finite (an overflow).

    ``what`` names the result, ``cause`` the arguments that made it (with their magnitudes), so
    that the message says which input to shrink instead of handing back NaN.
    """
    if not np.all(np.isfinite(value)):
        raise NonFiniteError(f"{what}: the result is not finite (overflow); {cause}")
    return value


def _fmt_bytes(n: float) -> str:
    for unit, size in (("PB", 1e15), ("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n / 1e3:.3g} kB"


def _fmt_seconds(s: float) -> str:
    if s >= 86400:
        return f"{s / 86400:.3g} days"
    if s >= 3600:
        return f"{s / 3600:.3g} h"
    if s >= 60:
        return f"{s / 60:.3g} min"
    return f"{s:.3g} s"


def check_work_size(
    name: str,
    value: object,
    n_bytes: float,
    *,
    seconds: float | None = None,
    limit: float = MAX_WORK_BYTES,
) -> None:
    """Refuse, before allocating, work that needs more than ``limit`` bytes.

    Examples
    --------
    >>> check_work_size("Np", 10, 1e6)
    >>> check_work_size("Np", 10**6, 1e13)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    auvlab.exceptions.ConfigurationError: Np: refusing 1000000: it would need about 10 TB ...
    """
    if n_bytes > limit:
        eta = "" if seconds is None else f" and about {_fmt_seconds(seconds)} of computing"
        raise ConfigurationError(
            f"{name}: refusing {value!r}: it would need about {_fmt_bytes(n_bytes)} of memory"
            f"{eta} (limit {_fmt_bytes(limit)})"
        )


def weight_array(value: ArrayLike | Mapping[str, float] | None, name: str) -> np.ndarray:
    """``value`` as a float array, or a clear error for None, a dict, text or complex."""
    if value is None:
        raise ConfigurationError(
            f"{name}: expected weights (a vector of diagonal weights or a matrix), got None"
        )
    if isinstance(value, Mapping):
        raise ConfigurationError(
            f"{name}: expected a vector or matrix of weights, got a dict (weights by name are "
            "for MPCController, whose states and inputs have names)"
        )
    return as_array(value, name, finite=False)


def weight_size(value: ArrayLike | Mapping[str, float] | None, name: str) -> int:
    """The dimension of a weight (a vector or a square matrix; a scalar is 1), checked as such."""
    arr = weight_array(value, name)
    return int(arr.shape[0]) if arr.ndim >= 1 else 1


def weight_matrix(value: ArrayLike, name: str, size: int) -> np.ndarray:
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
    arr = weight_array(value, name)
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
    diagonal = not np.any(mat - np.diag(np.diag(mat)))  # then PSD iff no negative entry
    lam = float(np.diag(mat).min() if diagonal else np.linalg.eigvalsh(mat).min()) if size else 0.0
    if lam < -1e-10 * max(1.0, np.abs(mat).max()):
        raise ConfigurationError(
            f"{name}: expected a positive semidefinite matrix, got smallest eigenvalue {lam:.3g}"
        )
    return mat


def bound_vector(
    value: ArrayLike | None, name: str, size: int | None, default: float | None = None
) -> np.ndarray:
    """A bound vector, ±inf allowed (no NaN): None -> ``default`` everywhere, a scalar broadcast.

    With ``size=None`` any length is accepted (a scalar is one entry).

    Raises
    ------
    ConfigurationError
        A NaN entry.
    DimensionError
        Wrong length (or ``None`` without a default).
    """
    if value is None and default is not None and size is not None:
        return np.full(size, default)
    arr = value
    if value is not None and size is not None and np.ndim(value) == 0:
        arr = np.full(size, float(as_array(value, name, finite=False)))
    vec = as_vector(arr, name, size, finite=False)
    if np.any(np.isnan(vec)):
        i = int(np.flatnonzero(np.isnan(vec))[0])
        raise ConfigurationError(f"{name}: expected numbers or ±inf, got NaN at index {i}")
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


def plain_system(
    A: object, B: object, d: object
) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(A, B, d) as given when they are finite float64 ndarrays of shapes (n, n), (n, m), (n,).

    The common call of the linear-model functions, recognized in a few operations (n, m >= 1);
    anything else returns None and goes through the full validation and its messages.
    """
    if not (type(A) is np.ndarray and type(B) is np.ndarray and type(d) is np.ndarray):
        return None
    if A.ndim != 2 or B.ndim != 2 or d.ndim != 1:
        return None
    n, m = B.shape
    if A.shape != (n, n) or d.shape != (n,) or n == 0 or m == 0:
        return None
    if A.dtype != np.float64 or B.dtype != np.float64 or d.dtype != np.float64:
        return None
    if not (np.isfinite(A).all() and np.isfinite(B).all() and np.isfinite(d).all()):
        return None
    return A, B, d
