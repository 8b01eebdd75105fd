"""Names shared by the grader's parent process and its pytest plugin (no pytest import here)."""

from __future__ import annotations

from collections.abc import Callable

__all__ = ["DEFAULT_TIMEOUT", "MAX_OUTPUT_CHARS", "STATUSES", "STUDENT_FILE", "import_failure"]

STATUSES = ("passed", "failed", "not attempted", "error", "timeout")
"""Every status a graded test can have."""

DEFAULT_TIMEOUT = 10.0
"""Seconds a graded test (and, separately, its setup, which imports ``student.py``) may run."""

MAX_OUTPUT_CHARS = 4000
"""Captured stdout/stderr kept per test (head and tail; the middle is elided)."""

STUDENT_FILE = "student.py"
"""The file a student edits, and the module name the graded tests receive as ``student``."""


def import_failure(exc: BaseException, in_student: Callable[[str], bool]) -> str:
    """What ``exc`` says about an import of the student's file, for "could not be imported: it ...".

    ``"called sys.exit(2) at line 3"`` or ``"raised ValueError: ... at line 3"``, the line being
    the last traceback frame whose file name ``in_student`` accepts.
    """
    line = None
    tb = exc.__traceback__
    while tb is not None:
        if in_student(tb.tb_frame.f_code.co_filename):
            line = tb.tb_lineno
        tb = tb.tb_next
    at = f" at line {line}" if line else ""
    if isinstance(exc, SystemExit):
        return f"called sys.exit({exc.code!r}){at}"
    return f"raised {type(exc).__name__}: {exc}{at}"
