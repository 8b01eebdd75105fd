"""Assertion helpers for graded tests: messages that name the inputs and say what is wrong.

A graded test calls the student's function, computes the expected value with the library (the
answer key) and hands both to :func:`assert_close`. When they differ, the message a student reads
names the call (``euler_rate_matrix(phi=0.5, theta=-0.3)``), then says what is wrong in this
order: the type (``returned None``), the shape, non-finite entries, and finally the largest error
with its index (and row/column for matrices), the two values there and how many entries differ.

Every helper lets :class:`NotImplementedError` propagate untouched, so an unfinished stub is
reported as "not attempted" by the grader rather than as a wrong answer.

Examples
--------
>>> import numpy as np
>>> try:
...     assert_close(np.eye(2), [[1.0, 0.0], [0.5, 1.0]], name="T", inputs={"phi": 0.1})
... except AssertionError as exc:
...     print(exc)
T(phi=0.1): wrong value.
  largest error 0.5 at index [1, 0] (row 2, column 1): got 0, expected 0.5
  1 of 4 entries outside the tolerance |got - expected| <= 1e-09 + 1e-06*|expected|
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

__all__ = [
    "assert_close",
    "assert_shape",
    "describe_call",
    "diagnose",
    "expect_raises",
    "format_value",
]

_MAX_VALUE_CHARS = 160


def format_value(value: Any, *, precision: int = 6) -> str:
    """Format an input or result compactly for a feedback message.

    Parameters
    ----------
    value : object
        A number, an array_like or anything else (shown with ``repr``).
    precision : int
        Significant digits of floats.

    Returns
    -------
    text : str
        At most about 160 characters; long arrays are summarised by numpy.

    Examples
    --------
    >>> format_value(0.30000000000000004)
    '0.3'
    >>> format_value(np.array([0.0, 1.0, 2.5]))
    '[0, 1, 2.5]'
    """
    if isinstance(value, bool | str) or value is None:
        return repr(value)
    if isinstance(value, int | float | np.integer | np.floating):
        return (
            f"{float(value):.{precision}g}"
            if isinstance(value, float | np.floating)
            else str(value)
        )
    if isinstance(value, np.ndarray | list | tuple) and _not_a_number(value) is None:
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            text = repr(value)
        else:
            text = np.array2string(
                arr,
                separator=", ",
                threshold=24,
                edgeitems=3,
                max_line_width=10_000,
                formatter={"float_kind": lambda x: f"{x:.{precision}g}"},
            )
    else:
        text = repr(value)
    text = " ".join(text.split())
    if len(text) > _MAX_VALUE_CHARS:
        text = text[: _MAX_VALUE_CHARS - 3] + "..."
    return text


def describe_call(name: str | None, inputs: Mapping[str, Any] | None) -> str:
    """Return ``name(arg=value, ...)``, the header of every feedback message.

    Examples
    --------
    >>> describe_call("euler_rate_matrix", {"phi": 0.5, "theta": -0.3})
    'euler_rate_matrix(phi=0.5, theta=-0.3)'
    >>> describe_call(None, None)
    'result'
    """
    head = name or "result"
    if inputs is None:
        return head
    args = ", ".join(f"{key}={format_value(val)}" for key, val in inputs.items())
    return f"{head}({args})"


def _index_text(index: tuple[int, ...]) -> str:
    text = "[" + ", ".join(str(i) for i in index) + "]"
    if len(index) == 2:
        text += f" (row {index[0] + 1}, column {index[1] + 1})"
    return text


def _distinct(got: Any, expected: Any) -> tuple[str, str]:
    """Both values with the digits that tell them apart (5516.24 and 5516.24 do not)."""
    for precision in (6, 9, 12, 17):
        a, b = format_value(got, precision=precision), format_value(expected, precision=precision)
        if a != b:
            break
    return a, b


def _shape_text(shape: tuple[int, ...]) -> str:
    return f"{shape} (a single number)" if shape == () else str(shape)


def _not_a_number(value: Any) -> str | None:
    """What in ``value`` only looks numeric to numpy (text, None), or None if nothing does.

    ``np.asarray(["0.5", None], dtype=float)`` is ``[0.5, nan]``: text would pass as the number
    it spells and None as a missing value, so both are named before any conversion.
    """
    if isinstance(value, str | bytes):
        return "it is text, not a number"
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError):  # ragged and the like: said by the conversion below
        return None
    if raw.dtype.kind not in "USO":
        return None
    for index, entry in np.ndenumerate(raw):
        if entry is None or isinstance(entry, str | bytes):
            what = "None" if entry is None else f"the text {str(entry)!r}"
            if raw.ndim == 0:
                return f"it is {what}" if entry is None else "it is text, not a number"
            return f"entry {_index_text(tuple(int(i) for i in index))} is {what}, not a number"
    return None


def assert_shape(
    actual: Any,
    shape: tuple[int, ...],
    *,
    inputs: Mapping[str, Any] | None = None,
    name: str | None = None,
) -> np.ndarray:
    """Check that a student's result is a numeric array of ``shape``; return it as an array.

    Raises
    ------
    AssertionError
        If ``actual`` is None, not numeric, complex, or of another shape.

    Examples
    --------
    >>> assert_shape([[1, 2], [3, 4]], (2, 2)).dtype
    dtype('float64')
    >>> try:
    ...     assert_shape(None, (3, 3), name="skew", inputs={"a": [1, 2, 3]})
    ... except AssertionError as exc:
    ...     print(exc)  # doctest: +ELLIPSIS
    skew(a=[1, 2, 3]): returned None, expected an array of shape (3, 3) (did you forget ...
    """
    call = describe_call(name, inputs)
    shape = tuple(shape)
    if actual is None:
        wanted = "a single number" if shape == () else f"an array of shape {shape}"
        raise AssertionError(
            f"{call}: returned None, expected {wanted} (did you forget the `return` statement?)."
        )
    not_a_number = _not_a_number(actual)
    if not_a_number is not None:
        raise AssertionError(
            f"{call}: returned {type(actual).__name__} {format_value(actual)}, which is not a "
            f"numeric array of shape {_shape_text(shape)}: {not_a_number}."
        )
    try:
        complex_values = np.iscomplexobj(actual)
    except (TypeError, ValueError):  # not an array at all: said below
        complex_values = False
    if complex_values:
        try:
            real_valued = not np.any(np.imag(np.asarray(actual)))
        except (TypeError, ValueError):
            real_valued = False
        why = (
            " (every imaginary part is 0: return the real part, e.g. np.real(...))"
            if real_valued
            else ""
        )
        raise AssertionError(f"{call}: returned complex values, expected real ones{why}.")
    try:
        arr = np.asarray(actual, dtype=float)
    except (TypeError, ValueError) as exc:
        raise AssertionError(
            f"{call}: returned {type(actual).__name__} {format_value(actual)}, which is not a "
            f"numeric array of shape {_shape_text(shape)} ({exc})."
        ) from None
    if arr.shape != shape:
        raise AssertionError(
            f"{call}: wrong shape: got {_shape_text(arr.shape)}, expected {_shape_text(shape)}."
        )
    return arr


def diagnose(
    actual: np.ndarray,
    expected: np.ndarray,
    *,
    rtol: float = 1e-6,
    atol: float = 1e-9,
    factors: Mapping[str, float] | None = None,
) -> list[tuple[str, str]]:
    """What a wrong array has in common with the right one: ``[(kind, text), ...]``.

    Kinds, most specific first: ``"factor:<name>"`` (off by a named factor such as ``dt``, in
    either direction), ``"sign"`` (the negative), ``"scale"`` (off by one common factor),
    ``"transposed"``, ``"rows"`` (the right rows in another order), ``"one_entry"`` (exactly one
    entry wrong). Each is only reported when it is true of these two arrays.

    Examples
    --------
    >>> diagnose(np.array([0.5, 1.0]), np.array([2.0, 4.0]), factors={"dt": 0.25})[0][0]
    'factor:dt'
    >>> right = np.array([[1.0, 2.0], [3.0, 4.0]])
    >>> [k for k, _ in diagnose(right[::-1], right)]
    ['rows']
    >>> diagnose(np.array([1.0, 2.0, 9.0]), np.array([1.0, 2.0, 3.0]))[-1][0]
    'one_entry'
    """

    def close(a: np.ndarray, b: np.ndarray) -> bool:
        return a.shape == b.shape and bool(np.all(np.abs(a - b) <= atol + rtol * np.abs(b)))

    out: list[tuple[str, str]] = []
    if actual.shape != expected.shape or not np.all(np.isfinite(actual)):
        return out
    nonzero = bool(np.any(np.abs(expected) > atol))
    if nonzero:
        for label, f in (factors or {}).items():
            f = float(f)
            if f in (0.0, 1.0) or not np.isfinite(f):
                continue
            if close(actual, expected * f):
                out.append(
                    (f"factor:{label}", f"every entry is {label} = {f:g} times the expected one")
                )
            elif close(actual, expected / f):
                out.append(
                    (
                        f"factor:{label}",
                        f"every entry is the expected one divided by {label} = {f:g}",
                    )
                )
        single = actual.size == 1
        if close(actual, -expected):
            what = "your value has" if single else "every entry has"
            out.append(("sign", f"{what} the wrong sign"))
        elif not out:
            k = int(np.argmax(np.abs(expected)))
            c = actual.flat[k] / expected.flat[k]
            if np.isfinite(c) and abs(c - 1.0) > 1e-6 and c != 0 and close(actual, c * expected):
                # any wrong number is some multiple of the right one: for a single number this
                # is its ratio, not a pattern among entries
                out.append(
                    ("scale", f"your value is {c:.6g} times the expected one")
                    if single
                    else ("scale", f"every entry is off by the same factor {c:.6g}")
                )
    if actual.ndim == 2 and actual.shape[0] == actual.shape[1] > 1:
        if not close(actual, actual.T) and close(actual.T, expected):
            out.append(("transposed", "your matrix is the transpose of the expected one"))
    if actual.ndim >= 1 and actual.shape[0] > 1 and not close(actual, expected):
        rows = list(range(actual.shape[0]))
        match = []
        for i in rows:
            js = [j for j in rows if j not in match and close(actual[i], expected[j])]
            if not js:
                break
            match.append(js[0])
        else:
            moved = [(i, j) for i, j in enumerate(match) if i != j]
            if moved and actual.ndim == 1:  # entries, numbered as the index in the message
                where = ", ".join(f"your entry [{i}] is entry [{j}]" for i, j in moved[:4])
                out.append(("rows", f"the entries are right but in the wrong order ({where})"))
            elif moved:
                where = ", ".join(f"your row {i + 1} is row {j + 1}" for i, j in moved[:4])
                out.append(("rows", f"the rows are right but in the wrong order ({where})"))
    outside = np.abs(actual - expected) > atol + rtol * np.abs(expected)
    if int(outside.sum()) == 1 and actual.size > 1:
        index = tuple(int(i) for i in np.argwhere(outside)[0])
        out.append(("one_entry", f"only one entry is wrong, at index {_index_text(index)}"))
    return out


def assert_close(
    actual: Any,
    expected: Any,
    *,
    inputs: Mapping[str, Any] | None = None,
    name: str | None = None,
    rtol: float = 1e-6,
    atol: float = 1e-9,
    hint: str | None = None,
    hints: Mapping[str, str] | None = None,
    factors: Mapping[str, float] | None = None,
    mistakes: Mapping[str, Any] | None = None,
) -> None:
    """Check a student's numeric result against the expected one, with a helpful message.

    Parameters
    ----------
    actual : array_like or object
        What the student's function returned.
    expected : array_like
        The answer (usually computed with the library).
    inputs : mapping of str to object, optional
        The arguments of the call, named as in the signature; they are shown in the message.
    name : str, optional
        The function's name, shown in the message.
    rtol, atol : float
        Entries agree when ``|actual - expected| <= atol + rtol * |expected|``.
    hint : str, optional
        One more line appended to the message of a wrong value (e.g. what the expected value
        is); shown whatever the mistake.
    hints : mapping of str to str, optional
        Lines shown only when :func:`diagnose` finds that kind of mistake (``"one_entry"``,
        ``"rows"``, ``"sign"``, ``"scale"``, ``"transposed"``, ``"factor:<name>"``); the
        diagnosis itself is always shown.
    factors : mapping of str to float, optional
        Named factors a value may be off by (e.g. ``{"dt": 0.25}``), for :func:`diagnose`.
    mistakes : mapping of str to array_like, optional
        Known wrong answers: hint text -> what that mistake returns (e.g. the result with the
        RPM not converted). A hint is shown only when the student's value is that one.

    Raises
    ------
    AssertionError
        If the type, the shape or any value disagrees. The message says, in this order:
        what was returned instead of an array, the shapes, non-finite entries, the largest error
        and where (index, and row/column for matrices), and how many entries are off.

    Notes
    -----
    The comparison is the one of :func:`numpy.testing.assert_allclose`; only the message differs.

    Examples
    --------
    >>> assert_close([1.0, 2.0], np.array([1.0, 2.0]))
    >>> try:
    ...     assert_close(np.ones(3), np.ones((3, 1)), name="f", inputs={"x": 2})
    ... except AssertionError as exc:
    ...     print(exc)
    f(x=2): wrong shape: got (3,), expected (3, 1).
    """
    call = describe_call(name, inputs)
    expected_arr = np.asarray(expected, dtype=float)
    actual_arr = assert_shape(actual, expected_arr.shape, inputs=inputs, name=name)
    bad_finite = ~np.isfinite(actual_arr) & np.isfinite(expected_arr)
    if np.any(bad_finite):
        where = tuple(int(i) for i in np.argwhere(bad_finite)[0])
        raise AssertionError(
            f"{call}: got {actual_arr[where]} at index {_index_text(where)}, expected "
            f"{format_value(expected_arr[where])} ({int(bad_finite.sum())} of "
            f"{actual_arr.size} entries are not finite)."
        )
    # where the expected value is not finite (±inf, nan) only that very value is right: a
    # tolerance there would be infinite (or nan) and accept anything
    special = ~np.isfinite(expected_arr)
    wrong_special = special & ~(
        (actual_arr == expected_arr) | (np.isnan(actual_arr) & np.isnan(expected_arr))
    )
    if np.any(wrong_special):
        where = tuple(int(i) for i in np.argwhere(wrong_special)[0])
        at = f" at index {_index_text(where)}" if actual_arr.ndim else ""
        raise AssertionError(
            f"{call}: wrong value{at}: got {format_value(actual_arr[where])}, expected "
            f"{format_value(expected_arr[where])} exactly ({int(wrong_special.sum())} of "
            f"{actual_arr.size} entries where a non-finite value is expected differ)."
        )
    with np.errstate(invalid="ignore"):
        err = np.where(special, 0.0, np.abs(actual_arr - expected_arr))
    tol = atol + rtol * np.abs(expected_arr)
    outside = err > tol
    if not np.any(outside):
        return
    excess = np.where(outside, err, -np.inf)
    where = tuple(int(i) for i in np.unravel_index(int(np.argmax(excess)), err.shape))
    got_text, expected_text = _distinct(actual_arr[where], expected_arr[where])
    lines = [
        f"{call}: wrong value.",
        f"  largest error {format_value(err[where], precision=4)} at index {_index_text(where)}: "
        f"got {got_text}, expected {expected_text}",
        f"  {int(outside.sum())} of {err.size} entries outside the tolerance "
        f"|got - expected| <= {atol:g} + {rtol:g}*|expected|",
    ]
    if actual_arr.ndim == 0:
        lines[1] = (
            f"  largest error {format_value(err[where], precision=4)}: got {got_text}, "
            f"expected {expected_text}"
        )
        del lines[2]
    try:
        dtype = np.asarray(actual).dtype
    except (TypeError, ValueError):
        dtype = None
    if dtype is not None and dtype.kind == "f" and dtype.itemsize < 8:
        lines.append(
            f"  your result is {dtype.name} (about {np.finfo(dtype).precision} significant "
            "digits); the tolerance needs float64: compute and return float64 arrays"
        )
    for text, wrong in (mistakes or {}).items():
        wrong_arr = np.asarray(wrong, dtype=float)
        if wrong_arr.shape == actual_arr.shape and np.all(
            np.abs(actual_arr - wrong_arr) <= atol + rtol * np.abs(wrong_arr)
        ):
            lines.append(f"  hint: {text}")
    for kind, text in diagnose(actual_arr, expected_arr, rtol=rtol, atol=atol, factors=factors):
        if kind != "one_entry":  # the count line above already says so
            lines.append(f"  {text}")
        if hints and kind in hints:
            lines.append(f"  hint: {hints[kind]}")
    if hint:
        lines.append(f"  hint: {hint}")
    raise AssertionError("\n".join(lines))


def expect_raises(
    exceptions: type[BaseException] | tuple[type[BaseException], ...],
    func: Callable[..., Any],
    /,
    *args: Any,
    name: str | None = None,
    why: str | None = None,
    **kwargs: Any,
) -> BaseException:
    """Check that ``func(*args, **kwargs)`` raises one of ``exceptions``.

    Parameters
    ----------
    exceptions : exception type or tuple of types
        What the call must raise (e.g. ``ValueError`` for an undefined input).
    func : callable
        The student's function.
    *args, **kwargs
        Its arguments; keyword arguments are also shown by name in the message.
    name : str, optional
        The function's name in the message (default ``func.__name__``).
    why : str, optional
        Why the call must fail, appended to the message.

    Returns
    -------
    exc : BaseException
        The exception that was raised.

    Raises
    ------
    AssertionError
        If the call returned, or raised something else. :class:`NotImplementedError` propagates
        (the stub is not attempted yet).

    Examples
    --------
    >>> def f(x):
    ...     return 1.0 / x
    >>> try:
    ...     expect_raises(ValueError, f, 0.5, why="x must be an integer")
    ... except AssertionError as exc:
    ...     print(exc)
    f(x=0.5): expected ValueError, but it returned 2 (x must be an integer).
    """
    label = name or getattr(func, "__name__", "function")
    try:
        shown: dict[str, Any] = dict(inspect.signature(func).bind(*args, **kwargs).arguments)
    except (TypeError, ValueError):
        shown = {f"arg{i}": a for i, a in enumerate(args)} | dict(kwargs)
    call = describe_call(label, shown)
    wanted = exceptions if isinstance(exceptions, tuple) else (exceptions,)
    wanted_text = " or ".join(e.__name__ for e in wanted)
    reason = f" ({why})" if why else ""
    try:
        result = func(*args, **kwargs)
    except NotImplementedError:
        raise
    except wanted as exc:
        return exc
    except Exception as exc:
        raise AssertionError(
            f"{call}: expected {wanted_text}, but it raised {type(exc).__name__}: {exc}{reason}."
        ) from None
    raise AssertionError(
        f"{call}: expected {wanted_text}, but it returned {format_value(result)}{reason}."
    )
