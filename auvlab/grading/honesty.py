"""Honesty checks of an exercise: the graded tests must be fair, and the stubs must be stubs.

For every exercise (run in CI by ``tests/test_exercises.py``, and by exercise authors with
``auvlab grade exNN --verify``):

- the **reference** (the library's answers, re-exported with the stub names through the test
  file's ``REFERENCE`` table) scores full marks, every test passes, every test declares points;
- the **untouched stub** scores 0 and every test reads "not attempted" (no crash, no "failed");
- every **mutant** (``mutants/*.py``: a plausible wrong answer) loses points with "failed" tests,
  and their messages contain the promised text (by default ``"largest error"``);
- ``student.py``: a module docstring saying what to edit and how to check; each stub of the table
  present, with ``# BEGIN YOUR CODE`` / ``# END YOUR CODE`` and a ``raise NotImplementedError``
  between them, and the same signature (parameter names, kinds, defaults) as its reference;
- ``student.py`` does not import the answers: no ``import auvlab``, no ``from auvlab... import``
  of a module or of a function that is an answer (importing a *given* helper by name, such as
  ``rotation_zyx``, is allowed), no ``importlib.import_module("auvlab...")``.

Each function returns a list of problems (empty = fine), worded for the exercise author.

Examples
--------
>>> from auvlab.grading.exercises import find_exercise
>>> stub_problems(find_exercise("ex01"))
[]
"""

from __future__ import annotations

import ast
import importlib
import importlib.util
import inspect
import os
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

from ._common import DEFAULT_TIMEOUT
from .exercises import Exercise, Mutant, reference_table
from .report import GradeReport
from .runner import REFERENCE, GradingJob, grade_many

__all__ = [
    "BEGIN_MARKER",
    "END_MARKER",
    "honesty_reports",
    "import_problems",
    "mutant_problems",
    "reference_problems",
    "resolve_target",
    "signature_problems",
    "stub_problems",
    "untouched_problems",
    "verify",
]

BEGIN_MARKER = "# BEGIN YOUR CODE"
END_MARKER = "# END YOUR CODE"


def resolve_target(target: str) -> Any:
    """Import ``"package.module:attribute"`` and return the attribute."""
    module, attr = target.split(":", 1)
    obj: Any = importlib.import_module(module)
    for part in attr.split("."):
        obj = getattr(obj, part)
    return obj


def _load_module(path: Path, name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise ImportError(f"cannot load {path}")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _sig_key(func: Any) -> list[tuple[str, str, str]]:
    sig = inspect.signature(func)
    return [
        (p.name, p.kind.name, "" if p.default is inspect.Parameter.empty else repr(p.default))
        for p in sig.parameters.values()
    ]


def _raises_not_implemented(node: ast.AST) -> bool:
    for sub in ast.walk(node):
        if isinstance(sub, ast.Raise) and sub.exc is not None:
            exc = sub.exc.func if isinstance(sub.exc, ast.Call) else sub.exc
            if isinstance(exc, ast.Name) and exc.id == "NotImplementedError":
                return True
    return False


def stub_problems(exercise: Exercise) -> list[str]:
    """Layout of ``student.py``: header, stubs, markers, ``NotImplementedError`` (module doc)."""
    problems: list[str] = []
    path = exercise.student_file
    for required in (exercise.student_file, exercise.test_file, exercise.readme):
        if not required.is_file():
            problems.append(f"{exercise.name}: missing {required.name}")
    if problems:
        return problems
    source = path.read_text(encoding="utf-8")
    tree = ast.parse(source, filename=str(path))
    doc = ast.get_docstring(tree) or ""
    for needle in (BEGIN_MARKER, f"auvlab grade {exercise.short_name}", "check("):
        if needle not in doc:
            problems.append(f"{path.name}: the module docstring should mention {needle!r}")
    lines = source.splitlines()
    functions = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}
    # a function's text runs to the next top-level statement (comments after its last
    # statement, such as the END marker, are outside its AST span)
    starts = [*sorted(n.lineno for n in tree.body), len(lines) + 1]
    for stub in reference_table(exercise):
        node = functions.get(stub)
        if node is None:
            problems.append(f"{path.name}: no top-level function {stub!r} (named in REFERENCE)")
            continue
        first = min([node.lineno] + [d.lineno for d in node.decorator_list])
        stop = next(line for line in starts if line > node.lineno) - 1
        body = lines[first - 1 : stop]
        begin = [i for i, line in enumerate(body) if line.strip() == BEGIN_MARKER]
        end = [i for i, line in enumerate(body) if line.strip() == END_MARKER]
        if len(begin) != 1 or len(end) != 1 or begin[0] > end[0]:
            problems.append(
                f"{path.name}: {stub} needs exactly one {BEGIN_MARKER!r} line followed by one "
                f"{END_MARKER!r} line"
            )
            continue
        region = ast.parse(
            "\n".join(line.strip() for line in body[begin[0] + 1 : end[0]] if line.strip())
            or "pass"
        )
        if not _raises_not_implemented(region):
            problems.append(
                f"{path.name}: {stub} must `raise NotImplementedError` between the markers"
            )
    return problems


def signature_problems(exercise: Exercise) -> list[str]:
    """Each stub's signature equals its reference's (names, kinds, defaults)."""
    problems = []
    module = _load_module(exercise.student_file, f"_auvlab_stub_{exercise.name}")
    for stub, target in reference_table(exercise).items():
        func = getattr(module, stub, None)
        if func is None:
            problems.append(f"student.py: no function {stub!r}")
            continue
        ref = resolve_target(target)
        if _sig_key(func) != _sig_key(ref):
            problems.append(
                f"student.py: {stub}{inspect.signature(func)} does not match the reference "
                f"{target}{inspect.signature(ref)}"
            )
    return problems


def import_problems(student_file: str | os.PathLike[str], table: dict[str, str]) -> list[str]:
    """``student.py`` must not import the answers (see the module docstring for the rules)."""
    path = Path(student_file)
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    answers = [resolve_target(t) for t in table.values()]
    problems = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "auvlab":
                    problems.append(
                        f"{path.name} line {node.lineno}: `import {alias.name}` gives access to "
                        "the answers; import only the given helpers by name"
                    )
        elif isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "auvlab":
            module = importlib.import_module(node.module or "auvlab")
            for alias in node.names:
                if alias.name == "*":
                    problems.append(f"{path.name} line {node.lineno}: star import from auvlab")
                    continue
                obj = getattr(module, alias.name, None)
                if obj is None:
                    try:
                        obj = importlib.import_module(f"{node.module}.{alias.name}")
                    except ImportError:
                        continue
                if inspect.ismodule(obj):
                    problems.append(
                        f"{path.name} line {node.lineno}: imports the module "
                        f"{node.module}.{alias.name}, which contains the answers"
                    )
                elif any(obj is a for a in answers):
                    problems.append(
                        f"{path.name} line {node.lineno}: imports the answer "
                        f"{node.module}.{alias.name}"
                    )
        elif isinstance(node, ast.Call):
            func = node.func
            fname = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")
            if fname in ("import_module", "__import__") and any(
                isinstance(a, ast.Constant) and "auvlab" in str(a.value) for a in node.args
            ):
                problems.append(f"{path.name} line {node.lineno}: imports auvlab dynamically")
    return problems


def _run_problems(report: GradeReport, *, collected: bool = False) -> list[str]:
    """The grader's own problems in a run, and (``collected``) a run that collected no test."""
    problems = [f"grading problem: {p}" for p in report.problems]
    if collected and not report.tests:
        problems.append("no graded tests collected")
    return problems


def reference_problems(report: GradeReport) -> list[str]:
    """The reference must pass every test, each with declared points."""
    problems = _run_problems(report, collected=True)
    for t in report.tests:
        if t.status != "passed":
            problems.append(f"reference {t.status} {t.name}: {t.message}")
        if not t.points_declared:
            problems.append(f"{t.name} has no @pytest.mark.points(n) marker")
        if t.max_score <= 0:
            problems.append(f"{t.name} is worth {t.max_score:g} points")
    return problems


def untouched_problems(report: GradeReport) -> list[str]:
    """The untouched stub must score 0 with every test "not attempted"."""
    problems = _run_problems(report, collected=True)
    if report.score != 0:
        problems.append(f"the untouched stub scores {report.score:g}, expected 0")
    for t in report.tests:
        if t.status != "not attempted":
            problems.append(f"untouched stub: {t.name} is {t.status!r}: {t.message}")
    return problems


def mutant_problems(mutant: Mutant, report: GradeReport) -> list[str]:
    """A mutant must lose points on "failed" tests whose messages say what is wrong."""
    problems = _run_problems(report)
    if report.score >= report.max_score:
        problems.append(f"mutant {mutant.name} scores full marks: no test catches it")
    for t in report.tests:
        if t.status not in ("passed", "failed"):
            problems.append(f"mutant {mutant.name}: {t.name} is {t.status!r}: {t.message}")
    failed = report.by_status("failed")
    for name in mutant.caught_by:
        if not any(t.name.split("[")[0] == name for t in failed):
            problems.append(f"mutant {mutant.name}: expected {name} to fail, it did not")
    checked = [
        t for t in failed if not mutant.caught_by or t.name.split("[")[0] in mutant.caught_by
    ]
    for t in checked:
        for needle in mutant.required_text(t.name.split("[")[0]):
            if needle not in t.message:
                problems.append(
                    f"mutant {mutant.name}: the message of {t.name} lacks {needle!r}: {t.message}"
                )
    return problems


def honesty_reports(
    exercises: Sequence[Exercise], *, timeout: float = DEFAULT_TIMEOUT
) -> dict[tuple[str, str], GradeReport]:
    """Grade the reference, the untouched stub and every mutant of each exercise, in one child.

    Returns
    -------
    reports : dict
        Keyed by ``(exercise name, kind)`` with kind ``"reference"``, ``"untouched"`` or
        ``"mutant:<name>"``.
    """
    jobs: list[GradingJob] = []
    keys: list[tuple[str, str]] = []
    for ex in exercises:
        jobs += [GradingJob(ex, REFERENCE), GradingJob(ex, ex.student_file, label="untouched")]
        keys += [(ex.name, "reference"), (ex.name, "untouched")]
        for m in ex.mutants():
            jobs.append(GradingJob(ex, m.path, label=f"mutant {m.name}", trusted=True))
            keys.append((ex.name, f"mutant:{m.name}"))
    reports = grade_many(jobs, timeout=timeout) if jobs else []
    return dict(zip(keys, reports, strict=True))


def verify(
    exercises: Sequence[Exercise], *, timeout: float = DEFAULT_TIMEOUT
) -> dict[str, list[str]]:
    """Run every honesty check on ``exercises`` (one child process); problems per exercise."""
    out: dict[str, list[str]] = {}
    ready = []
    for ex in exercises:
        out[ex.name] = stub_problems(ex)
        if out[ex.name]:
            continue
        out[ex.name] += signature_problems(ex)
        out[ex.name] += import_problems(ex.student_file, reference_table(ex))
        if not ex.mutants():
            out[ex.name].append("no mutants/*.py: add at least one plausible wrong answer")
        ready.append(ex)
    reports = honesty_reports(ready, timeout=timeout)
    for ex in ready:
        out[ex.name] += reference_problems(reports[ex.name, "reference"])
        out[ex.name] += untouched_problems(reports[ex.name, "untouched"])
        for m in ex.mutants():
            out[ex.name] += mutant_problems(m, reports[ex.name, f"mutant:{m.name}"])
    return out
