"""The exact cold-start route: DAQP answers a QP without a warm ProxQP workspace and seeds it.

Checked against independent solvers (DAQP alone, quadprog, Clarabel through qpsolvers): the
answers of the cold route and of the seeded ProxQP that follows, on random QPs (box and rows
active, degenerate rows, an infeasible QP, after a failure) and on the paper's closed loop.
"""

from __future__ import annotations

import numpy as np
import pytest

from auvlab.mpc import CondensedQP, QPSolver
from auvlab.mpc.solvers.exact import solve_exact_dual
from auvlab.mpc.solvers.proxqp import ProxQP


def random_qp(rng, n=12, m=20, active=True, duplicate=False):
    """A strictly convex QP with box bounds and one-sided rows, many of them active."""
    M = rng.standard_normal((n, n))
    P = M @ M.T + 0.1 * np.eye(n)
    q = rng.standard_normal(n) * (20.0 if active else 0.1)  # large q: the box binds
    G = rng.standard_normal((m, n))
    h = rng.uniform(0.2, 1.0, m)
    if duplicate:  # a repeated row: degenerate active sets (many multiplier splits)
        G = np.vstack([G, G[:3]])
        h = np.concatenate([h, h[:3]])
    return CondensedQP(
        P=P, q=q, G=G, h=h, A=None, b=None, lb=-np.ones(n), ub=np.ones(n), n_du=n,
        n_slack=0, scale=np.ones(n),
    )  # fmt: skip


def perturbed(qp, rng, size=0.02):
    """The next sample's QP: the same structure, data moved a little."""
    return CondensedQP(
        P=qp.P, q=qp.q + size * rng.standard_normal(qp.n), G=qp.G,
        h=qp.h + size * rng.uniform(0.0, 1.0, qp.h.size), A=None, b=None, lb=qp.lb, ub=qp.ub,
        n_du=qp.n_du, n_slack=0, scale=qp.scale,
    )  # fmt: skip


def references(qp):
    """The same QP by DAQP, quadprog and Clarabel (qpsolvers): every one must agree."""
    out = []
    for name in ("daqp", "quadprog", "clarabel"):
        res = QPSolver(name).solve(qp)
        assert res.success, name
        out.append(res.z)
    return out


def controllers_solver():
    return QPSolver(max_iter=30, max_iter_in=10, fallback=("daqp", "quadprog"), cold_start="daqp")


@pytest.mark.parametrize("duplicate", [False, True])
def test_cold_route_then_seeded_proxqp_agree_with_three_exact_solvers(rng, duplicate):
    solver = controllers_solver()
    qp = random_qp(rng, duplicate=duplicate)
    first = solver.solve(qp)
    assert (first.success, first.route, first.solver) == (True, "cold_start", "daqp")
    n_proxsuite = 0
    for _ in range(15):
        qp = perturbed(qp, rng)
        res = solver.solve(qp)
        assert res.success, res.status
        n_proxsuite += res.route == "proxsuite"
        for ref in references(qp):
            assert np.max(np.abs(res.z - ref)) <= 1e-6
    assert n_proxsuite >= 12  # after the cold QP, ProxQP answers (warm from the seed)


def assert_seed_is_the_solution(qp, z, lam_in, lam_box):
    """A workspace seeded with (z, multipliers), updated with the same QP and solved, stops
    after at most one iteration at z."""
    pq = ProxQP(QPSolver())
    pq.seed(qp, z, lam_in, lam_box)
    ws, form = pq._workspaces[pq._key(qp)]
    C, lo, up = pq._rows(qp, form)
    ws.update(qp.P, qp.q, None, None, C, lo, up, qp.lb, qp.ub, update_preconditioner=False)
    ws.solve()
    assert ws.results.info.status.name == "PROXQP_SOLVED"
    assert ws.results.info.iter <= 1
    np.testing.assert_allclose(np.asarray(ws.results.x), z, rtol=0, atol=1e-9)


def test_seeded_workspace_is_at_the_solution_of_its_qp(rng):
    """Seeding with DAQP's primal and multipliers (ProxQP's sign convention) leaves nothing to
    do: ProxQP, solving the same QP from the seed, stops after at most one iteration."""
    qp = random_qp(rng)
    z, status, duals, _ = solve_exact_dual(qp, "daqp")
    assert status == "solved" and duals is not None
    lam_in, lam_box = duals
    assert (lam_box != 0).sum() + (lam_in != 0).sum() >= 3  # a QP with active constraints
    assert_seed_is_the_solution(qp, z, lam_in, lam_box)
    # and a cold ProxQP on the same QP needs many more
    cold = ProxQP(QPSolver(warm_start=False))
    cold.solve(qp)
    ws_c, _ = cold._workspaces[cold._key(qp)]
    assert ws_c.results.info.iter > 3


def test_quadprog_multipliers_equal_daqps(rng):
    qp = random_qp(rng)
    zd, _, (li_d, lb_d), _ = solve_exact_dual(qp, "daqp")
    zq, _, (li_q, lb_q), _ = solve_exact_dual(qp, "quadprog")
    np.testing.assert_allclose(zq, zd, rtol=0, atol=1e-8)
    scale = 1.0 + np.abs(lb_d).max() + np.abs(li_d).max()
    np.testing.assert_allclose(li_q, li_d, rtol=0, atol=1e-7 * scale)
    np.testing.assert_allclose(lb_q, lb_d, rtol=0, atol=1e-7 * scale)


def infeasible_qp(rng):
    """A 4-variable QP whose two rows z_0 <= -0.5 and -z_0 <= -0.5 no z satisfies."""
    qp = random_qp(rng, n=4, m=2)
    G = np.vstack([np.eye(4)[:1], -np.eye(4)[:1]])
    bad = CondensedQP(
        P=qp.P, q=qp.q, G=G, h=np.array([-0.5, -0.5]), A=None, b=None, lb=qp.lb, ub=qp.ub,
        n_du=4, n_slack=0, scale=qp.scale,
    )  # fmt: skip
    return bad


def test_infeasible_qp_fails_on_every_route_and_the_next_feasible_one_is_cold(rng):
    solver = controllers_solver()
    bad = infeasible_qp(rng)
    qp, G = bad, bad.G
    res = solver.solve(bad)
    assert not res.success and res.route == "proxsuite"  # the cold route failed, then ProxQP
    good = CondensedQP(
        P=qp.P, q=qp.q, G=G, h=np.array([0.5, 0.5]), A=None, b=None, lb=qp.lb, ub=qp.ub,
        n_du=4, n_slack=0, scale=qp.scale,
    )  # fmt: skip
    res = solver.solve(good)  # same size, no workspace left after the failure: the cold route
    assert (res.success, res.route) == (True, "cold_start")
    for ref in references(good):
        assert np.max(np.abs(res.z - ref)) <= 1e-6


def test_after_a_proxqp_failure_the_next_qp_takes_the_cold_route_then_proxqp_is_warm(rng):
    """ProxQP stops (1 × 1 iterations from the first seed) and DAQP's fallback answers; the
    failure dropped the workspace, so the next QP takes the cold route (DAQP, seeding a workspace
    made with the larger budget set meanwhile), and the ones after are ProxQP's, warm, exact."""
    solver = QPSolver(max_iter=1, max_iter_in=1, fallback=("daqp",), cold_start="daqp")
    qp = random_qp(rng)
    assert solver.solve(qp).route == "cold_start"
    solver.max_iter, solver.max_iter_in = 30, 10  # read by the next workspace made
    far = CondensedQP(
        P=qp.P, q=-qp.q, G=qp.G, h=qp.h, A=None, b=None, lb=qp.lb, ub=qp.ub, n_du=qp.n_du,
        n_slack=0, scale=qp.scale,
    )  # fmt: skip
    res = solver.solve(far)
    assert (res.success, res.route, res.primary_status) == (True, "fallback", "max_iter")
    routes = []
    for _ in range(6):
        far = perturbed(far, rng)
        res = solver.solve(far)
        routes.append(res.route)
        assert res.success
        assert res.iterations <= 100  # DAQP, or ProxQP warm from the seed: never its cold path
        for ref in references(far):
            assert np.max(np.abs(res.z - ref)) <= 1e-6
    assert routes == ["cold_start"] + ["proxsuite"] * 5


def test_reset_brings_back_the_cold_route(rng):
    solver = controllers_solver()
    qp = random_qp(rng)
    assert solver.solve(qp).route == "cold_start"
    assert solver.solve(perturbed(qp, rng)).route == "proxsuite"
    solver.reset()
    res = solver.solve(qp)
    assert res.route == "cold_start"
    np.testing.assert_allclose(res.z, QPSolver("daqp").solve(qp).z, rtol=0, atol=1e-12)


def test_without_cold_start_or_warm_start_proxqp_answers_the_first_qp(rng):
    qp = random_qp(rng)
    assert QPSolver().solve(qp).route == "proxsuite"
    assert QPSolver(warm_start=False, cold_start="daqp").solve(qp).route == "proxsuite"


def test_bad_cold_start_name_is_refused():
    from auvlab.exceptions import ConfigurationError

    with pytest.raises(ConfigurationError, match="cold_start"):
        QPSolver(cold_start="osqp")


@pytest.mark.parametrize("Np", [10, 40])
def test_paper_loop_first_step_cold_then_proxsuite_moves_equal_daqps(Np):
    """The paper's loop: the first QP by the cold route, almost every other one by ProxQP, and
    every first move within 1e-6 of the rate limit of DAQP's (at Np = 10 the first answer from
    the seeded workspace was 1.5e-6 off before it was polished); after a reset mid-run the cold
    route again, still exact."""
    from threadpoolctl import threadpool_limits

    from auvlab.paper import PaperScenario
    from auvlab.simulate import simulate_closed_loop

    sc = PaperScenario()
    ctrl = sc.controller(Np)
    log = []
    real = ctrl.solver.solve

    def recording(qp):
        res = real(qp)
        log.append((qp, res))
        return res

    ctrl.solver.solve = recording
    x0, u0 = sc.initial_condition()
    with threadpool_limits(1):
        res = simulate_closed_loop(ctrl, x0, u0, 5.0, substeps=sc.substeps)
        ctrl.reset()
        res2 = simulate_closed_loop(ctrl, res.x[:, -1], res.u[:, -1], 2.0, substeps=sc.substeps)
    routes = [i.qp_route for i in res.info]
    assert routes[0] == "cold_start" and res2.info[0].qp_route == "cold_start"
    assert routes.count("proxsuite") >= 0.9 * len(routes)
    daqp = QPSolver("daqp")
    for qp, r in log:
        assert r.success
        assert np.max(np.abs(r.z[:2] - daqp.solve(qp).z[:2])) <= 1e-6
