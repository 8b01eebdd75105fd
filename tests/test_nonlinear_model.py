"""The CasADi vehicle model against auvlab's numpy model, its fast form and its exact Jacobian.

:func:`auvlab.nonlinear.casadi_dynamics` is a separate transcription of the equations of
``docs/vehicle.md`` into CasADi symbols. It must give the same ẋ as
:func:`auvlab.state_derivative` and :class:`auvlab._fast.FastModel` on random states and inputs
away from any fitting grid, for every variant, for a vehicle with changed coefficients (and must
*not* agree with the unchanged vehicle there), in a current, and its automatic Jacobian must
equal :func:`auvlab.jacobian`.
"""

import dataclasses

import numpy as np
import pytest

import auvlab as auv
from auvlab._fast import FastModel

ca = pytest.importorskip("casadi")
from auvlab.nonlinear import casadi_dynamics, casadi_rk4, casadi_rk4_lifted  # noqa: E402

VEHICLES = {
    "corrected": auv.NPSAUV(),
    "mss": auv.NPSAUV("mss"),
    "corrected+mss-propeller": auv.NPSAUV("corrected", propeller_form="mss"),
}


def random_points(seed: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    """States and inputs drawn off any grid: forward speed, angles up to 70°, all rates."""
    rng = np.random.default_rng(seed)
    X = np.vstack([
        rng.uniform(-100, 100, (3, n)), rng.uniform(-1.2, 1.2, (3, n)),
        rng.uniform(0.05, 2.5, (1, n)), rng.uniform(-0.8, 0.8, (5, n)),
    ])  # fmt: skip
    U = np.vstack([rng.uniform(-0.6, 0.6, (4, n)), rng.uniform(0.0, 1800.0, (1, n))])
    return X, U


def relative_error(a: np.ndarray, b: np.ndarray) -> float:
    """Largest |a − b| relative to the size of each ẋ row over the sample (rows differ in units)."""
    scale = np.abs(b).max(axis=1, keepdims=True) + 1e-300
    return float(np.max(np.abs(a - b) / scale))


def casadi_batch(f, X, U):
    return np.asarray(f.map(X.shape[1])(X, U))


@pytest.mark.parametrize("name", list(VEHICLES))
def test_state_derivative_equals_numpy_and_fast_model(name):
    v = VEHICLES[name]
    X, U = random_points(1, 400)
    f = casadi_dynamics(v)
    got = casadi_batch(f, X, U)
    ref = auv.state_derivative_batch(X, U, v)
    fm = FastModel(v)
    fast = np.stack([fm.f(X[:, k], U[:, k]) for k in range(X.shape[1])], axis=1)
    assert np.all(np.isfinite(ref))
    assert relative_error(got, ref) < 1e-10
    assert relative_error(got, fast) < 1e-10


def perturbed(v: auv.NPSAUV) -> auv.NPSAUV:
    """The vehicle with a handful of coefficients of every force group changed by 10-30 %."""
    changes = {
        "Xudot": 1.2, "Zwdot": 0.9, "Mqdot": 1.1, "Cd0": 1.3, "Zw": 0.8, "Muq": 1.25,
        "Mds": 0.85, "Zqn": 1.3, "Mwn": 0.7, "Cdz": 1.2, "Yv": 1.1, "Kp": 0.9, "Ct_coeff": 1.2,
    }  # fmt: skip
    return dataclasses.replace(v, **{k: getattr(v, k) * s for k, s in changes.items()},
                               r_g=(0.01, -0.005, 0.08), Iy=v.Iy * 1.1)  # fmt: skip


@pytest.mark.parametrize("name", ["corrected", "mss"])
def test_follows_a_changed_vehicle_and_a_changed_law_is_detected(name):
    v = VEHICLES[name]
    w = perturbed(v)
    X, U = random_points(2, 300)
    got = casadi_batch(casadi_dynamics(w), X, U)
    assert relative_error(got, auv.state_derivative_batch(X, U, w)) < 1e-10
    # the unchanged model is far outside the tolerance: the comparison can fail
    assert relative_error(casadi_batch(casadi_dynamics(v), X, U),
                          auv.state_derivative_batch(X, U, w)) > 1e-3  # fmt: skip


def test_variants_differ_where_the_sign_errors_act():
    X, U = random_points(3, 50)
    a = casadi_batch(casadi_dynamics(VEHICLES["corrected"]), X, U)
    b = casadi_batch(casadi_dynamics(VEHICLES["mss"]), X, U)
    assert relative_error(a, b) > 1e-3


@pytest.mark.parametrize("name", list(VEHICLES))
def test_jacobian_equals_the_exact_jacobian(name):
    v = VEHICLES[name]
    x, u = ca.SX.sym("x", 12), ca.SX.sym("u", 5)
    xdot = casadi_dynamics(v)(x, u)
    jac = ca.Function("J", [x, u], [ca.jacobian(xdot, x), ca.jacobian(xdot, u)])
    X, U = random_points(4, 60)
    worst = 0.0
    for k in range(X.shape[1]):
        A, B = auv.jacobian(X[:, k], U[:, k], v)
        Ac, Bc = (np.asarray(m) for m in jac(X[:, k], U[:, k]))
        ref, got = np.hstack([A, B]), np.hstack([Ac, Bc])
        scale = np.abs(ref).max(axis=1, keepdims=True) + 1e-300
        worst = max(worst, float(np.max(np.abs(got - ref) / scale)))
    assert worst < 1e-8


def test_jacobian_is_finite_at_rest_in_the_cross_flow():
    """v = w = q = r = 0 (the paper's start): the cross-flow speed's root has a finite slope."""
    x = auv.state_vector(u=0.5, z=10.0, theta=0.17)
    u = auv.input_vector(n=400.0)
    xs, us = ca.SX.sym("x", 12), ca.SX.sym("u", 5)
    jac = ca.Function("J", [xs, us], [ca.jacobian(casadi_dynamics()(xs, us), xs)])
    A = np.asarray(jac(x, u))
    A_ref, _ = auv.jacobian(x, u)
    assert np.all(np.isfinite(A))
    assert np.allclose(A, A_ref, rtol=1e-8, atol=1e-10)


def test_current_equals_the_relative_velocity_plant():
    vc = np.array([0.3, -0.2, 0.05])
    f = casadi_dynamics(auv.NPSAUV(), current=vc)
    X, U = random_points(5, 100)
    plant = auv.current_plant(vc)
    ref = np.stack([plant(0.0, X[:, k], U[:, k]) for k in range(X.shape[1])], axis=1)
    got = casadi_batch(f, X, U)
    assert relative_error(got, ref) < 1e-10
    still = casadi_batch(casadi_dynamics(auv.NPSAUV()), X, U)
    assert relative_error(still, ref) > 1e-3


def test_rk4_step_matches_the_simulator_and_the_lifted_form():
    v = auv.NPSAUV()
    X, U = random_points(6, 20)
    F = casadi_rk4(casadi_dynamics(v), 0.25, 5)
    stages, residual = casadi_rk4_lifted(casadi_dynamics(v), 0.25, 5)
    for k in range(X.shape[1]):
        ref = auv.rk4_step(X[:, k], U[:, k], 0.25, v, substeps=5)
        got = np.asarray(F(X[:, k], U[:, k])).ravel()
        assert np.allclose(got, ref, rtol=1e-12, atol=1e-12)
        K = stages(X[:, k], U[:, k])
        r, x_next = residual(X[:, k], K, U[:, k])
        assert float(np.abs(np.asarray(r)).max()) == 0.0
        assert np.allclose(np.asarray(x_next).ravel(), ref, rtol=1e-12, atol=1e-12)
        r_bad, _ = residual(X[:, k], K + 1e-3, U[:, k])
        assert float(np.abs(np.asarray(r_bad)).max()) > 1e-4


def test_bad_arguments_are_named():
    with pytest.raises(auv.ConfigurationError, match="vehicle"):
        casadi_dynamics("npsauv")
    with pytest.raises(auv.ConfigurationError, match="current"):
        casadi_dynamics(current=[20.0, 0.0, 0.0])
    with pytest.raises(auv.ConfigurationError, match="current"):
        casadi_dynamics(current=lambda t: [0.0, 0.0, 0.0])
    with pytest.raises(auv.DimensionError, match="current"):
        casadi_dynamics(current=[0.1, 0.2])
    with pytest.raises(auv.ConfigurationError, match="dt"):
        casadi_rk4(casadi_dynamics(), -1.0)


def test_missing_casadi_names_the_extra(monkeypatch):
    import builtins

    from auvlab.nonlinear import backend

    real = builtins.__import__

    def no_casadi(name, *args, **kwargs):
        if name == "casadi" or name.startswith("casadi."):
            raise ImportError("No module named 'casadi'")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_casadi)
    with pytest.raises(auv.MissingDependencyError, match=r"auvlab\[design\]"):
        backend.casadi_module("casadi_dynamics")
