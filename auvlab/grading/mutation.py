"""Catch student functions that change their arguments in place.

The ``student`` fixture hands the graded tests a :class:`GuardedModule`: a view of the student's
module whose public functions are wrapped by :func:`guard_arguments`. For each call, every
numpy-array, list or dict argument is deep-copied before the call and compared with its copy
after it; if the function changed one in place (and otherwise returned normally), the call raises
:class:`ArgumentMutatedError`, which the grader reports as ``"failed"`` for that test only.

Only calls made by the tests are checked: the module's own globals are untouched, so the
student's functions still call each other (and may modify their private copies) unwrapped.
Classes, constants and imported helpers are passed through as they are.

Examples
--------
>>> import numpy as np
>>> def skew(a):
...     a[1] = 0.0
...     return a
>>> try:
...     guard_arguments(skew)(np.array([1.0, 2.0, 3.0]))
... except ArgumentMutatedError as exc:
...     print(str(exc).replace("; ", ";\\n"))
your function skew changed its argument `a` in place (index [1]: 2.0 -> 0.0);
return a new array instead
"""

from __future__ import annotations

import copy
import functools
import inspect
from collections.abc import Callable
from types import ModuleType
from typing import Any

import numpy as np

__all__ = ["ArgumentMutatedError", "GuardedModule", "describe_change", "guard_arguments"]

_GUARDED = (np.ndarray, list, dict)
_NOUN = {np.ndarray: "array", list: "list", dict: "dict"}


class ArgumentMutatedError(AssertionError):
    """A student function changed one of its arguments in place (reported as ``"failed"``)."""


def _scalar(value: Any) -> str:
    if isinstance(value, np.generic):
        value = value.item()
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _arrays_equal(a: np.ndarray, b: np.ndarray) -> bool:
    try:
        return bool(np.array_equal(a, b, equal_nan=True))
    except TypeError:  # equal_nan needs a numeric dtype
        try:
            return bool(np.array_equal(a, b))
        except Exception:  # incomparable content: do not accuse
            return True


def describe_change(before: Any, after: Any) -> str | None:
    """Say where ``after`` differs from ``before`` (its deep copy), or ``None`` if it does not.

    Parameters
    ----------
    before : object
        The copy taken before the call.
    after : object
        The same argument after the call.

    Returns
    -------
    change : str or None
        ``"index [1]: 2.0 -> 0.0"``, ``"shape (3,) -> (4,)"``, ``"length 2 -> 3"``,
        ``"key 'k': 1 -> 2"``, ... ; ``None`` when equal.

    Examples
    --------
    >>> describe_change(np.zeros((2, 2)), np.array([[0.0, 0.0], [0.0, 5.0]]))
    'index [1, 1]: 0.0 -> 5.0'
    >>> describe_change([1, [2, 3]], [1, [2, 4]])
    'index [1][1]: 3 -> 4'
    >>> describe_change({"a": 1}, {"a": 1, "b": 2}) is None
    False
    >>> describe_change(np.array([np.nan]), np.array([np.nan])) is None
    True
    """
    if isinstance(before, np.ndarray) and isinstance(after, np.ndarray):
        if before.shape != after.shape:
            return f"shape {before.shape} -> {after.shape}"
        if before.dtype != after.dtype:
            return f"dtype {before.dtype} -> {after.dtype}"
        if _arrays_equal(before, after):
            return None
        if before.ndim == 0:
            return f"value {_scalar(before[()])} -> {_scalar(after[()])}"
        try:
            differ = ~((before == after) | ((before != before) & (after != after)))
            index = tuple(int(i) for i in np.argwhere(differ)[0])
        except Exception:
            return "its values changed"
        where = ", ".join(str(i) for i in index)
        return f"index [{where}]: {_scalar(before[index])} -> {_scalar(after[index])}"
    if isinstance(before, list | tuple) and type(before) is type(after):
        if len(before) != len(after):
            return f"length {len(before)} -> {len(after)}"
        for i, (b, a) in enumerate(zip(before, after, strict=True)):
            inner = describe_change(b, a)
            if inner is not None:
                if inner.startswith("index "):
                    return f"index [{i}]{inner[len('index ') :]}"
                return f"index [{i}]: {inner}"
        return None
    if isinstance(before, dict) and isinstance(after, dict):
        added = [k for k in after if k not in before]
        removed = [k for k in before if k not in after]
        if added:
            return f"key {added[0]!r} added"
        if removed:
            return f"key {removed[0]!r} removed"
        for key in before:
            inner = describe_change(before[key], after[key])
            if inner is not None:
                return f"key {key!r}: {inner}"
        return None
    if type(before) is not type(after):
        return f"{_scalar(before)} -> {_scalar(after)}"
    try:
        same = bool(before == after)
    except Exception:  # incomparable objects: do not accuse
        return None
    return None if same else f"{_scalar(before)} -> {_scalar(after)}"


def _labelled_arguments(
    sig: inspect.Signature | None, args: tuple[Any, ...], kwargs: dict[str, Any]
) -> list[tuple[str, Any]]:
    """``(name, value)`` of every argument of the call (positional index if it cannot bind)."""
    if sig is not None:
        try:
            bound = sig.bind(*args, **kwargs)
        except TypeError:
            pass
        else:
            out: list[tuple[str, Any]] = []
            for name, value in bound.arguments.items():
                kind = sig.parameters[name].kind
                if kind is inspect.Parameter.VAR_POSITIONAL:
                    out += [(f"{name}[{i}]", v) for i, v in enumerate(value)]
                elif kind is inspect.Parameter.VAR_KEYWORD:
                    out += list(value.items())
                else:
                    out.append((name, value))
            return out
    return [(f"argument {i + 1}", v) for i, v in enumerate(args)] + list(kwargs.items())


def guard_arguments(func: Callable[..., Any], name: str | None = None) -> Callable[..., Any]:
    """Wrap ``func`` so that changing an array, list or dict argument in place raises.

    Parameters
    ----------
    func : callable
        The student's function.
    name : str, optional
        The name used in the message (default ``func.__name__``).

    Returns
    -------
    wrapper : callable
        Same signature (``functools.wraps``); raises :class:`ArgumentMutatedError` after a call
        that returned normally but changed an argument. Exceptions of ``func`` pass unchanged.

    Examples
    --------
    >>> guard_arguments(np.cumsum)(np.array([1.0, 2.0]))
    array([1., 3.])
    """
    label = name or getattr(func, "__name__", "?")
    try:
        sig: inspect.Signature | None = inspect.signature(func)
    except (TypeError, ValueError):
        sig = None

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        watched = []
        for arg_name, value in _labelled_arguments(sig, args, kwargs):
            if isinstance(value, _GUARDED):
                try:
                    watched.append((arg_name, value, copy.deepcopy(value)))
                except Exception:  # cannot be copied: cannot be checked
                    continue
        result = func(*args, **kwargs)
        for arg_name, value, before in watched:
            change = describe_change(before, value)
            if change is not None:
                noun = next(n for t, n in _NOUN.items() if isinstance(value, t))
                raise ArgumentMutatedError(
                    f"your function {label} changed its argument `{arg_name}` in place "
                    f"({change}); return a new {noun} instead"
                )
        return result

    wrapper.__auvlab_guarded__ = True  # type: ignore[attr-defined]
    return wrapper


def _is_guarded_target(module: ModuleType, name: str, obj: Any) -> bool:
    """A public plain function defined in ``module`` (or named in its ``__all__``)."""
    if name.startswith("_") or not inspect.isfunction(obj):
        return False
    if getattr(obj, "__auvlab_guarded__", False):
        return False
    exported = getattr(module, "__all__", ())
    return obj.__module__ == module.__name__ or name in exported


class GuardedModule(ModuleType):
    """A live view of a module whose public functions check their arguments for changes.

    Attribute reads go to the wrapped module at every access (constants and classes unchanged,
    rebinding inside the module is seen); functions defined in the module, or named in its
    ``__all__``, come wrapped by :func:`guard_arguments`. Attribute writes go to the module.

    Examples
    --------
    >>> import types
    >>> m = types.ModuleType("student")
    >>> exec("import numpy as np\\nK = 3\\ndef f(a):\\n    a += 1\\n    return a", m.__dict__)
    >>> g = GuardedModule(m)
    >>> g.K, g.np is np, g.f(2)
    (3, True, 3)
    >>> try:
    ...     g.f(np.ones(2))
    ... except ArgumentMutatedError as exc:
    ...     print(exc)  # doctest: +ELLIPSIS
    your function f changed its argument `a` in place (index [0]: 1.0 -> 2.0); return a new...
    """

    def __init__(self, module: ModuleType) -> None:
        super().__init__(module.__name__, module.__doc__)
        object.__setattr__(self, "_auvlab_module", module)
        object.__setattr__(self, "_auvlab_wrappers", {})
        for key in ("__file__", "__spec__", "__loader__"):
            if hasattr(module, key):
                object.__setattr__(self, key, getattr(module, key))

    def __getattr__(self, name: str) -> Any:
        module = object.__getattribute__(self, "_auvlab_module")
        obj = getattr(module, name)
        if not _is_guarded_target(module, name, obj):
            return obj
        wrappers = object.__getattribute__(self, "_auvlab_wrappers")
        cached = wrappers.get(name)
        if cached is None or cached[0] is not obj:
            cached = (obj, guard_arguments(obj, name))
            wrappers[name] = cached
        return cached[1]

    def __setattr__(self, name: str, value: Any) -> None:
        setattr(object.__getattribute__(self, "_auvlab_module"), name, value)

    def __delattr__(self, name: str) -> None:
        delattr(object.__getattribute__(self, "_auvlab_module"), name)

    def __dir__(self) -> list[str]:
        return dir(object.__getattribute__(self, "_auvlab_module"))
