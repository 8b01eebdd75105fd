"""Active-set Newton iterations before DAQP on the cold-start route (``exact.solve_newton``).

The answers are checked against solvers that know nothing of them (DAQP, quadprog and Clarabel
through qpsolvers), their multipliers against the KKT conditions of the full QP and by seeding a
ProxQP workspace with them; a "converged" active set that the certificate must reject, the
hand-over to DAQP when the iterations do not converge, a singular Hessian, an infeasible QP,
and the paper's controller at Np = 40, first step and after ``reset()``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from test_cold_start import assert_seed_is_the_solution, infeasible_qp, random_qp
from test_cold_start import references as exact_answers
from test_screened_daqp import kkt_residuals, many_rows_qp

from auvlab.mpc import CondensedQP, QPSolver
from auvlab.mpc.solvers import exact
from auvlab.mpc.solvers.exact import newton_applies, solve_cold, solve_exact_dual, solve_newton
from auvlab.paper import PaperScenario


@pytest.fixture
def newton_at_any_size(monkeypatch):
    """Newton iterations for the small QPs of these tests (by default from NEWTON_MIN_SIZE)."""
    monkeypatch.setattr(exact, "NEWTON_MIN_SIZE", 0)


def assert_exact(qp, z, duals, tol=1e-7):
    """z equals three independent solvers' answers and the multipliers satisfy the KKT
    conditions of the full QP (and seed ProxQP at the solution)."""
    for ref in exact_answers(qp):
        assert np.max(np.abs(z - ref)) <= tol
    lam_in, lam_box = duals
    scale = 1.0 + float(np.abs(qp.q).max())
    for name, value in kkt_residuals(qp, z, lam_in, lam_box).items():
        assert value <= 1e-7 * scale, name
    assert_seed_is_the_solution(qp, z, lam_in, lam_box)


def well_conditioned_qp(rng, n=14, m=24):
    """A QP like the MPC's (a Hessian with a dominant diagonal, box and rows active), on which
    the active-set iterations converge more often than not."""
    M = rng.standard_normal((n, n))
    P = M @ M.T + 5.0 * np.eye(n)
    q = 5.0 * rng.standard_normal(n)
    G = rng.standard_normal((m, n))
    h = rng.uniform(0.5, 2.0, m)
    return CondensedQP(
        P=P, q=q, G=G, h=h, A=None, b=None, lb=-np.ones(n), ub=np.ones(n), n_du=n,
        n_slack=0, scale=np.ones(n),
    )  # fmt: skip


@pytest.mark.parametrize(
    "make",
    [
        lambda rng: random_qp(rng),
        lambda rng: random_qp(rng, duplicate=True),  # repeated rows: dependent active sets
        lambda rng: many_rows_qp(rng, spread=3.0),
        lambda rng: many_rows_qp(rng, spread=0.3),
        well_conditioned_qp,
    ],
    ids=["box and rows", "repeated rows", "many rows, far", "many rows, near", "MPC-like"],
)
def test_cold_route_answers_are_exact_whichever_method_answers(newton_at_any_size, rng, make):
    """On ill-conditioned random QPs the iterations rarely converge (DAQP answers from their
    last active set); wherever they do, the answer is the exact one."""
    for _ in range(8):
        qp = make(rng)
        z, status, duals, iters, method = solve_cold(qp, "daqp")
        assert status == "solved" and duals is not None and iters is not None
        assert method in ("newton", "daqp")
        assert_exact(qp, z, duals)


def test_newton_answers_most_well_conditioned_qps(newton_at_any_size, rng):
    methods = [solve_cold(well_conditioned_qp(rng), "daqp")[4] for _ in range(20)]
    assert methods.count("newton") >= 10, methods


def _trap_qp():
    """Newton's guess "converges" with z_0 fixed at its upper bound while the row z_0 <= 0.5,
    zero on the free variables and so left out of the solve, is violated: the certificate
    must refuse it (the minimizer has the row active and z_0 = 0.5 inside its bounds)."""
    P = np.diag([1.0, 2.0, 3.0])
    q = np.array([-5.0, 0.5, -0.2])
    G = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 1.0]])
    h = np.array([0.5, 2.0])
    return CondensedQP(
        P=P, q=q, G=G, h=h, A=None, b=None, lb=-np.ones(3), ub=np.ones(3), n_du=3,
        n_slack=0, scale=np.ones(3),
    )  # fmt: skip


def test_a_converged_guess_that_violates_a_row_is_refused_and_daqp_answers(newton_at_any_size):
    qp = _trap_qp()
    guess = exact._newton(qp, 10)
    assert guess is not None and guess[3]  # the guess stopped changing ...
    assert guess[1][0] > 0  # ... with z_0 at its upper bound, where the row is violated
    answer, start, _ = solve_newton(qp)
    assert answer is None and start is not None  # refused by the certificate
    z, status, duals, _, method = solve_cold(qp, "daqp")
    assert (status, method) == ("solved", "daqp")
    assert abs(z[0] - 0.5) <= 1e-12
    assert_exact(qp, z, duals)


def test_unconverged_iterations_hand_their_active_set_to_daqp(newton_at_any_size, monkeypatch, rng):
    """With one iteration allowed nothing converges: DAQP starts from the rows and working
    set of the last guess (its first screen is those rows) and its answer is exact."""
    monkeypatch.setattr(exact, "_NEWTON_ITERATIONS", 1)
    calls = []
    real = exact._daqp

    def spy(qp, rows, h, b, working=None):
        calls.append((rows.shape[0], working is not None))
        return real(qp, rows, h, b, working)

    monkeypatch.setattr(exact, "_daqp", spy)
    handed = 0
    for _ in range(6):
        qp = many_rows_qp(rng, spread=3.0)
        answer, start, spent = solve_newton(qp)
        if answer is not None:
            continue
        assert start is not None and spent == 1
        keep, working = start
        assert working.size == qp.n + keep.size
        calls.clear()
        z, status, duals, _ = solve_exact_dual(qp, "daqp", screen=True, start=start)
        assert status == "solved"
        assert calls[0] == (keep.size, True)  # DAQP's first round: Newton's rows and set
        assert_exact(qp, z, duals)
        handed += 1
    assert handed >= 3


def test_a_singular_hessian_is_left_to_daqp(newton_at_any_size, rng):
    qp = random_qp(rng)
    P = qp.P.copy()
    P[0, :] = P[:, 0] = 0.0  # z_0 has no cost: P is only semidefinite
    semi = CondensedQP(
        P=P, q=qp.q, G=qp.G, h=qp.h, A=None, b=None, lb=qp.lb, ub=qp.ub, n_du=qp.n,
        n_slack=0, scale=qp.scale,
    )  # fmt: skip
    answer, start, spent = solve_newton(semi)
    assert answer is None and start is None and spent == 0
    z, status, _, _, method = solve_cold(semi, "daqp")
    assert (status, method) == ("solved", "daqp")
    z_ref, status_ref, _, _ = solve_exact_dual(semi, "daqp")
    assert status_ref == "solved"
    np.testing.assert_allclose(z, z_ref, rtol=0, atol=1e-9)


def test_an_infeasible_qp_is_not_solved_by_the_cold_route(newton_at_any_size, rng):
    bad = infeasible_qp(rng)  # z_0 <= -0.5 and -z_0 <= -0.5
    answer, _, _ = solve_newton(bad)
    assert answer is None
    _, status, _, _, _ = solve_cold(bad, "daqp")
    assert status != "solved"
    res = QPSolver(fallback=("daqp",), cold_start="daqp").solve(bad)
    assert not res.success


def test_only_large_qps_with_daqp_take_the_newton_iterations(rng):
    qp = many_rows_qp(rng, n=20, m=300)
    assert qp.G.size < exact.NEWTON_MIN_SIZE and not newton_applies(qp, "daqp")
    big = many_rows_qp(rng, n=160, m=600)
    assert big.G.size >= exact.NEWTON_MIN_SIZE
    assert newton_applies(big, "daqp") and not newton_applies(big, "quadprog")


def test_paper_controller_cold_steps_at_np_80_equal_quadprog_and_proxqp_follows():
    """At Np = Nc = 80 (G of 560 × 162) the first step and the step after reset() are answered
    on the cold route (Newton or DAQP), with first moves equal to quadprog's on the same QP, and
    ProxQP answers the next steps from the seed."""
    sc = PaperScenario()
    x0, u0 = sc.initial_condition()
    ctrl = sc.controller(80)
    captured = []
    real = ctrl.solver.solve
    ctrl.solver.solve = lambda qp: captured.append((qp, real(qp))) or captured[-1][1]
    assert ctrl.builder._G0.size >= exact.NEWTON_MIN_SIZE
    from auvlab.simulate import simulate_closed_loop

    res = simulate_closed_loop(ctrl, x0, u0, 5.0, substeps=sc.substeps)
    ctrl.reset()
    x_mid, u_mid = res.x[:, 10], res.u[:, 9]
    _, info_reset = ctrl.step(x_mid, u_mid)
    infos = [*res.info, info_reset]
    assert all(i.success for i in infos)
    cold = [0, len(infos) - 1]
    assert [infos[k].qp_route for k in cold] == ["cold_start", "cold_start"]
    assert {infos[k].qp_solver for k in cold} <= {"newton", "daqp"}
    assert all(i.qp_route == "proxsuite" for i in infos[1:-1])
    rate = ctrl.builder.scale_u
    for k in cold:
        qp, r = captured[k]
        z_q, status, _, _ = solve_exact_dual(qp, "quadprog")
        assert status == "solved"
        assert np.max(np.abs(r.du[:2] - z_q[:2] * qp.scale[:2]) / rate) <= 1e-8


def test_a_chain_of_rows_giving_way_one_at_a_time_is_left_to_daqp_early():
    """On the paper's first QP at Np = Nc = 160 the propeller's input rows leave the guess one
    per iteration (52 iterations to converge): the iterations stop after two such trades and
    DAQP, started from their last active set, gives quadprog's answer."""
    from test_screened_daqp import _paper_first_qp

    qp = _paper_first_qp(160)
    assert newton_applies(qp, "daqp")
    guess = exact._newton(qp, 60)
    assert guess is not None
    _, _, _, converged, iters = guess
    assert not converged and iters == 4
    z, status, duals, _, method = solve_cold(qp, "daqp")
    assert (status, method) == ("solved", "daqp")
    z_q, status_q, _, _ = solve_exact_dual(qp, "quadprog")
    assert status_q == "solved"
    assert np.max(np.abs(z - z_q)) <= 1e-7
    lam_in, lam_box = duals
    scale = 1.0 + float(np.abs(qp.q).max())
    ub = np.where(np.isfinite(qp.ub), qp.ub, 1e30)  # the slack's upper bound is infinite
    bounded = dataclasses.replace(qp, ub=ub)
    for name, value in kkt_residuals(bounded, z, lam_in, lam_box).items():
        assert value <= 1e-7 * scale, name
