"""Tests of auvlab.qp: condensed MPC QPs and the ProxSuite solver, against qpsolvers backends.

The prediction used here is built in the test by simulating a random stable LTI model (a unit
pulse per ΔU entry), so these tests do not depend on auvlab.prediction.
"""

from __future__ import annotations

import numpy as np
import pytest

from auvlab.exceptions import ConfigurationError, InfeasibleError
from auvlab.qp import CondensedQPBuilder, QPSolver, build_condensed_qp

EXACT = ("daqp", "quadprog", "clarabel")


def random_lti(rng: np.random.Generator, nx: int, nu: int) -> tuple[np.ndarray, np.ndarray]:
    """A random stable discrete-time model (spectral radius 0.95)."""
    A = rng.normal(size=(nx, nx))
    A *= 0.95 / max(abs(np.linalg.eigvals(A)))
    B = rng.normal(size=(nx, nu))
    return A, B


def simulate(A, B, x0, u_prev, du, Np, Nc):
    """States 1..Np (stacked) and inputs 0..Np-1 (Np, nu), input held after Nc moves."""
    nu = B.shape[1]
    du = np.asarray(du).reshape(Nc, nu)
    u = np.array(u_prev, dtype=float)
    x = np.array(x0, dtype=float)
    xs, us = [], []
    for j in range(Np):
        if j < Nc:
            u = u + du[j]
        x = A @ x + B @ u
        xs.append(x)
        us.append(u.copy())
    return np.concatenate(xs), np.array(us)


def prediction_by_simulation(A, B, x0, u_prev, Np, Nc):
    nu = B.shape[1]
    X_free, _ = simulate(A, B, x0, u_prev, np.zeros(Nc * nu), Np, Nc)
    S = np.empty((X_free.size, Nc * nu))
    for k in range(Nc * nu):
        e = np.zeros(Nc * nu)
        e[k] = 1.0
        S[:, k] = simulate(A, B, x0, u_prev, e, Np, Nc)[0] - X_free
    return X_free, S


def mpc_problem(seed: int, *, nx=4, nu=2, Np=8, Nc=5, soft=False, tight=True):
    """A random MPC-shaped problem whose hard version is feasible (ΔU = 0 satisfies it)."""
    rng = np.random.default_rng(seed)
    A, B = random_lti(rng, nx, nu)
    x0 = rng.normal(size=nx)
    u_prev = rng.uniform(-0.5, 0.5, size=nu)
    X_free, S = prediction_by_simulation(A, B, x0, u_prev, Np, Nc)
    ref = 3.0 * rng.normal(size=nx)
    Q = rng.uniform(0.5, 2.0, size=nx)
    R = rng.uniform(0.01, 0.1, size=nu)
    idx = [0, 2]
    Xb = X_free.reshape(Np, nx)[:, idx]
    # Bounds that the free response satisfies but the reference pulls across.
    x_max = np.maximum(Xb.max(axis=0), 0.0) + (0.1 if tight else 50.0)
    x_min = np.minimum(Xb.min(axis=0), 0.0) - (0.1 if tight else 50.0)
    kw = dict(
        u_prev=u_prev,
        u_min=np.full(nu, -1.0),
        u_max=np.full(nu, 1.0),
        du_min=np.full(nu, -0.3),
        du_max=np.array([0.3, 0.2])[:nu],
        state_index=idx,
        x_min=x_min,
        x_max=x_max,
        soft=soft,
    )
    data = dict(A=A, B=B, x0=x0, X_free=X_free, S=S, ref=ref, Q=Q, R=R, Np=Np, Nc=Nc)
    return data, kw


def direct_cost(data, kw, du):
    """Cost (15) evaluated by simulation (terminal weight = Q)."""
    X, _ = simulate(data["A"], data["B"], data["x0"], kw["u_prev"], du, data["Np"], data["Nc"])
    E = (X.reshape(data["Np"], -1) - data["ref"]) * np.sqrt(data["Q"])
    du2 = np.asarray(du).reshape(data["Nc"], -1) ** 2 * data["R"]
    return float(np.sum(E**2) + np.sum(du2))


def build(data, kw, **extra):
    args = {**kw, **extra}
    return build_condensed_qp(data["X_free"], data["S"], data["ref"], data["Q"], data["R"], **args)


@pytest.mark.parametrize("seed", range(8))
def test_proxsuite_agrees_with_exact_solvers(seed):
    data, kw = mpc_problem(seed, Nc=5 if seed % 2 else 8)
    qp = build(data, kw)
    res = QPSolver().solve(qp)
    assert res.success, res.status
    assert res.max_violation <= 1e-8
    n_active = 0
    for name in EXACT:
        ref = QPSolver(name).solve(qp)
        assert ref.success, (name, ref.status)
        np.testing.assert_allclose(res.z, ref.z, atol=1e-6, err_msg=name)
        np.testing.assert_allclose(res.du[:2], ref.du[:2], atol=1e-6, err_msg=f"{name} Δu_0")
        n_active = max(n_active, int(np.sum(np.abs(np.abs(ref.z) - 1.0) < 1e-7)))
    # The objective is the MPC cost (15) computed by direct simulation.
    assert res.objective == pytest.approx(direct_cost(data, kw, res.du), rel=1e-9, abs=1e-9)


def test_problems_have_active_constraints():
    """The random problems above exercise rate, input and state bounds (not only the interior)."""
    active = {"rate": 0, "rows": 0}
    for seed in range(8):
        data, kw = mpc_problem(seed)
        qp = build(data, kw)
        z = QPSolver("daqp").solve(qp).z
        active["rate"] += int(np.sum(np.isclose(np.abs(z), 1.0, atol=1e-9)))
        active["rows"] += int(np.sum(qp.G @ z - qp.h > -1e-9))
    assert active["rate"] > 0
    assert active["rows"] > 0


@pytest.mark.parametrize("seed", range(4))
def test_solution_satisfies_bounds_by_simulation(seed):
    data, kw = mpc_problem(seed)
    res = QPSolver().solve(build(data, kw))
    X, U = simulate(data["A"], data["B"], data["x0"], kw["u_prev"], res.du, data["Np"], data["Nc"])
    dU = np.diff(np.vstack([kw["u_prev"], U]), axis=0)
    tol = 1e-8
    assert np.all(U <= kw["u_max"] + tol) and np.all(U >= kw["u_min"] - tol)
    assert np.all(dU <= kw["du_max"] + tol) and np.all(dU >= kw["du_min"] - tol)
    Xb = X.reshape(data["Np"], -1)[:, kw["state_index"]]
    assert np.all(Xb <= kw["x_max"] + tol) and np.all(Xb >= kw["x_min"] - tol)


def test_unconstrained_matches_least_squares():
    data, _ = mpc_problem(3)
    qp = build_condensed_qp(data["X_free"], data["S"], data["ref"], data["Q"], data["R"])
    res = QPSolver().solve(qp)
    # Independent: stacked weighted least squares [√Q̄ S; √R̄] ΔU ≈ [√Q̄ (r − X_free); 0].
    Np, Nc = data["Np"], data["Nc"]
    wq = np.sqrt(np.tile(data["Q"], Np))
    wr = np.sqrt(np.tile(data["R"], Nc))
    M = np.vstack([wq[:, None] * data["S"], np.diag(wr)])
    rhs = np.concatenate([wq * (np.tile(data["ref"], Np) - data["X_free"]), np.zeros(wr.size)])
    du_ls = np.linalg.lstsq(M, rhs, rcond=None)[0]
    np.testing.assert_allclose(res.du, du_ls, atol=1e-7)


def test_full_weight_matrices_and_terminal_weight():
    data, _ = mpc_problem(5)
    rng = np.random.default_rng(11)
    M = rng.normal(size=(4, 4))
    Q = M @ M.T
    P = 3.0 * Q + np.eye(4)
    qp = build_condensed_qp(data["X_free"], data["S"], data["ref"], Q, np.diag(data["R"]), P=P)
    du = rng.normal(size=data["S"].shape[1])
    X = data["X_free"] + data["S"] @ du  # S, X_free came from simulation
    E = X.reshape(data["Np"], -1) - data["ref"]
    J = sum(e @ Q @ e for e in E[:-1]) + E[-1] @ P @ E[-1]
    J += float(np.sum(du.reshape(data["Nc"], -1) ** 2 * data["R"]))
    z = du / qp.scale
    assert qp.objective(z) == pytest.approx(J, rel=1e-10)
    # Same minimizer as an exact solver.
    np.testing.assert_allclose(QPSolver().solve(qp).z, QPSolver("daqp").solve(qp).z, atol=1e-6)


def test_scaling_does_not_change_the_minimizer():
    data, kw = mpc_problem(2)
    a = QPSolver("daqp").solve(build(data, kw, scale="rate"))
    b = QPSolver("daqp").solve(build(data, kw, scale="none"))
    np.testing.assert_allclose(a.du, b.du, atol=1e-9)
    assert a.objective == pytest.approx(b.objective, rel=1e-10)


def test_warm_started_solves_agree_with_cold_solves():
    """A sequence of same-size QPs (a moving reference) through one warm-started solver."""
    data, kw = mpc_problem(7)
    builder = CondensedQPBuilder(
        data["Np"],
        data["Nc"],
        data["Q"],
        data["R"],
        u_min=kw["u_min"],
        u_max=kw["u_max"],
        du_min=kw["du_min"],
        du_max=kw["du_max"],
        state_index=kw["state_index"],
        x_min=kw["x_min"],
        x_max=kw["x_max"],
    )
    warm, cold = QPSolver(), QPSolver(warm_start=False)
    rng = np.random.default_rng(0)
    for k in range(12):
        ref = data["ref"] + 0.3 * k * rng.normal(size=4)
        qp = builder.build(data["X_free"], data["S"], ref, kw["u_prev"])
        rw, rc, rd = warm.solve(qp), cold.solve(qp), QPSolver("daqp").solve(qp)
        assert rw.success and rc.success and rd.success
        np.testing.assert_allclose(rw.z, rc.z, atol=1e-6)
        np.testing.assert_allclose(rw.z, rd.z, atol=1e-6)
    # Solving the identical QP again (update + solve on the same workspace) is still right.
    again = warm.solve(qp)
    np.testing.assert_allclose(again.z, rd.z, atol=1e-6)


def test_soft_bounds_zero_slack_when_feasible():
    data, kw = mpc_problem(1)
    hard = QPSolver().solve(build(data, kw))
    soft = QPSolver().solve(build(data, kw, soft=True))
    assert hard.success and soft.success
    assert soft.slack == pytest.approx(0.0, abs=1e-8)
    np.testing.assert_allclose(soft.du, hard.du, atol=1e-6)
    ref = QPSolver("daqp").solve(build(data, kw, soft=True))
    np.testing.assert_allclose(soft.z, ref.z, atol=1e-6)


@pytest.mark.parametrize("penalty", [1e4, 1e6])
@pytest.mark.parametrize("seed", range(6))
def test_soft_qps_with_large_penalty_agree_with_daqp(seed, penalty):
    """ProxQP's default infeasibility test wrongly flagged some of these (see QPSolver Notes)."""
    data, kw = mpc_problem(seed, tight=bool(seed % 2))
    qp = build(data, kw, soft=True, penalty=penalty)
    res, ref = QPSolver().solve(qp), QPSolver("daqp").solve(qp)
    assert res.success, res.status
    np.testing.assert_allclose(res.z, ref.z, atol=1e-6)


def test_soft_bounds_positive_slack_when_hard_is_infeasible():
    data, kw = mpc_problem(4)
    # An upper bound on state 0 below what the first predicted state can reach with one move.
    first = data["X_free"][0]
    reach = np.abs(data["S"][0, :2]) @ np.array([0.3, 0.2])
    kw = {**kw, "x_max": np.array([first - reach - 0.5, np.inf]), "x_min": np.full(2, -np.inf)}
    hard = QPSolver().solve(build(data, kw))
    assert not hard.success
    assert hard.status in ("infeasible", "max_iter", "closest_feasible", "inaccurate")
    assert not QPSolver("daqp").solve(build(data, kw)).success
    soft_qp = build(data, kw, soft=True, penalty=1e3)
    soft = QPSolver().solve(soft_qp)
    assert soft.success, soft.status
    assert soft.slack >= 0.5 - 1e-6
    assert soft.max_violation <= 1e-8
    ref = QPSolver("clarabel").solve(soft_qp)
    np.testing.assert_allclose(soft.z, ref.z, atol=1e-6)
    assert soft.slack == pytest.approx(ref.slack, abs=1e-6)


@pytest.mark.parametrize(
    ("extra", "word"),
    [
        ({"u_min": [1.0, -1.0], "u_max": [0.0, 1.0]}, "u_min"),
        ({"du_min": [-0.3, 0.1], "du_max": [0.3, 0.3]}, "du_min"),
        ({"du_min": [-0.3, -0.3], "du_max": [-0.1, 0.3]}, "du_max"),
        ({"x_min": [1.0, -1.0], "x_max": [0.0, 1.0]}, "x_min"),
        ({"u_prev": [2.0, 0.0], "du_min": [0.0, -0.3]}, "u_prev"),
    ],
)
def test_contradictory_bounds_raise(extra, word):
    data, kw = mpc_problem(0)
    with pytest.raises(InfeasibleError, match=word):
        build(data, kw, **extra)


def test_input_outside_bounds_moves_toward_bound_at_max_rate():
    data, kw = mpc_problem(0)
    kw = {**kw, "u_prev": np.array([1.7, 0.0]), "x_min": None, "x_max": None, "state_index": ()}
    res = QPSolver().solve(build(data, kw))
    assert res.success
    du = res.du.reshape(data["Nc"], 2)
    # 1.7 -> 1.4 -> 1.1 -> ≤ 1.0: the first two moves are at the rate limit.
    np.testing.assert_allclose(du[:2, 0], -0.3, atol=1e-7)
    assert 1.7 + du[:3, 0].sum() <= 1.0 + 1e-7


def test_max_iter_is_reported_not_raised():
    data, kw = mpc_problem(6, Np=20, Nc=20)
    res = QPSolver(max_iter=1).solve(build(data, kw))
    assert res.status == "max_iter"
    assert not res.success
    # The solver recovers on the next call (the failed workspace is dropped).
    solver = QPSolver(max_iter=1)
    solver.solve(build(data, kw))
    solver.max_iter = 1000
    again = solver.solve(build(data, kw))
    assert again.success


def test_max_violation_is_measured_on_the_returned_point():
    data, kw = mpc_problem(0)
    qp = build(data, kw)
    z = np.zeros(qp.n)
    z[0] = 2.0  # twice the rate limit of input 0
    assert qp.max_violation(z) >= 0.3 - 1e-12  # 0.3 in the input's unit per step
    assert qp.max_violation(np.zeros(qp.n)) == 0.0


def test_argument_validation():
    data, _ = mpc_problem(0)
    with pytest.raises(ConfigurationError, match="Q"):
        build_condensed_qp(data["X_free"], data["S"], data["ref"], -data["Q"], data["R"])
    with pytest.raises(ConfigurationError, match="solver"):
        QPSolver("no-such-solver")
    with pytest.raises(ConfigurationError, match="Nc"):
        CondensedQPBuilder(3, 4, [1.0], [1.0])


# ---------------------------------------------------------------------------------------------
# Certified answers (polish) and the exact fallback
# ---------------------------------------------------------------------------------------------


def test_polish_returns_the_exact_minimizer_from_rough_multipliers():
    from auvlab.mpc.solvers import polish

    data, kw = mpc_problem(3)
    qp = build(data, kw)
    ref = QPSolver("quadprog").solve(qp)
    rough = QPSolver(eps_abs=1e-3, polish=False, check_duality_gap=False).solve(qp)
    assert np.max(np.abs(rough.z - ref.z)) > 1e-7  # loose tolerance, visibly inexact
    # Multipliers of the true active set, with the wrong magnitudes: still the exact minimizer.
    lam_in = np.where(qp.G @ ref.z - qp.h > -1e-9, 1.0, 0.0)
    lam_box = np.where(ref.z >= qp.ub - 1e-9, 1.0, np.where(ref.z <= qp.lb + 1e-9, -1.0, 0.0))
    z = polish(qp, lam_in, lam_box)
    assert z is not None
    np.testing.assert_allclose(z, ref.z, atol=1e-9)
    # A wrong active set (nothing active) breaks a bound, so it does not certify.
    assert polish(qp, np.zeros_like(lam_in), np.zeros_like(lam_box)) is None


def test_polished_answers_agree_with_exact_solvers_to_round_off():
    for seed in range(6):
        data, kw = mpc_problem(seed, soft=bool(seed % 2))
        qp = build(data, kw, penalty=1e5)
        res = QPSolver(polish=True).solve(qp)
        assert res.success and res.polished and res.solver == "proxsuite"
        np.testing.assert_allclose(res.z, QPSolver("daqp").solve(qp).z, atol=1e-9)


def test_auto_polish_uses_proxqp_answers_with_a_tiny_gap_and_polishes_the_others():
    """polish="auto": an answer with |gap| <= polish_gap is ProxQP's own (close to the exact
    one); polish_gap small enough polishes every answer, exactly as polish=True."""
    used_raw = 0
    for seed in range(8):
        data, kw = mpc_problem(seed, soft=bool(seed % 2), Nc=5 if seed % 3 else 8)
        qp = build(data, kw, penalty=1e5)
        ref = QPSolver("daqp").solve(qp).z
        auto = QPSolver().solve(qp)
        assert auto.success and auto.solver == "proxsuite"
        np.testing.assert_allclose(auto.z, ref, atol=1e-7)
        used_raw += not auto.polished
        always = QPSolver(polish_gap=1e-300).solve(qp)
        assert always.polished
        np.testing.assert_allclose(always.z, ref, atol=1e-9)
    assert used_raw >= 1  # the shortcut is exercised
    with pytest.raises(ConfigurationError, match="polish"):
        QPSolver(polish="yes")
    with pytest.raises(ConfigurationError, match="polish_gap"):
        QPSolver(polish_gap=0.0)


def test_fallback_answers_when_proxqp_stops():
    data, kw = mpc_problem(6, Np=20, Nc=20)
    qp = build(data, kw)
    res = QPSolver(max_iter=1, fallback=("daqp", "quadprog")).solve(qp)
    assert (res.success, res.solver, res.primary_status) == (True, "daqp", "max_iter")
    np.testing.assert_allclose(res.z, QPSolver("quadprog").solve(qp).z, atol=1e-8)
    # Without a fallback the failure is reported as before.
    assert QPSolver(max_iter=1).solve(qp).status == "max_iter"
    with pytest.raises(ConfigurationError, match="fallback"):
        QPSolver(fallback="osqp")


@pytest.mark.parametrize("backend", ["daqp", "quadprog"])
@pytest.mark.parametrize("soft", [False, True])
def test_native_fallbacks_agree_with_qpsolvers(backend, soft):
    """The fallbacks call DAQP and quadprog through their own APIs; qpsolvers is the referee."""
    import dataclasses

    data, kw = mpc_problem(7, Np=12, Nc=6, soft=soft)
    qp = build(data, kw, penalty=1e5)
    res = QPSolver(max_iter=1, fallback=backend).solve(qp)
    assert (res.success, res.solver, res.primary_status) == (True, backend, "max_iter")
    other = "quadprog" if backend == "daqp" else "daqp"
    np.testing.assert_allclose(res.z, QPSolver(other).solve(qp).z, atol=1e-8)
    # With an equality row: the first move of the first input fixed at zero (ΔU = 0 is feasible).
    row = np.zeros((1, qp.n))
    row[0, 0] = 1.0
    qp_eq = dataclasses.replace(qp, A=row, b=np.zeros(1))
    res_eq = QPSolver(max_iter=1, fallback=backend).solve(qp_eq)
    assert res_eq.success and res_eq.solver == backend
    assert abs(res_eq.z[0]) <= 1e-10 and abs(res.z[0]) > 1e-3  # the row changed the answer
    np.testing.assert_allclose(res_eq.z, QPSolver(other).solve(qp_eq).z, atol=1e-8)


def test_infeasible_qp_reports_every_fallback_failing():
    data, kw = mpc_problem(2)
    qp = build(data, kw)
    row = np.zeros((2, qp.n))
    row[:, 0] = 1.0
    import dataclasses

    bad = dataclasses.replace(qp, A=row, b=np.array([0.0, 0.5 * qp.ub[0]]))  # z0 = 0 and z0 > 0
    res = QPSolver(max_iter=5, fallback=("daqp", "quadprog")).solve(bad)
    assert not res.success and res.solver == "proxsuite"
    assert np.isnan(res.z).all() or res.status != "solved"


class RecordingSolver(QPSolver):
    """The controllers' default solver, keeping every QP it is given and its answer."""

    def __init__(self) -> None:
        super().__init__(
            max_iter=30, max_iter_in=10, fallback=("daqp", "quadprog"), cold_start="daqp"
        )
        self.log: list = []

    def solve(self, qp):
        res = super().solve(qp)
        self.log.append((qp, res))
        return res


def closed_loop_qps(q_reading: str, Np: int, t_final: float):
    """Run the paper's loop with a recording solver; return the (QP, result) pairs."""
    import dataclasses

    from threadpoolctl import threadpool_limits

    import auvlab.paper as paper
    from auvlab.simulate import simulate_closed_loop

    sc = dataclasses.replace(paper.PaperScenario(), q_reading=q_reading)
    mpc = sc.controller(Np)
    mpc.solver = RecordingSolver()
    x0, u0 = sc.initial_condition()
    with threadpool_limits(1):
        res = simulate_closed_loop(mpc, x0, u0, t_final, substeps=sc.substeps)
    assert all(i.success for i in res.info)
    return mpc.solver.log


def check_moves_against_daqp(log, nu=2):
    """Every QP: solved, and the first move within 1e-6 of DAQP's (relative to the rate limit)."""
    daqp = QPSolver("daqp")
    worst = 0.0
    for qp, res in log:
        assert res.success, res.status
        ref = daqp.solve(qp)
        if not ref.success:  # DAQP failed (once in 11,520 loop QPs): quadprog is the referee
            ref = QPSolver("quadprog").solve(qp)
        assert ref.success
        worst = max(worst, float(np.max(np.abs(res.z[:nu] - ref.z[:nu]))))  # z = ΔU / rate limit
    assert worst <= 1e-6
    return worst


def test_exact_penalty_loop_qps_agree_with_daqp():
    """The 'literal' weight reading at Np = 20 drives the vehicle below its 11 m bound, so the
    exact penalty (ρ = 1e5) is active: ProxQP alone failed or answered wrongly there. Every
    captured QP must be solved, with the applied move equal to DAQP's."""
    log = closed_loop_qps("literal", 20, 45.0)
    assert sum(res.slack > 1e-6 for _, res in log) >= 10  # the hard regime is exercised
    assert sum(res.solver == "proxsuite" for _, res in log) >= 100  # most answers are ProxQP's
    # ProxQP's duality-gap tolerance at a tenth of polish_gap leaves (almost) no answer to
    # polish (4 were polished here at ProxSuite's default gap tolerance, 1e-4); the first answer
    # from a workspace seeded by the cold route (the first QP, and the QP after each fallback) is
    # always polished
    seeded = [i + 1 for i, (_, res) in enumerate(log) if res.route == "cold_start"]
    assert sum(res.polished for i, (_, res) in enumerate(log) if i not in seeded) <= 1
    assert all(
        log[i][1].polished for i in seeded if i < len(log) and log[i][1].route == "proxsuite"
    )
    check_moves_against_daqp(log)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("q_reading", "Np"), [("literal", 10), ("literal", 20), ("motions_rotations", 10)]
)
def test_full_paper_loops_agree_with_daqp(q_reading, Np):
    """240 s (960 steps) on the weight readings where ProxQP alone failed 18 / 437 / 137 QPs."""
    log = closed_loop_qps(q_reading, Np, 240.0)
    assert len(log) == 960
    check_moves_against_daqp(log)
