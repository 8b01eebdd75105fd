"""The nonlinear MPC: IPOPT status at every step, Table 2 limits, agreement with the linear MPC.

:class:`auvlab.nonlinear.NonlinearMPC` solves the linear MPC's problem (same cost, limits, Δt,
horizons) on the nonlinear model. Near a trim, with a tiny reference step, the two problems
differ only at second order in the step, so their first moves must agree, and the disagreement
must shrink with the step; on a short closed loop from the paper's start every step must be
solved and every Table 2 limit must hold.
"""

import math

import numpy as np
import pytest

import auvlab as auv
from auvlab.paper import PaperScenario, summarize

pytest.importorskip("casadi")
from auvlab.nonlinear import NonlinearMPC

SCENARIO = PaperScenario()


@pytest.fixture(scope="module")
def nmpc10():
    return NonlinearMPC.from_scenario(SCENARIO, Np=10)


def test_short_closed_loop_is_solved_at_every_step_within_table_2(nmpc10):
    nmpc10.reset()
    x0, u0 = SCENARIO.initial_condition()
    res = auv.simulate_closed_loop(nmpc10, x0, u0, 5.0)
    assert [i.status for i in res.info] == ["solved"] * 20
    assert all(i.success and i.fallback is None for i in res.info)
    viol = summarize(res, SCENARIO)["violations"]
    assert set(viol) >= {"n_bounds", "n_rate", "delta_s_bounds", "delta_s_rate"}
    assert all(v <= 1e-6 for v in viol.values()), viol
    dn = np.diff(np.concatenate([[u0[4]], res.input("n")]))
    assert np.all(dn > 0.0)  # the propeller runs up (within its 10 RPM per step)
    assert res.state("u")[-1] > x0[auv.StateIdx.U]
    info = res.info[-1]
    assert info.predicted_states.shape == (12, 10) and info.planned_inputs.shape == (2, 10)
    assert info.max_violation < 1e-6 and np.isfinite(info.cost)


def first_moves(nmpc, step):
    """First moves (Δn, Δδs) of the linear and the nonlinear MPC from trim, speed ref 1 + step."""
    x1, u1 = auv.trim(speed=1.0, depth=10.0)
    ref = SCENARIO.reference()
    ref[auv.StateIdx.U] = 1.0 + step
    lin = SCENARIO.controller(nmpc.Np)
    lin.set_reference(ref)
    nmpc.set_reference(ref)
    nmpc.reset()
    try:
        ul, il = lin.step(x1, u1)
        un, inf = nmpc.step(x1, u1)
    finally:
        nmpc.set_reference(SCENARIO.reference())
    assert il.status == "solved" and inf.status == "solved"
    idx = [auv.INPUTS.index("n"), auv.INPUTS.index("delta_s")]
    return (ul - u1)[idx], (un - u1)[idx]


def test_first_move_agrees_with_the_linear_mpc_near_trim(nmpc10):
    """Same cost and limits: at a 1 mm/s step (moves far inside the rate limits) the first moves
    agree to 1e-3 (propeller) and 1e-2 (stern plane) of their size; at a 10 mm/s step the
    disagreement is about ten times larger — the second-order term of the nonlinear model."""
    lin_s, nl_s = first_moves(nmpc10, 1e-3)
    rel_small = np.abs(nl_s - lin_s) / np.abs(lin_s)
    assert np.all(np.abs(lin_s) < [10.0, math.radians(1.0)])  # no rate limit active
    assert rel_small[0] < 1e-3 and rel_small[1] < 1e-2, rel_small
    lin_b, nl_b = first_moves(nmpc10, 1e-2)
    rel_big = np.abs(nl_b - lin_b) / np.abs(lin_b)
    assert np.all(rel_big > 5.0 * rel_small), (rel_small, rel_big)


def test_failure_holds_the_previous_input_and_reports_the_status():
    nmpc = NonlinearMPC.from_scenario(SCENARIO, Np=5, ipopt_options={"max_iter": 1})
    x0, u0 = SCENARIO.initial_condition()
    u, info = nmpc.step(x0, u0)
    assert info.status == "maximum_iterations_exceeded"
    assert info.solver_status == "Maximum_Iterations_Exceeded"
    assert not info.success and info.fallback == "hold"
    assert np.array_equal(u, u0) and math.isnan(info.cost)


def test_bad_arguments_are_named():
    with pytest.raises(auv.ConfigurationError, match="P"):
        NonlinearMPC.from_scenario(SCENARIO, Np=5, terminal="dare")
    with pytest.raises(auv.ConfigurationError, match="scenario"):
        NonlinearMPC.from_scenario("paper", Np=5)
    with pytest.raises(auv.ConfigurationError, match="controller"):
        NonlinearMPC.from_controller(object())
    with pytest.raises(auv.ConfigurationError, match="substeps"):
        NonlinearMPC.from_scenario(SCENARIO, Np=5, substeps=0)
    with pytest.raises(auv.ConfigurationError, match="Np"):
        NonlinearMPC.from_scenario(SCENARIO, Np=0)


def test_step_checks_its_arguments(nmpc10):
    x0, u0 = SCENARIO.initial_condition()
    with pytest.raises(auv.DimensionError, match="x"):
        nmpc10.step(x0[:5], u0)
    with pytest.raises(auv.NonFiniteError, match="u_prev"):
        nmpc10.step(x0, np.full(5, np.nan))


@pytest.mark.slow
def test_paper_run_at_np40_matches_the_linear_mpc_cost():
    """The paper's whole run (240 s, Np = 40): every step solved, Table 2 held, and the closed-loop
    cost within 1 % of the linear MPC's (measured: 8071.8 against 8072.2) — on this step the
    successive linearization loses almost nothing; the slow settling is the horizon's."""
    from auvlab.nonlinear import closed_loop_cost

    x0, u0 = SCENARIO.initial_condition()
    lin = SCENARIO.controller(40)
    nmpc = NonlinearMPC.from_scenario(SCENARIO, Np=40)
    res_l = auv.simulate_closed_loop(lin, x0, u0, SCENARIO.t_final)
    res_n = auv.simulate_closed_loop(nmpc, x0, u0, SCENARIO.t_final)
    assert all(i.status == "solved" for i in res_n.info)
    s_n = summarize(res_n, SCENARIO)
    assert all(v <= 1e-6 for v in s_n["violations"].values())
    J_l, J_n = closed_loop_cost(res_l, lin, u0), closed_loop_cost(res_n, nmpc, u0)
    assert abs(J_n - J_l) <= 0.01 * J_l, (J_n, J_l)
    s_l = summarize(res_l, SCENARIO)
    assert abs(s_n["settling_time"] - s_l["settling_time"]) <= 2.0


def test_closed_loop_cost_is_the_stage_cost_of_the_run(nmpc10):
    """Σ (x_k − X_M)ᵀQ(x_k − X_M) + Σ Δu_kᵀRΔu_k, by hand on a two-step run."""
    from auvlab.nonlinear import closed_loop_cost

    x0, u0 = SCENARIO.initial_condition()
    lin = SCENARIO.controller(5)
    res = auv.simulate_closed_loop(lin, x0, u0, 0.5)
    p = lin.horizon.problem
    J = 0.0
    u_prev = u0[lin.input_indices]
    for k in range(2):
        e = res.x[:, k + 1] - lin.x_ref
        du = res.u[lin.input_indices, k] - u_prev
        J += e @ p.Q @ e + du @ p.R @ du
        u_prev = res.u[lin.input_indices, k]
    assert closed_loop_cost(res, lin, u0) == pytest.approx(J, rel=1e-12)
    assert closed_loop_cost(res, nmpc10, u0) == pytest.approx(J, rel=1e-12)  # same weights
    with pytest.raises(auv.ConfigurationError, match="controller"):
        closed_loop_cost(res, object(), u0)
