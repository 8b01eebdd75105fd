"""The tuned MPC: overshoot <= 1 %, every Table 2 limit, faster than every baseline."""

from __future__ import annotations

import os

import numpy as np
import pytest

import auvlab as auv
from auvlab.design import (
    LQRController,
    PIController,
    SaturatedMPC,
    bryson_overrides,
    horizon_for_excursion,
    limit_violations,
    step_metrics,
    tuned_controller,
)
from auvlab.exceptions import ConfigurationError
from auvlab.paper import PaperScenario

SC = PaperScenario()
SLOW = pytest.mark.skipif(
    not os.environ.get("AUVLAB_SLOW"), reason="240 s closed loops: AUVLAB_SLOW=1 (make test-slow)"
)


def test_design_rules():
    # Bryson: 1 / (largest acceptable value)^2, moves at one sample of the rate limits
    o = bryson_overrides()
    assert o["q_weights"][0] == pytest.approx(1.0 / 0.005**2)
    assert o["r_n_per_rpm2"] == pytest.approx(1.0 / (SC.n_rate_rpm_per_s * SC.dt) ** 2)
    assert o["r_plane_per_deg2"] == pytest.approx(1.0 / (SC.plane_rate_deg_per_s * SC.dt) ** 2)
    # 18 s to undo an excursion at 40 RPM/s is 72 samples; the tuned horizon covers it
    assert horizon_for_excursion(720.0, SC) == 72
    mpc = tuned_controller(SC)
    assert mpc.Np * mpc.dt >= 18.0 and mpc.Nc <= 20
    assert mpc.horizon.problem.terminal == "lqr"
    with pytest.raises(ConfigurationError, match="max_deviation"):
        bryson_overrides({"u": 0.01})


def _run(ctrl, t_final):
    x0, u0 = SC.initial_condition()
    res = auv.simulate_closed_loop(ctrl, x0, u0, t_final)
    return res, step_metrics(res.t, res.state("u"), y0=SC.u_initial, ref=SC.speed_ref)


def test_tuned_settles_within_60_s_where_no_baseline_does():
    """The fast form of the claim: in 60 s the tuned MPC has settled (1 % of the step, and
    stays), with at most 1 % overshoot and every limit held; no baseline has."""
    _x0, u0 = SC.initial_condition()
    res, m = _run(tuned_controller(SC), 60.0)
    assert m.settling_time is not None and m.settling_time < 55.0, m
    assert m.overshoot_pct <= 1.0
    assert res.qp_failures == 0
    v = limit_violations(res, SC, u0)
    assert max(v.values()) <= 1e-6, v
    for ctrl in (PIController.from_scenario(SC), LQRController.from_scenario(SC),
                 SaturatedMPC(SC, Np=40)):  # fmt: skip
        _, mb = _run(ctrl, 60.0)
        assert mb.settling_time is None, (type(ctrl).__name__, mb)


@SLOW
@pytest.mark.slow
def test_tuned_beats_every_baseline_over_the_paper_run():
    _x0, u0 = SC.initial_condition()
    res, m = _run(tuned_controller(SC), 240.0)
    assert m.overshoot_pct <= 1.0
    assert max(limit_violations(res, SC, u0).values()) <= 1e-6
    for ctrl in (PIController.from_scenario(SC), LQRController.from_scenario(SC),
                 SaturatedMPC(SC, Np=40), SC.controller(40)):  # fmt: skip
        _, mb = _run(ctrl, 240.0)
        assert mb.settling_time is not None and m.settling_time < mb.settling_time
    assert np.isfinite(res.state("u")).all()
