"""Names shared by the grader's parent process and its pytest plugin (no pytest import here)."""

from __future__ import annotations

__all__ = ["DEFAULT_TIMEOUT", "MAX_OUTPUT_CHARS", "STATUSES", "STUDENT_FILE"]

STATUSES = ("passed", "failed", "not attempted", "error", "timeout")
"""Every status a graded test can have."""

DEFAULT_TIMEOUT = 10.0
"""Seconds a graded test (and, separately, its setup, which imports ``student.py``) may run."""

MAX_OUTPUT_CHARS = 4000
"""Captured stdout/stderr kept per test (head and tail; the middle is elided)."""

STUDENT_FILE = "student.py"
"""The file a student edits, and the module name the graded tests receive as ``student``."""
