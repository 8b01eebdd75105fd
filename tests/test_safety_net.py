"""Fault injection: every way a QP solve or the DARE can go wrong ends in the documented chain.

The chain (:mod:`auvlab.mpc.horizon`): inside :class:`~auvlab.mpc.solvers.QPSolver`, ProxQP, then
the exact backends DAQP and quadprog; in the controller, the shifted previous plan, then hold
u_{k−1}. Each test breaks one link on purpose (a NaN or wrong-length "solved" answer, an
exception from ProxSuite, from the fallback backends, from the solver object, a RuntimeError from
the DARE) and checks that the step still returns a finite input within the hard limits, that
the step info says what happened, and that nothing raises.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest
import scipy.linalg

import auvlab as auv
from auvlab.mpc import LinearMPC, QPSolver, build_condensed_qp
from auvlab.mpc.solvers import exact as exact_module
from auvlab.mpc.solvers import proxqp as proxqp_module

X0, U0 = auv.trim(speed=1.0, depth=10.0)
N_I, S_I = auv.InputIdx.N, auv.InputIdx.DELTA_S
N_RATE = 40.0 * 0.25  # RPM per step
S_RATE = math.radians(4.0) * 0.25
S_MAX = 0.5


def mpc(**kw):
    args = dict(
        Np=5,
        Q={"u": 400.0, "theta": 400.0, "q": 400.0},
        R={"n": 0.01, "delta_s": 300.0},
        x_ref=auv.state_vector(u=1.2, z=10.0),  # faster than trim: the plan moves the propeller
        input_bounds={"n": (0.0, 1800.0), "delta_s": (-S_MAX, S_MAX)},
        rate_bounds_per_s={"n": 40.0, "delta_s": math.radians(4.0)},
    )
    args.update(kw)
    return auv.MPCController(**args)


def assert_within_limits(u, u_prev):
    assert np.all(np.isfinite(u))
    assert 0.0 <= u[N_I] <= 1800.0 and abs(u[S_I]) <= S_MAX
    assert abs(u[N_I] - u_prev[N_I]) <= N_RATE * (1 + 1e-9)
    assert abs(u[S_I] - u_prev[S_I]) <= S_RATE * (1 + 1e-9)
    others = [i for i in range(5) if i not in (N_I, S_I)]
    np.testing.assert_array_equal(u[others], u_prev[others])


def broken_answer(real_solve, **changes):
    """A solve that returns the real result with ``changes`` (e.g. du=NaN), still "solved"."""

    def solve(qp):
        res = real_solve(qp)
        return replace(res, **{k: (v(res) if callable(v) else v) for k, v in changes.items()})

    return solve


def raising(exc):
    def solve(*args, **kwargs):
        raise exc

    return solve


FAULTS = {
    "nan-moves": lambda real: broken_answer(real, du=lambda r: np.full_like(r.du, np.nan)),
    "one-nan-move": lambda real: broken_answer(real, du=lambda r: np.r_[np.nan, r.du[1:]]),
    "inf-move": lambda real: broken_answer(real, du=lambda r: np.r_[r.du[:-1], np.inf]),
    "short-answer": lambda real: broken_answer(real, du=lambda r: r.du[:-1]),
    "long-answer": lambda real: broken_answer(real, du=lambda r: np.r_[r.du, 0.0]),
    "2d-answer": lambda real: broken_answer(real, du=lambda r: r.du[:, None]),
    "text-answer": lambda real: broken_answer(real, du="abc"),
    "none-answer": lambda real: broken_answer(real, du=None),
    "nan-slack": lambda real: broken_answer(real, slack=np.nan),
    "raises-runtime": lambda real: raising(RuntimeError("ProxQP: internal error")),
    "raises-value": lambda real: raising(ValueError("bad data")),
    "raises-memory": lambda real: raising(MemoryError()),
    "raises-auvlab": lambda real: raising(auv.SolverError("gave up")),
    "returns-none": lambda real: lambda qp: None,
}
STATUS = {"raises-runtime": "error", "raises-value": "error", "raises-memory": "error"}
STATUS.update({"raises-auvlab": "error", "returns-none": "invalid_answer"})


@pytest.mark.parametrize("fault", list(FAULTS))
def test_bad_solver_answer_at_the_first_step_holds(fault, monkeypatch):
    ctrl = mpc()
    monkeypatch.setattr(ctrl.horizon.solver, "solve", FAULTS[fault](ctrl.horizon.solver.solve))
    u, info = ctrl.step(X0, U0)
    assert info.status == STATUS.get(fault, "invalid_answer")
    assert not info.success and info.fallback == "hold"  # no previous plan to shift
    np.testing.assert_array_equal(u, U0)  # u_{k-1} held (it is within the bounds)
    assert_within_limits(u, U0)
    if fault.startswith("raises"):
        assert info.error and info.error.split(":")[0] in {
            "RuntimeError",
            "ValueError",
            "MemoryError",
            "SolverError",
        }
    assert math.isnan(info.cost) and math.isnan(info.slack)


@pytest.mark.parametrize("fault", list(FAULTS))
def test_bad_solver_answer_later_applies_the_shifted_plan(fault, monkeypatch):
    ctrl = mpc()
    u1, info1 = ctrl.step(X0, U0)
    assert info1.success and u1[N_I] > U0[N_I]  # the plan speeds the propeller up
    plan = info1.planned_inputs  # (nu, Nc): u_k, u_{k+1}, ...
    monkeypatch.setattr(ctrl.horizon.solver, "solve", FAULTS[fault](ctrl.horizon.solver.solve))
    u2, info2 = ctrl.step(X0, u1)
    assert not info2.success and info2.fallback == "shifted_plan"
    np.testing.assert_allclose(u2[[N_I, S_I]], plan[:, 1], rtol=0, atol=1e-12)
    assert_within_limits(u2, u1)
    # a third failure in a row shifts once more, and the run goes on
    u3, info3 = ctrl.step(X0, u2)
    assert info3.fallback == "shifted_plan"
    np.testing.assert_allclose(u3[[N_I, S_I]], plan[:, 2], rtol=0, atol=1e-12)


def test_proxsuite_raising_falls_back_to_the_exact_solver(monkeypatch):
    """An exception from ProxSuite itself does not abort the run: DAQP answers."""
    ctrl = mpc()
    _, first = ctrl.step(X0, U0)  # the cold first QP: DAQP, which seeds ProxQP's workspace
    assert first.qp_route == "cold_start" and first.qp_solver == "daqp"
    monkeypatch.setattr(proxqp_module.ProxQP, "solve", raising(RuntimeError("proxsuite exploded")))
    u, info = ctrl.step(X0, U0)  # warm: ProxQP is called, raises, DAQP answers
    assert info.success and info.fallback is None and info.qp_solver == "daqp"
    assert info.qp_route == "fallback"
    assert info.error == "RuntimeError: proxsuite exploded"
    reference = mpc(solver="daqp").step(X0, U0)[0]  # the same QP solved by DAQP alone
    np.testing.assert_allclose(u, reference, rtol=0, atol=1e-8 * N_RATE)
    assert_within_limits(u, U0)


def test_every_backend_raising_ends_in_hold(monkeypatch):
    monkeypatch.setattr(proxqp_module.ProxQP, "solve", raising(RuntimeError("proxqp down")))
    monkeypatch.setattr(exact_module, "solve_exact_dual", raising(OSError("no daqp library")))
    ctrl = mpc()
    u, info = ctrl.step(X0, U0)
    assert info.status == "error" and info.fallback == "hold"
    assert "proxqp down" in info.error
    np.testing.assert_array_equal(u, U0)


def test_qpsolver_never_raises_for_a_backend_failure(monkeypatch):
    qp = build_condensed_qp([1.0, 1.0], [[1.0], [1.0]], [0.0], Q=[1.0], R=[1.0])
    monkeypatch.setattr(proxqp_module.ProxQP, "solve", raising(ValueError("bad matrix")))
    res = QPSolver().solve(qp)  # no fallback configured
    assert res.status == "error" and not res.success and res.error == "ValueError: bad matrix"
    assert np.isnan(res.du).all()
    res = QPSolver(fallback=("daqp", "quadprog")).solve(qp)
    assert res.success and res.solver == "daqp" and res.primary_status == "error"
    assert res.du[0] == pytest.approx(-2.0 / 3.0, abs=1e-9)  # min 2(1+d)² + d²


def test_proxsuite_nan_answer_reported_solved_goes_to_the_fallback(monkeypatch):
    real = proxqp_module.ProxQP.solve

    def nan_solved(self, qp):
        z, _status, iters, polished = real(self, qp)
        return np.full_like(z, np.nan), "solved", iters, polished

    ctrl = mpc()
    ctrl.step(X0, U0)  # the cold first QP (DAQP); the next one is ProxQP's
    monkeypatch.setattr(proxqp_module.ProxQP, "solve", nan_solved)
    u, info = ctrl.step(X0, U0)
    assert info.success and info.qp_solver == "daqp" and info.qp_route == "fallback"
    assert_within_limits(u, U0)


@pytest.mark.parametrize(
    "exc",
    [
        RuntimeError("dare did not converge"),
        np.linalg.LinAlgError("singular"),
        ValueError("not stabilizable"),
        FloatingPointError("overflow"),
    ],
)
def test_dare_raising_uses_Q_for_the_step(exc, monkeypatch):
    ctrl = mpc(P="dare")
    _, info_ok = ctrl.step(X0, U0)
    assert info_ok.terminal == "dare" and info_ok.error is None
    monkeypatch.setattr(scipy.linalg, "solve_discrete_are", raising(exc))
    ctrl.reset()
    u, info = ctrl.step(X0, U0)
    assert info.success and info.terminal == "Q (dare failed)"
    assert info.error.startswith(f"dare: {type(exc).__name__}")
    reference = mpc(P="Q").step(X0, U0)[0]  # the step is the P = Q one
    np.testing.assert_allclose(u, reference, rtol=0, atol=1e-8 * N_RATE)
    assert_within_limits(u, U0)


def test_dare_returning_nan_uses_Q(monkeypatch):
    monkeypatch.setattr(
        scipy.linalg, "solve_discrete_are", lambda F, G, Q, R: np.full_like(Q, np.nan)
    )
    _, info = mpc(P="dare").step(X0, U0)
    assert info.success and info.terminal == "Q (dare failed)"


def test_linear_mpc_has_the_same_net(monkeypatch):
    ctrl = LinearMPC([[0.9]], [[0.1]], Np=10, Q=[1.0], R=[0.01], x_ref=[1.0],
                     u_min=[-1.0], u_max=[1.0], du_min=[-0.5], du_max=[0.5])  # fmt: skip
    u1, info1 = ctrl.step([0.0], [0.0])
    assert info1.success and float(u1[0]) == pytest.approx(0.5)
    monkeypatch.setattr(
        ctrl.horizon.solver, "solve", FAULTS["nan-moves"](ctrl.horizon.solver.solve)
    )
    u2, info2 = ctrl.step([0.05], u1)
    assert info2.status == "invalid_answer" and info2.fallback == "shifted_plan"
    assert np.isfinite(u2).all() and -1.0 <= float(u2[0]) <= 1.0
    assert abs(float(u2[0] - u1[0])) <= 0.5


@pytest.mark.timeout(120)
def test_closed_loop_with_a_flaky_solver_never_applies_a_bad_input(monkeypatch):
    """Every third QP raises, every fifth returns NaN: 40 steps, all inputs within limits."""
    ctrl = mpc()
    real = ctrl.horizon.solver.solve
    calls = {"n": 0}

    def flaky(qp):
        calls["n"] += 1
        if calls["n"] % 3 == 0:
            raise RuntimeError("flaky")
        res = real(qp)
        if calls["n"] % 5 == 0:
            return replace(res, du=np.full_like(res.du, np.nan))
        return res

    monkeypatch.setattr(ctrl.horizon.solver, "solve", flaky)
    res = auv.simulate_closed_loop(ctrl, X0, U0, 40 * 0.25)
    prev = np.column_stack([U0, res.u[:, :-1]])
    for k in range(res.u.shape[1]):
        assert_within_limits(res.u[:, k], prev[:, k])
    failed = [i for i in res.info if not i.success]
    assert len(failed) == res.qp_failures >= 13 + 5  # 13 raises and at least 5 NaN answers
    assert sum(res.fallback_counts.values()) == res.qp_failures
    assert {i.status for i in failed} == {"error", "invalid_answer"}
    assert all((i.error or "").startswith("RuntimeError") for i in failed if i.status == "error")
    assert np.isfinite(res.x).all()


def test_summary_of_a_run_failing_at_the_first_step_is_strict_json(monkeypatch, tmp_path):
    """A failure at step 0 used to write "max_slack": NaN (not JSON) into summary.json."""
    monkeypatch.setattr(proxqp_module.ProxQP, "solve", raising(RuntimeError("down")))
    monkeypatch.setattr(exact_module, "solve_exact_dual", raising(RuntimeError("down too")))
    run = auv.paper.run(horizons=(5,), t_final=1.0)
    s = run.summary[5]
    assert s["qp_failures"] == 4 and s["fallbacks"] == {"shifted_plan": 0, "hold": 4}
    assert s["max_slack"] == 0.0  # no step produced a slack; never NaN
    auv.paper.write_outputs(run, tmp_path / "res")

    def refuse(token):
        raise ValueError(token)

    loaded = json.loads((tmp_path / "res" / "summary.json").read_text(), parse_constant=refuse)
    assert loaded["horizons"]["5"]["qp_failures"] == 4
