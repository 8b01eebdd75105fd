"""Lets ``pytest exercises/exNN_topic`` run the graded tests directly, with full tracebacks.

It loads the grader's pytest plugin (the ``points`` marker, the ``student`` fixture, the per-test
time limit and a score summary at the end). ``auvlab grade exNN`` does not use this file: it runs
pristine copies of the tests in a separate process with the same plugin.
"""

from auvlab.grading.plugin import *  # noqa: F403  (hooks and the ``student`` fixture)
