"""The student's side of grading: a disposable process per test, limited and answer-blind.

The grader starts one *zygote* per grading run::

    python -I -S -c "<set sys.path>; from auvlab.grading.sandbox import zygote_main; ..."

(``-I``: no user site, no ``PYTHON*`` variables, no script folder on the path; ``-S``: no
``site`` module, so no ``.pth`` file and no ``sitecustomize`` runs in it). The zygote imports
numpy and the library once, becomes a *child subreaper* (every orphan of a process it starts
is re-parented to it, also after ``setsid``), and then forks one *worker* per graded test on
request. A worker, before any student code runs:

1. starts a new session (``setsid``), closes every inherited file descriptor but its socket to
   the grader, sends its output to a file in its own fresh folder, and sets ``HOME``/``TMPDIR``
   there;
2. when the grader runs as root (a Gradescope container), switches to an unprivileged user and
   group of its own (``100000 + pid``), so it cannot write the grader's files, the exercise, the
   virtual environment or ``results.json``, nor signal or trace the grader;
3. sets resource limits: CPU time, address space, size of written files (its output), number of
   processes (no new processes or threads), open files, no core dumps;
4. for a submission (not the reference), hides the answer key: the library functions named in
   the exercise's ``REFERENCE`` table cannot be imported from the student's module
   (``ImportError`` saying why; the library's own code still uses them), and ``auvlab.grading``
   (the grader and the keys in ``auvlab.grading.keys``) cannot be imported at all;
5. imports ``student.py`` from its folder and serves the grader's requests (call a function,
   read an attribute) with pickled arguments, answering with data only (:mod:`.wire`).

After each test the grader asks the zygote to end the worker: the zygote kills the worker's
session and then every process left below it (its children, which include every orphan), and
replies only when it has no child left.
"""

from __future__ import annotations

import ctypes
import faulthandler
import importlib
import importlib.util
import io
import json
import os
import pickle
import resource
import signal
import socket
import sys
import time
import traceback
from collections.abc import Collection
from pathlib import Path
from types import ModuleType
from typing import Any

from . import wire
from ._common import import_failure
from .mutation import guard_arguments
from .static_check import STDLIB_ALLOWED

__all__ = [
    "AnswerKeyBlocked",
    "CodeNotAllowed",
    "child_pids",
    "prctl",
    "remove_worker_files",
    "sweep_children",
    "sweep_pids",
    "zygote_main",
]

PR_SET_PDEATHSIG = 1
PR_SET_DUMPABLE = 4
PR_SET_CHILD_SUBREAPER = 36
PR_SET_NO_NEW_PRIVS = 38
UID_BASE = 100000
"""The unprivileged user of a worker started by root is ``UID_BASE + pid``."""


_KEEP: list[Any] = []
"""Objects a worker keeps alive (the file its stack is dumped to on a timeout)."""


class AnswerKeyBlocked(ImportError):
    """Importing an answer of the exercise being graded (the library is the answer key)."""


def prctl(option: int, arg: int) -> bool:
    """Call Linux ``prctl(option, arg)``; False where it is not available."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(option, ctypes.c_ulong(arg), 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def child_pids(pid: int | None = None) -> list[int]:
    """Pids whose parent is ``pid`` (default: this process), read from ``/proc``."""
    me = os.getpid() if pid is None else pid
    out: list[int] = []
    try:
        names = os.listdir("/proc")
    except OSError:
        return out
    for name in names:
        if not name.isdigit():
            continue
        try:
            with open(f"/proc/{name}/stat", "rb") as fh:
                data = fh.read()
        except OSError:
            continue
        try:
            ppid = int(data[data.rindex(b")") + 2 :].split()[1])
        except (ValueError, IndexError):
            continue
        if ppid == me:
            out.append(int(name))
    return out


def sweep_children(first: int | None = None, rounds: int = 500) -> list[int]:
    """Kill ``first``'s session and then every child of this process, until none is left.

    Meant for a child subreaper: every descendant is then a child or below one, so no child
    left means no descendant left. Stops each round's processes first (a stopped process cannot
    fork), then kills them. Returns the pids that were killed.
    """
    killed: list[int] = []
    if first is not None:
        for sig in (signal.SIGSTOP, signal.SIGKILL):
            try:
                os.killpg(first, sig)
            except (ProcessLookupError, PermissionError):
                pass
        try:
            os.kill(first, signal.SIGKILL)  # also when it left its session
            os.waitpid(first, 0)
        except (ProcessLookupError, ChildProcessError, PermissionError):
            pass
        try:  # the usual case: the worker was the only child, and it is gone
            os.waitpid(-1, os.WNOHANG)
        except ChildProcessError:
            return killed
    for _ in range(rounds):
        _reap()
        pids = child_pids()
        if not pids:
            try:
                os.waitpid(-1, os.WNOHANG)
            except ChildProcessError:
                return killed
            time.sleep(0.001)
            continue
        _stop_and_kill(pids)
        killed += pids
        for pid in pids:
            try:
                os.waitpid(pid, 0)
            except ChildProcessError:
                pass
    return killed


def _stop_and_kill(pids: list[int]) -> None:
    """SIGSTOP every pid first (none can fork or signal the others meanwhile), then SIGKILL."""
    for sig in (signal.SIGSTOP, signal.SIGKILL):
        for pid in pids:
            try:
                os.kill(pid, sig)
            except (ProcessLookupError, PermissionError):
                pass


def sweep_pids(pids: list[int], rounds: int = 200) -> None:
    """Stop and kill ``pids`` (children of this process) and whatever they leave behind."""
    known = set(pids)
    for _ in range(rounds):
        alive = [p for p in known if _exists(p)]
        _stop_and_kill(alive)
        for pid in alive:
            try:
                os.waitpid(pid, 0)
            except ChildProcessError:
                pass
        new = [p for p in child_pids() if p not in known]
        known = set(new)
        if not known:
            return


def _exists(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _reap() -> None:
    while True:
        try:
            pid, _ = os.waitpid(-1, os.WNOHANG)
        except ChildProcessError:
            return
        if pid == 0:
            return


SHARED_TEMP_DIRS = ("/tmp", "/var/tmp", "/dev/shm")
"""World-writable folders a worker (another user) could leave files in for a later test."""


def remove_worker_files(
    uids: Collection[int], roots: tuple[str, ...] = SHARED_TEMP_DIRS
) -> list[str]:
    """Remove what the workers' users ``uids`` (``UID_BASE + pid``) left in world-writable
    folders.

    A worker running as its own user can create files only where that user may write: its own
    folder (removed after each test) and world-writable folders such as ``/tmp``. Those are
    searched here (descending only into world-writable folders, never through a symbolic
    link), and every entry one of ``uids`` owns is removed: only this grader's workers, so that
    another grader running on the same machine keeps its workers' files. Returns the removed
    paths. Does nothing useful when the grader is not root (the workers then run as the
    grader's user).
    """
    owners = {int(u) for u in uids if UID_BASE <= int(u) < UID_BASE + (1 << 23)}
    if not owners:
        return []
    import shutil
    import stat

    removed: list[str] = []
    stack = [r for r in dict.fromkeys(roots) if os.path.isdir(r)]
    seen = 0
    while stack and seen < 100_000:
        folder = stack.pop()
        try:
            entries = list(os.scandir(folder))
        except OSError:
            continue
        for entry in entries:
            seen += 1
            try:
                info = entry.stat(follow_symlinks=False)
            except OSError:
                continue
            if info.st_uid in owners:
                try:
                    if stat.S_ISDIR(info.st_mode):
                        shutil.rmtree(entry.path, ignore_errors=True)
                    else:
                        os.unlink(entry.path)
                    removed.append(entry.path)
                except OSError:
                    pass
            elif stat.S_ISDIR(info.st_mode) and info.st_mode & stat.S_IWOTH:
                stack.append(entry.path)
    return removed


# ---------------------------------------------------------------------------------------------
# the zygote


def zygote_main(fd: int, preload: list[str]) -> None:
    """Serve spawn/kill requests of the grader on the socket ``fd`` (runs in the zygote).

    Workers are forked from a *template* per kind of job (exercise, answer key hidden or not):
    a fork of the zygote that has hidden that exercise's answers once, so a worker starts with
    that work done.
    """
    prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    prctl(PR_SET_CHILD_SUBREAPER, 1)
    prctl(PR_SET_DUMPABLE, 0)
    sock = socket.socket(fileno=fd)
    # a worker may run as another user, who cannot always read the Python installation:
    # everything a submission may import from the standard library is imported here, once
    extra = ["encodings.ascii", "encodings.latin_1", "json", "pickle", "copy", "inspect"]
    for name in [*sorted(STDLIB_ALLOWED), *extra, *preload]:
        try:
            importlib.import_module(name)
        except Exception:
            continue
    _freeze()
    wire.send_message(sock, {"op": "ready", "pid": os.getpid()})
    templates: dict[str, tuple[socket.socket, int]] = {}
    owner: dict[int, str] = {}
    while True:
        msg, fds = _next_request(sock)
        op = msg.get("op")
        if op == "spawn":
            cfg = msg["config"]
            key = json.dumps(
                [cfg.get("exercise"), bool(cfg.get("trusted")), sorted(cfg.get("answers", []))]
            )
            if key not in templates:
                others = [t for t, _ in templates.values()]
                templates[key] = _start_template(cfg, sock, others, fds)
            tsock = templates[key][0]
            socket.send_fds(tsock, [json.dumps(msg).encode("utf-8")], fds)
            for f in fds:
                os.close(f)
            reply, _ = wire.recv_message(tsock)
            owner[int(reply["pid"])] = key
            wire.send_message(sock, reply)
        elif op == "kill":
            pid = int(msg["pid"])
            owned = owner.pop(pid, None)
            if owned is None:
                wire.send_message(sock, {"op": "killed", "killed": [], "left": []})
                continue
            tsock = templates[owned][0]
            socket.send_fds(tsock, [json.dumps(msg).encode("utf-8")], [])
            reply, _ = wire.recv_message(tsock)
            wire.send_message(sock, reply)
        elif op == "exit":
            for tsock, _ in templates.values():
                try:
                    socket.send_fds(tsock, [b'{"op": "exit"}'], [])
                    wire.recv_message(tsock)
                except (OSError, EOFError, wire.ProtocolError):
                    pass
            sweep_children()
            wire.send_message(sock, {"op": "bye"})
            os._exit(0)


def _freeze() -> None:
    import gc

    gc.collect()
    gc.freeze()  # a child's garbage collection then leaves this process's pages shared


def _start_template(
    cfg: dict[str, Any],
    zygote_sock: socket.socket,
    others: list[socket.socket],
    inherited: list[int],
) -> tuple[socket.socket, int]:
    """Fork the template of ``cfg``'s kind of job; ``inherited``: descriptors it must not keep
    (the socket of the worker being spawned: a copy held here would hide the worker's end)."""
    mine, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
    pid = os.fork()
    if pid == 0:
        try:
            zygote_sock.close()
            mine.close()
            for other in others:
                other.close()
            for fd in inherited:
                os.close(fd)
            prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
            prctl(PR_SET_CHILD_SUBREAPER, 1)
            if not cfg.get("trusted"):
                _hide_answers(
                    list(cfg.get("answers", [])),
                    str(cfg.get("exercise", "?")),
                    str(Path(cfg["folder"]).parent),
                )
            _freeze()
            _template_loop(theirs)
        finally:
            os._exit(70)
    theirs.close()
    return mine, pid


def _template_loop(sock: socket.socket) -> None:
    """Fork a worker per spawn request; end a worker and all below it per kill request."""
    while True:
        msg, fds = _next_request(sock)
        op = msg.get("op")
        if op == "spawn":
            pid = os.fork()
            if pid == 0:
                try:
                    sock.close()
                    _worker(fds[0], msg["config"])
                except BaseException:
                    _last_words(msg["config"])
                finally:
                    os._exit(70)
            for f in fds:
                os.close(f)
            wire.send_message(sock, {"op": "spawned", "pid": pid})
        elif op == "kill":
            killed = sweep_children(int(msg["pid"]))
            left = child_pids()
            wire.send_message(sock, {"op": "killed", "killed": killed, "left": left})
        elif op == "exit":
            sweep_children()
            wire.send_message(sock, {"op": "bye"})
            os._exit(0)


def _last_words(config: dict[str, Any]) -> None:
    """The worker's own failure before the student's code runs: into its output file."""
    try:
        with open(Path(config["folder"]) / "worker_error.txt", "a", encoding="utf-8") as fh:
            traceback.print_exc(file=fh)
    except OSError:
        pass


def _next_request(sock: socket.socket) -> tuple[dict[str, Any], list[int]]:
    """The next request of the grader; when the grader has gone, end every child and exit."""
    try:
        return _recv_with_fds(sock)
    except (EOFError, OSError):
        sweep_children()
        os._exit(0)


def _recv_with_fds(sock: socket.socket) -> tuple[dict[str, Any], list[int]]:
    data, fds, _, _ = socket.recv_fds(sock, 1 << 20, 4)
    if not data:
        raise EOFError
    return json.loads(data.decode("utf-8")), list(fds)


# ---------------------------------------------------------------------------------------------
# the worker


class _Handles:
    def __init__(self) -> None:
        self.objects: dict[int, Any] = {}

    def add(self, obj: Any) -> dict[str, Any]:
        key = len(self.objects) + 1
        self.objects[key] = obj
        return {"id": key, "type": type(obj).__name__, "callable": callable(obj)}


class ParentObject:
    """In the worker: an object that lives in the grader (a test's controller, a callable).

    Reading an attribute or calling it asks the grader; arguments cross as data only.
    """

    def __init__(self, conn: _Conn, key: int, type_name: str, is_callable: bool) -> None:
        object.__setattr__(self, "_conn", conn)
        object.__setattr__(self, "_key", key)
        object.__setattr__(self, "_type", type_name)
        object.__setattr__(self, "_callable", is_callable)

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):
            raise AttributeError(name)
        return self._conn.request({"op": "getattr", "target": self._key, "name": name}, None)

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        return self._conn.request({"op": "call", "target": self._key}, (args, kwargs))

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"{self._type} of the grader: its attributes are read-only")

    def __repr__(self) -> str:
        return f"<{self._type} (the grader's)>"


class _Unpickler(pickle.Unpickler):
    def __init__(self, data: bytes, conn: _Conn) -> None:
        super().__init__(io.BytesIO(data))
        self.conn = conn

    def persistent_load(self, pid: Any) -> Any:
        kind, key, type_name, is_callable = pid
        if kind == "c":
            return self.conn.handles.objects[key]
        return ParentObject(self.conn, key, type_name, is_callable)


class _Conn:
    """The worker's end of the conversation with the grader."""

    def __init__(self, sock: socket.socket, module: ModuleType | None) -> None:
        self.sock = sock
        self.module = module
        self.handles = _Handles()

    def send_value(self, op: str, value: Any, source: Any = None) -> None:
        """Send a result (``op`` "return") or an exception ("raise") of ``source``'s code.

        A value that cannot be encoded (not data, nested too deeply, an object whose
        conversion raises) is reported as such, located at ``source`` (the student's function,
        or for an exception the innermost line of its traceback)."""
        try:
            header, buffers = wire.encode(value, self.handles.add)
        except BaseException as exc:
            why = _failure_text(exc)
            if op == "raise":
                text = f"your code raised an exception that cannot be shown ({why})"
                where = _innermost(value)
            else:
                text = f"your function returned a value that is not plain data ({why})"
                where = _code_location(source)
            wire.send_message(self.sock, {"op": "unsendable", "message": text, "where": where})
            return
        wire.send_message(self.sock, {"op": op, "value": header}, buffers)

    def request(self, msg: dict[str, Any], args: Any) -> Any:
        """Ask the grader (a callback) and serve nested requests until it answers."""
        if args is not None:
            header, buffers = wire.encode(args, self.handles.add)
            msg = {**msg, "args": header}
        else:
            buffers = []
        wire.send_message(self.sock, msg, buffers)
        return self.serve(until_reply=True)

    def serve(self, until_reply: bool = False) -> Any:
        while True:
            msg, buffers = wire.recv_message(self.sock)
            op = msg.get("op")
            if op == "reply":
                return _Unpickler(buffers[0], self).load()
            if op == "reply_error":
                raise _Unpickler(buffers[0], self).load()
            if op == "call":
                self._serve_call(msg, buffers)
            elif op == "getattr":
                self._serve_getattr(msg)
            elif op == "bye":
                os._exit(0)

    def _target(self, key: Any) -> Any:
        return self.module if key == "student" else self.handles.objects[int(key)]

    def _serve_call(self, msg: dict[str, Any], buffers: list[bytes]) -> None:
        try:
            args, kwargs = _Unpickler(buffers[0], self).load()
            func = self._target(msg["target"])
            name = msg.get("name")
            if name:
                func = getattr(func, name)
            if msg.get("guard"):
                func = guard_arguments(func, name)
            value = func(*args, **kwargs)
        except BaseException as exc:
            _flush()
            self.send_value("raise", exc)
            return
        _flush()
        self.send_value("return", value, func)

    def _serve_getattr(self, msg: dict[str, Any]) -> None:
        try:
            value = getattr(self._target(msg["target"]), str(msg["name"]))
        except BaseException as exc:
            self.send_value("raise", exc)
            return
        self.send_value("return", value)


def _failure_text(exc: BaseException) -> str:
    """Why a value could not be encoded, in words (never the text of the value's own code)."""
    if isinstance(exc, wire.ProtocolError):
        try:
            return str(exc)
        except Exception:
            return "it is not data"
    if isinstance(exc, RecursionError):
        return "it is nested too deeply"
    try:
        name = str(type(exc).__name__)
    except Exception:
        name = "an exception"
    return f"converting it to numbers or text raised {name}"


def _code_location(func: Any) -> list[Any] | None:
    """[file, first line, name] of a function (through the argument guard's ``__wrapped__``)."""
    for _ in range(4):
        code = getattr(func, "__code__", None)
        if code is not None and not str(code.co_filename).startswith(_GRADING_DIRS):
            return [str(code.co_filename), int(code.co_firstlineno), str(code.co_name)]
        func = getattr(func, "__wrapped__", None)
        if func is None:
            return None
    return None


def _innermost(exc: Any) -> list[Any] | None:
    """[file, line, function] of the innermost frame of an exception's traceback."""
    tb = getattr(exc, "__traceback__", None)
    last = None
    while tb is not None:
        code = tb.tb_frame.f_code
        last = [str(code.co_filename), int(tb.tb_lineno), str(code.co_name)]
        tb = tb.tb_next
    return last


def _flush() -> None:
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except Exception:
            pass


def _set_limits(config: dict[str, Any]) -> None:
    def limit(what: int, value: int | None) -> None:
        if value is None:
            return
        _, hard = resource.getrlimit(what)
        new_hard = value if hard == resource.RLIM_INFINITY else min(hard, value)
        try:
            resource.setrlimit(what, (min(value, new_hard), new_hard))
        except (ValueError, OSError):
            pass

    cpu = config.get("cpu_seconds")
    if cpu:
        resource.setrlimit(resource.RLIMIT_CPU, (int(cpu), int(cpu) + 2))
    memory = config.get("memory_bytes")
    if memory:
        vm = _vm_size()
        limit(resource.RLIMIT_AS, vm + int(memory))
    limit(resource.RLIMIT_FSIZE, config.get("output_bytes"))
    limit(resource.RLIMIT_NPROC, config.get("processes"))
    limit(resource.RLIMIT_NOFILE, config.get("open_files"))
    limit(resource.RLIMIT_CORE, 0)


def _vm_size() -> int:
    try:
        with open("/proc/self/status", "rb") as fh:
            for line in fh:
                if line.startswith(b"VmSize:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 0


def _drop_privileges(folder: Path) -> None:
    if os.getuid() != 0:
        return
    uid = UID_BASE + os.getpid()
    for path in [folder, *folder.rglob("*")]:
        os.chown(path, uid, uid)
    os.setgroups([])
    os.setgid(uid)
    os.setuid(uid)
    if os.getuid() == 0:  # pragma: no cover - setuid silently ignored
        os._exit(71)


def _blocked_view(real: ModuleType, blocked: dict[str, str]) -> ModuleType:
    """A library module as the student's code sees it: the answer functions hidden.

    The real module is held by the closure of the view's class, not by an attribute, so the
    view has nothing to read that leads back to it. An answer is handed out only to the
    library's own code (a caller whose file is inside the auvlab package); any other caller
    (``student.py``, code run by ``eval``, a helper of the standard library) gets
    :class:`AnswerKeyBlocked`.
    """

    class BlockedModule(ModuleType):
        def __getattr__(self, name: str) -> Any:
            if name in blocked and not _called_from_library():
                raise AnswerKeyBlocked(blocked[name], name=real.__name__)
            return getattr(real, name)

        def __dir__(self) -> list[str]:
            return [n for n in dir(real) if n not in blocked]

    view = BlockedModule(real.__name__, real.__doc__)
    for key in ("__file__", "__path__", "__package__", "__spec__", "__all__"):
        if hasattr(real, key):
            object.__setattr__(view, key, getattr(real, key))
    return view


def _folders(path: str) -> tuple[str, ...]:
    return tuple(
        dict.fromkeys(os.path.join(p, "") for p in (os.path.abspath(path), os.path.realpath(path)))
    )


_LIBRARY_DIRS = _folders(os.path.dirname(os.path.dirname(__file__)))
"""The auvlab package folder (as imported, and resolved): code there is the library's."""

_GRADING_DIRS = _folders(os.path.dirname(__file__))
"""This package's folder: the grader and its answer keys."""


def _called_from_library() -> bool:
    """Whether the code reading a blocked name (skipping the import machinery) is the library's."""
    frame: Any = sys._getframe(2)
    while frame is not None:
        name = frame.f_code.co_filename
        if not name.startswith("<frozen importlib"):
            return os.path.abspath(name).startswith(_LIBRARY_DIRS)
        frame = frame.f_back
    return False


class _GraderFinder:
    """A meta path finder that refuses ``auvlab.grading`` (the grader and its answer keys)."""

    def __init__(self, exercise: str) -> None:
        self.exercise = exercise

    def find_spec(self, name: str, path: Any = None, target: Any = None) -> None:
        if name == "auvlab.grading" or name.startswith("auvlab.grading."):
            raise AnswerKeyBlocked(
                f"{name} cannot be imported while {self.exercise} is graded: it is the grader "
                "(and its answer keys); a submission may import only what exercises/README.md "
                "lists",
                name=name,
            )
        return None


class CodeNotAllowed(RuntimeError):
    """Code of the submission that runs strings as code (``eval``, ``exec``, ``compile``)."""


_EVAL_CALLERS = frozenset(
    {
        "typing.py",
        "inspect.py",
        "timeit.py",
        "code.py",
        "codeop.py",
        "runpy.py",
        "pdb.py",
        "bdb.py",
        "doctest.py",
        "pydoc.py",
    }
)
"""Standard-library files that run strings a caller chose as code (annotations, statements)."""


def _install_guard(exercise: str, student_root: str) -> None:
    """An audit hook (it cannot be removed) that keeps the grader out of a submission's reach.

    Whatever the submission does to ``sys.meta_path`` or ``sys.modules``, it refuses: importing
    ``auvlab.grading`` (the ``import`` event), running or compiling any code of its files
    (``exec``/``compile``: a fresh import of an answer key through ``importlib``), opening its
    files (``open``: reading a key's source), and ``eval``/``exec``/``compile`` called by
    ``student.py`` itself, by code such a call runs, or by ``typing``/``inspect`` evaluating a
    string annotation.
    """
    busy = [False]
    numpy_file = getattr(sys.modules.get("numpy"), "__file__", None)
    site = [os.path.dirname(os.path.dirname(numpy_file))] if numpy_file else []
    trusted = tuple(d for p in site for d in _folders(p)) + _LIBRARY_DIRS
    why = (
        f"while {exercise} is graded: it is the grader (and its answer keys); a submission "
        "may import only what exercises/README.md lists"
    )

    def in_grading(path: Any) -> bool:
        try:
            text = os.fsdecode(path)
        except TypeError:
            return False
        return os.path.realpath(text).startswith(_GRADING_DIRS) or text.startswith(_GRADING_DIRS)

    def is_student(name: str) -> bool:
        return name.startswith(student_root) and name.endswith("student.py")

    def caller_is_student(frame: Any) -> bool:
        name = frame.f_code.co_filename if frame is not None else ""
        if is_student(name):
            return True
        if name.startswith("<") and not name.startswith("<frozen"):
            return True  # code that eval or exec runs
        if os.path.basename(name) not in _EVAL_CALLERS:
            return False
        # typing or inspect evaluating annotations: for the library (allowed) or for the
        # submission (refused), whichever comes first up the stack
        while frame is not None:
            name = frame.f_code.co_filename
            if is_student(name):
                return True
            if os.path.abspath(name).startswith(trusted):
                return False
            frame = frame.f_back
        return False

    def check(event: str, args: tuple[Any, ...], caller: Any) -> None:
        if event == "import":
            name = str(args[0])
            if name == "auvlab.grading" or name.startswith("auvlab.grading."):
                raise AnswerKeyBlocked(f"{name} cannot be imported {why}", name=name)
        elif event == "open":
            if args and in_grading(args[0]):
                raise PermissionError(f"{os.fsdecode(args[0])} cannot be opened {why}")
        elif event in ("exec", "compile"):
            code = args[0] if args else None
            filename = getattr(code, "co_filename", None) or (
                args[1] if event == "compile" and len(args) > 1 else None
            )
            if filename is not None and in_grading(filename):
                raise AnswerKeyBlocked(f"{filename} cannot be run {why}")
            if caller_is_student(caller):
                raise CodeNotAllowed(
                    "eval, exec and compile cannot be used in student.py (exercises/README.md "
                    "lists what a submission may use): write the code itself"
                )

    def hook(event: str, args: tuple[Any, ...]) -> None:
        if busy[0] or event not in ("import", "open", "exec", "compile"):
            return
        busy[0] = True
        try:
            try:
                caller: Any = sys._getframe(1)
            except ValueError:
                caller = None
            check(event, args, caller)
        finally:
            busy[0] = False

    sys.addaudithook(hook)


def _hide_answers(targets: list[str], exercise: str, student_root: str) -> None:
    """Make the answer functions (``"module:name"``) unimportable from a ``student.py`` below
    ``student_root``."""
    answers: dict[int, str] = {}
    for target in targets:
        module_name, _, attr = target.partition(":")
        if module_name.startswith("auvlab.grading"):
            continue  # the whole grading package is refused below
        try:
            obj: Any = importlib.import_module(module_name)
            for part in attr.split("."):
                obj = getattr(obj, part)
        except (ImportError, AttributeError):
            continue
        answers[id(obj)] = f"{module_name}.{attr}"
    for name in list(sys.modules):
        if name == "auvlab.grading" or name.startswith("auvlab.grading."):
            del sys.modules[name]
    auvlab = sys.modules.get("auvlab")
    if auvlab is not None and "grading" in vars(auvlab):
        delattr(auvlab, "grading")
    views: dict[str, ModuleType] = {}
    for name, module in list(sys.modules.items()):
        if not (name == "auvlab" or name.startswith("auvlab.")) or module is None:
            continue
        blocked = {
            key: (
                f"{answers[id(value)]} is the answer to {exercise}, which is being graded: "
                "the library is the answer key, so a submission cannot import it (write your "
                "own; exercises/README.md lists what a submission may import)"
            )
            for key, value in list(vars(module).items())
            if id(value) in answers
        }
        if blocked:
            views[name] = _blocked_view(module, blocked)
    reals = {name: sys.modules[name] for name in views}
    for name, view in views.items():
        sys.modules[name] = view
        parent, _, child = name.rpartition(".")
        holder = reals.get(parent) or sys.modules.get(parent)
        if parent and holder is not None:
            setattr(holder, child, view)
    sys.meta_path.insert(0, _GraderFinder(exercise))
    _install_guard(exercise, student_root)


def _import_student(path: Path, timeout_note: str) -> tuple[ModuleType | None, str | None]:
    spec = importlib.util.spec_from_file_location("student", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["student"] = module
    try:
        spec.loader.exec_module(module)
    except SyntaxError as exc:
        return (
            None,
            f"student.py could not be imported: SyntaxError at line {exc.lineno}: {exc.msg}",
        )
    except BaseException as exc:
        what = import_failure(exc, lambda name: name == str(path))
        return None, f"student.py could not be imported: it {what}"
    return module, None


def _worker(fd: int, config: dict[str, Any]) -> None:
    """The worker process: isolate, limit, hide the answers, import student.py, serve."""
    os.setsid()
    folder = Path(config["folder"])
    out = os.open(folder / "output.txt", os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    null = os.open(os.devnull, os.O_RDONLY)
    os.dup2(null, 0)
    os.dup2(out, 1)
    os.dup2(out, 2)
    os.dup2(fd, 3)
    os.closerange(4, 1 << 16)
    stack = open(folder / "stack.txt", "w", encoding="utf-8")
    faulthandler.register(signal.SIGUSR1, file=stack, all_threads=False)
    _KEEP.append(stack)
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    signal.signal(signal.SIGPIPE, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    sys.stdin = open(0, closefd=False)
    sys.stdout = open(1, "w", encoding="utf-8", errors="replace", closefd=False)
    sys.stderr = open(2, "w", encoding="utf-8", errors="replace", closefd=False)
    sock = socket.socket(fileno=3)
    os.chdir(folder)
    for key in ("HOME", "TMPDIR", "MPLCONFIGDIR"):
        os.environ[key] = str(folder)
    student_file = folder / "student.py"
    _drop_privileges(folder)
    prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    prctl(PR_SET_NO_NEW_PRIVS, 1)
    if os.getppid() == 1:
        os._exit(72)
    _set_limits(config)
    sys.path.insert(0, str(folder))
    module, error = _import_student(student_file, "")
    _flush()
    conn = _Conn(sock, module)
    if error is not None:
        wire.send_message(sock, {"op": "ready", "error": error})
    else:
        wire.send_message(sock, {"op": "ready", "error": None})
    try:
        conn.serve()
    except (EOFError, OSError, wire.ProtocolError):
        pass
    except BaseException:
        traceback.print_exc()
    finally:
        _flush()
        os._exit(0)
