"""The time-optimal limit: certified by the replay through the plant, and a floor for the MPC.

:func:`auvlab.nonlinear.time_optimal` must return an input sequence that, replayed through
auvlab's own plant, meets every Table 2 limit (1e-6) and keeps the speed in the band from
``time_optimal_s`` on, between samples included; the entry index before it must have been found
infeasible; and no controller of the same limits may settle faster.
"""

import numpy as np
import pytest

import auvlab as auv
from auvlab.paper import PaperScenario, summarize

pytest.importorskip("casadi")
from auvlab.nonlinear import time_optimal

SMALL = PaperScenario(u_initial=0.9, theta_initial_deg=3.0)
"""A short version of the paper's step (0.9 → 1 m/s), so that the NLPs are small (still some
20 s of CPU: the NLP's construction and a handful of solves; hence ``slow``)."""


@pytest.fixture(scope="module")
def small():
    return time_optimal(SMALL, horizon_s=20.0, hold_s=20.0)


def check_certificate(r, scenario):
    assert r.replay_ok
    assert set(r.violations) == {
        "n_bounds", "n_rate", "delta_s_bounds", "delta_s_rate", "pitch_bounds_rad",
        "depth_max_m", "band",
    }  # fmt: skip
    assert all(v <= 1e-6 for v in r.violations.values()), r.violations
    speed = r.replay.state("u")
    after = r.replay.t >= r.time_optimal_s - 1e-9
    assert np.all(np.abs(speed[after] - scenario.speed_ref) <= 0.01 * scenario.speed_ref)
    # the sequence itself: ZOH on the Δt grid, Table 2 per sample
    assert r.u.shape == (5, r.t.size - 1)
    dn = np.diff(np.concatenate([[scenario.initial_condition()[1][4]], r.u[4]]))
    assert np.all(np.abs(dn) <= scenario.n_rate_rpm_per_s * scenario.dt + 1e-9)
    # the entry index is the smallest feasible one the search met
    verdicts = {k: ok for k, ok, _, _ in r.solves}
    assert verdicts.get(r.entry_index) is True
    assert r.entry_index == 1 or verdicts.get(r.entry_index - 1) is False
    assert r.time_optimal_s == pytest.approx(r.entry_index * scenario.dt)
    # the NLP's own trajectory is the plant's (same model, finer integration in the plant)
    assert np.max(np.abs(r.x_ocp[auv.StateIdx.U] - r.x[auv.StateIdx.U])) < 1e-5


@pytest.mark.slow
def test_small_step_is_certified_by_the_replay(small):
    check_certificate(small, SMALL)
    assert 0.0 < small.time_optimal_s < 20.0


@pytest.mark.slow
def test_no_mpc_settles_faster_than_the_floor(small):
    x0, u0 = SMALL.initial_condition()
    # a well-tuned MPC (long horizon, short control horizon: 25 s here) and still above the floor
    res = auv.simulate_closed_loop(SMALL.controller(80, 10), x0, u0, 60.0)
    settle = summarize(res, SMALL)["settling_time"]
    assert settle is not None and settle >= small.time_optimal_s


def test_bad_arguments_are_named():
    with pytest.raises(auv.ConfigurationError, match="margin"):
        time_optimal(SMALL, margin=0.02)
    with pytest.raises(auv.ConfigurationError, match="scenario"):
        time_optimal("paper")
    with pytest.raises(auv.ConfigurationError, match="model"):
        time_optimal(SMALL, model="planar")
    with pytest.raises(auv.ConfigurationError, match="horizon_s"):
        time_optimal(SMALL, horizon_s=0.25)


@pytest.mark.slow
def test_paper_step_floor_is_certified_and_below_every_mpc():
    sc = PaperScenario()
    r = time_optimal(sc)
    check_certificate(r, sc)
    assert 20.0 < r.time_optimal_s < 60.0
    x0, u0 = sc.initial_condition()
    for mpc in (sc.controller(40), sc.controller(80, 10)):
        res = auv.simulate_closed_loop(mpc, x0, u0, 120.0)
        settle = summarize(res, sc)["settling_time"]
        assert settle is not None and settle >= r.time_optimal_s
