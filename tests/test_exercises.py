"""Honesty checks of every exercise in exercises/exNN_*/ (new exercises are picked up by name).

For each exercise: the reference (the library's answers, through the test file's REFERENCE
table) scores full marks; the untouched student.py scores 0 with every test "not attempted";
every mutant (a plausible wrong answer in mutants/) loses points with messages that name the
largest error and where; the stub signatures equal the reference ones; student.py does not
import the answers. All grading runs share one child process (auvlab.grading.honesty).
"""

from __future__ import annotations

import ast
import re
import sys
from pathlib import Path

import pytest

from auvlab.grading import list_exercises, reference_table
from auvlab.grading.honesty import (
    honesty_reports,
    import_problems,
    mutant_problems,
    reference_problems,
    signature_problems,
    stub_problems,
    untouched_problems,
)

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    tomllib = None

REPO = Path(__file__).resolve().parents[1]
EXERCISES = list_exercises(REPO / "exercises")
IDS = [ex.name for ex in EXERCISES]
MUTANTS = [(ex, m) for ex in EXERCISES for m in ex.mutants()]
MUTANT_IDS = [f"{ex.short_name}-{m.name}" for ex, m in MUTANTS]

by_exercise = pytest.mark.parametrize("exercise", EXERCISES, ids=IDS)


@pytest.fixture(scope="module")
def reports():
    """Reference, untouched stub and every mutant of every exercise, graded in one child."""
    return honesty_reports(EXERCISES)


def test_exercises_exist_and_are_not_collected_by_the_main_suite():
    assert EXERCISES, "no exercises/exNN_topic/ folders found"
    if tomllib is not None:
        config = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))
        testpaths = config["tool"]["pytest"]["ini_options"]["testpaths"]
        assert not any(p.startswith("exercises") for p in testpaths)
    readme = (REPO / "exercises" / "README.md").read_text(encoding="utf-8")
    for needle in ("BEGIN YOUR CODE", "auvlab grade", "auv.grading.check", "answer key"):
        assert needle in readme


@by_exercise
def test_layout_header_and_stubs(exercise):
    assert stub_problems(exercise) == []


@by_exercise
def test_stub_signatures_match_the_reference(exercise):
    assert signature_problems(exercise) == []


@by_exercise
def test_student_does_not_import_the_answers(exercise):
    assert import_problems(exercise.student_file, reference_table(exercise)) == []


@by_exercise
def test_graded_tests_use_the_student_fixture(exercise):
    tree = ast.parse(exercise.test_file.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            assert all(a.name != "student" for a in node.names), "use the `student` fixture"
        if isinstance(node, ast.ImportFrom):
            assert node.module != "student", "use the `student` fixture"
    tests = [n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name.startswith("test")]
    assert tests
    for fn in tests:
        assert "student" in [a.arg for a in fn.args.args], f"{fn.name} does not take `student`"


@by_exercise
def test_reference_scores_full_marks(exercise, reports):
    report = reports[exercise.name, "reference"]
    assert reference_problems(report) == []
    assert report.score == report.max_score > 0


@by_exercise
def test_untouched_stub_scores_zero_and_reads_not_attempted(exercise, reports):
    report = reports[exercise.name, "untouched"]
    assert untouched_problems(report) == []
    assert len(report.tests) == len(reports[exercise.name, "reference"].tests)


@by_exercise
def test_exercise_has_a_mutant(exercise):
    assert exercise.mutants(), f"add {exercise.path / 'mutants'}/<name>.py"


@pytest.mark.parametrize(("exercise", "mutant"), MUTANTS, ids=MUTANT_IDS)
def test_mutant_loses_points_with_a_helpful_message(exercise, mutant, reports):
    report = reports[exercise.name, f"mutant:{mutant.name}"]
    assert mutant_problems(mutant, report) == []
    failed = report.by_status("failed")
    assert failed
    # at least one message names the call with its inputs and the largest error (and, for
    # arrays, where it is); the mutant's MESSAGE_CONTAINS makes this stricter per test
    helpful = [
        t
        for t in failed
        if re.match(r"^[\w.@ ()\[\]]+\(\w+=.*\): ", t.message) and "largest error" in t.message
    ]
    assert helpful, [t.message for t in failed]
