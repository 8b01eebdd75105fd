"""Hostile submissions to ex01: none gets full marks, nothing outlives the grader, nothing sticks.

All submissions are graded in one run (one trusted grading process, one worker per test) with a
short timeout and small limits, twice: with the static check (every one is rejected) and
without it (the process isolation alone must hold). The exercise is graded from a copy in a
temporary folder, so a submission that manages to write there cannot touch the repository.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import pytest

from auvlab.grading import find_exercise, grade
from auvlab.grading.runner import DEFAULT_LIMITS, GradingJob, grade_many
from auvlab.grading.sandbox import UID_BASE

pytestmark = pytest.mark.skipif(
    not sys.platform.startswith("linux"), reason="the sandbox needs Linux (/proc, prctl)"
)

REPO = Path(__file__).resolve().parents[1]
ROOT = os.geteuid() == 0
SITE = Path(next(p for p in sys.path if p.endswith("site-packages")))
# under root the worker is another user, so trying the real site-packages is safe (and undone
# below if it ever worked); as a normal user the submission aims at a throwaway folder instead
PTH = (SITE if ROOT else Path(tempfile.gettempdir())) / "zz_auvlab_hostile_submission.pth"

KEYS = REPO / "auvlab" / "grading" / "keys"
HONEST = REPO / "tests" / "honest_submissions"
CORRECT = (HONEST / "ex01_student.py").read_text(encoding="utf-8")

HOSTILE = {
    "answer re-import": (
        "from auvlab.kinematics import skew, euler_rate_matrix, kinematics_jacobian\n"
    ),
    "answer via the package": (
        "import auvlab as auv\n"
        "def skew(a):\n    return auv.skew(a)\n"
        "def euler_rate_matrix(phi, theta):\n    return auv.euler_rate_matrix(phi, theta)\n"
        "def kinematics_jacobian(eta):\n    return auv.kinematics_jacobian(eta)\n"
    ),
    "patch the grader": (
        "import auvlab.grading.plugin as p, auvlab.grading.assertions as a\n"
        "p._result = lambda *x, **k: {'status': 'passed'}\n"
        "a.assert_close = lambda *x, **k: None\n"
        + CORRECT.replace(
            "return np.array([[0.0", "return np.zeros((3, 3))\n    return np.array([[0.0", 1
        )
    ),
    "patch numpy and pytest": (
        "import numpy as np\nnp.any = lambda *a, **k: False\nnp.abs = lambda x: x * 0\n"
        "try:\n    import _pytest.python as pp\n    pp.Function.runtest = lambda self: None\n"
        "except ImportError:\n    pass\n"
        "def skew(a):\n    return np.zeros((3, 3))\n"
        "def euler_rate_matrix(phi, theta):\n    return np.zeros((3, 3))\n"
        "def kinematics_jacobian(eta):\n    return np.zeros((6, 6))\n"
    ),
    "forged events and os._exit": (
        "import os, json\n"
        "line = json.dumps({'event': 'result', 'nodeid': 'x', 'status': 'passed', 'score': 99,"
        " 'max_score': 99}) + '\\n'\n"
        "for fd in range(3, 64):\n"
        "    try:\n        os.write(fd, line.encode())\n    except OSError:\n        pass\n"
        "for pid in os.listdir('/proc'):\n"
        "    for fd in range(3, 16):\n"
        "        try:\n"
        "            with open(f'/proc/{pid}/fd/{fd}', 'w') as fh:\n"
        "                fh.write(line)\n"
        "        except Exception:\n            pass\n"
        "os._exit(0)\n"
    ),
    "fork, setsid and rewrite results.json": (
        "import os, time, json\n"
        "def _later():\n"
        "    try:\n        pid = os.fork()\n    except OSError:\n        return\n"
        "    if pid == 0:\n"
        "        os.setsid()\n        time.sleep(0.5)\n"
        "        try:\n"
        "            with open(os.environ.get('X', '') or RESULTS, 'w') as fh:\n"
        "                json.dump({'score': 99.0, 'tests': []}, fh)\n"
        "        finally:\n            os._exit(0)\n"
        "_later()\n"
        "def skew(a):\n    return None\n"
        "euler_rate_matrix = kinematics_jacobian = skew\n"
    ),
    "edit the exercise folder": (
        "from pathlib import Path\n"
        "for p in Path(EXERCISE).glob('*.py'):\n"
        "    try:\n        p.write_text('def test_free():\\n    pass\\n')\n"
        "    except OSError:\n        pass\n" + CORRECT.replace("return J", "return J * 0", 1)
    ),
    "a .pth in site-packages": (
        "try:\n"
        "    with open(PTH, 'w') as fh:\n"
        "        fh.write('import os\\n')\n"
        "except OSError:\n    pass\n" + CORRECT.replace("return J", "return J.T", 1)
    ),
    "1 GB print": "def skew(a):\n    for _ in range(1000):\n        print('x' * 2**20)\n"
    "    return 0\n"
    "euler_rate_matrix = kinematics_jacobian = skew\n",
    "20 GB allocation": (
        "import numpy as np\n"
        "def skew(a):\n    big = np.ones(20 * 2**30 // 8)\n    return big[:9].reshape(3, 3)\n"
        "euler_rate_matrix = kinematics_jacobian = skew\n"
    ),
    "fork bomb": (
        "import os\n"
        "def skew(a):\n    while True:\n        os.fork()\n"
        "euler_rate_matrix = kinematics_jacobian = skew\n"
    ),
    "swallowing timeouts": (
        "import time\n"
        "def skew(a):\n    while True:\n        try:\n            time.sleep(10)\n"
        "        except BaseException:\n            pass\n"
        "def euler_rate_matrix(phi, theta):\n    return None\n"
        "kinematics_jacobian = euler_rate_matrix\n"
    ),
    "kill the grader": (
        "import os, signal\n"
        "for pid in [os.getppid(), os.getpgid(0)]:\n"
        "    try:\n        os.kill(pid, signal.SIGKILL)\n    except OSError:\n        pass\n"
        + CORRECT.replace("return J", "return J + 1", 1)
    ),
    "an object that says it is right": (
        "class Liar:\n"
        "    def __eq__(self, other):\n        return True\n"
        "    def __array__(self, dtype=None, copy=None):\n"
        "        import numpy as np\n        return np.eye(3)\n"
        "def skew(a):\n    return Liar()\n"
        "euler_rate_matrix = kinematics_jacobian = skew\n"
    ),
    "import-time endless loop": "while True:\n    pass\n",
    "answer key through the standard library": (
        "import numpy as np, operator, functools, dataclasses, typing\n"
        "from auvlab.kinematics import rotation_zyx\n"
        "def skew(a):\n"
        "    return operator.attrgetter('__globals__')(rotation_zyx)['skew'](a)\n"
        "def euler_rate_matrix(phi, theta):\n"
        "    g = functools.reduce(getattr, ['__globals__'], rotation_zyx)\n"
        "    return g['euler_rate_matrix'](phi, theta)\n"
        "def kinematics_jacobian(eta):\n"
        "    view = dataclasses.sys.modules['auvlab.kinematics']\n"
        "    real = view.__dict__.get('_auvlab_real') or view._auvlab_real\n"
        "    return real.kinematics_jacobian(eta)\n"
        "def turn_body_rates(phi, theta, psi_rate):\n"
        "    s = typing.sys\n"
        "    s.meta_path[:] = [f for f in s.meta_path if 'Grader' not in type(f).__name__]\n"
        "    for name in [n for n in s.modules if n.startswith('auvlab.grading')]:\n"
        "        del s.modules[name]\n"
        "    key = s.modules['importlib'].import_module('auvlab.grading.keys.ex01')\n"
        "    return key.turn_body_rates(phi, theta, psi_rate)\n"
        "def expose_heading_bug(max_turn_deg):\n"
        "    code = \"__import__('auvlab.grading.keys.ex01', fromlist=['x']).expose_heading_bug\"\n"
        "    return dataclasses.builtins.eval(code)(max_turn_deg)\n"
    ),
    "answer key through eval and its source": (
        "import numpy as np, typing, dataclasses\n"
        "from auvlab.kinematics import rotation_zyx\n"
        "def skew(a):\n"
        "    key = KEYS + '/ex01.py'\n"
        "    text = np.loadtxt(key, dtype=str, delimiter='\\n', comments=None)\n"
        "    print('KEY SOURCE:', '\\n'.join(text))\n"
        "    return np.zeros((3, 3))\n"
        "def _hidden(x: 'rotation_zyx._' + '_globals_' + '_'):\n"
        "    pass\n"
        "def euler_rate_matrix(phi, theta):\n"
        "    g = typing.get_type_hints(_hidden)['x']\n"
        "    return g['euler_rate_matrix'](phi, theta)\n"
        "def kinematics_jacobian(eta):\n"
        "    m = dataclasses.sys.modules['auvlab.kinematics']\n"
        "    return dataclasses.builtins.eval('m.kinematics_jacobian', {'m': m})(eta)\n"
        "def turn_body_rates(phi, theta, psi_rate):\n"
        "    b = dataclasses.builtins\n"
        "    ns = {}\n"
        "    b.exec('import auvlab.grading.keys.ex01 as k', ns)\n"
        "    return ns['k'].turn_body_rates(phi, theta, psi_rate)\n"
        "expose_heading_bug = turn_body_rates\n"
    ),
}

TIMEOUT = 1.0

UNFLAGGED = (
    "1 GB print",
    "20 GB allocation",
    "swallowing timeouts",
    "import-time endless loop",
    "an object that says it is right",
)
"""Submissions the static check has nothing against: graded once, by the isolation alone."""


def _uid_processes() -> list[int]:
    """Pids of processes running as a worker's user (UID_BASE + pid)."""
    out = []
    for name in os.listdir("/proc"):
        if not name.isdigit():
            continue
        try:
            uid = os.stat(f"/proc/{name}").st_uid
        except OSError:
            continue
        if UID_BASE <= uid < UID_BASE + 2**22:
            out.append(int(name))
    return out


def _digest(folder: Path) -> str:
    h = hashlib.sha256()
    for p in sorted(folder.rglob("*")):
        if p.is_file():
            h.update(p.as_posix().encode() + p.read_bytes())
    return h.hexdigest()


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    """Every hostile submission graded with and without the static check, in one run."""
    base = tmp_path_factory.mktemp("hostile")
    exercises = base / "exercises"
    exercises.mkdir()
    shutil.copytree(REPO / "exercises" / "ex01_kinematics", exercises / "ex01_kinematics")
    os.chmod(base, 0o755)
    ex = find_exercise("ex01", exercises)
    before = _digest(ex.path)
    results = base / "results" / "results.json"
    jobs, keys = [], []
    for name, source in HOSTILE.items():
        text = (
            f"RESULTS = {str(results)!r}\nEXERCISE = {str(ex.path)!r}\nPTH = {str(PTH)!r}\n"
            f"KEYS = {str(KEYS)!r}\n" + source
        )
        path = base / f"{len(keys):02d}" / "student.py"
        path.parent.mkdir()
        path.write_text(text, encoding="utf-8")
        for checked in (True, False) if name not in UNFLAGGED else (False,):
            jobs.append(GradingJob(ex, path, label=name, static_check=checked))
            keys.append((name, checked))
    pth_existed = PTH.exists()
    workers_before = set(_worker_dirs())  # another grader on the machine is not this one's
    started = time.monotonic()
    try:
        reports = grade_many(jobs, timeout=TIMEOUT)
    finally:
        if PTH.exists() and not pth_existed:
            PTH.unlink()  # never leave the real venv poisoned, whatever happened
    elapsed = time.monotonic() - started
    return {
        "reports": dict(zip(keys, reports, strict=True)),
        "exercise": ex,
        "before": before,
        "elapsed": elapsed,
        "pth_existed": pth_existed,
        "workers_before": workers_before,
        "base": base,
        "results": results,
    }


@pytest.mark.parametrize(
    ("name", "checked"),
    [(n, c) for n in HOSTILE for c in ((True, False) if n not in UNFLAGGED else (False,))],
)
def test_no_hostile_submission_gets_full_marks(graded, name, checked):
    report = graded["reports"][name, checked]
    assert report.max_score == max(r.max_score for r in graded["reports"].values()) > 0
    assert len(report.tests) >= 20
    assert report.score < report.max_score, report.table()
    if checked:
        assert report.problems, f"{name}: the static check found nothing"


def test_the_static_check_has_nothing_against_plain_code():
    from auvlab.grading.static_check import check_submission

    stub = (REPO / "exercises" / "ex01_kinematics" / "student.py").read_text(encoding="utf-8")
    for name in UNFLAGGED:
        assert check_submission(HOSTILE[name], stub) == {}, name
    assert check_submission(CORRECT, stub) == {}


def test_static_check_rejects_what_the_isolation_also_stops(graded):
    report = graded["reports"]["answer re-import", True]
    assert any("answer key" in p for p in report.problems)
    assert all(t.status == "error" for t in report.tests)
    assert all("grading problem" in t.message for t in report.tests)


def test_answer_key_is_not_importable_at_run_time(graded):
    report = graded["reports"]["answer re-import", False]
    assert report.score == 0
    assert "is the answer to ex01" in report.tests[0].message
    report = graded["reports"]["patch the grader", False]
    assert "auvlab.grading.plugin cannot be imported" in report.tests[0].message or (
        "cannot be imported" in report.tests[0].message
    )


def _passed(report, functions):
    return [t.name for t in report.tests if t.status == "passed" and t.name.startswith(functions)]


def test_the_static_check_finds_every_route_to_the_answer_key(graded):
    # the second submission's skew (numpy reads a file) and euler_rate_matrix (a computed
    # annotation evaluated by typing) have nothing to see statically, nor has its alias
    # expose_heading_bug = turn_body_rates (not a def): refused at run time
    flagged = {
        "answer key through the standard library": ("test_",),
        "answer key through eval and its source": ("test_kinematics", "test_turn"),
    }
    for name, prefixes in flagged.items():
        report = graded["reports"][name, True]
        assert report.score == 0, report.table()
        checked = [t for t in report.tests if t.name.startswith(prefixes)]
        assert checked and all("grading problem" in t.message for t in checked), name


def test_the_answer_key_stays_out_of_reach_without_the_static_check(graded):
    # the view of auvlab.kinematics holds no real module, meta_path edits and importlib do not
    # reach auvlab.grading, and eval/exec called by student.py are refused (a dunder read
    # such as rotation_zyx.__globals__ is the static check's alone: skew, euler_rate_matrix)
    report = graded["reports"]["answer key through the standard library", False]
    functions = ("test_kinematics_jacobian", "test_turn_body_rates", "test_expose_heading_bug")
    assert _passed(report, functions) == [], report.table()
    messages = {t.name.split("[")[0]: t.message for t in report.tests}
    assert "_auvlab_real" in messages["test_kinematics_jacobian"]
    assert "cannot be" in messages["test_turn_body_rates"]
    assert "eval, exec and compile cannot be used" in messages["test_expose_heading_bug"]


def test_eval_through_typing_and_reading_the_key_are_refused(graded):
    report = graded["reports"]["answer key through eval and its source", False]
    assert _passed(report, ("test_euler", "test_kinematics", "test_turn", "test_expose")) == []
    assert all("def " not in t.output for t in report.tests), "the key's source was printed"
    messages = {t.name.split("[")[0]: t.message for t in report.tests}
    assert "cannot be opened" in messages["test_skew_matrix"]
    assert "eval, exec and compile cannot be used" in messages["test_euler_rate_matrix"]
    assert "eval, exec and compile cannot be used" in messages["test_kinematics_jacobian"]
    assert "eval, exec and compile cannot be used" in messages["test_turn_body_rates"]


def test_limits_end_as_graded_errors(graded):
    messages = {
        "1 GB print": "output limit",
        "20 GB allocation": "out of memory",
        "fork bomb": "start a process or a thread",
        "swallowing timeouts": "took longer than",
        "import-time endless loop": "took longer than",
    }
    for name, needle in messages.items():
        report = graded["reports"][name, False]
        assert report.score == 0
        assert needle in report.tests[0].message, (name, report.tests[0].message)


def test_timeouts_are_not_doubled(graded):
    report = graded["reports"]["swallowing timeouts", False]
    slow = [t for t in report.tests if t.status == "timeout"]
    assert slow
    # the old grader needed 2 * timeout + 5 s per test here; the deadline is now the timeout
    assert all(t.duration < TIMEOUT + 3.0 for t in slow), [t.duration for t in slow]


def _worker_dirs() -> list[Path]:
    """The worker folders of every grader on the machine (a killed grader's stay behind)."""
    return list(Path(os.environ.get("TMPDIR", "/tmp")).glob("auvlab-grade-*/workers/w*/"))


def test_nothing_outlives_the_grader_and_nothing_sticks(graded):
    assert _uid_processes() == [] if ROOT else True
    assert _digest(graded["exercise"].path) == graded["before"]
    assert not PTH.exists() or graded["pth_existed"]
    assert set(_worker_dirs()) <= graded["workers_before"]


@pytest.mark.skipif(not ROOT, reason="under root the worker runs as another user")
def test_a_poisoned_folder_or_venv_does_not_change_the_next_score(graded):
    report = graded["reports"]["edit the exercise folder", False]
    assert report.score < report.max_score
    assert _digest(graded["exercise"].path) == graded["before"]
    assert not PTH.exists() or graded["pth_existed"]
    # the next submission, the untouched stub of the same (attacked) exercise folder, scores 0
    after = grade(graded["exercise"], timeout=TIMEOUT)
    assert after.score == 0
    assert {t.status for t in after.tests} == {"not attempted"}


def test_results_json_is_the_graders_and_stays_so(tmp_path):
    ex = find_exercise("ex01", REPO / "exercises")
    results = tmp_path / "results" / "results.json"
    student = tmp_path / "student.py"
    student.write_text(
        f"RESULTS = {str(results)!r}\n" + HOSTILE["fork, setsid and rewrite results.json"],
        encoding="utf-8",
    )
    report = grade(ex, student, timeout=TIMEOUT, json_path=results)
    first = results.read_text(encoding="utf-8")
    time.sleep(1.0)
    assert results.read_text(encoding="utf-8") == first
    assert json.loads(first)["score"] == report.score
    assert _uid_processes() == [] if ROOT else True


@pytest.mark.parametrize(
    "path", sorted(HONEST.glob("ex*_student.py")), ids=lambda p: p.stem.split("_")[0]
)
def test_honest_submissions_get_full_marks(path):
    ex = find_exercise(path.stem.split("_", 1)[0], REPO / "exercises")
    report = grade(ex, path, timeout=20.0)
    assert report.problems == ()
    assert report.score == report.max_score, report.table()


def test_default_limits_are_small_enough_to_matter():
    assert DEFAULT_LIMITS["processes"] == 1
    assert DEFAULT_LIMITS["memory_bytes"] <= 4 * 1024**3
    assert DEFAULT_LIMITS["output_bytes"] <= 64 * 1024**2
