"""The grader's side of a test: the ``student`` the tests see, and the worker behind it.

In the trusted grading process the tests' ``student`` fixture is a :class:`StudentProxy`.
``student.skew(a)`` pickles ``(a,)`` to the test's worker process (:mod:`.sandbox`), which calls
the student's ``skew`` and answers with data (:mod:`.wire`); the proxy decodes it with the strict
decoder and returns it to the test, which compares it with the library's answer *here*. The
worker cannot reach the test's expectations, the assertion helpers or the scores: they never
leave this process.

Objects that are not data cross as handles. A callable the student returns (``current_plant``)
arrives as a :class:`ChildObject`: calling it is a request to the worker. An object of the test
that the student's code must use (a scripted controller, a current given as a function) goes to
the worker as a handle the other way round, and the worker's calls come back here with data
arguments, only to public attributes (no leading underscore) of that very object.

Every wait for the worker has a deadline: when the test's time is up the worker's session is
killed at once (code that catches the timeout, blocks signals or sits in a C call does not
delay it) and the test reads "timeout".

Examples
--------
>>> remote_exception_class(ValueError).__mro__[1] is ValueError
True
"""

from __future__ import annotations

import builtins
import inspect
import io
import json
import os
import pickle
import re
import select
import signal
import socket
import sys
import time
import types
from pathlib import Path
from typing import Any

from . import wire

__all__ = [
    "ChildObject",
    "GraderTimeout",
    "StudentImportError",
    "StudentProxy",
    "StudentRaised",
    "StudentValueError",
    "SubmissionRejected",
    "WorkerGone",
    "Zygote",
    "remote_exception_class",
]


class GraderTimeout(BaseException):
    """The test's time ran out while the worker was busy (the worker has been killed)."""

    def __init__(self, limit: float, where: str = "") -> None:
        super().__init__(f"{limit:g} s")
        self.limit = limit
        self.where = where


class StudentImportError(Exception):
    """``student.py`` could not be imported (the message says why)."""

    def __init__(self, message: str, *, timed_out: bool = False) -> None:
        super().__init__(message)
        self.timed_out = timed_out


class SubmissionRejected(Exception):
    """The static check of ``student.py`` found code a submission may not contain."""


class StudentValueError(Exception):
    """A result or an exception of the student's code that cannot be sent as data.

    Attributes
    ----------
    where : tuple of (file, line, function) or None
        The student's function (a result) or the innermost line of the exception.
    """

    def __init__(self, message: str, where: tuple[str, int, str] | None = None) -> None:
        super().__init__(message)
        self.where = where


class WorkerGone(Exception):
    """The worker process ended (``os._exit``, a signal, a resource limit) during a call."""


class StudentRaised:
    """Mixin of the exceptions re-raised here for an exception of the student's code."""

    remote_traceback: tuple[tuple[str, int, str], ...] = ()
    remote_names: tuple[tuple[str, str], ...] = ()
    remote_errno: int | None = None


_REMOTE_CLASSES: dict[type, type] = {}


def remote_exception_class(base: type[BaseException]) -> type[BaseException]:
    """The class raised here for a student's exception of class ``base`` (a subclass of it)."""
    cls = _REMOTE_CLASSES.get(base)
    if cls is None:
        cls = type(base.__name__, (base, StudentRaised), {"__module__": base.__module__})
        _REMOTE_CLASSES[base] = cls
    return cls


_SAFE_BASES = {
    "SystemExit": RuntimeError,
    "KeyboardInterrupt": RuntimeError,
    "GeneratorExit": RuntimeError,
    "BaseExceptionGroup": RuntimeError,
}


def _exception_from(err: wire.RemoteError) -> BaseException:
    base: type[BaseException] = Exception
    for module, qualname in err.names:
        if module == "builtins":
            if qualname in _SAFE_BASES:
                base = _SAFE_BASES[qualname]
                break
            cand = getattr(builtins, qualname, None)
            if isinstance(cand, type) and issubclass(cand, Exception):
                base = cand
                break
        elif module == "auvlab.exceptions" or module == "auvlab.grading.mutation":
            mod = sys.modules.get(module)
            cand = getattr(mod, qualname, None) if mod is not None else None
            if isinstance(cand, type) and issubclass(cand, Exception):
                base = cand
                break
    cls = remote_exception_class(base)
    exc = cls.__new__(cls)
    BaseException.__init__(exc, err.message)
    exc.remote_traceback = list(err.traceback)  # type: ignore[attr-defined]
    exc.remote_names = list(err.names)  # type: ignore[attr-defined]
    exc.remote_errno = err.errno  # type: ignore[attr-defined]
    if err.names and err.names[0][1] == "SystemExit":
        exc.remote_exit = err.message  # type: ignore[attr-defined]
    return exc


# ---------------------------------------------------------------------------------------------
# the zygote (one per grading process)


class Zygote:
    """The process that forks one isolated worker per test (see :mod:`.sandbox`).

    It is a fork of this (trusted, ``python -I -S``) grading process made before any test
    module is imported, so it starts with the library already imported; it closes every file
    descriptor but its socket to this process, and starts its own session.
    """

    def __init__(self, preload: list[str]) -> None:
        import importlib

        from .static_check import STDLIB_ALLOWED

        for name in [*sorted(STDLIB_ALLOWED), *preload]:  # once, here, before the fork
            try:
                importlib.import_module(name)
            except Exception:
                continue
        parent, child = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
        for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
            os.environ.setdefault(var, "1")
        sys.stdout.flush()
        sys.stderr.flush()
        pid = os.fork()
        if pid == 0:  # pragma: no cover - the zygote (its work is tested through the workers)
            try:
                from .sandbox import zygote_main

                parent.close()
                os.setsid()
                keep = child.fileno()
                null = os.open(os.devnull, os.O_RDWR)
                for fd in (0, 1, 2):
                    os.dup2(null, fd)
                os.closerange(3, keep)
                os.closerange(keep + 1, 1 << 16)
                zygote_main(keep, preload)
            finally:
                os._exit(70)
        child.close()
        self.pid = pid
        self.sock = parent
        self._ready = False

    def wait_ready(self) -> None:
        """Block until the zygote has imported the library."""
        if not self._ready:
            msg, _ = wire.recv_message(self.sock)
            if msg.get("op") != "ready":
                raise RuntimeError("the grader's worker process did not start")
            self._ready = True

    def spawn(self, config: dict[str, Any]) -> tuple[int, socket.socket]:
        """Fork a worker; return its pid and the grader's end of its socket."""
        self.wait_ready()
        mine, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
        data = json.dumps({"op": "spawn", "config": config}).encode("utf-8")
        socket.send_fds(self.sock, [data], [theirs.fileno()])
        theirs.close()
        msg, _ = wire.recv_message(self.sock)
        return int(msg["pid"]), mine

    def kill(self, pid: int) -> list[int]:
        """End the worker's session and everything below it; return what is still alive."""
        data = json.dumps({"op": "kill", "pid": pid}).encode("utf-8")
        socket.send_fds(self.sock, [data], [])
        msg, _ = wire.recv_message(self.sock)
        return [int(p) for p in msg.get("left", [])]

    def close(self) -> None:
        """Sweep and end the zygote."""
        try:
            socket.send_fds(self.sock, [json.dumps({"op": "exit"}).encode()], [])
            self.sock.settimeout(10.0)
            wire.recv_message(self.sock)
        except (OSError, EOFError, wire.ProtocolError):
            pass
        self.sock.close()
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline:
            try:
                done, _ = os.waitpid(self.pid, os.WNOHANG)
            except ChildProcessError:
                return
            if done:
                return
            time.sleep(0.01)
        try:
            os.killpg(self.pid, 9)
        except OSError:
            pass
        try:
            os.waitpid(self.pid, 0)
        except ChildProcessError:
            pass


# ---------------------------------------------------------------------------------------------
# the proxies


class _Pickler(pickle.Pickler):
    """Pickles the arguments of a call; objects only this process can run go as handles."""

    def __init__(self, file: io.BytesIO, worker: Worker) -> None:
        super().__init__(file, protocol=pickle.HIGHEST_PROTOCOL)
        self.worker = worker

    def persistent_id(self, obj: Any) -> Any:
        if isinstance(obj, ChildObject):
            return ("c", obj._key, obj._type, obj._callable)
        if _by_reference(obj) or not _picklable(obj):
            return self.worker.add_handle(obj)
        return None


def _picklable(obj: Any) -> bool:
    """Library objects that hold a solver or a module cross as handles instead."""
    mod = _module_of(obj)
    if not mod.startswith("auvlab") or isinstance(obj, type):
        return True
    try:
        pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    except Exception:
        return False
    return True


_VALUE_MODULES = frozenset(
    {
        "builtins",
        "pickle",
        "_pickle",
        "copyreg",
        "numpy",
        "scipy",
        "control",
        "slycot",
        "auvlab",
        "collections",
        "math",
        "numbers",
        "fractions",
        "decimal",
        "datetime",
        "enum",
        "typing",
        "functools",
        "pathlib",
        "types",
    }
)
"""Modules whose objects cross by value (pickled); the tests' own objects cross as handles."""


def _module_of(obj: Any) -> str:
    if isinstance(obj, types.FunctionType | types.MethodType | types.BuiltinFunctionType):
        return getattr(obj, "__module__", None) or ""
    if isinstance(obj, type):
        return obj.__module__
    return type(obj).__module__


def _by_reference(obj: Any) -> bool:
    if obj is None or isinstance(
        obj, bool | int | float | complex | str | bytes | bytearray | pickle.PickleBuffer
    ):
        return False
    if isinstance(obj, types.FunctionType) and (
        obj.__name__ == "<lambda>" or "<locals>" in obj.__qualname__
    ):
        return True
    mod = _module_of(obj) or "?"
    if mod.startswith("auvlab.grading"):
        return not isinstance(obj, type)
    return mod.split(".", 1)[0] not in _VALUE_MODULES and not isinstance(obj, type)


class Worker:
    """One test's worker process: requests, callbacks, deadline, end."""

    def __init__(
        self, zygote: Zygote, config: dict[str, Any], deadline: float, limit: float
    ) -> None:
        self.zygote = zygote
        self.deadline = deadline
        self.limit = limit
        self.budget = max(deadline - time.monotonic(), 0.0)
        self.folder = Path(config["folder"])
        self.pid, self.sock = zygote.spawn(config)
        self.handles: dict[int, Any] = {}
        self.alive = True
        self.left: list[int] = []

    def add_handle(self, obj: Any) -> tuple[str, int, str, bool]:
        key = len(self.handles) + 1
        self.handles[key] = obj
        return ("p", key, type(obj).__name__, callable(obj))

    def _timed_out(self) -> GraderTimeout:
        """Ask the worker where it is (its stack, dumped by faulthandler), then end it."""
        stack = self.folder / "stack.txt"
        try:
            os.kill(self.pid, signal.SIGUSR1)
            for _ in range(20):
                time.sleep(0.01)
                if stack.stat().st_size:
                    break
        except OSError:
            pass
        where = ""
        try:
            with open(stack, "rb") as fh:
                text = fh.read(20000).decode("utf-8", errors="replace")
        except OSError:
            text = ""
        for line in text.splitlines():
            m = re.match(r'\s*File "(.*)", line (\d+) in (\S+)', line)
            if m and m.group(1).endswith("student.py"):
                func = "module level" if m.group(3) == "<module>" else m.group(3)
                where = f" (in {func}, student.py line {m.group(2)})"
                break
        self.end()
        return GraderTimeout(self.limit, where)

    def _recv(self) -> tuple[Any, list[bytes]]:
        # the budget counts the time the worker keeps this process waiting, not the test's own
        # work (its expectations, or a callback into the test's objects)
        t0 = time.monotonic()
        try:
            return self._recv_within(self.budget)
        finally:
            self.budget -= time.monotonic() - t0

    def _recv_within(self, remaining: float) -> tuple[Any, list[bytes]]:
        t0 = time.monotonic()
        if remaining <= 0 or not select.select([self.sock], [], [], remaining)[0]:
            raise self._timed_out()
        self.sock.settimeout(max(remaining - (time.monotonic() - t0), 0.001))
        try:
            return wire.recv_message(self.sock)
        except TimeoutError:
            raise self._timed_out() from None
        except (EOFError, ConnectionError):
            self.end()
            raise WorkerGone(
                "the process running your code ended during this call: your code called "
                "os._exit(), was killed by a resource limit (CPU time, memory, output size, "
                "processes), or crashed in compiled code"
            ) from None
        except wire.ProtocolError as exc:
            self.end()
            raise WorkerGone(f"the process running your code sent {exc}") from None

    def wait_ready(self) -> str | None:
        msg, _ = self._recv()
        if msg.get("op") != "ready":
            raise WorkerGone("the process running your code did not start")
        error = msg.get("error")
        return None if error is None else str(error)[:4000]

    def _send_pickled(self, header: dict[str, Any], value: Any) -> None:
        buf = io.BytesIO()
        _Pickler(buf, self).dump(value)
        try:
            wire.send_message(self.sock, header, [buf.getvalue()])
        except OSError:
            self.end()
            raise WorkerGone("the process running your code ended") from None

    def request(self, header: dict[str, Any], args: Any = None) -> Any:
        """Send a request; serve callbacks until the worker answers; decode the answer."""
        if not self.alive:
            raise WorkerGone("the process running your code has already ended")
        if args is None:
            try:
                wire.send_message(self.sock, header)
            except OSError:
                self.end()
                raise WorkerGone("the process running your code ended") from None
        else:
            self._send_pickled(header, args)
        while True:
            msg, buffers = self._recv()
            op = msg.get("op") if isinstance(msg, dict) else None
            if op in ("return", "raise"):
                try:
                    value = wire.decode(msg.get("value"), buffers, self._child_object)
                except wire.ProtocolError as exc:
                    raise TypeError(
                        f"your code returned a value the grader cannot use: {exc}"
                    ) from None
                if op == "raise":
                    if isinstance(value, wire.RemoteError):
                        raise _exception_from(value)
                    raise RuntimeError("your code raised something that is not an exception")
                return value
            if op == "unsendable":
                where = msg.get("where")
                try:
                    loc = (str(where[0]), int(where[1]), str(where[2])) if where else None
                except (TypeError, ValueError, IndexError, KeyError):
                    loc = None
                raise StudentValueError(str(msg.get("message", ""))[:4000], loc)
            if op in ("call", "getattr"):
                self._serve_callback(msg, buffers)
            else:
                self.end()
                raise WorkerGone("the process running your code broke the grading protocol")

    def _child_object(self, desc: dict[str, Any]) -> ChildObject:
        return ChildObject(
            self,
            int(desc.get("id", 0)),
            str(desc.get("type", "object"))[:100],
            bool(desc.get("callable")),
        )

    def _serve_callback(self, msg: dict[str, Any], buffers: list[bytes]) -> None:
        try:
            key = int(msg["target"])
            obj = self.handles[key]
            name = msg.get("name")
            if msg["op"] == "getattr":
                if not isinstance(name, str) or name.startswith("_"):
                    raise AttributeError(f"{type(obj).__name__} has no attribute {name!r}")
                value = getattr(obj, name)
            else:
                args, kwargs = wire.decode(msg.get("args"), buffers, self._child_object)
                if not isinstance(args, tuple | list) or not isinstance(kwargs, dict):
                    raise TypeError("malformed call")
                if not all(isinstance(k, str) for k in kwargs):
                    raise TypeError("keyword names must be strings")
                value = obj(*args, **kwargs)
        except (wire.ProtocolError, KeyError, ValueError) as exc:
            self._send_pickled({"op": "reply_error"}, TypeError(str(exc)))
            return
        except Exception as exc:
            self._send_pickled({"op": "reply_error"}, _plain_exception(exc))
            return
        try:
            self._send_pickled({"op": "reply"}, value)
        except (pickle.PicklingError, TypeError, AttributeError) as exc:
            self._send_pickled({"op": "reply_error"}, TypeError(f"cannot send the value: {exc}"))

    def end(self) -> list[int]:
        """Kill the worker's session and every process below it; close the socket."""
        if self.alive:
            self.alive = False
            try:
                self.sock.close()
            except OSError:
                pass
            self.left = self.zygote.kill(self.pid)
        return self.left


def _plain_exception(exc: Exception) -> Exception:
    for cls in type(exc).__mro__:
        if cls.__module__ == "builtins" and issubclass(cls, Exception):
            return cls(str(exc))
    return RuntimeError(str(exc))


class ChildObject:
    """Here: an object that lives in the worker (e.g. the ``plant`` a student returned)."""

    __slots__ = ("_callable", "_key", "_type", "_worker")

    def __init__(self, worker: Worker, key: int, type_name: str, is_callable: bool) -> None:
        object.__setattr__(self, "_worker", worker)
        object.__setattr__(self, "_key", key)
        object.__setattr__(self, "_type", type_name)
        object.__setattr__(self, "_callable", is_callable)

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__"):
            raise AttributeError(name)
        return self._worker.request({"op": "getattr", "target": self._key, "name": name})

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        if not self._callable:
            raise TypeError(f"{self._type!r} object (returned by your code) is not callable")
        return self._worker.request({"op": "call", "target": self._key}, (args, kwargs))

    def __repr__(self) -> str:
        return f"<{self._type} returned by your code>"


class StudentProxy:
    """What the graded tests receive as ``student``: attribute calls run in the worker.

    ``student.f`` is a callable whose calls go to the worker; a module-level constant is read
    from the worker as data. Names the static check rejected raise :class:`SubmissionRejected`.
    """

    def __init__(
        self,
        worker: Worker | None,
        import_error: str | None,
        rejected: dict[str, str],
        timed_out: bool = False,
        signatures: dict[str, list[list[Any]]] | None = None,
    ) -> None:
        object.__setattr__(self, "_signatures", signatures or {})
        object.__setattr__(self, "_worker", worker)
        object.__setattr__(self, "_import_error", import_error)
        object.__setattr__(self, "_rejected", rejected)
        object.__setattr__(self, "_timed_out", timed_out)
        object.__setattr__(self, "_called", [])

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__"):
            raise AttributeError(name)
        problem = self._rejected.get(name) or self._rejected.get("*")
        if problem:
            raise SubmissionRejected(problem)
        if self._import_error is not None:
            raise StudentImportError(self._import_error, timed_out=self._timed_out)
        self._called.append(name)
        return _StudentFunction(self, name)

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("student: the graded tests cannot change the student's module")


class _StudentFunction:
    __slots__ = ("name", "proxy")

    def __init__(self, proxy: StudentProxy, name: str) -> None:
        self.proxy = proxy
        self.name = name

    @property
    def __name__(self) -> str:
        return self.name

    @property
    def __signature__(self) -> inspect.Signature | None:
        spec = object.__getattribute__(self.proxy, "_signatures").get(self.name)
        if spec is None:
            return None
        params = [
            inspect.Parameter(
                name,
                inspect._ParameterKind[kind],
                **({"default": None} if has_default else {}),
            )
            for name, kind, has_default in spec
        ]
        return inspect.Signature(params)

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        worker = object.__getattribute__(self.proxy, "_worker")
        return worker.request(
            {"op": "call", "target": "student", "name": self.name, "guard": True}, (args, kwargs)
        )

    def __repr__(self) -> str:
        return f"<student.{self.name}>"
