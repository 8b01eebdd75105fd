"""Pairs of rows ``G_j = −G_i`` handed to ProxQP as one two-sided row (``proxqp.RowForm``).

The answers are checked against solvers that see the one-sided rows as they are (DAQP, quadprog
and Clarabel through qpsolvers), the multipliers against DAQP's, and the structure against the
QPs the MPC builder makes (its input bounds are such pairs, its soft state rows are not).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from test_cold_start import assert_seed_is_the_solution
from test_cold_start import references as exact  # DAQP, quadprog and Clarabel answers

from auvlab.mpc import CondensedQP, QPSolver
from auvlab.mpc.solvers import proxqp
from auvlab.mpc.solvers.exact import solve_exact_dual
from auvlab.mpc.solvers.proxqp import ProxQP, RowForm
from auvlab.paper import PaperScenario


@pytest.fixture
def pairs_at_any_size(monkeypatch):
    """Two-sided rows for the small QPs of these tests (by default from TWO_SIDED_MIN_SIZE)."""
    monkeypatch.setattr(proxqp, "TWO_SIDED_MIN_SIZE", 0)


def two_sided_qp(rng, n=10, pairs=8, singles=6, width=0.6):
    """A strictly convex QP whose rows are ``pairs`` two-sided ones (as two rows) and singles.

    The pairs are interleaved with the single rows and their lower sides come later, in
    another order, so that nothing depends on where the partner of a row is.
    """
    M = rng.standard_normal((n, n))
    P = M @ M.T + 0.1 * np.eye(n)
    q = 20.0 * rng.standard_normal(n)  # the box and the rows bind
    Gp = rng.standard_normal((pairs, n))
    centre = rng.uniform(-0.3, 0.3, pairs)
    Gs = rng.standard_normal((singles, n))
    order = rng.permutation(pairs)
    G = np.vstack([Gp[: pairs // 2], Gs, Gp[pairs // 2 :], -Gp[order]])
    h = np.concatenate(
        [
            (centre + width)[: pairs // 2],
            rng.uniform(0.2, 1.0, singles),
            (centre + width)[pairs // 2 :],
            -(centre - width)[order],
        ]
    )
    return CondensedQP(
        P=P, q=q, G=G, h=h, A=None, b=None, lb=-np.ones(n), ub=np.ones(n), n_du=n,
        n_slack=0, scale=np.ones(n),
    )  # fmt: skip


def test_row_form_finds_exact_negatives_once_each():
    G = np.array(
        [
            [1.0, 2.0],  # 0: pairs with 3 (the first free negative)
            [0.0, 0.0],  # 1: a zero row pairs with the next zero row (5)
            [1.0, -0.0],  # 2: pairs with 4 (-0.0 and 0.0 alike)
            [-1.0, -2.0],  # 3
            [-1.0, 0.0],  # 4
            [0.0, 0.0],  # 5
            [-1.0, -2.0],  # 6: its negative (0) is taken: one-sided
            [1.0, 2.0 + 1e-15],  # 7: not an exact negative of 3 or 6
        ]
    )
    form = RowForm.of(G)
    assert form.keep.tolist() == [0, 1, 2, 6, 7]
    assert form.partner.tolist() == [3, 5, 4, -1, -1]
    h = np.arange(1.0, 9.0)
    lo, up = form.bounds(h)
    np.testing.assert_array_equal(up, h[[0, 1, 2, 6, 7]])
    np.testing.assert_array_equal(lo, [-4.0, -6.0, -5.0, -np.inf, -np.inf])
    # multipliers there and back: > 0 the upper side (row keep[k]), < 0 the lower (its partner)
    y = np.array([0.5, -2.0, 0.0, 3.0, 0.25])
    lam = form.expand(y)
    np.testing.assert_array_equal(lam, [0.5, 0.0, 0.0, 0.0, 0.0, 2.0, 3.0, 0.25])
    np.testing.assert_array_equal(form.compress(lam), y)
    assert form.holds_for(G)
    broken = G.copy()
    broken[4, 1] = 1e-12
    assert not form.holds_for(broken)
    assert not form.holds_for(G[:-1])


@pytest.mark.parametrize("seed", range(6))
def test_proxqp_on_two_sided_rows_equals_the_one_sided_qp(pairs_at_any_size, seed):
    rng = np.random.default_rng(100 + seed)
    qp = two_sided_qp(rng)
    solver = QPSolver(fallback=None)  # ProxQP's answer or nothing
    res = solver.solve(qp)
    assert res.success and res.route == "proxsuite", res.status
    ws, _form = solver._proxqp._workspaces[solver._proxqp._key(qp)]
    assert ws.model.n_in == qp.G.shape[0] - 8  # eight pairs became eight rows
    for ref in exact(qp):
        np.testing.assert_allclose(res.z, ref, rtol=0, atol=1e-7)
    # active on both sides of the pairs, so that both signs of the multipliers were exercised
    r = qp.G @ res.z - qp.h
    active = np.flatnonzero(r > -1e-7)
    assert active.size >= 2


def test_two_sided_multipliers_equal_daqps_and_polish_certifies_them(pairs_at_any_size, rng):
    for _ in range(20):
        qp = two_sided_qp(rng)
        _, _, (lam_d, _box_d), _ = solve_exact_dual(qp, "daqp")
        if (lam_d[qp.G.shape[0] - 8 :] > 1e-6).any():  # a lower side active
            break
    else:
        pytest.fail("no random QP with an active lower side")
    pq = ProxQP(QPSolver(polish=True))
    _z, status, _, polished = pq.solve(qp)
    assert status == "solved" and polished  # the certificate accepted the expanded multipliers
    ws, form = pq._workspaces[pq._key(qp)]
    lam = form.expand(np.asarray(ws.results.z)[: form.keep.size])
    scale = 1.0 + np.abs(lam_d).max()
    np.testing.assert_allclose(lam, lam_d, rtol=0, atol=1e-5 * scale)


def test_seeded_two_sided_workspace_is_at_the_solution(pairs_at_any_size, rng):
    """The exact multipliers compressed into the two-sided rows (a lower side active, so that
    its sign flips) seed a workspace that is already at the solution."""
    for _ in range(20):
        qp = two_sided_qp(rng)
        z, status, (lam_in, lam_box), _ = solve_exact_dual(qp, "daqp")
        if status == "solved" and (lam_in[qp.G.shape[0] - 8 :] > 1e-6).any():
            break
    else:
        pytest.fail("no random QP with an active lower side")
    assert_seed_is_the_solution(qp, z, lam_in, lam_box)


def test_an_empty_pair_is_infeasible_without_proxqp(pairs_at_any_size, rng):
    qp = two_sided_qp(rng)
    h = qp.h.copy()
    m = h.size
    h[m - 1] = -h[np.flatnonzero((qp.G == -qp.G[m - 1]).all(axis=1))[0]] - 0.5  # l > u
    bad = CondensedQP(
        P=qp.P, q=qp.q, G=qp.G, h=h, A=None, b=None, lb=qp.lb, ub=qp.ub, n_du=qp.n_du,
        n_slack=0, scale=qp.scale,
    )  # fmt: skip
    pq = ProxQP(QPSolver())
    z, status, iters, _ = pq.solve(bad)
    assert (z, status, iters) == (None, "infeasible", 0)
    assert pq.is_fresh(bad)
    res = QPSolver(fallback=("daqp", "quadprog")).solve(bad)
    assert not res.success
    # the next feasible QP of that size is solved again
    res = QPSolver(fallback=None).solve(qp)
    assert res.success


def test_rows_that_stop_pairing_get_a_new_workspace(pairs_at_any_size, rng):
    qp = two_sided_qp(rng)
    solver = QPSolver(fallback=None)
    assert solver.solve(qp).success
    G = qp.G.copy()
    G[-1] *= 1.5  # that row's partner is no longer its negative
    other = CondensedQP(
        P=qp.P, q=qp.q, G=G, h=qp.h, A=None, b=None, lb=qp.lb, ub=qp.ub, n_du=qp.n_du,
        n_slack=0, scale=qp.scale,
    )  # fmt: skip
    res = solver.solve(other)
    assert res.success and res.route == "proxsuite"
    ws, _form = solver._proxqp._workspaces[solver._proxqp._key(other)]
    assert ws.model.n_in == G.shape[0] - 7
    for ref in exact(other):
        np.testing.assert_allclose(res.z, ref, rtol=0, atol=1e-7)


def test_small_qps_keep_their_rows_one_sided(rng):
    qp = two_sided_qp(rng)
    assert qp.G.size < proxqp.TWO_SIDED_MIN_SIZE
    solver = QPSolver(fallback=None)
    res = solver.solve(qp)
    assert res.success
    ws, form = solver._proxqp._workspaces[solver._proxqp._key(qp)]
    assert ws.model.n_in == qp.G.shape[0] and form.pairs == 0
    for ref in exact(qp):
        np.testing.assert_allclose(res.z, ref, rtol=0, atol=1e-7)


def test_the_controllers_input_bounds_reach_proxqp_as_two_sided_rows():
    """On the paper's loop at Np = 40 the input-bound rows (upper, then lower, at every move)
    pair up and the soft state rows do not: ProxQP holds m − (input rows)/2 rows, and the first
    moves equal quadprog's on the one-sided QP."""
    from auvlab.simulate import simulate_closed_loop

    sc = PaperScenario()
    ctrl = sc.controller(40)
    x0, u0 = sc.initial_condition()
    captured = []  # (qp, result) of every step
    real = ctrl.solver.solve
    ctrl.solver.solve = lambda qp: captured.append((qp, real(qp))) or captured[-1][1]
    res = simulate_closed_loop(ctrl, x0, u0, 10.0, substeps=sc.substeps)  # 40 steps
    assert len(captured) == 40 and all(i.success for i in res.info)
    qp, _ = captured[-1]
    assert qp.G.size >= proxqp.TWO_SIDED_MIN_SIZE
    m_u = ctrl.builder._m_u
    ws, form = ctrl.solver._proxqp._workspaces[ctrl.solver._proxqp._key(qp)]
    assert ws.model.n_in == qp.G.shape[0] - m_u // 2
    assert (form.partner >= 0).sum() == m_u // 2
    routes = [r.route for _, r in captured]
    assert routes.count("proxsuite") >= 35
    rate = ctrl.builder.scale_u
    for qp, r in captured:
        ref = QPSolver("quadprog").solve(qp)
        assert ref.success
        first = slice(0, ctrl.nu)
        assert np.max(np.abs(r.du[first] - ref.du[first]) / rate) <= 1e-6


def _counting_row_form(monkeypatch):
    """Count the calls of RowForm.of (pairing a QP's rows from scratch)."""
    calls = []
    real = RowForm.of.__func__

    def counted(cls, G):
        calls.append(G.shape)
        return real(cls, G)

    monkeypatch.setattr(RowForm, "of", classmethod(counted))
    return calls


def test_a_form_is_kept_by_reset_only_while_the_rows_still_pair(
    pairs_at_any_size, monkeypatch, rng
):
    """After reset() a new workspace takes the form found before if its QP's rows still pair
    as they did (no new pairing), else pairs them again; the answers are the exact ones."""
    calls = _counting_row_form(monkeypatch)
    qp = two_sided_qp(rng)
    solver = QPSolver(fallback=None)
    assert solver.solve(qp).success and len(calls) == 1
    solver.reset()
    moved = dataclasses.replace(qp, q=qp.q + 3.0, h=qp.h + 0.05)  # same rows, another QP
    res = solver.solve(moved)
    assert res.success and len(calls) == 1  # the kept form, checked
    for ref in exact(moved):
        np.testing.assert_allclose(res.z, ref, rtol=0, atol=1e-7)
    solver.reset()
    G = qp.G.copy()
    G[-1] *= 1.5  # that row's partner is no longer its negative
    other = dataclasses.replace(qp, G=G)
    res = solver.solve(other)
    assert res.success and len(calls) == 2  # paired again: one pair fewer
    ws, form = solver._proxqp._workspaces[solver._proxqp._key(other)]
    assert ws.model.n_in == G.shape[0] - 7 and form.pairs == 7
    for ref in exact(other):
        np.testing.assert_allclose(res.z, ref, rtol=0, atol=1e-7)


@pytest.mark.parametrize("soft", [True, False], ids=["soft state bounds", "hard state bounds"])
def test_a_controller_pairs_its_rows_when_it_is_built(monkeypatch, soft):
    """The first step of a controller above TWO_SIDED_MIN_SIZE does not pair rows (done when
    it was built, from its constant rows) and gives the exact first move; with hard state
    bounds (rows that are zero in the constant part) the first QP is paired on its own rows."""
    sc = PaperScenario(soft_state_bounds=soft)
    x0, u0 = sc.initial_condition()
    calls = _counting_row_form(monkeypatch)
    ctrl = sc.controller(40)
    assert ctrl.builder._G0.size >= proxqp.TWO_SIDED_MIN_SIZE
    assert len(calls) == 1  # when it was built
    u, info = ctrl.step(x0, u0)
    assert info.success
    assert len(calls) == (1 if soft else 2), calls
    _, info2 = ctrl.step(x0, u)
    assert info2.success and info2.qp_route == "proxsuite"
    assert len(calls) == (1 if soft else 2)
    _, form = ctrl.solver._proxqp._workspaces[(ctrl.builder.n, 0, ctrl.builder._G0.shape[0])]
    m_u = ctrl.builder._m_u
    if soft:  # the input rows pair, the soft state rows cannot
        assert form.pairs == m_u // 2
    else:  # the hard state rows are two-sided too
        assert form.pairs > m_u // 2
    ref, _ = sc.controller(40, solver="daqp").step(x0, u0)
    rate = ctrl.builder.scale_u
    assert np.max(np.abs((u - ref)[ctrl.input_indices]) / rate) <= 1e-6
