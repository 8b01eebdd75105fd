"""The baseline controllers: Table 2 held by construction, convergence, LQR against control.dlqr."""

from __future__ import annotations

import math
from dataclasses import replace

import control as ct
import numpy as np
import pytest

import auvlab as auv
from auvlab.conventions import INPUTS, StateIdx
from auvlab.design import (
    LQRController,
    PIController,
    SaturatedMPC,
    limit_violations,
    step_metrics,
)
from auvlab.design.baselines import input_limits
from auvlab.paper import PaperScenario

SC = PaperScenario()
I_N, I_DS = INPUTS.index("n"), INPUTS.index("delta_s")

FACTORIES = {
    "pi": lambda sc: PIController.from_scenario(sc),
    "lqr": lambda sc: LQRController.from_scenario(sc),
    "saturated_mpc": lambda sc: SaturatedMPC(sc, Np=40),
}


def test_clip_holds_every_limit(rng):
    lim = input_limits(SC)
    for _ in range(500):
        up = np.zeros(5)
        up[lim.index] = rng.uniform(lim.lo, lim.hi)
        want = up.copy()
        want[lim.index] = up[lim.index] + rng.normal(0.0, 20.0, 2) * lim.rate
        u, clipped = lim.clip(up, want)
        got = u[lim.index]
        assert np.all(got >= lim.lo) and np.all(got <= lim.hi)
        assert np.all(np.abs(got - up[lim.index]) <= lim.rate * (1 + 1e-12))
        assert clipped == bool(np.any(got != want[lim.index]))
        assert np.array_equal(u[[0, 2, 3]], up[[0, 2, 3]])
    # outside its bounds, an input moves toward them at the full rate
    up = np.zeros(5)
    up[I_N] = 1900.0
    u, _ = lim.clip(up, up.copy())
    assert u[I_N] == pytest.approx(1890.0)


@pytest.mark.parametrize("name", sorted(FACTORIES))
def test_limits_hold_from_the_paper_start(name):
    """From the slow, pitched start the limits are active; every one of them holds."""
    ctrl = FACTORIES[name](SC)
    x0, u0 = SC.initial_condition()
    res = auv.simulate_closed_loop(ctrl, x0, u0, 30.0)
    assert res.info[0].clipped  # the limits are binding: the test is not vacuous
    v = limit_violations(res, SC, u0)
    for key in ("n_bounds", "n_rate", "delta_s_bounds", "delta_s_rate"):
        assert v[key] <= 1e-12, (name, key, v[key])
    moves = np.diff(np.hstack([u0[:, None], res.u]), axis=1)
    assert np.max(np.abs(moves[I_N])) == pytest.approx(10.0)  # the rate limit is reached
    assert np.all(res.u[[0, 2, 3]] == 0.0)


@pytest.mark.parametrize("name", sorted(FACTORIES))
def test_converges_to_one_metre_per_second(name):
    sc = replace(SC, u_initial=0.9, theta_initial_deg=2.0)
    ctrl = FACTORIES[name](sc)
    x0, u0 = sc.initial_condition()
    res = auv.simulate_closed_loop(ctrl, x0, u0, 120.0)
    late = res.t >= 100.0
    err = np.abs(res.state("u") - 1.0)
    # within 1 % of the reference over the last 20 s, and the error still shrinking
    assert np.max(err[late]) < 0.01, name
    assert err[-1] < 0.5 * np.max(err[res.t >= 60.0]), name
    assert abs(res.state("theta")[-1]) < math.radians(0.5)
    v = limit_violations(res, sc, u0)
    assert max(v.values()) <= 1e-12, (name, v)


def test_lqr_gain_equals_python_control_dlqr():
    lqr = LQRController.from_scenario(SC)
    K, _S, _E = ct.dlqr(lqr.A_aug, lqr.B_aug, lqr.Q_aug, lqr.R)
    np.testing.assert_allclose(lqr.K, K, rtol=1e-7, atol=1e-10)
    # and the closed loop of the augmented model is stable
    assert np.max(np.abs(np.linalg.eigvals(lqr.A_aug - lqr.B_aug @ lqr.K))) < 1.0
    # it is the model at the reference trim: the trim is a fixed point of the controller
    u, _ = lqr.step(lqr.x_s, lqr.u_s)
    np.testing.assert_allclose(u, lqr.u_s, atol=1e-9)


def test_saturated_mpc_equals_the_constrained_one_when_no_limit_is_active():
    """Near trim no limit binds: the closed form and the QP must give the same move."""
    sc = PaperScenario()
    x, u_prev = auv.trim(sc.vehicle(), 0.995, 10.0)
    sat = SaturatedMPC(sc, Np=20)
    mpc = sc.controller(20, solver="daqp")
    u_sat, info = sat.step(x, u_prev)
    u_qp, qinfo = mpc.step(x, u_prev)
    assert not info.clipped and qinfo.success
    np.testing.assert_allclose(u_sat, u_qp, atol=1e-6)
    assert u_sat[I_N] != u_prev[I_N]


def test_pi_integral_time_is_the_surge_time_constant():
    """T_i = tau when 4 lambda > tau: tau checked against an open-loop propeller step."""
    pi = PIController.from_scenario(SC, closed_loop_time_constant=20.0)
    veh = SC.vehicle()
    x0, u0 = auv.trim(veh, 1.0, 10.0)
    u = np.tile(u0[:, None], (1, 400))
    u[I_N] += 5.0  # a small step: the linear response, first order with time constant tau
    res = auv.simulate_open_loop(veh, x0, u, 1.0, substeps=4)
    du = res.state("u") - 1.0
    t63 = np.interp(0.632 * du[-1], du, res.t)
    assert pi.ti == pytest.approx(t63, rel=0.03)
    # the gain: K_p = tau / (K lambda) with K the steady-state gain of the step
    assert pi.kp == pytest.approx(pi.ti / (du[-1] / 5.0 * 20.0), rel=0.03)
    assert pi.k_theta > 0 and pi.k_z > 0  # a positive stern plane pitches the nose down


def test_pi_anti_windup_avoids_the_overshoot_of_a_plain_pi():
    x0, u0 = SC.initial_condition()
    pi = PIController.from_scenario(SC)
    res = auv.simulate_closed_loop(pi, x0, u0, 100.0)
    plain = PIController.from_scenario(SC)
    plain.step = _without_anti_windup(plain)
    res_plain = auv.simulate_closed_loop(plain, x0, u0, 100.0)
    os_aw = step_metrics(res.t, res.state("u"), y0=0.5, ref=1.0).overshoot_pct
    os_plain = step_metrics(res_plain.t, res_plain.state("u"), y0=0.5, ref=1.0).overshoot_pct
    assert os_aw < 5.0 < os_plain


def _without_anti_windup(pi):
    """The same PI integrating every step (no conditional integration)."""

    def step(x, u_prev):
        e = pi.speed_ref - x[StateIdx.U]
        v_n = pi.n_ff + pi._integral + pi.kp * e
        want = np.array(u_prev, dtype=float)
        theta_c = np.clip(pi.k_z * (x[StateIdx.Z] - pi.depth_ref), -pi.theta_cmd_max,
                          pi.theta_cmd_max)  # fmt: skip
        want[I_N] = v_n
        want[I_DS] = pi.k_theta * (x[StateIdx.THETA] - theta_c) + pi.k_q * x[StateIdx.Q]
        u, _ = pi.limits.clip(np.asarray(u_prev, float), want)
        pi._integral += pi.dt * pi.kp / pi.ti * e
        return u, None

    return step
