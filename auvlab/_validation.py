"""Argument checks shared by every public function (private module).

Each helper raises an :mod:`auvlab.exceptions` error whose message names the argument, the
expected value and the received one, so that a student never sees a numpy traceback from deep
inside the library.
"""

from __future__ import annotations

import numbers
import sys
from collections.abc import Sequence

import numpy as np

from .exceptions import ConfigurationError, DimensionError, NonFiniteError, UnitError

__all__ = [
    "as_matrix",
    "as_vector",
    "check_choice",
    "check_int",
    "check_positive",
    "check_radians",
]


def _describe(value: object) -> str:
    arr = np.asarray(value) if not isinstance(value, str) else None
    if arr is not None and arr.dtype != object:
        return f"shape {arr.shape}"
    return f"{type(value).__name__}"


def _to_float_array(value: object, name: str) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise DimensionError(
            f"{name}: expected a numeric array, got {type(value).__name__} ({exc})"
        ) from None
    return arr


def _check_finite(arr: np.ndarray, name: str) -> None:
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))
        where = tuple(int(i) for i in bad[0]) if bad.size else ()
        raise NonFiniteError(
            f"{name}: expected finite values, got {arr[where] if where else arr} at index {where}"
        )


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


def check_positive(value: object, name: str, *, allow_zero: bool = False) -> float:
    """Return ``value`` as a finite float that is > 0 (or >= 0 with ``allow_zero``)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ConfigurationError(f"{name}: expected a real number, got {value!r}")
    value = float(value)
    if not np.isfinite(value):
        raise NonFiniteError(f"{name}: expected a finite number, got {value}")
    if value < 0 or (value == 0 and not allow_zero):
        rel = ">= 0" if allow_zero else "> 0"
        raise ConfigurationError(f"{name}: expected a number {rel}, got {value}")
    return value


def check_choice(value: object, name: str, choices: Sequence[str]) -> str:
    """Return ``value`` if it is one of ``choices``, else raise with the list of choices."""
    if not isinstance(value, str) or value not in choices:
        raise ConfigurationError(f"{name}: expected one of {list(choices)}, got {value!r}")
    return value


def check_radians(value: float, name: str, *, limit: float = 2 * np.pi) -> float:
    """Reject an angle whose magnitude exceeds ``limit`` rad: it was probably given in degrees."""
    value = float(value)
    if abs(value) > limit:
        raise UnitError(
            f"{name}: expected an angle in radians with |value| <= {limit:.4g}, got {value:g} "
            f"(did you pass degrees? use np.deg2rad({value:g}) = {np.deg2rad(value):.4g} rad)"
        )
    return value
