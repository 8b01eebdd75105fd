"""What crosses between the grader and the student's process: framed messages of plain data.

The grader (the *parent*) and the disposable process that runs the student's code (the *child*)
talk over a socket pair. Each message is a JSON header (at most :data:`MAX_HEADER` bytes) and a
list of binary buffers (the bytes of numpy arrays)::

    [4-byte length][JSON header][8-byte length][buffer 0][8-byte length][buffer 1]...

**From the child to the parent only data crosses** (:func:`encode` / :func:`decode`): ``None``,
bools, ints, floats, complex numbers, strings, lists, tuples, dicts, sets, numpy arrays and
scalars of a numeric or string dtype (rebuilt with :func:`numpy.frombuffer`: never a pickle), the
fields of the library's dataclasses (``AffineModel``, ``StatePrediction``, ...; the parent builds
the genuine class from the decoded fields), a ``control.StateSpace`` as its matrices and signal
names, an exception as its class names, message and traceback lines, and *handles*: an object
that is none of these (e.g. the ``plant`` callable a student returns) stays in the child, and the
parent receives a handle whose calls and attribute reads are new requests to the child. The
parent never unpickles, never imports a module the child names outside ``auvlab`` (and never
``auvlab.grading``), and never calls a method of an object the child made.

**From the parent to the child** the arguments of a call are pickled (the child trusts the
parent): objects that only the parent can run (a test's scripted controller, a current given as
a function) cross as handles the other way round, so the student's code calls back into the
parent with data.

Examples
--------
>>> import numpy as np
>>> header, buffers = encode({"F": np.eye(2), "dt": 0.25})
>>> decode(header, buffers)["F"].tolist()
[[1.0, 0.0], [0.0, 1.0]]
"""

from __future__ import annotations

import dataclasses
import importlib
import json
import math
import socket
import struct
import sys
from collections.abc import Callable
from typing import Any

__all__ = [
    "MAX_HEADER",
    "MAX_MESSAGE",
    "ProtocolError",
    "RemoteError",
    "decode",
    "encode",
    "recv_message",
    "send_message",
]

MAX_HEADER = 32 * 1024 * 1024
"""Largest JSON header the parent reads [bytes]."""

MAX_MESSAGE = 256 * 1024 * 1024
"""Largest message (header and buffers) the parent reads [bytes]."""

MAX_DEPTH = 64
"""Deepest nesting of containers the parent decodes."""

MAX_NODES = 2_000_000
"""Most values in one decoded message."""

_ALLOWED_KINDS = "biufcUS"


class ProtocolError(Exception):
    """A message that is not what the protocol allows (malformed, too big, a forbidden type)."""


class RemoteError:
    """An exception raised in the other process, as data: class names, message, traceback.

    Attributes
    ----------
    names : list of (module, qualname)
        The exception's class and its bases (its ``__mro__`` without ``object``).
    message : str
        ``str(exc)``.
    traceback : list of (file, line, function)
        Outermost first.
    """

    def __init__(
        self,
        names: list[tuple[str, str]],
        message: str,
        traceback: list[tuple[str, int, str]],
        errno: int | None = None,
    ) -> None:
        self.names = names
        self.message = message
        self.traceback = traceback
        self.errno = errno

    def __repr__(self) -> str:
        return f"RemoteError({self.names[0][1] if self.names else '?'}: {self.message})"


# ---------------------------------------------------------------------------------------------
# framing


def _recv_exact(sock: socket.socket, n: int) -> bytes:
    chunks = []
    while n:
        chunk = sock.recv(min(n, 1 << 20))
        if not chunk:
            raise EOFError("the other process closed the connection")
        chunks.append(chunk)
        n -= len(chunk)
    return b"".join(chunks)


def send_message(sock: socket.socket, header: Any, buffers: list[bytes] | None = None) -> None:
    """Send one message: a JSON-able header and binary buffers."""
    head = json.dumps(header, separators=(",", ":")).encode("utf-8")
    parts = [struct.pack(">I", len(head)), head, struct.pack(">I", len(buffers or []))]
    for buf in buffers or []:
        parts.append(struct.pack(">Q", len(buf)))
        parts.append(buf)
    sock.sendall(b"".join(parts))


def recv_message(sock: socket.socket) -> tuple[Any, list[bytes]]:
    """Receive one message; sizes are checked before anything is allocated."""
    (n_head,) = struct.unpack(">I", _recv_exact(sock, 4))
    if n_head > MAX_HEADER:
        raise ProtocolError(f"a message header of {n_head} bytes (limit {MAX_HEADER})")
    try:
        header = json.loads(_recv_exact(sock, n_head).decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise ProtocolError(f"a malformed message header ({type(exc).__name__})") from None
    (n_buf,) = struct.unpack(">I", _recv_exact(sock, 4))
    total = n_head
    buffers = []
    for _ in range(n_buf):
        (size,) = struct.unpack(">Q", _recv_exact(sock, 8))
        total += size
        if total > MAX_MESSAGE:
            raise ProtocolError(f"a message of more than {MAX_MESSAGE} bytes")
        buffers.append(_recv_exact(sock, size))
    return header, buffers


# ---------------------------------------------------------------------------------------------
# encoding (either side)


def _dataclass_origin(obj: Any) -> type | None:
    """The first class in ``type(obj).__mro__`` that is a library dataclass (not the grader's)."""
    for cls in type(obj).__mro__:
        mod = getattr(cls, "__module__", "") or ""
        if (
            (mod == "auvlab" or mod.startswith("auvlab."))
            and not mod.startswith("auvlab.grading")
            and "__dataclass_fields__" in cls.__dict__
        ):
            return cls
    return None


def encode(
    value: Any, handle: Callable[[Any], dict[str, Any]] | None = None
) -> tuple[Any, list[bytes]]:
    """Encode ``value`` as (JSON-able tree, buffers).

    Parameters
    ----------
    value : object
        What to send.
    handle : callable, optional
        Called with an object that is not data; returns its handle description. Without it
        such an object raises :class:`ProtocolError`.
    """
    buffers: list[bytes] = []
    seen: set[int] = set()

    def array(arr: Any, scalar: bool) -> dict[str, Any]:
        import numpy as np

        arr = np.asarray(arr)  # not ascontiguousarray: it turns a 0-d array into shape (1,)
        if arr.dtype.kind not in _ALLOWED_KINDS or arr.dtype.hasobject:
            raise ProtocolError(f"an array of dtype {arr.dtype} (only numbers and strings)")
        buffers.append(arr.tobytes(order="C"))
        return {
            "$nd": len(buffers) - 1,
            "dtype": arr.dtype.str,
            "shape": list(arr.shape),
            "scalar": scalar,
        }

    def enc(v: Any, depth: int) -> Any:
        if depth > MAX_DEPTH:
            raise ProtocolError(f"a value nested deeper than {MAX_DEPTH}")
        if v is None or isinstance(v, bool | str):
            return v if not isinstance(v, str) or type(v) is str else str(v)
        if isinstance(v, int) and not isinstance(v, bool):
            return {"$int": str(int(v))} if abs(int(v)) > 2**53 else int(v)
        if isinstance(v, float):
            f = float(v)
            return f if math.isfinite(f) else {"$float": repr(f)}
        if isinstance(v, complex):
            return {"$complex": [enc(v.real, depth + 1), enc(v.imag, depth + 1)]}
        np = sys.modules.get("numpy")
        if np is not None and isinstance(v, np.ndarray | np.generic):
            if isinstance(v, np.ndarray) and v.dtype.hasobject:
                return {"$objarray": enc(v.tolist(), depth + 1), "shape": list(v.shape)}
            return array(v, isinstance(v, np.generic))
        if isinstance(v, BaseException):
            return {"$error": error_fields(v)}
        key = id(v)
        if key in seen:
            raise ProtocolError("a value that contains itself")
        seen.add(key)
        try:
            if isinstance(v, list):
                return [enc(x, depth + 1) for x in v]
            if isinstance(v, tuple):
                return {"$t": [enc(x, depth + 1) for x in v]}
            if isinstance(v, dict):
                return {"$d": [[enc(k, depth + 1), enc(x, depth + 1)] for k, x in v.items()]}
            if isinstance(v, set | frozenset):
                return {"$set": [enc(x, depth + 1) for x in v]}
            cls = _dataclass_origin(v)
            if cls is not None:
                fields = {}
                for fld in dataclasses.fields(cls):
                    if hasattr(v, fld.name):
                        fields[fld.name] = enc(getattr(v, fld.name), depth + 1)
                return {"$dc": f"{cls.__module__}:{cls.__qualname__}", "fields": fields}
            ct = sys.modules.get("control")
            if ct is not None and isinstance(v, ct.StateSpace):
                return {
                    "$ss": {
                        "A": array(v.A, False),
                        "B": array(v.B, False),
                        "C": array(v.C, False),
                        "D": array(v.D, False),
                        "dt": enc(v.dt, depth + 1),
                        "inputs": [str(s) for s in v.input_labels],
                        "outputs": [str(s) for s in v.output_labels],
                        "states": [str(s) for s in v.state_labels],
                        "name": str(v.name),
                    }
                }
            if handle is not None:
                return {"$h": handle(v)}
            raise ProtocolError(f"a {type(v).__name__}, which is not data")
        finally:
            seen.discard(key)

    return enc(value, 0), buffers


def error_fields(exc: BaseException) -> dict[str, Any]:
    """An exception as data (for :class:`RemoteError`)."""
    entries = []
    tb = exc.__traceback__
    while tb is not None:
        code = tb.tb_frame.f_code
        entries.append([str(code.co_filename), int(tb.tb_lineno), str(code.co_name)])
        tb = tb.tb_next
    try:
        message = str(exc)
    except Exception as err:
        raise ProtocolError(f"str() of it raised {type(err).__name__}") from None
    if not isinstance(message, str):  # pragma: no cover - str() always returns a str
        raise ProtocolError("str() of it is not text")
    names = [[str(c.__module__), str(c.__qualname__)] for c in type(exc).__mro__[:-1]]
    try:
        errno = getattr(exc, "errno", None)
    except Exception:
        errno = None
    return {
        "names": names[:32],
        "message": message[:20000],
        "traceback": entries[-200:],
        "errno": errno if isinstance(errno, int) else None,
    }


# ---------------------------------------------------------------------------------------------
# decoding (the parent's side: strict)


def _library_class(path: str) -> type:
    if not isinstance(path, str) or ":" not in path:
        raise ProtocolError("a dataclass without a valid name")
    module, qualname = path.split(":", 1)
    if not (module == "auvlab" or module.startswith("auvlab.")) or module.startswith(
        "auvlab.grading"
    ):
        raise ProtocolError(f"a dataclass {path!r} that is not the library's")
    if module not in sys.modules:
        try:
            importlib.import_module(module)
        except ImportError:
            raise ProtocolError(f"a dataclass of an unknown module {module!r}") from None
    obj: Any = sys.modules[module]
    for part in qualname.split("."):
        obj = getattr(obj, part, None)
    if not isinstance(obj, type) or "__dataclass_fields__" not in obj.__dict__:
        raise ProtocolError(f"{path!r} is not a dataclass of the library")
    return obj


def decode(
    header: Any,
    buffers: list[bytes],
    handle: Callable[[dict[str, Any]], Any] | None = None,
) -> Any:
    """Decode what :func:`encode` produced, accepting nothing but data (and handles).

    Parameters
    ----------
    header, buffers
        A received message's value.
    handle : callable, optional
        Builds the local stand-in of a remote object from its handle description; without it a
        handle raises :class:`ProtocolError`.
    """
    import numpy as np

    count = [0]

    def dec(v: Any, depth: int) -> Any:
        count[0] += 1
        if count[0] > MAX_NODES:
            raise ProtocolError(f"a message of more than {MAX_NODES} values")
        if depth > MAX_DEPTH:
            raise ProtocolError(f"a value nested deeper than {MAX_DEPTH}")
        if v is None or isinstance(v, bool | int | float | str):
            return v
        if isinstance(v, list):
            return [dec(x, depth + 1) for x in v]
        if not isinstance(v, dict) or len(v) < 1:
            raise ProtocolError("an unknown value")
        if "$nd" in v:
            try:
                dtype = np.dtype(str(v["dtype"]))
                shape = tuple(int(s) for s in v["shape"])
                buf = buffers[int(v["$nd"])]
            except (TypeError, ValueError, KeyError, IndexError):
                raise ProtocolError("a malformed array") from None
            if dtype.kind not in _ALLOWED_KINDS or dtype.hasobject:
                raise ProtocolError(f"an array of dtype {dtype}")
            if any(s < 0 for s in shape) or math.prod(shape) * dtype.itemsize != len(buf):
                raise ProtocolError("an array whose shape does not fit its bytes")
            arr = np.frombuffer(buf, dtype=dtype).reshape(shape).copy()
            return arr[()] if v.get("scalar") else arr
        if "$t" in v:
            return tuple(dec(x, depth + 1) for x in _list(v["$t"]))
        if "$d" in v:
            out = {}
            for pair in _list(v["$d"]):
                if not isinstance(pair, list) or len(pair) != 2:
                    raise ProtocolError("a malformed dict")
                k = dec(pair[0], depth + 1)
                try:
                    out[k] = dec(pair[1], depth + 1)
                except TypeError:
                    raise ProtocolError("a dict with an unhashable key") from None
            return out
        if "$set" in v:
            try:
                return set(dec(x, depth + 1) for x in _list(v["$set"]))
            except TypeError:
                raise ProtocolError("a set with an unhashable item") from None
        if "$int" in v:
            text = str(v["$int"])
            if len(text) > 4000:
                raise ProtocolError("an integer of more than 4000 digits")
            return int(text)
        if "$float" in v:
            text = str(v["$float"])
            if text not in ("nan", "inf", "-inf"):
                raise ProtocolError("a malformed float")
            return float(text)
        if "$complex" in v:
            re_, im_ = _list(v["$complex"])
            return complex(float(dec(re_, depth + 1)), float(dec(im_, depth + 1)))
        if "$objarray" in v:
            return _object_array(dec(v["$objarray"], depth + 1), v.get("shape"))
        if "$error" in v:
            e = v["$error"]
            if not isinstance(e, dict):
                raise ProtocolError("a malformed exception")
            names = [(str(m), str(q)) for m, q in _list(e.get("names", []))[:32]]
            tb = [(str(f), int(ln), str(fn)) for f, ln, fn in _list(e.get("traceback", []))]
            errno = e.get("errno")
            return RemoteError(
                names,
                str(e.get("message", ""))[:20000],
                tb[-200:],
                errno if isinstance(errno, int) and not isinstance(errno, bool) else None,
            )
        if "$dc" in v:
            cls = _library_class(v["$dc"])
            fields = v.get("fields")
            if not isinstance(fields, dict):
                raise ProtocolError("a malformed dataclass")
            known = {f.name for f in dataclasses.fields(cls)}
            obj: Any = object.__new__(cls)
            for name, raw in fields.items():
                if name in known:
                    object.__setattr__(obj, name, dec(raw, depth + 1))
            return obj
        if "$ss" in v:
            import control as ct

            s = v["$ss"]
            if not isinstance(s, dict):
                raise ProtocolError("a malformed StateSpace")
            mats = [np.asarray(dec(s[k], depth + 1), dtype=float) for k in "ABCD"]
            dt = dec(s.get("dt"), depth + 1)
            labels = {k: [str(x) for x in _list(s.get(k, []))] for k in ("inputs", "outputs")}
            states = [str(x) for x in _list(s.get("states", []))]
            try:
                return ct.ss(
                    *mats,
                    dt if isinstance(dt, bool | int | float) or dt is None else 0,
                    inputs=labels["inputs"] or None,
                    outputs=labels["outputs"] or None,
                    states=states or None,
                    name=str(s.get("name", "")) or None,
                )
            except Exception as exc:
                raise ProtocolError(f"a StateSpace that control rejects ({exc})") from None
        if "$h" in v:
            if handle is None or not isinstance(v["$h"], dict):
                raise ProtocolError("a handle where data was expected")
            return handle(v["$h"])
        raise ProtocolError("an unknown value")

    return dec(header, 0)


def _object_array(items: Any, shape: Any) -> Any:
    """The object array of ``shape`` whose nested lists of entries are ``items``."""
    import numpy as np

    try:
        dims = tuple(int(n) for n in _list(shape))
    except (TypeError, ValueError):
        raise ProtocolError("a malformed object array") from None
    if any(n < 0 for n in dims) or len(dims) > 32 or math.prod(dims) > MAX_NODES:
        raise ProtocolError("a malformed object array")
    arr = np.empty(dims, dtype=object)
    for index in np.ndindex(*dims):
        item = items
        for i in index:
            if not isinstance(item, list) or i >= len(item):
                raise ProtocolError("an object array whose entries do not fit its shape")
            item = item[i]
        arr[index] = item
    return arr


def _list(v: Any) -> list[Any]:
    if not isinstance(v, list):
        raise ProtocolError("a malformed message")
    return v
