"""The shifted warm start: each QP of a receding horizon starts from the previous answer moved
one sample (``CondensedQP.shift``, ``QPSolver(shift_warm_start=True)``).

The row map is checked against the model itself: for an LTI model whose state follows the
prediction, the shifted plan makes every continued row exactly as tight as its row one step
later was (the prediction is simulated here, not taken from auvlab). The solver is checked on
what the shift is for (fewer ProxQP iterations on the paper's loop at the same answers) and
on what it must not do (re-solving the same QP, a shift that does not fit).
"""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

from auvlab.exceptions import ConfigurationError
from auvlab.mpc import CondensedQPBuilder
from auvlab.mpc.qp import SampleShift
from auvlab.mpc.solvers import QPSolver
from auvlab.mpc.solvers.exact import solve_exact_dual
from auvlab.mpc.solvers.proxqp import RowForm, _shift_results, shifts


def _simulated_qp(builder, F, G, h, x, up, ref):
    """The builder's QP with X_free and S from a plain simulation of the LTI model."""
    Np, Nc, nu = builder.Np, builder.Nc, builder.nu

    def states(dU: np.ndarray) -> np.ndarray:
        out, xx, u = [], np.array(x, dtype=float), np.array(up, dtype=float)
        for i in range(Np):
            if i < Nc:
                u = u + dU[i]
            xx = F @ xx + G @ u + h
            out.append(xx)
        return np.concatenate(out)

    Xf = states(np.zeros((Nc, nu)))
    cols = [states(np.eye(Nc * nu)[k].reshape(Nc, nu)) - Xf for k in range(Nc * nu)]
    S = np.column_stack(cols)
    return builder.build(X_free=Xf, S=S, reference=np.tile(ref, 1), u_prev=up)


CASES = {
    "inputs and states, Nc < Np": dict(Np=6, Nc=3, soft=False),
    "Nc = Np, soft states": dict(Np=5, Nc=5, soft=True),
    "Nc = 1": dict(Np=4, Nc=1, soft=False),
}


@pytest.mark.parametrize("case", list(CASES))
def test_continued_rows_are_as_tight_as_their_row_one_step_later(case):
    rng = np.random.default_rng(7)
    Np, Nc, soft = CASES[case]["Np"], CASES[case]["Nc"], CASES[case]["soft"]
    nx, nu = 3, 2
    F = 0.9 * np.linalg.qr(rng.standard_normal((nx, nx)))[0]
    G = rng.standard_normal((nx, nu))
    h = 0.1 * rng.standard_normal(nx)
    b = CondensedQPBuilder(
        Np, Nc, Q=np.ones(nx), R=0.1 * np.ones(nu),
        u_min=[-2.0, -np.inf], u_max=[2.0, 3.0], du_min=[-0.5, -0.4], du_max=[0.5, 0.4],
        state_index=[0, 2], x_min=[-5.0, -np.inf], x_max=[5.0, 4.0], soft=soft,
    )  # fmt: skip
    x, up, ref = rng.standard_normal(nx), np.array([0.3, -0.2]), np.zeros(nx)
    qp0 = _simulated_qp(b, F, G, h, x, up, ref)
    assert qp0.shift is b.shift
    z0 = rng.uniform(qp0.lb, np.minimum(qp0.ub, 1.0))  # any plan (and slack)
    dU0 = qp0.delta_u(z0).reshape(Nc, nu)
    x1, up1 = F @ x + G @ (up + dU0[0]) + h, up + dU0[0]  # the state follows the prediction
    qp1 = _simulated_qp(b, F, G, h, x1, up1, ref)
    z1 = b.shift.of_variables(z0)
    r0, r1 = qp0.G @ z0 - qp0.h, qp1.G @ z1 - qp1.h
    cont = b.shift.rows >= 0
    np.testing.assert_allclose(r1[cont], r0[b.shift.rows[cont]], rtol=0, atol=1e-10)
    # what continues nothing: the last move, the rows of the last step (of each part)
    assert np.flatnonzero(b.shift.variables < 0).tolist() == list(range((Nc - 1) * nu, Nc * nu))
    n_u_rows = 3  # finite input bounds per step: u_0 both sides, u_1 above
    n_x_rows = 3  # finite state bounds per step: x_0 both sides, x_2 above
    assert int((~cont).sum()) == n_u_rows + n_x_rows
    # each earlier row is continued once at most, and only by a row of the same kind
    taken = b.shift.rows[cont]
    assert np.unique(taken).size == taken.size
    m_u = n_u_rows * Nc
    assert ((np.flatnonzero(cont) < m_u) == (taken < m_u)).all()
    if soft:  # the slacks continue themselves
        assert (b.shift.variables[Nc * nu :] == np.arange(Nc * nu, qp0.n)).all()


def _two_sided_workspace(rng):
    """A fake ProxQP workspace with results over a two-sided form: 3 pairs and 2 single rows."""
    G = rng.standard_normal((5, 4))
    G = np.vstack([G[:3], G[3:], -G[:3]])  # rows 5, 6, 7 pair with 0, 1, 2
    form = RowForm.of(G)
    assert form.pairs == 3
    y = rng.standard_normal(form.keep.size)  # signed: upper (> 0) or lower (< 0) side
    box = rng.standard_normal(4)
    ws = SimpleNamespace(results=SimpleNamespace(x=rng.standard_normal(4), z=np.r_[y, box]))
    return form, ws


def test_the_shifted_results_move_primal_row_and_bound_multipliers():
    rng = np.random.default_rng(3)
    form, ws = _two_sided_workspace(rng)
    x_old, z_old = ws.results.x.copy(), ws.results.z.copy()
    k = form.keep.size
    # pairs (0, 5), (1, 6), (2, 7) and single rows 3, 4, as a builder's bounds move: each pair
    # from the pair one step later, the last pair and single row from nothing
    rows = np.array([1, 2, -1, 4, -1, 6, 7, -1])
    shift = SampleShift(np.array([2, 3, -1, 1]), rows, Np=3, Nc=2, nu=2)
    _shift_results(ws, form, shift, 4)
    assert ws.results.x.tolist() == [x_old[2], x_old[3], 0.0, x_old[1]]
    assert ws.results.z[k:].tolist() == [z_old[k + 2], z_old[k + 3], 0.0, z_old[k + 1]]
    lam_old = form.expand(z_old[:k])  # one-sided, >= 0, one side of each pair
    expected = np.where(rows >= 0, lam_old[rows], 0.0)
    np.testing.assert_array_equal(form.expand(ws.results.z[:k]), expected)
    assert expected[[0, 1, 5, 6]].any() and (expected >= 0).all()


def _paper_loop_qps(Np: int, t_final: float):
    from auvlab.paper import PaperScenario
    from auvlab.simulate import simulate_closed_loop

    sc = PaperScenario()
    x0, u0 = sc.initial_condition()
    ctrl = sc.controller(Np)
    qps = []
    real = ctrl.solver.solve
    ctrl.solver.solve = lambda qp: (qps.append(qp), real(qp))[1]
    simulate_closed_loop(ctrl, x0, u0, t_final, substeps=sc.substeps)
    return qps


@pytest.fixture(scope="module")
def loop40():
    return _paper_loop_qps(40, 30.0)


def test_the_shift_saves_iterations_on_the_paper_loop_at_the_same_answers(loop40):
    """The paper's loop at Np = Nc = 40 (120 QPs), solved in order by the controllers' solver
    with and without the shift: the same first moves as DAQP (1e-6 of the rate limit) and fewer
    ProxQP iterations in all (813 against 625 when measured: a quarter fewer)."""
    iters = {}
    for shift in (False, True):
        s = QPSolver(
            max_iter=30, max_iter_in=10, fallback=("daqp", "quadprog"), cold_start="daqp",
            shift_warm_start=shift,
        )  # fmt: skip
        total = 0
        for qp in loop40:
            res = s.solve(qp)
            assert res.success and res.route in ("proxsuite", "cold_start")
            z_exact = solve_exact_dual(qp, "daqp")[0]
            assert np.max(np.abs(res.z[:2] - z_exact[:2])) < 1e-6
            total += res.iterations or 0
        iters[shift] = total
    assert iters[True] < 0.9 * iters[False], iters


def test_the_same_qp_again_starts_from_its_own_answer(loop40, monkeypatch):
    """Solving the same QP object again is not the next sample: no shift (an equal copy is)."""
    from auvlab.mpc.solvers import proxqp

    calls = []
    real = proxqp._shift_results
    monkeypatch.setattr(proxqp, "_shift_results", lambda *a: (calls.append(a[2]), real(*a))[1])
    qp = loop40[60]
    s = QPSolver(cold_start="daqp")
    s.solve(loop40[59])  # the cold route: DAQP seeds the workspace
    s.solve(qp)  # the next sample: shifted
    assert len(calls) == 1 and calls[0] is qp.shift
    again = s.solve(qp)
    assert again.success and len(calls) == 1  # the same QP: from its own answer
    copy = dataclasses.replace(qp)  # another QP object (equal data): taken as the next sample
    assert s.solve(copy).success and len(calls) == 2


def test_without_a_shift_the_warm_start_is_the_previous_answer(loop40):
    """A QP without ``shift`` (built by hand, not by a builder) is warm-started as before."""
    plain = [dataclasses.replace(qp, shift=None) for qp in loop40[:40]]
    a = QPSolver(cold_start="daqp", shift_warm_start=False)
    b = QPSolver(cold_start="daqp")
    for qp in plain:
        ra, rb = a.solve(qp), b.solve(qp)
        assert ra.iterations == rb.iterations
        np.testing.assert_array_equal(ra.z, rb.z)


def test_shift_warm_start_must_be_a_bool_or_auto():
    with pytest.raises(ConfigurationError, match='shift_warm_start: expected True, False or "a'):
        QPSolver(shift_warm_start="yes")


@pytest.mark.parametrize(
    ("Np", "Nc", "auto"),
    [(10, 10, False), (20, 20, False), (30, 30, True), (160, 160, True), (80, 40, True),
     (160, 40, False), (160, 10, False)],
)  # fmt: skip
def test_auto_shifts_long_control_horizons_that_cover_half_the_horizon(Np, Nc, auto):
    b = CondensedQPBuilder(Np, Nc, Q=[1.0], R=[1.0, 1.0], du_min=[-1, -1], du_max=[1, 1])
    assert shifts(b.shift, "auto") is auto
    assert shifts(b.shift, True) and not shifts(b.shift, False)


def test_a_shift_of_another_size_is_not_applied(loop40):
    """A hand-made QP whose ``shift`` does not fit it is solved as without one."""
    n = loop40[0].n
    plain = [dataclasses.replace(qp, shift=None) for qp in loop40[:20]]
    for wrong in (
        SampleShift(np.arange(3), loop40[0].shift.rows, Np=40, Nc=40, nu=2),  # variables
        SampleShift(np.arange(n), np.arange(2), Np=40, Nc=40, nu=2),  # rows
    ):
        odd = [dataclasses.replace(qp, shift=wrong) for qp in loop40[:20]]
        a, b = QPSolver(cold_start="daqp"), QPSolver(cold_start="daqp", shift_warm_start=True)
        for qp_a, qp_b in zip(plain, odd, strict=True):
            ra, rb = a.solve(qp_a), b.solve(qp_b)
            assert rb.success and rb.error is None
            assert ra.iterations == rb.iterations
