"""Tests of auvlab.mpc: against Wang's unconstrained solution, python-control's optimal control,
an exact active-set QP solver (DAQP) on the AUV, and the documented fallbacks."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
import scipy.optimize
from threadpoolctl import threadpool_limits

from auvlab.conventions import INPUTS, STATES
from auvlab.exceptions import ConfigurationError, InfeasibleError, UnitError
from auvlab.model import trim
from auvlab.mpc import LinearMPC, MPCController
from auvlab.prediction import (
    augment_delta_u,
    prediction_matrices,
    receding_horizon_gains,
    unconstrained_delta_u,
)
from auvlab.simulate import rk4_step

N, DS = INPUTS.index("n"), INPUTS.index("delta_s")
D30 = np.deg2rad(30.0)


def random_lti(seed: int, nx: int = 3, nu: int = 1, ny: int = 1):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(nx, nx))
    A *= 0.9 / max(abs(np.linalg.eigvals(A)))
    B = rng.normal(size=(nx, nu))
    C = rng.normal(size=(ny, nx))
    return rng, A, B, C


def planned_moves(info, u_prev):
    U = info.planned_inputs
    return np.diff(np.hstack([np.asarray(u_prev, float).reshape(-1, 1), U]), axis=1).T.reshape(-1)


# ---------------------------------------------------------------------------------------------
# LTI: Wang (2009) and python-control
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("seed", "Np", "Nc", "ny"), [(0, 10, 4, 1), (1, 8, 8, 1), (2, 12, 3, 2)])
def test_unconstrained_move_equals_wang(seed, Np, Nc, ny):
    nu = 2 if ny == 2 else 1
    rng, A, B, C = random_lti(seed, nx=3, nu=nu, ny=ny)
    r_w = 0.3
    r = rng.normal(size=ny)
    x_prev = rng.normal(size=3)
    u_prev = rng.normal(size=nu)
    x = A @ x_prev + B @ u_prev  # a history consistent with the model
    x_e = np.concatenate([x - x_prev, C @ x])
    Ae, Be, Ce = augment_delta_u(A, B, C)
    Fw, Phi = prediction_matrices(Ae, Be, Ce, Np, Nc)
    du_wang = unconstrained_delta_u(Fw, Phi, x_e, r, r_w, n_inputs=nu)
    Ky, Kmpc = receding_horizon_gains(Fw, Phi, r_w, nu, ny)

    # Same cost on the states: (Cx - r)ᵀ(Cx - r) = (x - x_ref)ᵀ CᵀC (x - x_ref) with C x_ref = r.
    x_ref = np.linalg.pinv(C) @ r
    mpc = LinearMPC(A, B, Np=Np, Nc=Nc, Q=C.T @ C, R=np.full(nu, r_w), x_ref=x_ref)
    u, info = mpc.step(x, u_prev)
    assert info.success and info.fallback is None
    np.testing.assert_allclose(planned_moves(info, u_prev), du_wang, atol=1e-7)
    np.testing.assert_allclose(u - u_prev, Ky @ r - Kmpc @ x_e, atol=1e-7)


def test_receding_horizon_closed_loop_equals_gain_law():
    """Several steps of the unconstrained MPC reproduce Δu = K_y r − K_mpc x_e step by step."""
    _, A, B, C = random_lti(5)
    Np, Nc, r_w, r = 10, 3, 0.5, np.array([1.0])
    Ae, Be, Ce = augment_delta_u(A, B, C)
    Fw, Phi = prediction_matrices(Ae, Be, Ce, Np, Nc)
    Ky, Kmpc = receding_horizon_gains(Fw, Phi, r_w, 1, 1)
    mpc = LinearMPC(A, B, Np=Np, Nc=Nc, Q=C.T @ C, R=[r_w], x_ref=np.linalg.pinv(C) @ r)
    x_prev, u_prev = np.zeros(3), np.zeros(1)
    x = A @ x_prev + B @ u_prev
    for _ in range(15):
        u, _ = mpc.step(x, u_prev)
        x_e = np.concatenate([x - x_prev, C @ x])
        np.testing.assert_allclose(u - u_prev, Ky @ r - Kmpc @ x_e, atol=1e-7)
        x_prev, x, u_prev = x, A @ x + B @ u, u


def test_agrees_with_python_control_optimal_with_input_bounds():
    """control.optimal.solve_ocp on the Δu-augmented model, horizon conventions aligned.

    python-control (0.10.2) minimizes Σ_{k=0}^{N-1} L(ξ_k, v_k) + V(ξ_N) for a discrete system:
    with ξ = [x; u_{k-1}], v = Δu, L = (x - r)ᵀQ(x - r) + vᵀRv and V = (x - r)ᵀP(x - r), this is
    our cost (15) plus the constant term at k = 0, with N = Np.
    """
    A = np.array([[1.0, 0.25], [0.0, 0.8]])  # a damped double integrator, Δt = 0.25
    B = np.array([[0.03], [0.25]])
    Np = 8
    Q, R, P = np.diag([2.0, 0.1]), np.array([[0.05]]), np.diag([4.0, 0.2])
    x_ref = np.array([1.0, 0.0])
    u_min, u_max = np.array([-0.5]), np.array([1.0])
    x0, u_prev = np.zeros(2), np.array([0.1])

    mpc = LinearMPC(A, B, Np=Np, Q=Q, R=R, P=P, x_ref=x_ref, u_min=u_min, u_max=u_max)
    _, info = mpc.step(x0, u_prev)
    assert info.success
    du_ours = planned_moves(info, u_prev)
    U_ours = info.planned_inputs[0]
    at_bound = np.isclose(U_ours, u_max[0], atol=1e-7) | np.isclose(U_ours, u_min[0], atol=1e-7)
    assert 0 < at_bound.sum() < Np  # both bounds matter, some steps are interior

    Fa = np.block([[A, B], [np.zeros((1, 2)), np.eye(1)]])
    Ga = np.vstack([B, np.eye(1)])
    sys = ct.ss(Fa, Ga, np.eye(3), 0, dt=1)
    xi_ref = np.concatenate([x_ref, [0.0]])
    cost = ct.optimal.quadratic_cost(sys, np.diag([2.0, 0.1, 0.0]), R, x0=xi_ref)
    term = ct.optimal.quadratic_cost(sys, np.diag([4.0, 0.2, 0.0]), None, x0=xi_ref)
    cons = [scipy.optimize.LinearConstraint(np.array([[0.0, 0.0, 1.0, 1.0]]), u_min, u_max)]
    res = ct.optimal.solve_ocp(
        sys,
        np.arange(Np + 1),
        np.concatenate([x0, u_prev]),
        cost,
        cons,
        terminal_cost=term,
        minimize_method="SLSQP",
        minimize_options={"ftol": 1e-10, "maxiter": 1000},
        print_summary=False,
    )
    assert res.success
    du_ct = np.asarray(res.inputs).reshape(-1)[:Np]
    np.testing.assert_allclose(du_ours, du_ct, atol=1e-3)
    assert abs(du_ours[0] - du_ct[0]) < 1e-3


def test_lti_terminal_dare_matches_scipy():
    _, A, B, _ = random_lti(4, nx=3, nu=1)
    Q = np.diag([1.0, 0.5, 2.0])
    mpc = LinearMPC(A, B, Np=6, Q=Q, R=[0.1], P="dare", x_ref=np.zeros(3))
    u, info = mpc.step(np.ones(3), [0.0])
    assert info.terminal == "dare"
    P = scipy.linalg.solve_discrete_are(A, B, Q, np.array([[0.1]]))
    ref = LinearMPC(A, B, Np=6, Q=Q, R=[0.1], P=P, x_ref=np.zeros(3), solver="daqp")
    np.testing.assert_allclose(u, ref.step(np.ones(3), [0.0])[0], atol=1e-7)


# ---------------------------------------------------------------------------------------------
# Fallbacks
# ---------------------------------------------------------------------------------------------


def _fallback_setup(Nc=4):
    """A scalar plant with a hard state bound the second step cannot satisfy."""
    return LinearMPC(
        [[1.0]],
        [[1.0]],
        Np=6,
        Nc=Nc,
        Q=[1.0],
        R=[0.1],
        x_ref=[5.0],
        u_min=[-1.0],
        u_max=[1.0],
        du_min=[-0.2],
        du_max=[0.2],
        state_index=[0],
        x_min=[-10.0],
        x_max=[10.0],
    )


def test_fallback_shifted_plan_then_hold():
    mpc = _fallback_setup()
    u1, info1 = mpc.step([0.0], [0.0])
    assert info1.success and info1.fallback is None
    plan = info1.planned_inputs[0]
    # Far above the state bound: the hard QP is infeasible.
    u2, info2 = mpc.step([30.0], u1)
    assert not info2.success and info2.fallback == "shifted_plan"
    assert u2[0] == pytest.approx(plan[1], abs=1e-12)
    u3, info3 = mpc.step([30.0], u2)
    assert info3.fallback == "shifted_plan"
    assert u3[0] == pytest.approx(plan[2], abs=1e-12)
    u4, _ = mpc.step([30.0], u3)
    u5, info5 = mpc.step([30.0], u4)  # the plan of Nc = 4 moves is used up
    assert info5.fallback == "hold"
    assert u5[0] == u4[0]


def test_fallback_holds_when_the_shifted_move_breaks_a_bound():
    mpc = _fallback_setup()
    _, info1 = mpc.step([0.0], [0.0])
    assert info1.planned_inputs[0, 1] - info1.planned_inputs[0, 0] > 0.0
    u2, info2 = mpc.step([30.0], [1.0])  # from u_max, the next planned (positive) move is illegal
    assert info2.fallback == "hold"
    assert u2[0] == 1.0


def test_fallback_hold_without_a_plan():
    mpc = _fallback_setup(Nc=1)
    u, info = mpc.step([30.0], [0.3])
    assert (info.success, info.fallback, float(u[0])) == (False, "hold", 0.3)
    assert np.isnan(info.cost)


# ---------------------------------------------------------------------------------------------
# The AUV at the paper's scenario
# ---------------------------------------------------------------------------------------------

PAPER_Q = {"u": 400.0, "v": 100.0, "w": 10.0, "p": 1.0, "q": 400.0, "r": 500.0, "theta": 400.0}
PAPER_R = {"n": 0.01, "delta_s": 0.1 * np.rad2deg(1.0) ** 2}  # 0.1 per deg², 0.01 per RPM²
X_M = np.zeros(12)
X_M[[STATES.index("x"), STATES.index("z"), STATES.index("u")]] = [200.0, 10.0, 1.0]


def paper_controller(Np=10, **kw):
    args = dict(
        Np=Np,
        Q=PAPER_Q,
        R=PAPER_R,
        x_ref=X_M,
        input_bounds={"n": (0.0, 1800.0), "delta_s": (-D30, D30)},
        rate_bounds_per_s={"n": 40.0, "delta_s": np.deg2rad(4.0)},
        state_bounds={"theta": (-D30, D30), "z": (None, 11.0)},
    )
    args.update(kw)
    return MPCController(**args)


@pytest.fixture(scope="module")
def paper_start():
    x0, u0 = trim(speed=0.5, depth=10.0)
    x0 = x0.copy()
    x0[STATES.index("theta")] = np.deg2rad(10.0)
    return x0, u0


def check_hard_limits(u, u_prev, dt=0.25):
    assert 0.0 - 1e-9 <= u[N] <= 1800.0 + 1e-9
    assert -D30 - 1e-9 <= u[DS] <= D30 + 1e-9
    assert abs(u[N] - u_prev[N]) <= 40.0 * dt + 1e-9
    assert abs(u[DS] - u_prev[DS]) <= np.deg2rad(4.0) * dt + 1e-9
    others = [i for i in range(5) if i not in (N, DS)]
    np.testing.assert_array_equal(u[others], u_prev[others])


@pytest.mark.parametrize("P", ["Q", "dare"])
@pytest.mark.parametrize("Np", [5, 20])
def test_auv_single_step_respects_limits_and_agrees_with_daqp(paper_start, Np, P):
    x0, u0 = paper_start
    u, info = paper_controller(Np, P=P).step(x0, u0)
    u_d, info_d = paper_controller(Np, P=P, solver="daqp").step(x0, u0)
    assert info.success and info_d.success, (info.status, info_d.status)
    assert info.terminal == info_d.terminal == P
    check_hard_limits(u, u0)
    np.testing.assert_allclose(u, u_d, atol=1e-6)
    np.testing.assert_allclose(info.planned_inputs, info_d.planned_inputs, atol=1e-6)
    assert info.predicted_states.shape == (12, Np)
    assert info.planned_inputs.shape == (2, Np)
    assert set(info.timings) >= {"linearize", "discretize", "predict", "qp", "total"}
    assert info.max_violation <= 1e-8


@pytest.mark.parametrize(("Np", "Nc"), [(10, 6), (20, None)])
def test_auv_short_closed_loop_agrees_with_daqp_every_step(paper_start, Np, Nc):
    """40 samples of the nonlinear closed loop; at every one the applied move equals DAQP's."""
    x, u_prev = paper_start
    mpc, ref = paper_controller(Np, Nc=Nc), paper_controller(Np, Nc=Nc, solver="daqp")
    worst = 0.0
    for _ in range(40):
        with threadpool_limits(1):  # 2 OpenBLAS threads made each step ~15x slower under load
            u, info = mpc.step(x, u_prev)
            u_d, info_d = ref.step(x, u_prev)
        assert info.success and info_d.success, (info.status, info_d.status)
        assert info.fallback is None
        check_hard_limits(u, u_prev)
        worst = max(worst, float(np.max(np.abs(u - u_d))))  # RPM and rad
        x, u_prev = rk4_step(x, u, 0.25, mpc.vehicle, 5), u
    assert worst <= 1e-6


def test_auv_input_outside_bounds_moves_back_at_max_rate(paper_start):
    x0, u0 = paper_start
    u_prev = u0.copy()
    u_prev[N] = 1900.0  # above the 1800 RPM bound (e.g. after the bound was lowered)
    ctrl = paper_controller(5)
    u, info = ctrl.step(x0, u_prev)
    assert info.success
    assert u[N] == pytest.approx(1890.0, abs=1e-6)
    assert info.input_bounds_relaxed  # the applied input is still above 1800 RPM: said so
    _, inside = ctrl.step(x0, u0)
    assert not inside.input_bounds_relaxed


def test_auv_soft_depth_bound_reports_slack(paper_start):
    x0, u0 = paper_start
    x = x0.copy()
    x[STATES.index("z")] = 11.3  # already below the 11 m bound: the hard QP has no solution
    u, info = paper_controller(10).step(x, u0)
    assert info.success and info.slack > 0.0
    check_hard_limits(u, u0)
    u_h, info_h = paper_controller(10, soft=False).step(x, u0)
    assert not info_h.success and info_h.fallback == "hold"
    np.testing.assert_array_equal(u_h, u0)


# ---------------------------------------------------------------------------------------------
# Argument validation
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kw", "exc", "word"),
    [
        ({"Np": 0}, ConfigurationError, "Np"),
        ({"Np": 5, "Nc": 6}, ConfigurationError, "Nc"),
        ({"inputs": ("n", "elevator")}, ConfigurationError, "inputs"),
        ({"input_bounds": {"n": (1800.0, 0.0)}}, InfeasibleError, "input_bounds\\['n'\\]"),
        ({"Q": {"u": -1.0}}, ConfigurationError, "Q"),
        ({"R": np.array([[1.0, 2.0], [2.0, 1.0]])}, ConfigurationError, "R"),
        ({"state_bounds": {"theta": (-30.0, 30.0)}}, UnitError, "theta"),
        ({"state_bounds": {"depth": (None, 11.0)}}, ConfigurationError, "depth"),
        ({"rate_bounds_per_s": {"n": -40.0}}, ConfigurationError, "rate_bounds_per_s"),
        ({"dt": 0.0}, ConfigurationError, "dt"),
        ({"P": "riccati"}, ConfigurationError, "P"),  # "lqr" is a terminal cost now
        ({"x_ref": np.zeros(11)}, Exception, "x_ref"),
    ],
)
def test_constructor_validation(kw, exc, word):
    with pytest.raises(exc, match=word):
        paper_controller(**kw)


def test_step_validation(paper_start):
    x0, u0 = paper_start
    mpc = paper_controller(5)
    with pytest.raises(ValueError, match="x"):
        mpc.step(x0[:6], u0)
    with pytest.raises(ValueError, match="u_prev"):
        mpc.step(x0, np.full(5, np.nan))


def test_default_solver_has_the_exact_fallback_and_reports_it(paper_start):
    x0, u0 = paper_start
    mpc = paper_controller(5)
    assert mpc.solver.fallback == ("daqp", "quadprog")
    u1, info = mpc.step(x0, u0)  # the first QP of a run: DAQP, seeding ProxQP's workspace
    assert info.success and (info.qp_solver, info.qp_route) == ("daqp", "cold_start")
    _, info = mpc.step(x0, u1)  # then ProxQP, warm
    assert info.success and (info.qp_solver, info.qp_route) == ("proxsuite", "proxsuite")
    mpc.reset()  # after a reset: the exact cold route again
    assert mpc.step(x0, u0)[1].qp_route == "cold_start"
    # A solver that always stops early: the fallback answers, the step still succeeds.
    from auvlab.mpc import QPSolver

    mpc = paper_controller(5, solver=QPSolver(max_iter=1, fallback="daqp"))
    u, info = mpc.step(x0, u0)
    u_d, _ = paper_controller(5, solver="daqp").step(x0, u0)
    assert (info.success, info.fallback, info.qp_solver) == (True, None, "daqp")
    np.testing.assert_allclose(u, u_d, atol=1e-9)


def test_public_names_are_importable_from_their_old_places():
    import auvlab
    import auvlab.mpc as mpc_mod
    import auvlab.qp as qp_mod

    for name in ("CondensedQP", "CondensedQPBuilder", "build_condensed_qp", "QPSolver", "QPResult"):
        assert getattr(qp_mod, name) is getattr(auvlab, name)
    for name in ("MPCController", "LinearMPC", "StepInfo", "MPCConfig"):
        assert getattr(mpc_mod, name) is getattr(auvlab, name)


# ---------------------------------------------------------------------------------------------
# set_reference: a new reference without a rebuild
# ---------------------------------------------------------------------------------------------


def test_linear_mpc_set_reference_equals_a_fresh_controller():
    rng, A, B, _ = random_lti(5, nx=3, nu=1)
    F, G = np.eye(3) + 0.1 * A, 0.1 * B
    common = dict(Np=12, Nc=6, Q=[1.0, 0.5, 0.2], R=[0.5], du_min=[-2.0], du_max=[2.0])
    old_ref, new_ref = np.array([1.0, 0.0, 0.0]), np.array([-0.4, 0.2, 0.1])
    mpc = LinearMPC(F, G, x_ref=old_ref, **common)
    x, u_prev = rng.normal(size=3), np.zeros(1)
    for _ in range(5):  # some history: a warm start and a plan for the old reference
        u, _ = mpc.step(x, u_prev)
        x, u_prev = F @ x + G @ u, u
    mpc.set_reference(new_ref)
    u_set, info_set = mpc.step(x, u_prev)
    u_new, info_new = LinearMPC(F, G, x_ref=new_ref, **common).step(x, u_prev)
    u_old, _ = LinearMPC(F, G, x_ref=old_ref, **common).step(x, u_prev)
    assert abs(u_new[0] - u_prev[0]) < 2.0 - 1e-3  # an interior move: the test can fail
    assert abs(u_new[0] - u_old[0]) > 1e-2
    np.testing.assert_allclose(u_set, u_new, rtol=0, atol=1e-8)
    assert info_set.cost == pytest.approx(info_new.cost, rel=1e-7)
    np.testing.assert_array_equal(mpc.x_ref, new_ref)


def test_auv_set_reference_equals_a_fresh_controller(paper_start):
    x, u_prev = paper_start
    mpc = paper_controller(10)
    with threadpool_limits(1):
        for _ in range(8):
            u, _ = mpc.step(x, u_prev)
            x, u_prev = rk4_step(x, u, 0.25, mpc.vehicle, 5), u
        new_ref = X_M.copy()
        new_ref[STATES.index("u")] = 0.55  # just above the current speed: interior moves
        new_ref[STATES.index("theta")] = np.deg2rad(2.0)
        mpc.set_reference(new_ref)
        u_set, info_set = mpc.step(x, u_prev)
        u_new, info_new = paper_controller(10, x_ref=new_ref).step(x, u_prev)
        u_old, _ = paper_controller(10).step(x, u_prev)
    assert info_set.success and info_new.success
    assert np.max(np.abs(u_new - u_old)) > 1e-3  # the reference matters for this move
    np.testing.assert_allclose(u_set, u_new, rtol=0, atol=1e-6)  # RPM and rad
    assert info_set.cost == pytest.approx(info_new.cost, rel=1e-6)
    np.testing.assert_array_equal(mpc.config.x_ref, new_ref)
    np.testing.assert_array_equal(mpc.x_ref, new_ref)


def test_set_reference_validation(paper_start):
    from auvlab.exceptions import DimensionError, NonFiniteError

    mpc = paper_controller(5)
    with pytest.raises(DimensionError, match=r"x_ref: expected shape \(12,\)"):
        mpc.set_reference(np.zeros(11))
    bad = X_M.copy()
    bad[STATES.index("u")] = np.nan
    with pytest.raises(NonFiniteError, match="x_ref: .*'u'"):
        mpc.set_reference(bad)
    np.testing.assert_array_equal(mpc.x_ref, X_M)  # a rejected reference changes nothing
    lin = LinearMPC([[0.9]], [[0.1]], Np=3, Q=[1.0], R=[0.1], x_ref=[1.0])
    with pytest.raises(DimensionError, match=r"x_ref: expected shape \(1,\)"):
        lin.set_reference([1.0, 2.0])


@pytest.mark.parametrize(("Np", "Nc"), [(12, 4), (20, 20)])
def test_controller_qp_equals_the_public_pipeline(Np, Nc):
    """The controller's step (inlined ZOH, doubling prediction, no re-validation) builds the QP
    that the public path linearize → discretize → state_prediction → builder.build gives, and
    its applied move is DAQP's on that QP to 1e-8 of the rate limit, mid-transient (limits
    active)."""
    from auvlab.discretization import discretize
    from auvlab.linearization import linearize
    from auvlab.mpc import QPSolver
    from auvlab.paper import PaperScenario
    from auvlab.prediction import state_prediction
    from auvlab.simulate import simulate_closed_loop

    sc = PaperScenario()
    x0, u0 = sc.initial_condition()
    res = simulate_closed_loop(sc.controller(Np, Nc), x0, u0, 3.0, substeps=sc.substeps)
    ctrl = sc.controller(Np, Nc)
    seen = []
    real = ctrl.solver.solve
    ctrl.solver.solve = lambda qp: seen.append(qp) or real(qp)
    for k in (4, 8):
        x, up = res.x[:, k], res.u[:, k - 1]
        u_new, _ = ctrl.step(x, up)
        lin = linearize(ctrl.vehicle, x, up, inputs=ctrl.inputs, method="analytic")
        d = discretize(lin, dt=sc.dt)
        p = state_prediction(d.F, d.G, Np, Nc, d.h)
        X_free = p.c + np.tile(x, Np)  # x_k + the deviation prediction with ΔU = 0
        qp = ctrl.builder.build(X_free, p.Sdu, ctrl.x_ref, up[ctrl.input_indices])
        mine = seen[-1]
        for a, b in ((mine.P, qp.P), (mine.q, qp.q), (mine.G, qp.G), (mine.h, qp.h)):
            assert np.abs(a - b).max() <= 1e-9 * max(1.0, np.abs(b).max())
        z = QPSolver("daqp").solve(qp).z
        moved = (u_new - up)[ctrl.input_indices] / ctrl.builder.scale_u
        assert np.abs(moved - z[:2]).max() <= 1e-8
