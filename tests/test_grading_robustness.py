"""What the grader says about awkward but possible submissions, and what it refuses statically.

- the static check: every way found to reach the answer key through the allowed modules is a
  finding, and the list of names that are not part of a module's public API is complete for
  the installed versions of the allowed modules;
- values: numpy scalars and 0-d arrays keep their shape on the way back, object arrays keep
  theirs, and a non-finite expected value accepts only that value;
- graded in one run: a worker that ends during the very first test, results and exceptions
  that cannot be sent, a submission that imports scipy submodules inside its functions, one
  that returns arrays of the wrong shape, one that leaves files in /tmp.
"""

from __future__ import annotations

import importlib
import os
import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest

from auvlab.grading import assert_close, find_exercise, wire
from auvlab.grading.runner import GradingJob, grade_many, submission_imports
from auvlab.grading.static_check import (
    ALLOWED_MODULES,
    NOT_MODULE_API,
    STDLIB_ALLOWED,
    check_submission,
)

REPO = Path(__file__).resolve().parents[1]
STUB = (REPO / "exercises" / "ex01_kinematics" / "student.py").read_text(encoding="utf-8")
HONEST = (REPO / "tests" / "honest_submissions" / "ex01_student.py").read_text(encoding="utf-8")
ROOT = os.geteuid() == 0
LINUX = sys.platform.startswith("linux")

# ---------------------------------------------------------------------------------------------
# the static check

REJECTED = {
    "dunder as a string": "import operator\nf = operator.attrgetter('__globals__')\n",
    "dunder inside a string": "def f(x: 'g.__globals__'):\n    pass\n",
    "getattr as a value": "import functools\nf = functools.reduce(getattr, ['x'], 1)\n",
    "attrgetter as a value": "from operator import attrgetter\nget = attrgetter\n",
    "attrgetter of a computed name": "import operator\nf = operator.attrgetter(str(1))\n",
    "methodcaller of a computed name": "import operator\nf = operator.methodcaller(str(1))\n",
    "getattr with a system name": "def f(m):\n    return getattr(m, 'sys')\n",
    "dataclasses.sys": "import dataclasses\ndef f():\n    return dataclasses.sys.modules\n",
    "typing.sys": "import typing\ndef f():\n    return typing.sys\n",
    "enum.bltns": "import enum\ndef f():\n    return enum.bltns\n",
    "dataclasses.builtins": "import dataclasses\ndef f():\n    return dataclasses.builtins.eval\n",
    "dataclasses.inspect": "import dataclasses\ndef f():\n    return dataclasses.inspect\n",
    "collections._sys": "import collections\ndef f():\n    return collections._sys\n",
    "random._os": "import random\ndef f():\n    return random._os\n",
    "a private attribute of an alias": "import random\nr = random\ndef f():\n    return r._os\n",
    "a module as a value": "import random\ndef f(g):\n    return g(random)\n",
    "from dataclasses import sys": "from dataclasses import sys\n",
    "from collections import _sys": "from collections import _sys\n",
    "a private module": "import numpy._core\n",
}


@pytest.mark.parametrize("name", sorted(REJECTED))
def test_the_static_check_rejects_the_routes_to_the_answer_key(name):
    found = check_submission(REJECTED[name], STUB)
    assert found, name


def test_the_static_check_keeps_ordinary_code():
    ok = (
        "from __future__ import annotations\n"
        "import operator, dataclasses\nimport numpy as np\nimport scipy.io\nfrom scipy import io\n"
        "from scipy.optimize import least_squares\n"
        "@dataclasses.dataclass\nclass P:\n    x: float\n    def __post_init__(self):\n"
        "        self._cache = None\n"
        "def f(a: np.ndarray) -> np.ndarray:\n    '''See __init__ and __name__.'''\n"
        "    g = operator.attrgetter('shape')\n    k = operator.itemgetter(0)\n"
        "    return getattr(a, 'T', None), g(a), k(a), hasattr(a, 'ndim'), scipy.io.loadmat\n"
        "if __name__ == '__main__':\n    f(np.zeros(3))\n"
    )
    assert check_submission(ok, STUB) == {}
    assert check_submission(HONEST, STUB) == {}


def _foreign_modules(module: types.ModuleType, depth: int, seen: set[int]) -> set[str]:
    """Public attributes of ``module`` (and its allowed submodules) that are modules outside
    the allowed ones."""
    out: set[str] = set()
    if id(module) in seen or depth > 2:
        return out
    seen.add(id(module))
    for key in dir(module):
        if key.startswith("_"):
            continue
        try:
            value = getattr(module, key)
        except Exception:
            continue
        if isinstance(value, types.ModuleType):
            if value.__name__.split(".")[0] not in ALLOWED_MODULES:
                out.add(key)
            else:
                out |= _foreign_modules(value, depth + 1, seen)
    return out


@pytest.mark.filterwarnings("ignore::DeprecationWarning")  # scipy's deprecated namespaces
def test_the_names_refused_on_modules_cover_what_the_allowed_modules_expose():
    seen: set[int] = set()
    foreign: set[str] = set()
    for name in [*sorted(STDLIB_ALLOWED - {"__future__"}), "numpy", "scipy", "control"]:
        foreign |= _foreign_modules(importlib.import_module(name), 0, seen)
    assert foreign, "the scan found nothing: it is broken"
    assert foreign <= NOT_MODULE_API, sorted(foreign - NOT_MODULE_API)


def test_the_submissions_imports_are_preloaded():
    source = (
        "import numpy as np\nimport scipy.signal\nfrom scipy import io, sparse\n"
        "from scipy.sparse import linalg\nimport os\nimport numpy._core\n"
        "from auvlab.kinematics import rotation_zyx\n"
    )
    names = submission_imports(source)
    assert {"numpy", "scipy.signal", "scipy.io", "scipy.sparse.linalg"} <= set(names)
    assert not {"os", "numpy._core", "auvlab.kinematics"} & set(names)


# ---------------------------------------------------------------------------------------------
# values


@pytest.mark.parametrize(
    "value",
    [np.int64(3), np.float32(1.5), np.array(2.5), np.array(7, dtype=np.int32)],
    ids=["int64", "float32", "0-d float", "0-d int32"],
)
def test_scalars_and_0d_arrays_keep_their_shape(value):
    back = wire.decode(*wire.encode(value))
    assert np.shape(back) == () and type(back) is type(value)
    assert back == value


def test_object_arrays_keep_their_shape():
    value = np.array([[1, "a", None], [2.5, (1, 2), "b"]], dtype=object)
    back = wire.decode(*wire.encode(value))
    assert back.shape == (2, 3) and back.dtype == object
    assert back.tolist() == value.tolist()


def test_a_list_of_numpy_scalars_and_floats_is_compared_as_numbers():
    back = wire.decode(*wire.encode([np.float32(0.5), 2.0]))
    assert_close(back, [0.5, 2.0])
    with pytest.raises(AssertionError, match="largest error"):
        assert_close(back, [0.5, 3.0])


@pytest.mark.parametrize("expected", [np.inf, -np.inf, np.nan])
@pytest.mark.parametrize("got", [0.0, 123.0, np.inf, -np.inf, np.nan])
def test_a_non_finite_expected_value_accepts_only_itself(got, expected):
    same = got == expected or (np.isnan(got) and np.isnan(expected))
    if same:
        assert_close([1.0, got], [1.0, expected])
        return
    with pytest.raises(AssertionError) as info:
        assert_close([1.0, got], [1.0, expected], name="f")
    text = str(info.value)
    assert "index [1]" in text
    assert f"got {got:g}" in text and f"expected {expected:g}" in text


# ---------------------------------------------------------------------------------------------
# graded

TMP_FILE = Path("/tmp") / f"auvlab_worker_file_{os.getpid()}.npy"

SUBMISSIONS = {
    "exits in the first test": "import os\ndef skew(a):\n    os._exit(3)\n",
    "cannot be sent": (
        "import numpy as np\n"
        "class Odd(float):\n    def __float__(self):\n        raise ZeroDivisionError\n"
        "    def __repr__(self):\n        raise ZeroDivisionError\n"
        "def skew(a):\n    return [[Odd(1.0)] * 3] * 3\n"
        "class Mute(ValueError):\n"
        "    def __str__(self):\n        raise RuntimeError('no')\n"
        "    @property\n    def errno(self):\n        raise RuntimeError('no')\n"
        "def euler_rate_matrix(phi, theta):\n    raise Mute()\n"
        "def kinematics_jacobian(eta):\n    x = []\n    for _ in range(100):\n        x = [x]\n"
        "    return x\n"
    ),
    "imports scipy inside": HONEST.replace(
        "def skew(a):\n",
        "def skew(a):\n    import scipy.signal, scipy.io, scipy.sparse.linalg, control.matlab\n",
    ),
    "wrong shapes": (
        "import numpy as np\n"
        "def skew(a):\n    return np.full((2, 2), np.nan)\n"
        "euler_rate_matrix = lambda phi, theta: np.full(4, np.nan)\n"
        "kinematics_jacobian = lambda eta: np.full((3, 3), np.nan)\n"
    ),
    "writes to /tmp": HONEST.replace(
        "def skew(a):\n", f"def skew(a):\n    np.save({str(TMP_FILE)!r}, np.zeros(3))\n"
    ),
}


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    base = tmp_path_factory.mktemp("robust")
    os.chmod(base, 0o755)
    ex = find_exercise("ex01", REPO / "exercises")
    jobs = []
    for k, (name, source) in enumerate(SUBMISSIONS.items()):
        path = base / f"{k:02d}" / "student.py"
        path.parent.mkdir()
        os.chmod(path.parent, 0o755)
        path.write_text(source, encoding="utf-8")
        jobs.append(GradingJob(ex, path, label=name, static_check=False))
    reports = grade_many(jobs, timeout=3.0)
    return dict(zip(SUBMISSIONS, reports, strict=True))


def _tests(report, prefix):
    return [t for t in report.tests if t.name.startswith(prefix)]


@pytest.mark.skipif(not LINUX, reason="the sandbox needs Linux")
def test_a_worker_that_ends_in_the_first_test_is_not_a_timeout(graded):
    first = graded["exits in the first test"].tests[0]
    assert first.status == "error", first.message
    assert "the process running your code ended" in first.message
    assert first.duration < 3.0


@pytest.mark.skipif(not LINUX, reason="the sandbox needs Linux")
def test_values_that_cannot_be_sent_are_named_at_the_students_function(graded):
    report = graded["cannot be sent"]
    for prefix, text in (
        ("test_skew_matrix", "your function returned a value that is not plain data"),
        ("test_euler_rate_matrix[", "your code raised an exception that cannot be shown"),
        ("test_kinematics_jacobian[", "your function returned a value that is not plain data"),
    ):
        tests = _tests(report, prefix)
        assert tests
        for t in tests:
            assert t.status == "error" and text in t.message, t.message
            assert "student.py line" in t.message, t.message
            assert "proxy.py" not in t.message and "wire.py" not in t.message, t.message
    assert "nested deeper than" in _tests(report, "test_kinematics_jacobian[")[0].message


@pytest.mark.skipif(not LINUX, reason="the sandbox needs Linux")
def test_allowed_modules_imported_inside_a_function_work(graded, tmp_path):
    report = graded["imports scipy inside"]
    assert report.score == report.max_score, report.table()
    # the same from the command line, as a student runs it (a fresh interpreter, which has
    # not imported the test suite's modules before the workers start)
    os.chmod(tmp_path, 0o755)
    student = tmp_path / "student.py"
    student.write_text(SUBMISSIONS["imports scipy inside"], encoding="utf-8")
    cli = Path(sys.executable).parent / "auvlab"
    args = ["grade", "ex01", "--exercises-dir", str(REPO / "exercises"), "--timeout", "10"]
    run = subprocess.run(
        [str(cli), *args, "--student", str(student)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=300,
    )
    assert run.returncode == 0, run.stdout[-3000:]
    assert "All tests passed" in run.stdout, run.stdout[-3000:]


@pytest.mark.skipif(not LINUX, reason="the sandbox needs Linux")
def test_float_array_test_checks_the_shape(graded):
    report = graded["wrong shapes"]
    tests = _tests(report, "test_functions_return_float_ndarrays")
    assert len(tests) == 3
    assert all(t.status == "failed" and "wrong shape" in t.message for t in tests), [
        t.message for t in tests
    ]


@pytest.mark.skipif(not ROOT, reason="the worker runs as its own user only under root")
def test_files_a_worker_leaves_in_tmp_are_removed(graded):
    report = graded["writes to /tmp"]
    assert report.score == report.max_score, report.table()
    assert not TMP_FILE.exists()


@pytest.mark.skipif(not ROOT, reason="files of another user can be made only as root")
def test_only_this_graders_worker_files_are_removed(tmp_path):
    """Another grader on the same machine keeps its workers' files: only ``uids`` are removed."""
    from auvlab.grading.sandbox import UID_BASE, remove_worker_files

    shared = tmp_path / "shared"
    shared.mkdir()
    shared.chmod(0o1777)  # world-writable, as /tmp
    mine, other = UID_BASE + 1_000_001, UID_BASE + 1_000_002
    files = {uid: shared / f"from_{uid}.npy" for uid in (mine, other)}
    for uid, path in files.items():
        path.write_bytes(b"x")
        os.chown(path, uid, uid)
    removed = remove_worker_files({mine}, roots=(str(shared),))
    assert removed == [str(files[mine])]
    assert not files[mine].exists() and files[other].exists()
    assert remove_worker_files(set(), roots=(str(shared),)) == []
