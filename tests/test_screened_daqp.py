"""DAQP on screened rows (``solve_exact_dual(..., screen=True)``): the cold route at long horizons.

The rows are brought in only when the answer violates them; the result must be the full QP's
minimizer. Checked against independent solvers (qpsolvers' DAQP on every row, quadprog,
Clarabel), against the KKT conditions of the full QP with the returned multipliers, on QPs
whose first screen misses active rows (several rounds), with the round cap reached, on an
infeasible QP, and on the paper's cold first step at Np = 80.
"""

from __future__ import annotations

import numpy as np
import pytest

from auvlab.mpc import CondensedQP, QPSolver
from auvlab.mpc.solvers import exact
from auvlab.mpc.solvers.exact import SCREEN_MIN_SIZE, solve_exact_dual


def many_rows_qp(rng, n=20, m=300, spread=1.0):
    """A strictly convex QP with box bounds and many rows, a few of them active.

    ``spread`` scales the linear term: large values push the unconstrained minimizer far out,
    so the rows violated there are not the ones active at the solution.
    """
    M = rng.standard_normal((n, n))
    P = M @ M.T + 0.5 * np.eye(n)
    q = rng.standard_normal(n) * 10.0 * spread
    G = rng.standard_normal((m, n))
    h = rng.uniform(1.0, 3.0, m)
    return CondensedQP(
        P=P, q=q, G=G, h=h, A=None, b=None, lb=-np.ones(n), ub=np.ones(n), n_du=n,
        n_slack=0, scale=np.ones(n),
    )  # fmt: skip


def kkt_residuals(qp, z, lam_in, lam_box):
    """Stationarity, primal and dual feasibility and complementarity of the full QP."""
    stat = qp.P @ z + qp.q + qp.G.T @ lam_in + lam_box
    rows = qp.G @ z - qp.h
    up, lo = np.maximum(lam_box, 0.0), np.maximum(-lam_box, 0.0)
    return {
        "stationarity": float(np.abs(stat).max()),
        "row violation": float(max(rows.max(), 0.0)),
        "bound violation": float(max((z - qp.ub).max(), (qp.lb - z).max(), 0.0)),
        "negative row multiplier": float(max(-lam_in.min(), 0.0)),
        "row complementarity": float(np.abs(lam_in * rows).max()),
        "bound complementarity": float(
            max(np.abs(up * (qp.ub - z)).max(), np.abs(lo * (z - qp.lb)).max())
        ),
    }


def counting(monkeypatch):
    """Record the rows DAQP is given at each call of the screened solve."""
    calls: list[int] = []
    real = exact._daqp

    def spy(qp, rows, h, b, working=None):
        calls.append(rows.shape[0])
        return real(qp, rows, h, b, working)

    monkeypatch.setattr(exact, "_daqp", spy)
    return calls


@pytest.mark.parametrize("spread", [0.3, 1.0, 3.0])
def test_screened_daqp_equals_three_independent_solvers_and_the_full_kkt(rng, spread):
    for _ in range(5):
        qp = many_rows_qp(rng, spread=spread)
        z, status, duals, iters = solve_exact_dual(qp, "daqp", screen=True)
        assert status == "solved" and duals is not None and iters > 0
        for name in ("daqp", "quadprog", "clarabel"):  # qpsolvers: every row at once
            ref = QPSolver(name).solve(qp)
            assert ref.success, name
            assert np.max(np.abs(z - ref.z)) <= 1e-7, name
        scale = 1.0 + np.abs(qp.q).max()
        for what, value in kkt_residuals(qp, z, *duals).items():
            assert value <= 1e-8 * scale, (what, value)


def test_screened_multipliers_equal_the_unscreened_ones(rng):
    qp = many_rows_qp(rng, spread=2.0)
    zs, _, (li_s, lb_s), _ = solve_exact_dual(qp, "daqp", screen=True)
    zf, _, (li_f, lb_f), _ = solve_exact_dual(qp, "daqp", screen=False)
    assert (li_f > 0).sum() + (lb_f != 0).sum() >= 3  # active rows and bounds
    np.testing.assert_allclose(zs, zf, rtol=0, atol=1e-10)
    scale = 1.0 + np.abs(li_f).max() + np.abs(lb_f).max()
    np.testing.assert_allclose(li_s, li_f, rtol=0, atol=1e-8 * scale)
    np.testing.assert_allclose(lb_s, lb_f, rtol=0, atol=1e-8 * scale)


def test_rows_missed_by_the_first_screen_are_added_in_later_rounds(rng, monkeypatch):
    """A QP whose unconstrained minimizer violates none of the rows active at the solution."""
    n = 6
    P = np.eye(n)
    q = np.zeros(n)
    q[0] = -10.0  # unconstrained minimizer (10, 0, ...), clipped to (1, 0, ...)
    G = np.vstack([rng.standard_normal((200, n)) * 0.01, [[1.0, 1.0, 0, 0, 0, 0]]])
    h = np.concatenate([np.ones(200), [0.5]])  # last row: z0 + z1 <= 0.5, violated at (1, 0)
    G = np.vstack([G, [[0.0, -1.0, 0, 0, 0, 0]]])  # and z1 >= -0.2: active only after round 1
    h = np.concatenate([h, [0.2]])
    qp = CondensedQP(
        P=P, q=q, G=G, h=h, A=None, b=None, lb=-np.ones(n), ub=np.ones(n), n_du=n,
        n_slack=0, scale=np.ones(n),
    )  # fmt: skip
    calls = counting(monkeypatch)
    z, status, (lam_in, _), _ = solve_exact_dual(qp, "daqp", screen=True)
    assert status == "solved"
    assert len(calls) >= 2 and calls[0] < calls[-1] < G.shape[0]  # grew, never needed all
    np.testing.assert_allclose(z[:2], [0.7, -0.2], atol=1e-10)
    assert lam_in[-1] > 0 and lam_in[-2] > 0  # both rows active, with multipliers
    ref = QPSolver("clarabel").solve(qp)
    assert np.max(np.abs(z - ref.z)) <= 1e-7


def test_round_cap_brings_every_row_in(rng, monkeypatch):
    monkeypatch.setattr(exact, "_SCREEN_ROUNDS", 1)
    calls = counting(monkeypatch)
    capped = 0
    for _ in range(10):
        qp = many_rows_qp(rng, spread=3.0)
        calls.clear()
        z, status, _, _ = solve_exact_dual(qp, "daqp", screen=True)
        assert status == "solved" and len(calls) <= 2
        if len(calls) == 2:
            assert calls[1] == qp.G.shape[0]
            capped += 1
        ref = QPSolver("quadprog").solve(qp)
        assert np.max(np.abs(z - ref.z)) <= 1e-7
    assert capped >= 1  # the cap was reached (the first screen missed rows)


def test_infeasible_rows_fail_screened_or_not(rng):
    qp = many_rows_qp(rng)
    G = np.vstack([qp.G, [np.eye(qp.n)[0]], [-np.eye(qp.n)[0]]])
    h = np.concatenate([qp.h, [-0.5, -0.5]])  # z_0 <= -0.5 and z_0 >= 0.5: empty
    bad = CondensedQP(
        P=qp.P, q=qp.q, G=G, h=h, A=None, b=None, lb=qp.lb, ub=qp.ub, n_du=qp.n,
        n_slack=0, scale=qp.scale,
    )  # fmt: skip
    for screen in (True, False):
        z, status, duals, _ = solve_exact_dual(bad, "daqp", screen=screen)
        assert (z, status, duals) == (None, "failed", None)


def test_screening_is_the_default_from_its_size_only(rng, monkeypatch):
    calls = counting(monkeypatch)
    small = many_rows_qp(rng, n=10, m=50)
    assert small.G.size < SCREEN_MIN_SIZE
    solve_exact_dual(small, "daqp")
    assert calls == [50]  # every row, once
    big = many_rows_qp(rng, n=40, m=SCREEN_MIN_SIZE // 40 + 10)
    calls.clear()
    solve_exact_dual(big, "daqp")
    assert calls and calls[0] < big.G.shape[0]


def test_paper_cold_first_step_at_np_80_is_screened_and_equals_quadprog(monkeypatch):
    from auvlab.paper import PaperScenario

    # DAQP's screened route alone (the active-set Newton iterations that come first on a QP of
    # this size: tests/test_newton_cold_start.py)
    monkeypatch.setattr(exact, "NEWTON_MIN_SIZE", np.inf)
    sc = PaperScenario()
    x, u = sc.initial_condition()
    mpc = sc.controller(80)
    captured = []
    real = mpc.solver.solve
    mpc.solver.solve = lambda qp: captured.append(qp) or real(qp)
    calls = counting(monkeypatch)
    u_new, info = mpc.step(x, u)
    assert (info.qp_route, info.qp_solver) == ("cold_start", "daqp")
    qp = captured[0]
    assert calls and calls[0] < qp.G.shape[0]  # screened
    z_q, status, _, _ = solve_exact_dual(qp, "quadprog")
    assert status == "solved"
    # the applied moves, in units of the per-step rate limit (z is ΔU scaled by it)
    move = (u_new - u)[list(mpc.input_indices)] / qp.scale[:2]
    assert np.max(np.abs(move - z_q[:2])) <= 1e-6
    assert np.max(np.abs(move - QPSolver("daqp").solve(qp).z[:2])) <= 1e-6


def _paper_first_qp(Np):
    from auvlab.paper import PaperScenario

    sc = PaperScenario()
    x, u = sc.initial_condition()
    mpc = sc.controller(Np)
    captured = []
    real = mpc.solver.solve
    mpc.solver.solve = lambda qp: captured.append(qp) or real(qp)
    mpc.step(x, u)
    return captured[0]


def test_later_rounds_start_from_the_last_working_set(rng, monkeypatch):
    """Hot rounds (each from the working set the round before ended with) give the answer and
    the multipliers of cold rounds (each from an empty working set) with fewer iterations in
    all, on the paper's cold first QP at Np = 160 (two rounds) and random QPs of several."""
    calls = counting(monkeypatch)
    qps = [_paper_first_qp(160)] + [many_rows_qp(rng, spread=3.0) for _ in range(6)]
    several = total_h = total_c = paper_rounds = 0
    for qp in qps:
        calls.clear()
        z_h, st_h, (li_h, lb_h), it_h = solve_exact_dual(qp, "daqp", screen=True)
        rounds = len(calls)
        monkeypatch.setattr(exact, "_HOT_ROUNDS", False)
        z_c, st_c, (li_c, lb_c), it_c = solve_exact_dual(qp, "daqp", screen=True)
        monkeypatch.setattr(exact, "_HOT_ROUNDS", True)
        assert st_h == st_c == "solved"
        np.testing.assert_allclose(z_h, z_c, rtol=0, atol=1e-10)
        scale = 1.0 + np.abs(li_c).max() + np.abs(lb_c).max()
        np.testing.assert_allclose(li_h, li_c, rtol=0, atol=1e-8 * scale)
        np.testing.assert_allclose(lb_h, lb_c, rtol=0, atol=1e-8 * scale)
        if rounds >= 2:
            several += 1
            total_h, total_c = total_h + it_h, total_c + it_c
            if qp is qps[0]:  # the paper's QP: the second round nearly done at its start
                assert it_h < 0.8 * it_c
                paper_rounds = rounds
    assert several >= 2 and paper_rounds >= 2
    assert total_h < total_c  # (a random QP may take one more: old constraints leave first)


def test_a_working_set_daqp_refuses_is_retried_from_an_empty_one(rng, monkeypatch):
    """Every bound and row flagged active (more than n: DAQP refuses to start there): the round
    is solved again from an empty working set, and the answer is still the QP's minimizer."""

    def everything(lam, keep, grown, n):
        return np.ones(n + grown.size, dtype=np.intc)

    monkeypatch.setattr(exact, "_working_set", everything)
    calls = counting(monkeypatch)
    for _ in range(10):
        qp = many_rows_qp(rng, spread=3.0)
        calls.clear()
        z, status, _, _ = solve_exact_dual(qp, "daqp", screen=True)
        assert status == "solved"
        ref = QPSolver("quadprog").solve(qp)
        assert np.max(np.abs(z - ref.z)) <= 1e-7
        if len(calls) >= 3:  # a refused round and its retry, after the first round
            break
    else:
        pytest.fail("no random QP needed a second round")
