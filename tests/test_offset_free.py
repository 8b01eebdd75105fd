"""Target calculation and terminal cost of the Δu-augmented model (auvlab.mpc.target, .terminal)."""

from __future__ import annotations

import numpy as np
import pytest
import qpsolvers
import scipy.linalg

import auvlab as auv
from auvlab.mpc.target import steady_state_target
from auvlab.mpc.terminal import cost_relevant_states, delta_u_terminal_cost, terminal_cost_terms


def _random_system(rng, nx=5, nu=2, integrator=True):
    """A random stabilizable (F, G) with, optionally, an unweighted decoupled integrator."""
    while True:
        F = rng.normal(size=(nx, nx)) * 0.6
        G = rng.normal(size=(nx, nu))
        ctrb = np.hstack([np.linalg.matrix_power(F, i) @ G for i in range(nx)])
        if np.linalg.matrix_rank(ctrb) == nx:
            break
    if integrator:  # state nx: x⁺ = x + 0.25·x_0, no weight, no influence on the rest
        F2 = np.zeros((nx + 1, nx + 1))
        F2[:nx, :nx] = F
        F2[nx, nx] = 1.0
        F2[nx, 0] = 0.25
        G2 = np.vstack([G, np.zeros((1, nu))])
        return F2, G2
    return F, G


def _mpc_first_move(F, G, h, x0, u_prev, x_s, u_s, Q, R, Pz, Np):
    """Unconstrained Δu-MPC with Nc = Np: Σ_{1..Np−1} Q + Σ R + z_Npᵀ Pz z_Np, by least squares."""
    nx, nu = G.shape
    pred = auv.state_prediction(F, G, Np, Np, h)
    X_free = pred.Sx @ x0 + pred.Su @ u_prev + pred.c
    S = pred.Sdu
    E = X_free - np.tile(x_s, Np)
    Qbar = np.kron(np.diag(np.r_[np.ones(Np - 1), 0.0]), Q)
    H = S.T @ Qbar @ S + np.kron(np.eye(Np), R)
    g = S.T @ Qbar @ E
    Ht, gt, _ = terminal_cost_terms(S[-nx:], E[-nx:], u_prev - u_s, Pz, Np)
    dU = np.linalg.solve(H + Ht, -(g + gt))
    return dU[:nu]


@pytest.mark.parametrize("Np", [1, 3, 25])
def test_first_move_is_the_infinite_horizon_lqr_random_system(rng, Np):
    F, G = _random_system(rng)
    nx, nu = G.shape
    Q = np.zeros((nx, nx))
    Q[:5, :5] = np.diag(rng.uniform(0.5, 2.0, 5))
    Q[0, 0] = 0.0  # a weighted subsystem with an unweighted (but relevant) state
    R = np.diag(rng.uniform(0.1, 1.0, nu))
    tc = delta_u_terminal_cost(F, G, Q, R)
    assert tc.index.tolist() == [0, 1, 2, 3, 4]  # the integrator is not cost-relevant
    # an independent LQR of the augmented model on the relevant states (python-control)
    ct = pytest.importorskip("control")
    k = 5
    Az = np.block([[F[:k, :k], G[:k]], [np.zeros((nu, k)), np.eye(nu)]])
    Bz = np.vstack([G[:k], np.eye(nu)])
    Qz = scipy.linalg.block_diag(Q[:k, :k], np.zeros((nu, nu)))
    K_ref, _, _ = ct.dlqr(Az, Bz, Qz, R)
    # a steady-state target of x⁺ = F x + G u + h and an off-target start
    h = rng.normal(size=nx) * 0.1
    u_s = rng.normal(size=nu)
    sub = np.arange(k)
    x_s = np.zeros(nx)
    x_s[sub] = np.linalg.solve(np.eye(k) - F[:k, :k], G[:k] @ u_s + h[:k])
    x0 = x_s + rng.normal(size=nx)
    u_prev = u_s + rng.normal(size=nu)
    z0 = np.concatenate([(x0 - x_s)[sub], u_prev - u_s])
    du_lqr = -K_ref @ z0
    # the MPC's affine model in absolute coordinates: x⁺ = F x + G u + h (no target assumed)
    du = _mpc_first_move(F, G, h, x0, u_prev, x_s, u_s, Q, R, tc.P, Np)
    np.testing.assert_allclose(du, du_lqr, rtol=1e-8, atol=1e-8 * np.abs(du_lqr).max())
    np.testing.assert_allclose(tc.K[:, np.r_[sub, nx + np.arange(nu)]], K_ref, rtol=1e-7)


def test_the_old_dare_on_F_G_does_not_give_the_lqr_move(rng):
    """P = DARE(F, G, Q, R) with R on the input deviation completes another cost (the bug)."""
    F, G = _random_system(rng, integrator=False)
    nx, nu = G.shape
    Q, R = np.eye(nx), 0.5 * np.eye(nu)
    tc = delta_u_terminal_cost(F, G, Q, R)
    Pold = np.zeros((nx + nu, nx + nu))
    Pold[:nx, :nx] = scipy.linalg.solve_discrete_are(F, G, Q, R)
    x0, u_prev = rng.normal(size=nx), rng.normal(size=nu)
    z0 = np.concatenate([x0, u_prev])
    good = _mpc_first_move(
        F, G, np.zeros(nx), x0, u_prev, np.zeros(nx), np.zeros(nu), Q, R, tc.P, 1
    )
    bad = _mpc_first_move(F, G, np.zeros(nx), x0, u_prev, np.zeros(nx), np.zeros(nu), Q, R, Pold, 1)
    np.testing.assert_allclose(good, -tc.K @ z0, rtol=1e-8)
    assert np.abs(bad - good).max() > 1e-4 * np.abs(good).max()  # 1e4 times the identity's tol


def test_first_move_is_the_lqr_for_the_vehicle_linearization():
    sc = auv.paper.PaperScenario()
    x0, u0 = sc.initial_condition()
    idx = [auv.INPUTS.index(n) for n in sc.inputs]
    A, B = auv.jacobian(x0, u0, inputs=list(sc.inputs))
    drift = auv.state_derivative(x0, u0)
    d = auv.discretize(A, B, sc.dt, drift)
    mpc = sc.controller(10)
    Q, R = mpc.builder.Q, mpc.builder.R
    tc = delta_u_terminal_cost(d.F, d.G, Q, R)
    assert [auv.STATES[i] for i in tc.index] == ["phi", "theta", "u", "v", "w", "p", "q", "r"]
    z_state = auv.StateIdx.Z
    steady = np.r_[tc.index, z_state]
    t = steady_state_target(
        d.F,
        d.G,
        d.h,
        x0,
        u0[idx],
        tracked=[auv.StateIdx.U],
        reference=[1.0],
        steady=steady,
        W=Q,  # no input limits: far from trim this linearization's target needs |δs| > 30°
    )
    assert t.status == "optimal"
    # the MPC model in absolute coordinates around (x0, u0): x⁺ = F x + G u + (x0 − F x0 − G u0 + h)
    hh = x0 - d.F @ x0 - d.G @ u0[idx] + d.h
    K = tc.K
    sub = tc.index
    z0 = np.concatenate([(x0 - t.x_s)[sub], u0[idx] - t.u_s])
    du_lqr = -K[:, np.r_[sub, 12 + np.arange(2)]] @ z0
    for Np in (5, 40):
        du = _mpc_first_move(d.F, d.G, hh, x0, u0[idx], t.x_s, t.u_s, Q, R, tc.P, Np)
        np.testing.assert_allclose(du, du_lqr, rtol=1e-8, atol=1e-10)


def test_target_meets_reference_and_is_stationary():
    x0, u0 = auv.trim(speed=0.8, depth=10.0)
    A, B = auv.jacobian(x0, u0, inputs=["n", "delta_s"])
    d = auv.discretize(A, B, 0.25, auv.state_derivative(x0, u0))
    sub = cost_relevant_states(d.F, np.diag([0, 0, 0, 0, 400, 0, 400, 100, 10, 1, 400, 500.0]))
    steady = np.r_[sub, auv.StateIdx.Z]
    ul = u0[[4, 1]]
    t = steady_state_target(
        d.F,
        d.G,
        d.h,
        x0,
        ul,
        tracked=[auv.StateIdx.U],
        reference=[1.0],
        steady=steady,
        u_min=[0, -0.5],
        u_max=[1800, 0.5],
    )
    assert t.feasible and t.residual < 1e-12
    x_next = x0 + d.F @ (t.x_s - x0) + d.G @ (t.u_s - ul) + d.h
    np.testing.assert_allclose(x_next[steady], t.x_s[steady], atol=1e-9)
    # linear model of thrust ∝ n², drag ∝ u²: n_s/n_0 close to 1/0.8 (not exact: linearized)
    assert 1.1 < t.u_s[0] / ul[0] < 1.3


def test_unreachable_target_is_flagged_not_clipped():
    F, G = np.array([[0.9]]), np.array([[0.1]])
    t = steady_state_target(
        F, G, np.zeros(1), [0.0], [0.0], tracked=[0], reference=[5.0], u_min=[-2.0], u_max=[2.0]
    )
    assert t.status == "unreachable" and not t.feasible
    assert t.u_s[0] == pytest.approx(2.0) and t.active.tolist() == [1]
    assert t.x_s[0] == pytest.approx(2.0, abs=1e-6) and t.residual == pytest.approx(3.0, abs=1e-6)
    with pytest.raises(auv.InfeasibleError, match="cannot be met"):
        steady_state_target(
            F,
            G,
            np.zeros(1),
            [0.0],
            [0.0],
            tracked=[0],
            reference=[5.0],
            u_min=[-2.0],
            u_max=[2.0],
            strict=True,
        )


def test_target_with_active_limit_matches_other_qp_solver(rng):
    """A non-square target (free directions) with an active input limit, cross-checked."""
    F = np.diag([0.9, 0.8, 0.7])
    G = rng.normal(size=(3, 2))
    h = rng.normal(size=3) * 0.05
    W = np.diag([1.0, 2.0, 3.0])
    kw = dict(tracked=[0], reference=[1.0], u_min=[-0.3, -0.3], u_max=[0.3, 0.3], W=W)
    t = steady_state_target(F, G, h, np.zeros(3), np.zeros(2), **kw)
    # the same QP through quadprog (x_ref = x_lin with the tracked entry at its reference)
    H = scipy.linalg.block_diag(W + 1e-9 * np.eye(3), 1e-6 * np.eye(2))
    xr = np.array([1.0, 0.0, 0.0])
    g = -np.r_[W @ xr, 0.0, 0.0]
    A = np.vstack([np.hstack([np.eye(3) - F, -G]), [1, 0, 0, 0, 0]])
    b = np.r_[h, 1.0]
    v = qpsolvers.solve_qp(
        H,
        g,
        A=A,
        b=b,
        lb=np.r_[[-1e9] * 3, -0.3, -0.3],
        ub=np.r_[[1e9] * 3, 0.3, 0.3],
        solver="quadprog",
    )
    if v is None:
        assert t.status == "unreachable"
    else:
        assert t.status == "optimal"
        np.testing.assert_allclose(np.r_[t.x_s, t.u_s], v, atol=1e-6)


def test_target_with_a_tiny_state_weight_is_not_reported_unreachable():
    """W ≈ 0 (only the input preference counts): a feasible target with active limits is found.

    DAQP returns no answer for this QP (Hessian condition ~1e9), which was once reported as
    "unreachable"; the answer is checked against Clarabel (an interior-point solver).
    """
    F = np.array([[0.7, 0.2, 0.0], [0.0, 0.6, 0.1], [0.1, 0.0, 0.5]])
    G = np.array([[0.3, 0.1, 0.0], [0.0, 0.2, 0.1], [0.1, 0.0, 0.4]])
    h = 0.25 * np.array([0.2, -0.1, 0.0])
    lo, hi, u_ref = np.array([-0.4, -2.0, -2.0]), np.array([2.0, 0.3, 2.0]), [0.0, 0.5, 0.0]
    kw = dict(tracked=[0, 2], reference=[1.0, -0.5], u_min=lo, u_max=hi, W=np.zeros(3))
    t = steady_state_target(F, G, h, np.zeros(3), np.zeros(3), u_ref=u_ref, R_s=np.ones(3), **kw)
    assert t.status == "optimal"
    # min |u - u_ref|^2 over u with the stationary x = (I - F)^-1 (G u + h) on the references
    S = np.linalg.inv(np.eye(3) - F)
    M, b = (S @ G)[[0, 2]], np.array([1.0, -0.5]) - (S @ h)[[0, 2]]
    u = qpsolvers.solve_qp(np.eye(3), -np.array(u_ref), A=M, b=b, lb=lo, ub=hi, solver="clarabel")
    np.testing.assert_allclose(t.u_s, u, atol=1e-7)
    assert t.active.tolist() == [0, 1, 0]


def test_target_bad_arguments_name_the_argument():
    F, G = np.eye(2) * 0.5, np.ones((2, 1))
    with pytest.raises(auv.ConfigurationError, match="tracked"):
        steady_state_target(F, G, np.zeros(2), [0, 0], [0], tracked=[5], reference=[1.0])
    with pytest.raises(auv.DimensionError, match="reference"):
        steady_state_target(F, G, np.zeros(2), [0, 0], [0], tracked=[0], reference=[1.0, 2.0])
    with pytest.raises(auv.InfeasibleError, match="u_min"):
        steady_state_target(
            F, G, np.zeros(2), [0, 0], [0], tracked=[0], reference=[1.0], u_min=[1.0], u_max=[0.0]
        )


def test_terminal_cost_not_stabilizable_is_reported():
    F = np.diag([1.2, 0.5])
    G = np.array([[0.0], [1.0]])  # the unstable mode is unreachable and weighted
    with pytest.raises(auv.SolverError, match="stabilizing"):
        delta_u_terminal_cost(F, G, np.eye(2), [[1.0]])


@pytest.mark.parametrize("Np", [4, 30])
def test_linear_mpc_with_p_lqr_moves_like_the_lqr(rng, Np):
    """The controller itself (QP, ProxQP/DAQP, move check): first move = LQR to 1e-8."""
    F, G = _random_system(rng)
    nx, nu = G.shape
    Q = np.diag(np.r_[rng.uniform(0.5, 2.0, nx - 1), 0.0])
    R = np.diag(rng.uniform(0.1, 1.0, nu))
    h = rng.normal(size=nx) * 0.1
    x_ref = rng.normal(size=nx)
    mpc = auv.LinearMPC(F, G, h=h, Np=Np, Q=Q, R=R, P="lqr", x_ref=x_ref, solver="daqp")
    x0, u_prev = rng.normal(size=nx), rng.normal(size=nu)
    u, info = mpc.step(x0, u_prev)
    assert info.terminal == "lqr" and info.target == "optimal" and info.success
    t = mpc.target
    # the target: closest steady state to x_ref in the Q-norm (independent KKT solve)
    k = nx - 1
    x_s_ref = np.linalg.solve(np.eye(k) - F[:k, :k], G[:k] @ t.u_s + h[:k])
    np.testing.assert_allclose(t.x_s[:k], x_s_ref, atol=1e-9)
    ct = pytest.importorskip("control")
    Az = np.block([[F[:k, :k], G[:k]], [np.zeros((nu, k)), np.eye(nu)]])
    Bz = np.vstack([G[:k], np.eye(nu)])
    K, _, _ = ct.dlqr(Az, Bz, scipy.linalg.block_diag(Q[:k, :k], np.zeros((nu, nu))), R)
    du_lqr = -K @ np.r_[(x0 - t.x_s)[:k], u_prev - t.u_s]
    np.testing.assert_allclose(u - u_prev, du_lqr, rtol=1e-8, atol=1e-9 * np.abs(du_lqr).max())


@pytest.mark.parametrize("scale", [1.0, 1e-2, 1e-4])
def test_a_reachable_reference_is_the_target_whatever_the_scale_of_the_weights(scale):
    """x_ref itself a steady state: the target is x_ref and the first move the exact LQR move
    (scipy's DARE here), however Q and R are scaled together (a regularization of u_s that
    did not scale with Q moved the target by 1e-6 / Q: 1 % at Q = 1e-4)."""
    F, G, r = np.array([[0.95]]), np.array([[0.05]]), np.array([2.0])
    Q, R = scale * np.eye(1), 1e-3 * scale * np.eye(1)
    mpc = auv.LinearMPC(F, G, Np=20, Q=Q, R=R, P="lqr", x_ref=r, solver="daqp")
    x0, u_prev = np.zeros(1), np.zeros(1)
    u, info = mpc.step(x0, u_prev)
    assert info.target == "optimal"
    u_s = (1.0 - F[0, 0]) * r / G[0, 0]  # the input that holds x at r
    np.testing.assert_allclose(mpc.target.x_s, r, rtol=1e-8)
    np.testing.assert_allclose(mpc.target.u_s, u_s, rtol=1e-8)
    Az, Bz = np.block([[F, G], [np.zeros((1, 1)), np.eye(1)]]), np.vstack([G, np.eye(1)])
    Pz = scipy.linalg.solve_discrete_are(Az, Bz, scipy.linalg.block_diag(Q, np.zeros((1, 1))), R)
    K = np.linalg.solve(R + Bz.T @ Pz @ Bz, Bz.T @ Pz @ Az)
    du_lqr = -K @ np.r_[x0 - r, u_prev - u_s]
    np.testing.assert_allclose(u - u_prev, du_lqr, rtol=1e-7)


def test_vehicle_linearization_through_linear_mpc(rng):
    """The vehicle's discretized linearization in LinearMPC(P="lqr"): the LQR move to 1e-8."""
    sc = auv.paper.PaperScenario()
    x0, u0 = sc.initial_condition()
    A, B = auv.jacobian(x0, u0, inputs=list(sc.inputs))
    d = auv.discretize(A, B, sc.dt, auv.state_derivative(x0, u0))
    ui = u0[[auv.INPUTS.index(n) for n in sc.inputs]]
    h_abs = x0 - d.F @ x0 - d.G @ ui + d.h  # x⁺ = F x + G u + h_abs around (x0, u0)
    Qm = sc.controller(10).builder.Q
    Rm = sc.controller(10).builder.R
    mpc = auv.LinearMPC(
        d.F,
        d.G,
        h=h_abs,
        Np=20,
        Q=Qm,
        R=Rm,
        P="lqr",
        x_ref=sc.reference(),
        tracked=[auv.StateIdx.U],
        solver="daqp",
    )
    u, info = mpc.step(x0, ui)
    assert info.terminal == "lqr" and info.success
    t = mpc.target
    tc = delta_u_terminal_cost(d.F, d.G, Qm, Rm)
    sub = tc.index
    z0 = np.r_[(x0 - t.x_s)[sub], ui - t.u_s]
    du_lqr = -tc.K[:, np.r_[sub, 12 + np.arange(2)]] @ z0
    np.testing.assert_allclose(u - ui, du_lqr, rtol=1e-8, atol=1e-10)
