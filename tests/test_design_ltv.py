"""LTV MPC: the time-varying prediction, its error against the nonlinear model, the closed loop."""

from __future__ import annotations

import numpy as np
import pytest

import auvlab as auv
from auvlab._fast import FastModel
from auvlab.conventions import INPUTS
from auvlab.design import LTVMPCController, limit_violations, ltv_prediction, prediction_errors
from auvlab.exceptions import ConfigurationError
from auvlab.paper import PaperScenario
from auvlab.prediction import state_prediction

SC = PaperScenario()
I_N = INPUTS.index("n")


def test_at_trim_the_ltv_prediction_is_the_lti_one():
    """At an equilibrium held, every point of the nominal trajectory has the same model."""
    veh = SC.vehicle()
    x_s, u_s = auv.trim(veh, 1.0, 10.0)
    model = FastModel.of(veh)
    Np, Nc = 12, 5
    lp = ltv_prediction(model, (4, 1), x_s, u_s, np.tile(u_s[:, None], (1, Np)), 0.25, Nc)
    A, B, d = model.linearize(x_s, u_s, (4, 1))
    disc = auv.discretize(A, B, 0.25, d)
    sp = state_prediction(disc.F, disc.G, Np, Nc, disc.h)
    np.testing.assert_allclose(lp.S, sp.Sdu, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(lp.X_free, np.tile(x_s, Np) + sp.c, atol=1e-9)


def test_with_the_plan_as_nominal_the_prediction_is_the_nonlinear_trajectory():
    x0, u0 = SC.initial_condition()
    plan = np.tile(u0[:, None], (1, 40))
    plan[I_N] = u0[I_N] + 10.0 * np.arange(1, 41)
    e = prediction_errors(SC.vehicle(), x0, u0, plan, plan)
    assert np.max(np.abs(e.ltv)) < 1e-6  # RK4 with 5 substeps on both sides
    assert np.max(np.abs(e.per_step[auv.StateIdx.U])) > 1e-3  # the per-step one is not


def test_ltv_prediction_error_is_smaller_on_a_transient():
    """The propeller ramped at its rate limit (the paper's first 20 s), the nominal plan the
    same ramp one sample late (the previous plan, shifted, when the plan is consistent)."""
    x0, u0 = SC.initial_condition()
    N = 80
    plan = np.tile(u0[:, None], (1, N))
    plan[I_N] = np.minimum(u0[I_N] + 10.0 * np.arange(1, N + 1), 1400.0)
    nominal = plan.copy()
    nominal[I_N] = np.minimum(u0[I_N] + 10.0 * np.arange(0, N), 1400.0)
    e = prediction_errors(SC.vehicle(), x0, u0, plan, nominal)
    for name in ("u", "w", "theta", "z"):
        per_step, ltv = e.rms(name)
        assert ltv < 0.5 * per_step, (name, per_step, ltv)
    per_step, ltv = e.rms("u")
    assert per_step > 0.02  # the per-step model is 2 cm/s off: a real transient
    # the per-step error grows along the horizon
    err = np.abs(e.per_step[auv.StateIdx.U])
    assert err[-1] > 5 * err[N // 4]


def test_plan_and_nominal_are_checked():
    x0, u0 = SC.initial_condition()
    plan = np.tile(u0[:, None], (1, 5))
    bad = plan.copy()
    bad[0] = 0.1  # the rudder is not a controlled input
    with pytest.raises(ConfigurationError, match="plan, nominal"):
        prediction_errors(SC.vehicle(), x0, u0, bad, plan)
    with pytest.raises(ConfigurationError, match="base"):
        LTVMPCController("mpc")


def test_ltv_closed_loop_holds_the_limits_and_tracks():
    x0, u0 = SC.initial_condition()
    ltv = LTVMPCController.from_scenario(SC, Np=20, Nc=5)
    res = auv.simulate_closed_loop(ltv, x0, u0, 20.0)
    assert res.qp_failures == 0
    v = limit_violations(res, SC, u0)
    for key in ("n_bounds", "n_rate", "delta_s_bounds", "delta_s_rate"):
        assert v[key] <= 1e-9, (key, v[key])
    assert res.state("u")[-1] > 0.6  # on its way from 0.5 to 1 m/s (the propeller ramps)
    # the prediction followed the plan: its nominal inputs are the previous plan shifted
    assert ltv.last_prediction is not None
    assert ltv.last_prediction.S.shape == (20 * 12, 5 * 2)
    ltv.reset()
    np.testing.assert_array_equal(ltv.nominal_inputs(u0), np.tile(u0[:, None], (1, 20)))
