"""``auvlab paper`` as a hostile user runs it: bad --out, absurd sizes, signals, concurrent runs.

Checked here:

* every argument (``--out`` included) is checked before anything is simulated: exit 2, one line
  on stderr, no traceback, nothing written;
* the output folder is replaced whole: an earlier result never mixes with a new one, and an
  interrupted run leaves the earlier result exactly as it was;
* SIGINT / SIGTERM end the run with 130 / 143 and one line, and leave no process behind (the
  CLI's children and grandchildren are recorded by pid from ``/proc`` before the signal), no
  ``pymp-*`` folder and no temporary or lock file;
* a second run into a folder that another run is writing is refused, naming the first run's pid;
* ``summary.json`` is strict JSON (no NaN / Infinity tokens; "not available" is ``null``).
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from auvlab import cli, paper
from auvlab._output import OutputBusyError, OutputLock, check_output_dir, strict_json

REPO = Path(__file__).resolve().parents[1]
CLI = [sys.executable, "-c", "import sys; from auvlab.cli import main; sys.exit(main())", "paper"]
POSIX_PROC = Path("/proc/self/task").is_dir()


def _strict_loads(text: str):
    def refuse(token):
        raise ValueError(f"non-standard JSON token {token}")

    return json.loads(text, parse_constant=refuse)


def _env(tmp: Path) -> dict[str, str]:
    env = dict(os.environ, MPLBACKEND="Agg", TMPDIR=str(tmp))
    env.pop("PYTHONWARNINGS", None)
    return env


def _run_cli(args, cwd: Path, timeout: float = 120.0) -> subprocess.CompletedProcess:
    return subprocess.run(
        [*CLI, "--no-progress", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=cwd,
        env=_env(cwd),
    )


def _descendants(pid: int) -> set[int]:
    """Every live descendant of ``pid``, read from /proc (children of every thread)."""
    found: set[int] = set()
    todo = [pid]
    while todo:
        p = todo.pop()
        for task in Path(f"/proc/{p}/task").glob("*"):
            try:
                kids = (task / "children").read_text().split()
            except OSError:
                continue
            for k in map(int, kids):
                if k not in found:
                    found.add(k)
                    todo.append(k)
    return found


def _alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"  # a zombie has ended


def _wait_gone(pids: set[int], timeout: float = 15.0) -> set[int]:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        left = {p for p in pids if _alive(p)}
        if not left:
            return set()
        time.sleep(0.1)
    return {p for p in pids if _alive(p)}


def _fake_result(folder: Path) -> dict[str, str]:
    """An earlier result: summary.json plus a stale trajectory the new run would not write."""
    folder.mkdir()
    files = {"summary.json": '{"old": true}', "trajectory_Np99.csv": "t\n0.0\n"}
    for name, text in files.items():
        (folder / name).write_text(text)
    return files


def _leftovers(parent: Path, name: str) -> list[str]:
    return sorted(p.name for p in parent.iterdir() if p.name.startswith(f".{name}."))


# ---------------------------------------------------------------------------------------------
# every argument is checked before simulating


@pytest.fixture
def no_simulation(monkeypatch):
    """Make any simulation a test failure: the checks must come first."""

    def fail(*args, **kwargs):
        raise AssertionError("paper.run was called before the arguments were checked")

    monkeypatch.setattr(paper, "run", fail)


def _bad_out_cases(tmp_path: Path) -> list[tuple[str, list[str]]]:
    a_file = tmp_path / "a_file.txt"
    a_file.write_text("keep me")
    other = tmp_path / "notes"
    other.mkdir()
    (other / "thesis.tex").write_text("keep me")
    return [
        ("", ["--out:", "expected a folder path", "''"]),
        ("   ", ["--out:", "expected a folder path"]),
        (str(a_file), ["--out:", "a_file.txt", "is a file"]),
        (str(a_file / "sub"), ["--out:", "lies under the file", "a_file.txt"]),
        (str(a_file / "sub" / "deeper"), ["--out:", "lies under the file"]),
        (str(other), ["--out:", "holding other files", "thesis.tex", "replaced as a whole"]),
        ("/proc/1/auvlab-results", ["--out:", "cannot write the results", "/proc/1"]),
    ]


@pytest.mark.parametrize("case", range(7))
def test_bad_out_is_refused_before_simulating(case, tmp_path, no_simulation, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    out, parts = _bad_out_cases(tmp_path)[case]
    before = sorted(p.name for p in tmp_path.rglob("*"))
    status = cli.main(["paper", "--out", out, "--no-progress"])
    err = capsys.readouterr().err
    assert status == 2
    assert err.count("\n") == 1 and "Traceback" not in err
    missing = [p for p in parts if p not in err]
    assert not missing, f"stderr {err!r} lacks {missing}"
    assert sorted(p.name for p in tmp_path.rglob("*")) == before  # nothing written or removed
    assert (tmp_path / "a_file.txt").read_text() == "keep me"


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root writes anywhere")
def test_read_only_parent_is_refused(tmp_path, no_simulation, capsys):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        status = cli.main(["paper", "--out", str(ro / "res"), "--no-progress"])
    finally:
        ro.chmod(0o755)
    assert status == 2
    assert "--out: cannot write the results" in capsys.readouterr().err


FLAG_CASES = [
    (["--horizons", "100000"], ["--horizons:", "refusing 100000", "TB of memory", "days"]),
    (["--horizons", "5000"], ["--horizons:", "refusing 5000", "of memory"]),
    (["--horizons", "10", "10"], ["--horizons:", "distinct"]),
    (["--t-final", "1e9"], ["--t-final:", "refusing", "TB of memory", "days of computing"]),
    (["--t-final", "1e6"], ["--t-final:", "refusing", "GB of memory", "h of computing"]),
    (["--t-final", "nan"], ["--t-final:", "> 0", "nan"]),
    (["--t-final", "inf"], ["--t-final:", "> 0", "inf"]),
    (["--t-final", "0.1"], ["--t-final:", "at least one sample period"]),
    (["--jobs", "-2"], ["--jobs:", ">= 1", "-2"]),
]


@pytest.mark.parametrize(("argv", "parts"), FLAG_CASES, ids=[" ".join(c[0]) for c in FLAG_CASES])
def test_absurd_flags_are_refused_with_the_estimate(argv, parts, tmp_path, no_simulation, capsys):
    status = cli.main(["paper", "--out", str(tmp_path / "res"), "--no-progress", *argv])
    err = capsys.readouterr().err
    assert status == 2 and "Traceback" not in err and err.count("\n") == 1
    missing = [p for p in parts if p not in err]
    assert not missing, f"stderr {err!r} lacks {missing}"
    assert not (tmp_path / "res").exists()


def test_empty_out_in_a_subprocess_writes_nothing_in_the_cwd(tmp_path):
    proc = _run_cli(["--out", ""], cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.strip() == "auvlab paper: error: --out: expected a folder path, got ''"
    assert "wrote" not in proc.stdout
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------------------------------------
# the folder is replaced whole


def test_earlier_result_is_replaced_whole_not_mixed(tmp_path, capsys):
    out = tmp_path / "res"
    _fake_result(out)
    status = cli.main(
        ["paper", "--out", str(out), "--horizons", "5", "--t-final", "1", "--no-progress"]
    )
    assert status == 0
    names = sorted(p.name for p in out.iterdir())
    assert "trajectory_Np99.csv" not in names  # the stale file of the earlier run is gone
    assert "trajectory_Np5.csv" in names and "summary.json" in names
    summary = _strict_loads((out / "summary.json").read_text())
    assert "old" not in summary and summary["horizons"]["5"]["qp_failures"] == 0
    assert _leftovers(tmp_path, "res") == []  # no temporary folder, no lock file
    assert f"wrote {len(names)} files to {out}" in capsys.readouterr().out


def test_a_failure_while_writing_leaves_the_earlier_result(tmp_path, monkeypatch):
    out = tmp_path / "res"
    files = _fake_result(out)
    run = paper.run(horizons=(5,), t_final=0.5)

    def broken(paper_run, folder):
        (folder / "fig3_speed.png").write_bytes(b"half a png")
        raise OSError("disk full")

    monkeypatch.setattr(paper, "_write_files", broken)
    with pytest.raises(OSError, match="disk full"):
        paper.write_outputs(run, out)
    assert {p.name: p.read_text() for p in out.iterdir()} == files
    assert _leftovers(tmp_path, "res") == []


def test_summary_json_is_strict_and_null_means_not_available(tmp_path):
    run = paper.run(horizons=(5,), t_final=0.5)
    s = run.summary[5]
    s["violations"]["depth_max_m"] = math.nan  # as for a run stopped by a non-finite state
    s["final_speed"] = math.inf
    paper.write_outputs(run, tmp_path / "res")
    text = (tmp_path / "res" / "summary.json").read_text()
    assert "NaN" not in text and "Infinity" not in text
    loaded = _strict_loads(text)["horizons"]["5"]
    assert loaded["violations"]["depth_max_m"] is None and loaded["final_speed"] is None
    assert loaded["violations"]["n_rate"] == pytest.approx(s["violations"]["n_rate"])
    assert _strict_loads(strict_json({"a": [1.5, math.nan]})) == {"a": [1.5, None]}


def test_violations_of_a_nan_trajectory_are_not_available_not_zero():
    sc = paper.PaperScenario(horizons=(5,), t_final=1.0)
    res = paper.run(sc).results[5]
    res.x[:, 2:] = math.nan  # a run stopped early (stop_on_nonfinite=False) is NaN-filled
    res.u[:, 2:] = math.nan
    v = paper.summarize(res, sc)["violations"]
    assert math.isnan(v["depth_max_m"]) and math.isnan(v["pitch_bounds_rad"])
    assert math.isnan(v["n_bounds"]) and math.isnan(v["delta_s_rate"])


# ---------------------------------------------------------------------------------------------
# concurrent runs


def test_lock_refuses_a_second_writer_and_is_reentrant(tmp_path):
    out = check_output_dir(tmp_path / "res")
    script = (
        "import sys, time; from pathlib import Path; from auvlab._output import OutputLock; "
        "lock = OutputLock(Path(sys.argv[1])); lock.__enter__(); print('locked', flush=True); "
        "time.sleep(60)"
    )
    holder = subprocess.Popen(
        [sys.executable, "-c", script, str(out)], stdout=subprocess.PIPE, text=True
    )
    try:
        assert holder.stdout.readline().strip() == "locked"
        with pytest.raises(OutputBusyError, match=rf"another auvlab run \(pid {holder.pid}\)"):
            with OutputLock(out):
                pass
    finally:
        holder.kill()
        holder.wait()
    with OutputLock(out), OutputLock(out):  # free again once the holder is gone; re-entrant
        assert (tmp_path / ".res.auvlab-lock").exists()
    assert not (tmp_path / ".res.auvlab-lock").exists()


@pytest.mark.timeout(300)
def test_second_concurrent_run_into_the_same_folder_is_refused(tmp_path):
    out = tmp_path / "res"
    lock = tmp_path / ".res.auvlab-lock"
    first = subprocess.Popen(
        [*CLI, "--no-progress", "--out", str(out), "--horizons", "5", "--t-final", "30"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
        env=_env(tmp_path),
    )
    try:
        deadline = time.monotonic() + 120

        def holds_lock() -> bool:  # the pid is written once the lock is taken
            try:
                return lock.read_text() == str(first.pid)
            except OSError:
                return False

        while not holds_lock() and first.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        first.send_signal(signal.SIGSTOP)  # freeze the first run while it holds the folder
        assert holds_lock(), "the first run never took its lock"
        try:
            second = _run_cli(["--out", str(out), "--horizons", "5", "--t-final", "1"], tmp_path)
        finally:
            first.send_signal(signal.SIGCONT)
        assert second.returncode == 2
        assert f"another auvlab run (pid {first.pid}) is writing into" in second.stderr
        assert second.stderr.count("\n") == 1 and "Traceback" not in second.stderr
        _stdout, stderr = first.communicate(timeout=240)
    finally:
        if first.poll() is None:
            first.kill()
            first.wait()
    assert first.returncode == 0, stderr
    summary = _strict_loads((out / "summary.json").read_text())
    assert list(summary["horizons"]) == ["5"] and summary["scenario"]["t_final"] == 30.0
    rows = (out / "trajectory_Np5.csv").read_text().splitlines()
    assert len(rows) == 1 + 121  # the first run's 120 steps, whole
    assert _leftovers(tmp_path, "res") == []


# ---------------------------------------------------------------------------------------------
# signals


@pytest.mark.skipif(not POSIX_PROC, reason="needs /proc to record the children by pid")
@pytest.mark.timeout(300)
@pytest.mark.parametrize(("signum", "status"), [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_signal_stops_the_workers_and_leaves_nothing(signum, status, tmp_path):
    out = tmp_path / "res"
    files = _fake_result(out)
    private_tmp = tmp_path / "tmp"
    private_tmp.mkdir()
    env = dict(_env(tmp_path), TMPDIR=str(private_tmp))
    args = ["--out", str(out), "--horizons", "20", "40", "--t-final", "2000", "--jobs", "2"]
    proc = subprocess.Popen(
        [*CLI, "--no-progress", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
        env=env,
    )
    try:
        # wait until both workers run (forked: 2+ descendants), then record them all
        deadline = time.monotonic() + 180
        children: set[int] = set()
        while time.monotonic() < deadline and proc.poll() is None:
            children = _descendants(proc.pid)
            if len(children) >= 2:
                break
            time.sleep(0.05)
        assert len(children) >= 2, f"expected two workers, saw {children}"
        time.sleep(0.5)
        children |= _descendants(proc.pid)
        proc.send_signal(signum)
        _stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == status, stderr
    name = signal.Signals(signum).name
    assert stderr.strip().splitlines() == [
        f"auvlab paper: stopped by {name}; workers ended, {out} left as it was"
    ]
    assert _wait_gone(children) == set(), "processes left behind"
    assert list(private_tmp.iterdir()) == []  # no pymp-* folder, no other temporary file
    assert {p.name: p.read_text() for p in out.iterdir()} == files  # the earlier result, as it was
    assert _leftovers(tmp_path, "res") == []


@pytest.mark.skipif(not POSIX_PROC, reason="needs /proc to record the children by pid")
@pytest.mark.timeout(300)
def test_sigkill_of_the_cli_takes_its_workers_along(tmp_path):
    """SIGKILL cannot be handled; the workers still end within seconds.

    The run would take minutes (20,000 s simulated at Np = 20 and 40): a worker that outlived
    its parent by more than the time to start up would be simulating for nobody.
    """
    private_tmp = tmp_path / "tmp"
    private_tmp.mkdir()
    env = dict(_env(tmp_path), TMPDIR=str(private_tmp))
    args = ["--out", str(tmp_path / "res"), "--horizons", "20", "40", "--t-final", "20000"]
    proc = subprocess.Popen(
        [*CLI, "--no-progress", *args, "--jobs", "2"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        cwd=tmp_path,
        env=env,
    )
    try:
        deadline = time.monotonic() + 180
        children: set[int] = set()
        while time.monotonic() < deadline and proc.poll() is None:
            children = _descendants(proc.pid)
            if len(children) >= 2:  # the two forked workers
                break
            time.sleep(0.05)
        assert len(children) >= 2, f"expected the two workers, saw {children}"
        proc.kill()
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert _wait_gone(children, timeout=45.0) == set(), "processes outlived the killed CLI"
    assert not (tmp_path / "res").exists()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_a_worker_whose_parent_died_before_prctl_exits_at_once():
    """The race between a fork and PR_SET_PDEATHSIG: a worker whose parent is already gone.

    The kernel only kills a child whose parent dies *after* the request; a parent killed in
    between (a SIGKILL right after the fork) is seen as a parent pid other than the expected one.
    """
    code = "from auvlab.paper import _die_with_parent; _die_with_parent({pid}); print('alive')"
    gone = subprocess.run(
        [sys.executable, "-c", code.format(pid=2**22 + 1)], capture_output=True, text=True
    )
    assert (gone.returncode, gone.stdout) == (1, "")
    here = subprocess.run(
        [sys.executable, "-c", code.format(pid=os.getpid())], capture_output=True, text=True
    )
    assert (here.returncode, here.stdout.strip()) == (0, "alive")
