"""The grader's pytest plugin: ``points`` marker, ``student`` fixture, per-test timeout, log.

The grader (:func:`auvlab.grading.grade`) runs ``python -m pytest -p auvlab.grading.plugin`` in a
child process on temporary copies of the graded test file and the student's ``student.py``. The
plugin

- registers the marker ``@pytest.mark.points(n, timeout=None)``: a test is worth ``n`` points, all
  or nothing (a parametrized test is worth ``n`` per case); ``timeout`` overrides the per-test
  limit in seconds;
- provides the fixture ``student``. Run by the grader, it is a
  :class:`~auvlab.grading.proxy.StudentProxy`: the student's functions run in a fresh, isolated
  worker process per test (:mod:`~auvlab.grading.sandbox`) and their results come back as data,
  to be checked here; run by hand (``pytest exercises/exNN_topic``) it is ``student.py`` imported
  into this process (full tracebacks, no isolation). Either way a syntax error, an exception,
  ``sys.exit`` or an endless loop at import time becomes a per-test "error" with a readable
  message instead of a collection crash;
- interrupts a test that runs longer than its limit: run by the grader, the worker is killed at
  the deadline (after its stack is dumped, to say where it was); by hand, ``SIGALRM``; the
  parent process also watches the clock and kills this process as a last resort;
- classifies each test as ``"passed"``, ``"failed"`` (an assertion in the test: a wrong answer,
  or a student function that changed an argument in place),
  ``"not attempted"`` (``NotImplementedError``: the stub is untouched), ``"error"`` (the student's
  code raised something else, called ``sys.exit``, or could not be imported) or ``"timeout"``, with
  a one-paragraph message naming the student function and line where it went wrong;
- appends one JSON object per line to the file given by ``--auvlab-events``: ``collected`` (every
  test with its points), ``start`` and ``result`` for each test, ``student_import`` begin/end and
  ``collect_error``. Each line is flushed at once, so the parent still learns everything that
  happened before a child killed itself with ``os._exit`` or a segfault; it then restarts the
  child on the tests that remain (``--auvlab-skip``).

Loaded without ``--auvlab-events`` (``pytest exercises/ex01_kinematics`` through
``exercises/conftest.py``) it behaves like plain pytest, with the timeout and a score summary at
the end.

Examples
--------
>>> classify_exception(NotImplementedError("write T here"), [])[0]
'not attempted'
>>> classify_exception(AssertionError("f(x=1): wrong value."), [])
('failed', 'f(x=1): wrong value.')
"""

from __future__ import annotations

import contextlib
import errno
import importlib.util
import json
import shutil
import signal
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from types import FrameType, ModuleType
from typing import IO, Any

import pytest

from ._common import DEFAULT_TIMEOUT, MAX_OUTPUT_CHARS, STATUSES, STUDENT_FILE, import_failure
from .mutation import ArgumentMutatedError, GuardedModule
from .proxy import (
    GraderTimeout,
    StudentProxy,
    StudentValueError,
    SubmissionRejected,
    Worker,
    WorkerGone,
    Zygote,
)
from .proxy import StudentImportError as ProxyImportError
from .sandbox import UID_BASE, remove_worker_files

__all__ = [
    "DEFAULT_TIMEOUT",
    "STATUSES",
    "GradingTimeout",
    "StudentImportError",
    "classify_exception",
    "pytest_addoption",
    "pytest_collection_modifyitems",
    "pytest_collectreport",
    "pytest_configure",
    "pytest_runtest_call",
    "pytest_runtest_logfinish",
    "pytest_runtest_logreport",
    "pytest_runtest_logstart",
    "pytest_runtest_makereport",
    "pytest_runtest_setup",
    "pytest_sessionfinish",
    "pytest_sessionstart",
    "pytest_terminal_summary",
    "student",
]


JOB_FILE = "job.json"
"""Written by the grader beside each job's copy of the test file: what to grade, and how."""


class GradingTimeout(BaseException):
    """Raised inside a test when its time is up (a ``BaseException``: ``except Exception`` in the
    student's code does not swallow it)."""


class StudentImportError(Exception):
    """``student.py`` could not be imported (the message says why)."""

    def __init__(self, message: str, *, timed_out: bool = False) -> None:
        super().__init__(message)
        self.timed_out = timed_out


# ---------------------------------------------------------------------------------------------
# timeouts


def _on_alarm(signum: int, frame: FrameType | None) -> None:
    raise GradingTimeout()


@contextlib.contextmanager
def _time_limit(seconds: float | None) -> Iterator[None]:
    """Raise :class:`GradingTimeout` in the main thread after ``seconds`` (needs SIGALRM)."""
    usable = (
        seconds is not None and seconds > 0 and hasattr(signal, "setitimer") and _in_main_thread()
    )
    if not usable:
        yield
        return
    previous = signal.signal(signal.SIGALRM, _on_alarm)
    signal.setitimer(signal.ITIMER_REAL, float(seconds))  # type: ignore[arg-type]
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)


def _in_main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


# ---------------------------------------------------------------------------------------------
# classification


def _student_frames(entries: list[tuple[str, int, str]]) -> list[tuple[str, int, str]]:
    return [e for e in entries if Path(e[0]).name == STUDENT_FILE]


def _where(entries: list[tuple[str, int, str]]) -> str:
    """``" (in f, student.py line 12)"`` for the innermost student frame, else the innermost one."""
    student = _student_frames(entries)
    if student:
        _, line, func = student[-1]
        where = "module level" if func == "<module>" else func
        return f" (in {where}, {STUDENT_FILE} line {line})"
    if entries:
        path, line, func = entries[-1]
        return f" (in {func}, {Path(path).name} line {line})"
    return ""


def classify_exception(
    exc: BaseException, entries: list[tuple[str, int, str]], *, timeout: float | None = None
) -> tuple[str, str]:
    """Return ``(status, message)`` for an exception raised by a graded test.

    Parameters
    ----------
    exc : BaseException
        What the test raised.
    entries : list of (path, line, function)
        Its traceback, outermost first (1-based lines).
    timeout : float, optional
        The limit that applied, for the message of a :class:`GradingTimeout`.

    Returns
    -------
    status : str
        One of :data:`STATUSES` other than ``"passed"``.
    message : str
        What a student reads.
    """
    remote = getattr(exc, "remote_traceback", None)
    if remote:
        entries = list(entries) + [tuple(e) for e in remote]
    student = _student_frames(entries)
    if isinstance(exc, GraderTimeout):
        return (
            "timeout",
            f"took longer than {exc.limit:g} s and was stopped{exc.where}: an endless loop, or "
            "much more work than needed?",
        )
    if isinstance(exc, WorkerGone):
        return "error", str(exc)
    if isinstance(exc, StudentValueError):
        return "error", f"{exc}{_where([exc.where] if exc.where else [])}"
    if isinstance(exc, SubmissionRejected):
        return "error", f"grading problem: {exc}"
    if isinstance(exc, ProxyImportError):
        return ("timeout" if exc.timed_out else "error"), str(exc)
    exit_code = getattr(exc, "remote_exit", None)
    if exit_code is not None:
        return "error", f"your code called sys.exit({exit_code}){_where(entries)}"
    efbig = isinstance(exc, OSError) and getattr(exc, "remote_errno", None) == errno.EFBIG
    if remote is not None and efbig:
        return (
            "error",
            f"your code printed more than the output limit{_where(entries)}; print less",
        )
    if remote is not None and isinstance(exc, MemoryError):
        return (
            "error",
            f"your code ran out of memory (the grader's limit){_where(entries)}: arrays far "
            "larger than the problem needs?",
        )
    if remote is not None and (
        (isinstance(exc, BlockingIOError) and getattr(exc, "remote_errno", None) == errno.EAGAIN)
        or (isinstance(exc, RuntimeError) and "can't start new thread" in str(exc))
    ):
        return (
            "error",
            f"your code tried to start a process or a thread{_where(entries)}: not allowed "
            "while grading",
        )
    if isinstance(exc, ArgumentMutatedError):
        return "failed", str(exc)
    if isinstance(exc, NotImplementedError):
        if student:
            first, last = student[0][2], student[-1][2]
            if first != last and last != "<module>":
                return (
                    "not attempted",
                    f"not attempted: {first} calls {last}, which still raises NotImplementedError",
                )
            return "not attempted", f"not attempted: {last} still raises NotImplementedError"
        return "not attempted", f"not attempted: NotImplementedError: {exc}".rstrip(": ")
    if isinstance(exc, GradingTimeout):
        limit = f" {timeout:g} s" if timeout else " its time limit"
        return (
            "timeout",
            f"took longer than{limit} and was stopped{_where(entries)}: an endless loop, or "
            "much more work than needed?",
        )
    if isinstance(exc, StudentImportError):
        return ("timeout" if exc.timed_out else "error"), str(exc)
    if isinstance(exc, SystemExit):
        return "error", f"your code called sys.exit({exc.code!r}){_where(entries)}"
    if isinstance(exc, AssertionError) and not student:
        text = str(exc).strip() or "assertion failed"
        return "failed", text
    detail = f"{type(exc).__name__}: {exc}".rstrip(": ")
    if student:
        return "error", f"your code raised {detail}{_where(entries)}"
    return "error", f"{detail}{_where(entries)}"


def _entries(excinfo: pytest.ExceptionInfo[BaseException]) -> list[tuple[str, int, str]]:
    out = []
    for entry in excinfo.traceback:
        out.append((str(entry.path), entry.lineno + 1, entry.name))
    return out


def truncate_output(text: str, limit: int = MAX_OUTPUT_CHARS) -> str:
    """Keep the head and the tail of ``text`` (at most ``limit`` characters plus a note)."""
    if len(text) <= limit:
        return text
    half = limit // 2
    hidden = len(text) - 2 * half
    return f"{text[:half]}\n... [{hidden} characters not shown] ...\n{text[-half:]}"


# ---------------------------------------------------------------------------------------------
# state


class _State:
    def __init__(self, events_path: str | None, timeout: float, skip: set[str]) -> None:
        self.events: IO[str] | None = (
            open(events_path, "a", encoding="utf-8") if events_path else None
        )
        self.timeout = timeout
        self.skip = skip
        self.info: dict[str, dict[str, Any]] = {}
        self.excinfo: dict[str, dict[str, pytest.ExceptionInfo[BaseException] | None]] = {}
        self.reports: dict[str, dict[str, pytest.TestReport]] = {}
        self.students: dict[str, ModuleType | StudentImportError] = {}
        self.results: list[dict[str, Any]] = []
        self.started: dict[str, float] = {}
        self.jobs: dict[str, dict[str, Any] | None] = {}
        self.zygote: Zygote | None = None
        self.n_workers = 0
        self.outputs: dict[str, str] = {}

    def emit(self, **event: Any) -> None:
        if self.events is None:
            return
        self.events.write(json.dumps(event, default=str) + "\n")
        self.events.flush()


_STATE = pytest.StashKey[_State]()


def _state(config: pytest.Config) -> _State:
    return config.stash[_STATE]


def pytest_addoption(parser: pytest.Parser) -> None:
    """Options used by the grader's parent process (students never pass them)."""
    group = parser.getgroup("auvlab-grading", "auvlab grader")
    group.addoption("--auvlab-events", default=None, help="append grading events (JSON lines)")
    group.addoption(
        "--auvlab-timeout",
        type=float,
        default=DEFAULT_TIMEOUT,
        help=f"per-test time limit in seconds (default {DEFAULT_TIMEOUT:g})",
    )
    group.addoption("--auvlab-skip", default=None, help="JSON file: node ids not to run again")


def pytest_configure(config: pytest.Config) -> None:
    """Register the ``points`` marker and the plugin state."""
    config.addinivalue_line(
        "markers", "points(n, timeout=None): points a graded exercise test is worth"
    )
    skip: set[str] = set()
    skip_file = config.getoption("auvlab_skip", None)
    if skip_file:
        skip = set(json.loads(Path(skip_file).read_text(encoding="utf-8")))
    timeout = config.getoption("auvlab_timeout", DEFAULT_TIMEOUT)
    state = _State(config.getoption("auvlab_events", None), timeout, skip)
    config.stash[_STATE] = state
    if state.events is not None:
        # run by the grader: start the zygote now, so that it boots while the tests are collected
        preload: list[str] = []
        for arg in config.args:
            job = Path(arg) / JOB_FILE
            if job.is_file():
                preload += json.loads(job.read_text(encoding="utf-8")).get("preload", [])
        if preload:
            state.zygote = Zygote(list(dict.fromkeys(preload)))


def _points(item: pytest.Item) -> tuple[float, bool, float | None]:
    marker = item.get_closest_marker("points")
    if marker is None:
        return 1.0, False, None
    value = marker.args[0] if marker.args else marker.kwargs.get("n", 1)
    timeout = marker.kwargs.get("timeout")
    return float(value), True, (float(timeout) if timeout is not None else None)


def _job(item: pytest.Item) -> str:
    return Path(str(item.path)).parent.name


def pytest_collection_modifyitems(
    session: pytest.Session, config: pytest.Config, items: list[pytest.Item]
) -> None:
    """Record every collected test with its points; leave out the ones already graded."""
    state = _state(config)
    tests = []
    for item in items:
        points, declared, timeout = _points(item)
        func = getattr(item, "function", None)
        doc = (getattr(func, "__doc__", None) or "").strip().splitlines()
        info = {
            "nodeid": item.nodeid,
            "job": _job(item),
            "name": item.name,
            "function": getattr(item, "originalname", item.name),
            "points": points,
            "points_declared": declared,
            "timeout": timeout or state.timeout,
            "description": doc[0] if doc else "",
        }
        state.info[item.nodeid] = info
        tests.append(info)
    state.emit(event="collected", tests=tests)
    if state.skip:
        keep = [item for item in items if item.nodeid not in state.skip]
        dropped = [item for item in items if item.nodeid in state.skip]
        if dropped:
            config.hook.pytest_deselected(items=dropped)
            items[:] = keep


def pytest_collectreport(report: pytest.CollectReport) -> None:
    """A test file that cannot be collected is the grader's problem: report it loudly."""
    if report.failed:
        for state in _LIVE_STATES:
            state.emit(
                event="collect_error", nodeid=report.nodeid, message=str(report.longrepr)[-4000:]
            )


_LIVE_STATES: list[_State] = []
"""States of the running sessions, for the hooks that do not receive the config."""


@pytest.hookimpl(trylast=True)
def pytest_sessionstart(session: pytest.Session) -> None:
    """Remember the state for hooks that do not receive the config."""
    _LIVE_STATES.append(_state(session.config))


def pytest_sessionfinish(session: pytest.Session) -> None:
    """Close the events file."""
    state = _state(session.config)
    if state in _LIVE_STATES:
        _LIVE_STATES.remove(state)
    if state.zygote is not None:
        state.zygote.close()
        state.zygote = None
    if state.events is not None:
        state.events.close()
        state.events = None


def pytest_runtest_logstart(nodeid: str, location: tuple[str, int | None, str]) -> None:
    """Tell the parent which test runs now (its watchdog measures from here)."""
    for state in _LIVE_STATES:
        state.started[nodeid] = time.monotonic()
        info = state.info.get(nodeid, {})
        state.emit(event="start", nodeid=nodeid, timeout=info.get("timeout", state.timeout))


def _limit(item: pytest.Item) -> float:
    state = _state(item.config)
    return state.info.get(item.nodeid, {}).get("timeout") or state.timeout


def _alarm(item: pytest.Item) -> float:
    # run by the grader, the worker's deadline ends a slow test; the alarm is the backstop
    return _limit(item) + (5.0 if _state(item.config).events is not None else 0.0)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_setup(item: pytest.Item) -> Iterator[None]:
    """Time-limit the setup (it imports ``student.py``)."""
    with _time_limit(_alarm(item)):
        yield


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_call(item: pytest.Item) -> Iterator[None]:
    """Time-limit the test itself."""
    with _time_limit(_alarm(item)):
        yield


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo[None]) -> None:
    """Keep each phase's exception for the classification."""
    _state(item.config).excinfo.setdefault(item.nodeid, {})[call.when] = call.excinfo


def pytest_runtest_logreport(report: pytest.TestReport) -> None:
    """Keep each phase's report (outcome, captured output)."""
    for state in _LIVE_STATES:
        state.reports.setdefault(report.nodeid, {})[report.when] = report


def _captured(reports: dict[str, pytest.TestReport]) -> str:
    seen: dict[str, str] = {}
    for when in ("setup", "call", "teardown"):
        rep = reports.get(when)
        if rep is None:
            continue
        for title, content in rep.sections:
            if title.startswith("Captured") and content:
                seen[title] = content
    parts = [f"--- {title} ---\n{truncate_output(text)}" for title, text in seen.items()]
    return truncate_output("\n".join(parts), 2 * MAX_OUTPUT_CHARS)


def _result(state: _State, nodeid: str) -> dict[str, Any]:
    info = state.info.get(nodeid, {"points": 1.0, "timeout": state.timeout})
    reports = state.reports.get(nodeid, {})
    excinfos = state.excinfo.get(nodeid, {})
    status, message = "passed", ""
    for when in ("setup", "call", "teardown"):
        rep = reports.get(when)
        exc = excinfos.get(when)
        if rep is None:
            continue
        if rep.skipped:
            reason = rep.longrepr[2] if isinstance(rep.longrepr, tuple) else str(rep.longrepr)
            status, message = "error", f"the test was skipped: {reason}"
            break
        if rep.failed:
            if exc is not None:
                status, message = classify_exception(
                    exc.value, _entries(exc), timeout=info.get("timeout")
                )
            else:
                status, message = "error", str(rep.longrepr)[-2000:]
            if when == "teardown" and status == "failed":
                status = "error"
            break
    if "call" not in reports and status == "passed":
        status, message = "error", "the test did not run"
    points = float(info.get("points", 1.0))
    started = state.started.get(nodeid)
    return {
        "nodeid": nodeid,
        "status": status,
        "score": points if status == "passed" else 0.0,
        "max_score": points,
        "message": message,
        "output": state.outputs.pop(nodeid, "") or _captured(reports),
        "duration": (time.monotonic() - started) if started is not None else 0.0,
    }


def pytest_runtest_logfinish(nodeid: str, location: tuple[str, int | None, str]) -> None:
    """Classify the finished test and write its result line."""
    for state in _LIVE_STATES:
        result = _result(state, nodeid)
        state.results.append(result)
        state.emit(event="result", **result)
        state.reports.pop(nodeid, None)
        state.excinfo.pop(nodeid, None)


# ---------------------------------------------------------------------------------------------
# the student fixture


def _import_student(state: _State, path: Path) -> ModuleType:
    key = str(path)
    cached = state.students.get(key)
    if isinstance(cached, ModuleType):
        return cached
    if isinstance(cached, StudentImportError):
        raise cached
    job = path.parent.name
    if not path.is_file():
        missing = StudentImportError(f"{STUDENT_FILE} not found at {path}")
        state.students[key] = missing
        raise missing
    state.emit(event="student_import", job=job, phase="begin")
    spec = importlib.util.spec_from_file_location("student", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    previous = sys.modules.get("student")
    sys.modules["student"] = module
    error: StudentImportError | None = None
    try:
        spec.loader.exec_module(module)
    except KeyboardInterrupt:
        raise
    except SyntaxError as exc:
        error = StudentImportError(
            f"{STUDENT_FILE} could not be imported: SyntaxError at line {exc.lineno}: {exc.msg}"
        )
    except GradingTimeout:
        error = StudentImportError(
            f"importing {STUDENT_FILE} took longer than {state.timeout:g} s: code at module "
            "level runs on import; keep it inside the functions",
            timed_out=True,
        )
    except BaseException as exc:
        what = import_failure(exc, lambda name: Path(name).name == STUDENT_FILE)
        error = StudentImportError(f"{STUDENT_FILE} could not be imported: it {what}")
    finally:
        if previous is None:
            sys.modules.pop("student", None)
        else:
            sys.modules["student"] = previous
    state.emit(event="student_import", job=job, phase="end", ok=error is None)
    if error is not None:
        state.students[key] = error
        raise error
    state.students[key] = module
    return module


def _job_config(state: _State, test_dir: Path) -> dict[str, Any] | None:
    key = str(test_dir)
    if key not in state.jobs:
        path = test_dir / JOB_FILE
        state.jobs[key] = (
            json.loads(path.read_text(encoding="utf-8"))
            if state.events is not None and path.is_file()
            else None
        )
    return state.jobs[key]


def _zygote(state: _State, preload: list[str]) -> Zygote:
    if state.zygote is None:
        state.zygote = Zygote(preload)
    return state.zygote


def _read_output(path: Path) -> str:
    try:
        size = path.stat().st_size
        with open(path, "rb") as fh:
            if size <= 2 * MAX_OUTPUT_CHARS:
                data = fh.read()
            else:
                head = fh.read(MAX_OUTPUT_CHARS)
                fh.seek(size - MAX_OUTPUT_CHARS)
                data = (
                    head
                    + f"\n... [{size - 2 * MAX_OUTPUT_CHARS} bytes not shown] ...\n".encode()
                    + fh.read()
                )
    except OSError:
        return ""
    return data.decode("utf-8", errors="replace")


def _sandboxed_student(request: pytest.FixtureRequest, job: dict[str, Any]) -> StudentProxy:
    state = _state(request.config)
    limit = _limit(request.node)
    rejected = {k: "; ".join(v) for k, v in job.get("rejected", {}).items()}
    if job.get("missing"):
        return StudentProxy(None, str(job["missing"]), rejected)
    if "*" in rejected:  # rejected at module level: none of it runs
        return StudentProxy(None, "rejected by the static check", rejected)
    state.n_workers += 1
    folder = Path(job["worker_root"]) / f"w{state.n_workers:05d}"
    folder.mkdir(mode=0o700)
    shutil.copyfile(job["student"], folder / STUDENT_FILE)
    config = {
        "folder": str(folder),
        "exercise": job["exercise"],
        "answers": job.get("answers", []),
        "trusted": bool(job.get("trusted")),
        **job.get("limits", {}),
    }
    zygote = _zygote(state, job.get("preload", []))
    zygote.wait_ready()  # its start-up is the grader's time, not the test's
    worker = Worker(zygote, config, time.monotonic() + limit, limit)
    nodeid = request.node.nodeid

    def finish() -> None:
        left = worker.end()
        output = _read_output(folder / "output.txt")
        if output:
            state.outputs[nodeid] = output
        shutil.rmtree(folder, ignore_errors=True)
        # what the worker wrote to /tmp must not reach the next test
        remove_worker_files({UID_BASE + worker.pid})
        if left or folder.exists():
            state.emit(
                event="problem",
                job=job.get("job", ""),
                message=f"after {nodeid} processes {left} were still running"
                if left
                else f"the worker folder {folder} could not be removed",
            )

    request.addfinalizer(finish)
    try:
        error = worker.wait_ready()
    except GraderTimeout:
        return StudentProxy(
            None,
            f"importing {STUDENT_FILE} took longer than {limit:g} s: code at module level runs "
            "on import; keep it inside the functions",
            rejected,
            timed_out=True,
        )
    except WorkerGone as exc:
        return StudentProxy(None, f"importing {STUDENT_FILE} failed: {exc}", rejected)
    return StudentProxy(worker, error, rejected, signatures=job.get("signatures", {}))


@pytest.fixture
def student(request: pytest.FixtureRequest) -> Any:
    """The student's module as the graded tests see it.

    Run by the grader (``auvlab grade``): a :class:`~auvlab.grading.proxy.StudentProxy` whose
    calls run in a fresh, isolated, resource-limited worker process for this test only (see
    :mod:`auvlab.grading.sandbox`); the results come back as data and are checked here.

    Run by hand (``pytest exercises/exNN_topic``): ``student.py`` beside the test file,
    imported once from its path into this process (full tracebacks, no isolation), its public
    functions wrapped (:class:`~auvlab.grading.mutation.GuardedModule`) so that a call that
    changes an array, list or dict argument in place fails the test that made it.
    """
    state = _state(request.config)
    test_dir = Path(str(request.path)).parent
    job = _job_config(state, test_dir)
    if job is not None:
        return _sandboxed_student(request, job)
    return GuardedModule(_import_student(state, test_dir / STUDENT_FILE))


# ---------------------------------------------------------------------------------------------
# plain pytest runs: a score summary


def pytest_terminal_summary(terminalreporter: Any, exitstatus: int, config: pytest.Config) -> None:
    """Print the score of each graded test file (only when run by hand, not by the grader)."""
    state = _state(config)
    if config.getoption("auvlab_events", None) or not state.results:
        return
    by_job: dict[str, list[dict[str, Any]]] = {}
    for res in state.results:
        job = state.info.get(res["nodeid"], {}).get("job", "?")
        by_job.setdefault(job, []).append(res)
    terminalreporter.section("auvlab score")
    for job, results in by_job.items():
        score = sum(r["score"] for r in results)
        total = sum(r["max_score"] for r in results)
        counts = {s: sum(r["status"] == s for r in results) for s in STATUSES}
        detail = ", ".join(f"{n} {s}" for s, n in counts.items() if n)
        terminalreporter.write_line(f"{job}: {score:g} / {total:g} points ({detail})")
