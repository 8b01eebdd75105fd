"""Run graded tests in a trusted grading process and collect a :class:`GradeReport` per job.

How a run works (the design, in order):

1. **Pristine copies, checked first.** A fresh temporary folder gets, per job, a copy of the
   exercise's graded test file (and its optional ``data/`` folder), a copy of the student's
   ``student.py`` and a ``job.json`` (what to hide, the static check's findings, the limits). A
   missing or misnamed ``student.py`` is graded as 0 with a message; a submission is checked
   statically (:mod:`.static_check`) before any of it runs.
2. **A trusted grading process.** ``python -I -S`` (no ``.pth`` file, no ``sitecustomize``, no
   ``PYTHON*`` variables) runs pytest with :mod:`auvlab.grading.plugin` on those copies. The
   tests, their expectations, the assertion helpers and the scores live only there. It reports
   each test's result to this process over a pipe that no student code can reach.
3. **A disposable worker per test.** The plugin's ``student`` fixture runs the student's
   functions in a fresh, isolated, resource-limited worker process (:mod:`.sandbox`, through
   :mod:`.proxy`), which hands back data only (:mod:`.wire`). The worker's session and every
   process below it are killed after the test, and the zygote that forks the workers (a child
   subreaper) checks that none is left.
4. **Limits.** A test's time limit is enforced from outside the worker (wall clock; the worker
   is killed at once, whatever it does with signals). A watchdog here kills the grading process
   if a test still runs after ``2 * timeout + 5`` s and restarts it on the remaining tests.
5. **Clean end.** This process is a child subreaper while it grades: whatever is left of the
   run is killed before :func:`grade_many` returns (SIGTERM unwinds through the same cleanup),
   the temporary folder is removed, and only then is ``results.json`` written (atomically).
6. **Several jobs, one process.** Jobs (exercise, student file) share the grading process: the
   tests of job ``k`` live in their own folder, are imported with ``--import-mode=importlib``
   and each folder's ``job.json`` says which ``student.py`` its workers run. This is how the
   honesty checks grade the reference, the stub and every mutant of every exercise with one
   interpreter start.

Examples
--------
>>> job = GradingJob(find_exercise("ex01"), REFERENCE)
>>> job.exercise.short_name, job.student
('ex01', 'reference')
"""

from __future__ import annotations

import ast
import importlib
import inspect
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from types import FrameType
from typing import Any

from ..exceptions import ConfigurationError
from ._common import DEFAULT_TIMEOUT, STUDENT_FILE
from .exercises import (
    Exercise,
    ExerciseNotFoundError,
    find_exercise,
    reference_student_source,
    reference_table,
)
from .report import GradeReport, TestResult
from .sandbox import PR_SET_CHILD_SUBREAPER, child_pids, prctl, sweep_pids
from .static_check import ALLOWED_MODULES, check_submission

__all__ = ["REFERENCE", "GradingJob", "check", "grade", "grade_many"]

REFERENCE = "reference"
"""Pass ``student=REFERENCE`` to grade the library's answers (must score full marks)."""

WATCHDOG_GRACE = 5.0
"""Seconds the parent waits beyond ``2 * timeout`` before it kills a child ignoring its limit."""

EXIT_GRACE = 5.0
"""Seconds the child may take to exit once every test has its result."""

COLLECT_TIMEOUT = 120.0
"""Seconds the child may take to start and collect the tests."""

MAX_TIMEOUT = 3600.0
"""Largest per-test limit [s] the grader accepts."""

ENV_KEEP = "AUVLAB_GRADING_KEEP"
"""Environment variable: if set, the temporary grading folder (logs, events) is kept."""

_POLL = 0.02

JOB_FILE = "job.json"

_SUBREAPER = sys.platform.startswith("linux")


@dataclass(frozen=True)
class GradingJob:
    """One student module to grade against one exercise.

    Attributes
    ----------
    exercise : Exercise
        What to grade against.
    student : Path or "reference"
        The ``student.py`` to grade, or :data:`REFERENCE` for the library's answers.
    label : str
        Free text shown in the report header (e.g. ``"mutant paper_j2_typo"``).
    trusted : bool
        Code of the exercise's authors (the reference, a mutant): not statically checked, and
        the answer key stays importable. A submission is never trusted.
    static_check : bool
        Whether a submission is statically checked first (True; False only to test the
        process isolation on its own).
    """

    exercise: Exercise
    student: Path | str
    label: str = ""
    trusted: bool = False
    static_check: bool = True


def _resolve_student(exercise: Exercise, student: str | os.PathLike[str] | None) -> Path | str:
    if student is None:
        return exercise.student_file
    if isinstance(student, str) and student == REFERENCE:
        return REFERENCE
    path = Path(student).expanduser()
    if path.is_dir():
        path = path / STUDENT_FILE
    return path.resolve()


def missing_submission_message(path: Path) -> str | None:
    """Why ``path`` cannot be graded (no such file, a folder, another name), or None."""
    if path.is_file():
        return None
    folder = path.parent
    try:
        found = sorted(p.name for p in folder.iterdir())[:20] if folder.is_dir() else []
    except OSError:
        found = []
    seen = f"; found: {', '.join(found)}" if found else "; the folder is empty or missing"
    return (
        f"no {STUDENT_FILE} to grade at {path} (submit the exercise's {STUDENT_FILE}, with "
        f"this exact name{seen})"
    )


def validate_timeout(timeout: Any) -> float:
    """``timeout`` as a float, or a :class:`ConfigurationError` unless it is finite and > 0."""
    try:
        value = float(timeout)
    except (TypeError, ValueError):
        raise ConfigurationError(
            f"timeout: expected a number of seconds > 0, got {timeout!r}"
        ) from None
    if not math.isfinite(value) or value <= 0:
        raise ConfigurationError(
            f"timeout: expected a finite number of seconds > 0, got {timeout!r}"
        )
    if value > MAX_TIMEOUT:
        raise ConfigurationError(
            f"timeout: expected at most {MAX_TIMEOUT:g} s per test, got {timeout!r}"
        )
    return value


def _child_env() -> dict[str, str]:
    env = {
        key: os.environ[key]
        for key in ("PATH", "LANG", "LC_ALL", "TZ", "SYSTEMROOT")
        if key in os.environ
    }
    env["PYTEST_DISABLE_PLUGIN_AUTOLOAD"] = "1"
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    env["MPLBACKEND"] = "Agg"
    env["OPENBLAS_NUM_THREADS"] = env["OMP_NUM_THREADS"] = env["MKL_NUM_THREADS"] = "1"
    return env


def _boot_command(args: list[str]) -> list[str]:
    """``python -I -S`` running pytest with this process's import path (no ``.pth`` runs)."""
    package_parent = str(Path(__file__).resolve().parents[2])
    paths = [package_parent] + [p for p in sys.path if p and os.path.exists(p)]
    boot = (
        f"import sys; sys.path[:0] = {paths!r}; "
        "from auvlab.grading.sandbox import prctl; prctl(1, 9); prctl(4, 0); "  # PDEATHSIG, no dump
        f"import pytest; sys.exit(pytest.main({args!r}))"
    )
    return [sys.executable, "-I", "-S", "-c", boot]


class _EventReader:
    """Reads the grading events the trusted pytest process writes to a pipe."""

    def __init__(self, fd: int) -> None:
        self.fd = fd
        os.set_blocking(fd, False)
        self.partial = b""

    def read(self) -> list[dict[str, Any]]:
        chunks = []
        while True:
            try:
                data = os.read(self.fd, 1 << 16)
            except BlockingIOError:
                break
            except OSError:
                break
            if not data:
                break
            chunks.append(data)
        data = self.partial + b"".join(chunks)
        *lines, self.partial = data.split(b"\n")
        events = []
        for line in lines:
            if line.strip():
                try:
                    events.append(json.loads(line))
                except json.JSONDecodeError:
                    continue
        return events


def _kill(proc: subprocess.Popen[bytes]) -> None:
    if proc.poll() is not None:
        return
    try:
        if os.name == "posix":
            os.killpg(proc.pid, signal.SIGKILL)
        else:
            proc.kill()
    except (ProcessLookupError, PermissionError):
        proc.kill()
    proc.wait()


def _tail(path: Path, n: int = 3000) -> str:
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return ""
    return text[-n:]


def _missing_result(info: dict[str, Any], status: str, message: str) -> dict[str, Any]:
    return {
        "nodeid": info["nodeid"],
        "status": status,
        "score": 0.0,
        "max_score": float(info["points"]),
        "message": message,
        "output": "",
        "duration": 0.0,
    }


def _run(root: Path, job_dirs: list[Path], timeout: float) -> tuple[dict, dict, list[str]]:
    """Run the child (again, after a crash or a kill) until every collected test has a result."""
    ini = root / "pytest.ini"
    ini.write_text(
        "[pytest]\naddopts =\npython_files = test_*.py\n"
        "markers =\n    points(n, timeout=None): points a graded exercise test is worth\n",
        encoding="utf-8",
    )
    tests: dict[str, dict[str, Any]] | None = None
    results: dict[str, dict[str, Any]] = {}
    problems: list[str] = []
    env = _child_env()
    attempt = 0
    while True:
        attempt += 1
        skip_path = root / f"skip_{attempt}.json"
        log_path = root / f"child_{attempt}.log"
        skip_path.write_text(json.dumps(sorted(results)), encoding="utf-8")
        read_fd, write_fd = os.pipe()
        args = [
            "-c",
            str(ini),
            "--rootdir",
            str(root),
            "-p",
            "auvlab.grading.plugin",
            "-p",
            "no:cacheprovider",
            "--import-mode=importlib",
            "--continue-on-collection-errors",
            "-q",
            "--no-header",
            "-W",
            "ignore::pytest.PytestAssertRewriteWarning",
            "--auvlab-events",
            f"/dev/fd/{write_fd}",
            "--auvlab-timeout",
            repr(float(timeout)),
            "--auvlab-skip",
            str(skip_path),
            *[str(d) for d in job_dirs],
        ]
        cmd = _boot_command(args)
        reader = _EventReader(read_fd)
        current: dict[str, Any] | None = None
        importing: str | None = None
        collected = False
        killed: str | None = None
        all_done = 0.0
        n_before = len(results)
        started = time.monotonic()
        with open(log_path, "wb") as log:
            proc = subprocess.Popen(
                cmd,
                cwd=root,
                env=env,
                stdin=subprocess.DEVNULL,
                stdout=log,
                stderr=subprocess.STDOUT,
                start_new_session=(os.name == "posix"),
                pass_fds=(write_fd,),
            )
            os.close(write_fd)
            try:
                while True:
                    finished = proc.poll() is not None
                    for ev in reader.read():
                        kind = ev.get("event")
                        if kind == "collected":
                            collected = True
                            if tests is None:
                                tests = {t["nodeid"]: t for t in ev["tests"]}
                        elif kind == "start":
                            current = {**ev, "t0": time.monotonic()}
                        elif kind == "result":
                            results[ev["nodeid"]] = ev
                            current = None
                        elif kind == "student_import":
                            importing = ev["job"] if ev.get("phase") == "begin" else None
                        elif kind == "problem":
                            problems.append(f"{ev.get('job', '')}: {ev.get('message', '')}")
                        elif kind == "collect_error":
                            problems.append(
                                f"could not collect {ev.get('nodeid')}:\n{ev.get('message')}"
                            )
                    if finished:
                        break
                    now = time.monotonic()
                    if tests is not None and current is None and len(results) >= len(tests):
                        # every test has its result: a child that does not exit now (a thread
                        # or an atexit handler of the student's code) is ended after a grace
                        all_done = all_done or now
                        if now - all_done > EXIT_GRACE:
                            _kill(proc)
                            continue
                    if current is not None:
                        limit = 2.0 * float(current.get("timeout") or timeout) + WATCHDOG_GRACE
                        if now - current["t0"] > limit:
                            killed = f"{limit:g}"
                            _kill(proc)
                            continue
                    elif not collected and now - started > COLLECT_TIMEOUT:
                        _kill(proc)
                        problems.append(
                            f"the grading process did not collect the tests within "
                            f"{COLLECT_TIMEOUT:g} s; its output:\n{_tail(log_path)}"
                        )
                        break
                    time.sleep(_POLL)
                for ev in reader.read():
                    if ev.get("event") == "result":
                        results[ev["nodeid"]] = ev
                        current = None
                    elif ev.get("event") == "problem":
                        problems.append(f"{ev.get('job', '')}: {ev.get('message', '')}")
            finally:
                _kill(proc)
                os.close(read_fd)
        rc = proc.returncode
        if tests is None:
            if not problems:
                problems.append(
                    f"the grading process ended (exit code {rc}) before collecting the tests; "
                    f"its output:\n{_tail(log_path)}"
                )
            return {}, results, problems
        if current is not None and current["nodeid"] not in results:
            info = tests[current["nodeid"]]
            if importing is not None:
                why = (
                    f"did not finish within {killed} s, and the grader had to stop it"
                    if killed
                    else f"ended the Python process (exit code {rc}: os._exit, a crash in "
                    "compiled code, or a KeyboardInterrupt)"
                )
                for nodeid, other in tests.items():
                    if other["job"] == importing and nodeid not in results:
                        results[nodeid] = _missing_result(
                            other,
                            "timeout" if killed else "error",
                            f"importing {STUDENT_FILE} {why}",
                        )
            elif killed:
                results[info["nodeid"]] = _missing_result(
                    info,
                    "timeout",
                    f"took longer than {info['timeout']:g} s, ignored the request to stop, and "
                    f"was ended by the grader after {killed} s (an endless loop?)",
                )
            else:
                results[info["nodeid"]] = _missing_result(
                    info,
                    "error",
                    f"the Python process ended during this test (exit code {rc}): your code "
                    "called os._exit(), crashed in compiled code, or raised KeyboardInterrupt",
                )
        remaining = [n for n in tests if n not in results]
        if not remaining:
            return tests, results, problems
        if len(results) == n_before or attempt > len(tests) + 2:
            reason = f"the grading process stopped (exit code {rc}) before running these tests"
            problems.append(f"{reason}; its output:\n{_tail(log_path)}")
            for nodeid in remaining:
                results[nodeid] = _missing_result(tests[nodeid], "error", reason)
            return tests, results, problems


def _check_test_file(exercise: Exercise) -> None:
    """An exercise folder without its graded tests (a copy, a folder of notes named exNN_...)."""
    if not exercise.test_file.is_file():
        raise ExerciseNotFoundError(
            f"exercise {exercise.short_name}: {exercise.path} has no graded tests "
            f"({exercise.test_file.name}); it was taken for the exercise because "
            f"{exercise.path.parent} holds exNN_* folders. Run from inside the repository or "
            "pass --exercises-dir (the repository's exercises/ folder)"
        )


def grade_many(
    jobs: Sequence[GradingJob], *, timeout: float = DEFAULT_TIMEOUT
) -> list[GradeReport]:
    """Grade several (exercise, student module) pairs in one child process.

    Parameters
    ----------
    jobs : sequence of GradingJob
        What to grade.
    timeout : float
        Per-test limit [s] (a ``points(n, timeout=...)`` marker overrides it).

    Returns
    -------
    reports : list of GradeReport
        One per job, in order.
    """
    timeout = validate_timeout(timeout)
    for job in jobs:
        _check_test_file(job.exercise)
    t_start = time.monotonic()
    root = Path(tempfile.mkdtemp(prefix="auvlab-grade-"))
    os.chmod(root, 0o711)  # workers (another user under root) reach only their own folder
    worker_root = root / "workers"
    worker_root.mkdir(mode=0o711)
    previous_term = _on_sigterm()
    before = set(child_pids()) if _SUBREAPER else set()
    reaper = _SUBREAPER and prctl(PR_SET_CHILD_SUBREAPER, 1)
    findings: dict[int, list[str]] = {}
    try:
        job_dirs = []
        for k, job in enumerate(jobs):
            folder = root / f"j{k:03d}_{job.exercise.name}"
            folder.mkdir(mode=0o700)
            folder.joinpath(job.exercise.test_file.name).write_bytes(
                job.exercise.test_file.read_bytes()
            )
            if job.exercise.data_dir.is_dir():
                shutil.copytree(job.exercise.data_dir, folder / "data")
            target = folder / STUDENT_FILE
            try:
                table = reference_table(job.exercise)
            except ConfigurationError:
                if job.student == REFERENCE:
                    raise
                table = {}  # a test file without REFERENCE: nothing to hide
            trusted = job.trusted or job.student == REFERENCE
            config: dict[str, Any] = {
                "job": folder.name,
                "exercise": job.exercise.short_name,
                "student": str(target),
                "answers": sorted(set(table.values())),
                "trusted": trusted,
                "worker_root": str(worker_root),
                "limits": dict(DEFAULT_LIMITS, cpu_seconds=math.ceil(timeout) + 1),
                "preload": _preload(job.exercise),
                "signatures": _signatures(table),
            }
            if job.student == REFERENCE:
                target.write_text(reference_student_source(table), encoding="utf-8")
            else:
                missing = missing_submission_message(Path(job.student))
                if missing is not None:
                    config["missing"] = missing
                    findings[k] = [missing]
                else:
                    source = Path(job.student).read_bytes()
                    target.write_bytes(source)
                    config["preload"] += submission_imports(
                        source.decode("utf-8", errors="replace")
                    )
                    if not trusted and job.static_check:
                        rejected = check_submission(
                            source.decode("utf-8", errors="replace"),
                            job.exercise.student_file.read_text(encoding="utf-8"),
                        )
                        config["rejected"] = rejected
                        findings[k] = [
                            f"{STUDENT_FILE} rejected ({'all functions' if name == '*' else name}"
                            f"): {msg}"
                            for name, msgs in rejected.items()
                            for msg in msgs
                        ]
            (folder / JOB_FILE).write_text(json.dumps(config), encoding="utf-8")
            job_dirs.append(folder)
        tests, results, problems = _run(root, job_dirs, timeout)
    finally:
        if reaper:
            left = [p for p in child_pids() if p not in before]
            if left:
                sweep_pids(left)
            prctl(PR_SET_CHILD_SUBREAPER, 0)
        if os.environ.get(ENV_KEEP):
            print(f"auvlab.grading: kept the grading folder {root}", file=sys.stderr)
        else:
            shutil.rmtree(root, ignore_errors=True)
        if previous_term is not None:
            signal.signal(signal.SIGTERM, previous_term)
    elapsed = time.monotonic() - t_start
    reports: list[GradeReport] = []
    for job, folder in zip(jobs, job_dirs, strict=True):
        items = []
        for nodeid, info in tests.items():
            if info["job"] != folder.name:
                continue
            res = results.get(nodeid) or _missing_result(info, "error", "no result")
            items.append(
                TestResult(
                    name=info["name"],
                    status=res["status"],
                    score=float(res["score"]),
                    max_score=float(res["max_score"]),
                    message=res.get("message", ""),
                    output=res.get("output", ""),
                    duration=float(res.get("duration", 0.0)),
                    description=info.get("description", ""),
                    nodeid=nodeid.split("/", 1)[-1],
                    points_declared=bool(info.get("points_declared", False)),
                )
            )
        who = (
            "reference solution (the auvlab library)"
            if job.student == REFERENCE
            else str(_display_path(Path(job.student)))
        )
        if job.label:
            who = f"{job.label}: {who}"
        own = [p for p in problems if folder.name in p or not any(d.name in p for d in job_dirs)]
        own = findings.get(len(reports), []) + own
        reports.append(
            GradeReport(
                exercise=job.exercise.name,
                student=who,
                tests=tuple(items),
                execution_time=elapsed if len(jobs) == 1 else sum(t.duration for t in items),
                problems=tuple(own) if (own or items) else ("no graded tests were collected",),
            )
        )
    return reports


DEFAULT_LIMITS: dict[str, int] = {
    "memory_bytes": 2 * 1024**3,
    "output_bytes": 8 * 1024**2,
    "processes": 1,
    "open_files": 64,
}
"""Per-test limits of the worker (see :mod:`.sandbox`): address space beyond what the worker
starts with, bytes of output, processes (1: no new process or thread), open files. CPU
seconds are the timeout rounded up plus one."""


def _preload(exercise: Exercise) -> list[str]:
    """Modules the zygote imports once: numpy, the library, and what student.py imports."""
    names = ["numpy", "auvlab"]
    try:
        tree = ast.parse(exercise.student_file.read_text(encoding="utf-8"))
    except (OSError, SyntaxError):
        return names
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.append(node.module)
    return [n for n in dict.fromkeys(names) if n != "__future__"]


def submission_imports(source: str) -> list[str]:
    """The allowed modules a submission imports (with the candidates ``from m import n``).

    The zygote imports them before any worker starts: a worker that runs as another user may
    not be able to read the Python installation (e.g. one under ``/root``), so a module that
    was not imported before it dropped its privileges could not be imported at all. Only
    modules of :data:`~.static_check.ALLOWED_MODULES` (public submodules, no auvlab) are named.
    """
    try:
        tree = ast.parse(source)
    except (SyntaxError, ValueError):
        return []
    names: list[str] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.append(node.module)
            names += [f"{node.module}.{a.name}" for a in node.names if a.name != "*"]

    def allowed(name: str) -> bool:
        parts = name.split(".")
        return (
            parts[0] in ALLOWED_MODULES
            and parts[0] != "__future__"
            and all(p.isidentifier() and not p.startswith("_") for p in parts)
        )

    return [n for n in dict.fromkeys(names) if allowed(n)][:100]


def _signatures(table: dict[str, str]) -> dict[str, list[list[Any]]]:
    """The reference signatures, so that messages name the student's arguments."""
    out: dict[str, list[list[Any]]] = {}
    for name, target in table.items():
        try:
            module, _, attr = target.partition(":")
            obj: Any = importlib.import_module(module)
            for part in attr.split("."):
                obj = getattr(obj, part)
            sig = inspect.signature(obj)
        except (ImportError, AttributeError, TypeError, ValueError):
            continue
        out[name] = [
            [p.name, p.kind.name, p.default is not inspect.Parameter.empty]
            for p in sig.parameters.values()
        ]
    return out


class GradingTerminated(BaseException):
    """SIGTERM arrived while grading: the child processes and the folder are cleaned first."""


def _raise_terminated(signum: int, frame: FrameType | None) -> None:
    raise GradingTerminated(f"signal {signum}")


def _on_sigterm() -> Any:
    """Make SIGTERM unwind (and clean up) instead of ending the process at once."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        return None
    previous = signal.getsignal(signal.SIGTERM)
    if previous is signal.SIG_DFL:
        signal.signal(signal.SIGTERM, _raise_terminated)
        return previous
    return None


def _display_path(path: Path) -> Path:
    try:
        return path.resolve().relative_to(Path.cwd().resolve())
    except ValueError:
        return path


def grade(
    exercise: str | os.PathLike[str] | Exercise,
    student: str | os.PathLike[str] | None = None,
    *,
    exercises_dir: str | os.PathLike[str] | None = None,
    timeout: float = DEFAULT_TIMEOUT,
    json_path: str | os.PathLike[str] | None = None,
) -> GradeReport:
    """Grade a ``student.py`` against an exercise's tests and return the report.

    Parameters
    ----------
    exercise : str, path or Exercise
        ``"ex01"``, ``"ex01_kinematics"``, ``"1"`` or the exercise folder.
    student : path or "reference", optional
        The ``student.py`` (or a folder holding one) to grade; default the exercise's own
        ``student.py``; ``"reference"`` grades the library's answers.
    exercises_dir : path, optional
        Where the exercises are (default: searched from the current directory upwards).
    timeout : float
        Per-test limit [s].
    json_path : path, optional
        Also write Gradescope's ``results.json`` there.

    Returns
    -------
    report : GradeReport
        ``print(report)`` shows the score table.

    Examples
    --------
    >>> report = grade("ex01", student="reference")
    >>> report.counts()["passed"] == len(report.tests)
    True
    """
    ex = exercise if isinstance(exercise, Exercise) else find_exercise(exercise, exercises_dir)
    job = GradingJob(ex, _resolve_student(ex, student))
    (report,) = grade_many([job], timeout=timeout)
    if json_path is not None:
        report.write_json(json_path)
    return report


def check(
    exercise: str | os.PathLike[str] | Exercise,
    student: str | os.PathLike[str] | None = None,
    **kwargs: Any,
) -> GradeReport:
    """Grade and print the score table: the notebook one-liner ``auv.grading.check("ex01")``.

    Takes the arguments of :func:`grade`. The student's module is imported fresh in a separate
    process, so edits to ``student.py`` count without restarting the kernel.

    Examples
    --------
    >>> check("ex01", student="reference")  # doctest: +ELLIPSIS
    ex01_kinematics   (graded reference solution (the auvlab library))
    ...
    All tests passed.
    GradeReport(exercise='ex01_kinematics', score=..., max_score=...)
    """
    report = grade(exercise, student, **kwargs)
    print(report.table())
    return report
