"""The python-control system and the trim: labels, simulation, operating point, linearization."""

from __future__ import annotations

import dataclasses

import control as ct
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import auvlab as auv
from auvlab.exceptions import ConfigurationError, NonFiniteError

N_1MPS = 60 / (2 * np.pi) / 0.012


def _central_jacobians(x0, u0, vehicle, h=1e-6):
    def f(x, u):
        return auv.state_derivative(x, u, vehicle)

    A = np.column_stack([(f(x0 + h * e, u0) - f(x0 - h * e, u0)) / (2 * h) for e in np.eye(12)])
    steps = np.array([h, h, h, h, 1e-3])
    B = np.column_stack(
        [
            (f(x0, u0 + s * e) - f(x0, u0 - s * e)) / (2 * s)
            for s, e in zip(steps, np.eye(5), strict=True)
        ]
    )
    return A, B


def test_labels_and_rhs():
    sys = auv.auv_nlsys(name="npsauv")
    assert isinstance(sys, ct.NonlinearIOSystem) and sys.name == "npsauv"
    assert tuple(sys.state_labels) == auv.STATES
    assert tuple(sys.output_labels) == auv.STATES
    assert tuple(sys.input_labels) == auv.INPUTS
    assert sys.isctime()
    rng = np.random.default_rng(0)
    x = auv.state_vector(u=1.2, theta=0.1, q=0.01, w=0.05)
    u = np.r_[rng.normal(scale=0.1, size=4), 1000.0]
    np.testing.assert_array_equal(sys._rhs(0.0, x, u), auv.state_derivative(x, u))
    np.testing.assert_array_equal(sys.output(0.0, x, u), x)


def test_params_override_the_vehicle():
    sys = auv.auv_nlsys()
    x, u = auv.state_vector(u=1.5, w=0.1, q=0.02), auv.input_vector(n=1200.0, delta_s=0.05)
    mss = auv.NPSAUV(variant="mss")
    resp = ct.input_output_response(
        sys, [0.0, 0.5], np.tile(u[:, None], 2), x, params={"vehicle": mss}
    )
    ref = solve_ivp(
        lambda t, y: auv.state_derivative(y, u, mss), (0, 0.5), x, rtol=1e-10, atol=1e-12
    )
    np.testing.assert_allclose(resp.states[:, -1], ref.y[:, -1], rtol=1e-6, atol=1e-8)


def test_input_output_response_matches_solve_ivp():
    sys = auv.auv_nlsys()
    x0, u0 = auv.trim(speed=1.0, depth=10.0)
    u_step = u0.copy()
    u_step[auv.InputIdx.DELTA_S] = np.deg2rad(5.0)
    t = np.linspace(0.0, 20.0, 41)
    kw = {"rtol": 1e-10, "atol": 1e-12, "method": "DOP853"}
    resp = ct.input_output_response(
        sys, t, np.tile(u_step[:, None], t.size), x0, solve_ivp_kwargs=kw
    )
    ref = solve_ivp(lambda s, y: auv.state_derivative(y, u_step), (0, 20), x0, t_eval=t, **kw)
    np.testing.assert_allclose(resp.states, ref.y, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(resp.outputs, resp.states)
    theta = resp.states[auv.StateIdx.THETA]
    assert theta[-1] < -0.01  # δ_s > 0 pitches the nose down (M_ds < 0)


@pytest.mark.parametrize("variant", ["corrected", "mss"])
def test_trim_at_1_mps(variant):
    vehicle = auv.NPSAUV(variant=variant)
    x0, u0 = auv.trim(vehicle, speed=1.0, depth=10.0)
    assert u0[auv.InputIdx.N] == pytest.approx(795.7747, abs=1e-4)
    np.testing.assert_allclose(u0[:4], 0.0, atol=1e-12)
    np.testing.assert_allclose(x0, auv.state_vector(z=10.0, u=1.0), atol=1e-12)
    xdot = auv.state_derivative(x0, u0, vehicle)
    assert xdot[0] == pytest.approx(1.0)
    # "mss" keeps its 1e-10 guard in u + eps: thrust off by a relative 2e-10 (u̇ ≈ 2e-12)
    np.testing.assert_allclose(xdot[1:], 0.0, atol=1e-12 if variant == "corrected" else 1e-11)


def test_trim_other_speed_and_modified_vehicle_needs_the_root_solve():
    x0, u0 = auv.trim(speed=1.5, depth=3.0)
    assert u0[-1] == pytest.approx(1.5 / 0.012 * 60 / (2 * np.pi), rel=1e-12)
    assert x0[auv.StateIdx.Z] == 3.0
    heavy = dataclasses.replace(auv.NPSAUV(), W=53400.0 * 1.001, r_g=(0.01, 0.0, 0.061))
    x1, u1 = auv.trim(heavy, speed=1.0)
    xdot = auv.state_derivative(x1, u1, heavy)
    np.testing.assert_allclose(xdot[1:], 0.0, atol=1e-9)
    assert abs(u1[auv.InputIdx.DELTA_S]) > 1e-3 and abs(x1[auv.StateIdx.THETA]) > 1e-3
    # level flight: the depth rate −u sinθ + w cosθ vanishes although θ ≠ 0
    assert abs(xdot[auv.StateIdx.Z]) < 1e-9


def test_trim_bad_arguments():
    with pytest.raises(ConfigurationError, match="speed"):
        auv.trim(speed=-1.0)
    with pytest.raises(NonFiniteError, match="depth"):
        auv.trim(depth=np.nan)
    with pytest.raises(ConfigurationError, match="vehicle"):
        auv.trim(vehicle=object())


@pytest.mark.filterwarnings("ignore:number of constraints:UserWarning")
def test_find_operating_point_finds_the_trim_rpm():
    sys = auv.auv_nlsys()
    x0 = auv.state_vector(z=10.0, u=1.0)
    u_guess = auv.input_vector(n=700.0)
    dx0 = np.zeros(12)
    dx0[auv.StateIdx.X] = 1.0  # moving north at 1 m/s; every other derivative zero
    op = ct.find_operating_point(
        sys,
        x0,
        u_guess,
        state_indices=list(range(12)),  # the state is given: find the input
        input_indices=[0, 1, 2, 3],  # planes fixed at 0, n free
        derivs=dx0,
        deriv_indices=list(range(1, 12)),
        root_method="lm",  # over-determined (11 conditions, 1 unknown): least squares
        return_result=True,
    )
    assert op.result.success
    assert op.inputs[auv.InputIdx.N] == pytest.approx(795.7747, abs=1e-4)
    np.testing.assert_allclose(auv.state_derivative(op.states, op.inputs)[1:], 0.0, atol=1e-10)


@pytest.mark.parametrize("speed", [1.0, 1.5])
def test_linearize_matches_central_differences(speed):
    sys = auv.auv_nlsys()
    x0, u0 = auv.trim(speed=speed)
    x0[auv.StateIdx.THETA] = 0.05  # not only at the trim: a slightly pitched state
    lin = ct.linearize(sys, x0, u0, copy_names=True)
    A, B = _central_jacobians(x0, u0, auv.NPSAUV())
    # python-control uses one-sided differences with a fixed step of 1e-6
    np.testing.assert_allclose(lin.A, A, rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(lin.B, B, rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(lin.C, np.eye(12), atol=1e-8)
    assert list(lin.state_labels) == list(auv.STATES)
    # a physically meaningful entry: surge damping ∂u̇/∂u = −2 r2 C_d0 u · (M⁻¹)_00 (+ coupling)
    Minv = np.linalg.inv(auv.mass_matrix(auv.NPSAUV()))
    r2 = 0.5 * 1025 * 5.3**2
    assert A[6, 6] == pytest.approx(-2 * r2 * 0.00385 * speed * Minv[0, 0], rel=0.02)
