"""The paper's scenario in closed loop: hard limits, soft bounds, settling, and the CLI."""

from __future__ import annotations

import csv
import dataclasses
import itertools
import json
import math
import threading

import numpy as np
import pytest

import auvlab as auv
from auvlab import paper
from auvlab.cli import main


@pytest.fixture(scope="module")
def default_run() -> paper.PaperRun:
    return paper.run()


def _applied_moves(res: auv.ClosedLoopResult, scenario: paper.PaperScenario) -> np.ndarray:
    _, u_prev = scenario.initial_condition()
    return np.diff(np.hstack([u_prev[:, None], res.u]), axis=1)


@pytest.mark.slow
def test_hard_limits_hold_at_every_step(default_run):
    sc = default_run.scenario
    n, ds = auv.InputIdx.N, auv.InputIdx.DELTA_S
    for Np, res in default_run.results.items():
        assert np.all(np.isfinite(res.x)) and np.all(np.isfinite(res.u)), Np
        moves = _applied_moves(res, sc)
        assert res.u[n].min() >= 0.0 - 1e-7 and res.u[n].max() <= 1800.0 + 1e-7, Np
        assert np.max(np.abs(moves[n])) <= 10.0 + 1e-7, Np  # 40 RPM/s x 0.25 s
        assert np.max(np.abs(res.u[ds])) <= math.radians(30.0) + 1e-7, Np
        assert np.max(np.abs(moves[ds])) <= math.radians(1.0) + 1e-7, Np  # 4 deg/s x 0.25 s
        # the inputs that are not controlled stay where they started
        for held in (auv.InputIdx.DELTA_R, auv.InputIdx.DELTA_BP, auv.InputIdx.DELTA_BS):
            assert np.all(res.u[held] == 0.0), Np


@pytest.mark.slow
def test_soft_output_bounds_hold_or_report_slack(default_run):
    for Np, res in default_run.results.items():
        s = default_run.summary[Np]
        theta_excess = np.max(np.abs(res.state("theta"))) - math.radians(30.0)
        depth_excess = np.max(res.state("z")) - 11.0
        if s["steps_with_slack"] == 0:
            assert theta_excess <= 1e-6 and depth_excess <= 1e-6, Np
        # the summary measures the same thing the trajectory shows
        assert s["violations"]["pitch_bounds_rad"] == pytest.approx(max(0.0, theta_excess))
        assert s["violations"]["depth_max_m"] == pytest.approx(max(0.0, depth_excess))


@pytest.mark.slow
def test_speed_settles_for_moderate_horizons(default_run):
    for Np in (10, 20, 40):
        s = default_run.summary[Np]
        assert s["qp_failures"] == 0, Np
        assert abs(s["final_speed"] - 1.0) <= 0.01, (Np, s["final_speed"])
        assert s["settling_time"] is not None and s["settling_time"] < 240.0, Np
        assert abs(s["final_pitch_deg"]) < 1.0, Np
        assert abs(s["final_depth"] - 10.0) < 1.0, Np
    # the longest horizon settles first here (the paper's claim that long horizons hurt does
    # not hold on this vehicle)
    st = {Np: default_run.summary[Np]["settling_time"] for Np in (10, 20, 40)}
    assert st[40] < st[10] and st[40] < st[20]


@pytest.mark.slow
def test_literal_reading_of_q_leaves_pitch_and_depth_unregulated():
    sc = dataclasses.replace(paper.PaperScenario(), q_reading="literal")
    assert "theta" not in sc.state_weights()
    r = paper.run(sc, horizons=(10,))
    s = r.summary[10]
    # with no weight on the angles nothing brings the vehicle back to 10 m and level flight
    assert abs(s["final_depth"] - 10.0) > 5.0 or abs(s["final_pitch_deg"]) > 5.0


def test_scenario_documents_its_readings():
    sc = paper.PaperScenario()
    Q = sc.state_weights()
    assert Q == {
        "u": 400.0,
        "v": 100.0,
        "w": 10.0,
        "p": 1.0,
        "q": 400.0,
        "r": 500.0,
        "theta": 400.0,
    }
    R = sc.move_weights()
    # 0.1 per deg^2 on the stern plane, 0.01 per RPM^2 on the propeller
    assert R["delta_s"] == pytest.approx(0.1 * (180.0 / math.pi) ** 2)
    assert R["n"] == 0.01
    x0, u0 = sc.initial_condition()
    assert x0[auv.StateIdx.U] == 0.5 and x0[auv.StateIdx.THETA] == pytest.approx(math.radians(10))
    # the propeller starts at the trim speed for 0.5 m/s: u = 0.012 n_p
    assert u0[auv.InputIdx.N] == pytest.approx(0.5 / 0.012 * 60 / (2 * math.pi), rel=1e-6)
    np.testing.assert_allclose(
        auv.to_paper_order(sc.reference())[:4], [0.0, 0.0, 10.0, 1.0]
    )  # X_M = [200, 0, 10, 1, ...] without the unweighted x
    with pytest.raises(auv.ConfigurationError, match="q_reading"):
        paper.PaperScenario(q_reading="everything")
    with pytest.raises(auv.ConfigurationError, match="horizons"):
        paper.PaperScenario(horizons=(0,))


def test_cli_writes_figures_trajectories_and_summary(tmp_path, capsys):
    out = tmp_path / "res"
    status = main(
        ["paper", "--out", str(out), "--horizons", "10", "--t-final", "5", "--no-progress"]
    )
    assert status == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted(
        [
            *(f"{stem}.png" for stem in auv.plotting.PAPER_FIGURES),
            "trajectory_Np10.csv",
            "summary.json",
        ]
    )
    rows = list(csv.reader((out / "trajectory_Np10.csv").open()))
    assert rows[0] == ["t", *auv.STATES, *auv.INPUTS]
    assert len(rows) == 1 + 21  # 20 steps of 0.25 s plus the final state
    summary = json.loads((out / "summary.json").read_text())
    s = summary["horizons"]["10"]
    for key in (
        "final_speed",
        "settling_time",
        "overshoot_percent",
        "violations",
        "max_slack",
        "qp_failures",
        "step_time_median_ms",
        "step_time_max_ms",
    ):
        assert key in s
    assert summary["scenario"]["q_reading"] == "rates+pitch"
    printed = capsys.readouterr().out
    assert "final u [m/s]" in printed and "wrote 7 files" in printed


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--horizons", "0"], "--horizons: expected integers >= 1, got [0]"),
        (["--t-final", "-3"], "--t-final: expected seconds > 0, got -3"),
        (["--jobs", "0"], "--jobs: expected an integer >= 1, got 0"),
    ],
)
def test_cli_rejects_bad_flags_without_traceback(argv, message, capsys, tmp_path):
    status = main(["paper", "--out", str(tmp_path), "--no-progress", *argv])
    err = capsys.readouterr().err
    assert status == 2
    assert message in err and "Traceback" not in err


@pytest.mark.parametrize("cores", [1, 2, 8])
def test_while_waiting_is_called_once_while_workers_run(monkeypatch, cores):
    """The hook (``auvlab paper``: pyplot's import) runs once per parallel run, when a core is
    free of workers (at once with spare cores; after the first worker with one per core; after
    the last ones when there is never a free core), and not at all with jobs = 1."""
    import multiprocessing

    monkeypatch.setattr(paper, "_cores", lambda: cores)
    running_then: list[int] = []
    before = set(multiprocessing.active_children())  # children of earlier tests do not count

    def hook() -> None:
        running_then.append(len(set(multiprocessing.active_children()) - before))

    paper.run(horizons=(5, 10, 20), t_final=2.0, jobs=2, while_waiting=hook)
    assert len(running_then) == 1
    if cores == 8:  # spare cores: right after the last fork, both workers still running
        assert running_then[0] >= 1
    if cores == 1:  # never a free core: after every worker ended
        assert running_then[0] == 0
    paper.run(horizons=(5,), t_final=1.0, jobs=1, while_waiting=hook)
    assert len(running_then) == 1


def test_parallel_horizons_give_the_same_results_as_sequential():
    """jobs > 1 runs each horizon in its own process: the same deterministic computation."""
    seq = paper.run(horizons=(10, 5, 20), t_final=4.0, jobs=1)
    par = paper.run(horizons=(10, 5, 20), t_final=4.0, jobs=2)
    assert list(par.results) == [10, 5, 20]  # in the scenario's order, not completion order
    stop = threading.Event()  # a second thread: the workers are spawned instead of forked
    waiter = threading.Thread(target=stop.wait)
    waiter.start()
    try:
        assert paper._start_method() != "fork"
        served = paper.run(horizons=(10, 5, 20), t_final=4.0, jobs=2)
    finally:
        stop.set()
        waiter.join()
    for Np, other in itertools.product((10, 5, 20), (par, served)):
        np.testing.assert_array_equal(other.results[Np].x, seq.results[Np].x)
        np.testing.assert_array_equal(other.results[Np].u, seq.results[Np].u)
        statuses = [i.status for i in other.results[Np].info]
        assert statuses == [i.status for i in seq.results[Np].info]
        same = {k: v for k, v in seq.summary[Np].items() if not k.startswith("step_time")}
        assert {k: other.summary[Np][k] for k in same} == same
    with pytest.raises(auv.ConfigurationError, match="jobs"):
        paper.run(horizons=(10,), t_final=1.0, jobs=0)
