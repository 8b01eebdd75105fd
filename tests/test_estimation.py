"""Sensors, the EKF and the disturbance-augmented model (auvlab.estimation)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

import auvlab as auv
from auvlab.estimation import (
    AUVEstimator,
    DisturbanceModel,
    ExtendedKalmanFilter,
    Sensor,
    SensorModel,
    detectability,
    ideal_sensors,
    noisy_sensors,
)

filterpy_kalman = pytest.importorskip("filterpy.kalman")


def _linear_case(rng):
    n, m, ny = 4, 2, 2
    A = rng.normal(size=(n, n)) - 1.5 * np.eye(n)
    B = rng.normal(size=(n, m))
    C = rng.normal(size=(ny, n))
    Qd = np.diag(rng.uniform(0.01, 0.1, n))
    R = np.diag(rng.uniform(0.1, 0.5, ny))
    return A, B, C, Qd, R


def test_ekf_on_a_linear_model_is_the_kalman_filter_of_filterpy(rng):
    A, B, C, Qd, R = _linear_case(rng)
    dt = 0.2
    n = A.shape[0]
    ekf = ExtendedKalmanFilter(
        lambda x, u: (A, B, A @ x + B @ u), x0=np.ones(n), P0=np.eye(n), Q=Qd, C=C, R=R, dt=dt
    )
    # filterpy's KalmanFilter with the exact ZOH of (A, B), from scipy (independent of auvlab)
    F = scipy.linalg.expm(A * dt)
    Gamma = np.linalg.solve(A, F - np.eye(n))  # ∫e^{Aτ}dτ, A invertible here
    kf = filterpy_kalman.KalmanFilter(dim_x=n, dim_z=C.shape[0], dim_u=B.shape[1])
    kf.x, kf.P, kf.F, kf.B, kf.H, kf.Q, kf.R = np.ones(n), np.eye(n), F, Gamma @ B, C, Qd, R
    x_true = rng.normal(size=n)
    for _ in range(30):
        y = C @ x_true + rng.normal(size=C.shape[0]) * 0.3
        ekf.update(y)
        kf.update(y)
        np.testing.assert_allclose(ekf.x, kf.x, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(ekf.P, kf.P, rtol=1e-10, atol=1e-12)
        u = rng.normal(size=B.shape[1])
        ekf.predict(u)
        kf.predict(u=u)
        np.testing.assert_allclose(ekf.x, kf.x, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(ekf.P, kf.P, rtol=1e-10, atol=1e-12)
        x_true = F @ x_true + Gamma @ B @ u


def test_ekf_partial_update_uses_only_the_available_rows(rng):
    A, B, C, Qd, R = _linear_case(rng)
    n = A.shape[0]
    model = lambda x, u: (A, B, A @ x + B @ u)  # noqa: E731
    full = ExtendedKalmanFilter(
        model, x0=np.zeros(n), P0=np.eye(n), Q=Qd, C=C[:1], R=R[:1, :1], dt=0.1
    )
    part = ExtendedKalmanFilter(model, x0=np.zeros(n), P0=np.eye(n), Q=Qd, C=C, R=R, dt=0.1)
    y = np.array([1.0, np.nan])
    part.update(y, available=[True, False])
    full.update(y[:1])
    np.testing.assert_allclose(part.x, full.x)
    np.testing.assert_allclose(part.P, full.P)


def test_ekf_bad_arguments():
    ok = dict(x0=[0.0], P0=[[1.0]], Q=[[0.0]], C=[[1.0]], R=[[1.0]], dt=0.1)
    model = lambda x, u: (np.zeros((1, 1)), np.zeros((1, 1)), np.zeros(1))  # noqa: E731
    with pytest.raises(auv.ConfigurationError, match="R: expected a positive definite"):
        ExtendedKalmanFilter(model, **{**ok, "R": [[0.0]]})
    with pytest.raises(auv.ConfigurationError, match="P0"):
        ExtendedKalmanFilter(model, **{**ok, "P0": [[-1.0]]})
    with pytest.raises(auv.ConfigurationError, match="model"):
        ExtendedKalmanFilter("f", **ok)
    with pytest.raises(auv.DimensionError, match="y"):
        ExtendedKalmanFilter(model, **ok).update([1.0, 2.0])


def test_sensor_model_noise_statistics_and_rows(rng):
    s = noisy_sensors()
    assert "x" not in s.labels and "y" not in s.labels and len(s.labels) == 10
    x0, _ = auv.trim(speed=1.0, depth=10.0)
    Y = np.array([s.measure(x0, rng) for _ in range(4000)])
    std = np.sqrt(np.diag(s.noise_covariance))
    np.testing.assert_allclose(Y.std(axis=0), std, rtol=0.05)
    assert np.all(np.abs(Y.mean(axis=0) - x0[s.index]) < 4 * std / np.sqrt(4000))
    # seeded: the same generator state gives the same noise
    a = s.measure(x0, np.random.default_rng(3))
    b = s.measure(x0, np.random.default_rng(3))
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(ideal_sensors().measure(x0), x0)


def test_sensor_rates_and_errors():
    slow = SensorModel((Sensor("dvl", ("u",), (0.01,), 2.0), Sensor("p", ("z",), (0.1,), 10.0)))
    avail = np.array([slow.available(k, 0.25) for k in range(6)])
    assert avail[:, slow.labels.index("u")].tolist() == [True, False, True, False, True, False]
    assert avail[:, slow.labels.index("z")].all()
    with pytest.raises(auv.ConfigurationError, match="measured twice"):
        SensorModel((Sensor("a", ("u",), (0.1,), 1.0), Sensor("b", ("u",), (0.1,), 1.0)))
    with pytest.raises(auv.ConfigurationError, match="unknown state"):
        Sensor("a", ("speed",), (0.1,), 1.0)
    with pytest.raises(auv.ConfigurationError, match="rng"):
        noisy_sensors().measure(np.zeros(12))


def test_disturbance_model_jacobian_matches_central_differences():
    dm = DisturbanceModel()
    x0, u0 = auv.trim(speed=1.0, depth=10.0)
    xi = np.concatenate([x0 + 0.05, [0.01, -0.02, 0.03, 0.0, 0.001, -0.002]])
    lin = dm.linearization(xi, u0)

    def f(z):
        return dm.linearization(z, u0).f

    J = np.empty_like(lin.A)
    for j in range(xi.size):
        e = np.zeros(xi.size)
        e[j] = 1e-6 * max(1.0, abs(xi[j]))
        J[:, j] = (f(xi + e) - f(xi - e)) / (2 * e[j])
    np.testing.assert_allclose(lin.A, J, rtol=1e-5, atol=1e-7)


def test_detectability_condition():
    dm = DisturbanceModel()
    x0, u0 = auv.trim(speed=1.0, depth=10.0)
    lin = dm.linearization(np.concatenate([x0, np.zeros(6)]), u0)
    keep = [i for i, s in enumerate(auv.STATES) if s not in ("x", "y")]
    ok = detectability(lin.A, lin.E, noisy_sensors().C, dt=0.25, keep=keep)
    assert ok.detectable and ok.rank == ok.required == 16
    # without the DVL the surge/sway/heave biases cannot be told from the velocities
    no_dvl = SensorModel(tuple(s for s in noisy_sensors().sensors if s.name != "dvl"))
    bad = detectability(lin.A, lin.E, no_dvl.C, dt=0.25, keep=keep)
    assert not bad.detectable
    # x, y are never observed: the full state is not detectable
    assert not detectability(lin.A, lin.E, noisy_sensors().C, dt=0.25).plant_detectable


def test_estimator_in_a_current_recovers_state_and_bias(rng):
    """Open loop at trim in a 0.2 m/s head current: the EKF's errors fall below the raw noise."""
    x0, u0 = auv.trim(speed=1.0, depth=10.0)
    sensors = noisy_sensors()
    est = AUVEstimator(sensors, sensors.measure(x0, rng) @ sensors.C, dt=0.25)
    n = 320
    res = auv.simulate_open_loop(
        auv.NPSAUV(), x0, np.tile(u0[:, None], (1, n)), 0.25, current=[-0.2, 0.0, 0.0]
    )
    err = []
    for k in range(n):
        est.update(sensors.measure(res.x[:, k], rng), k)
        err.append(est.x_hat - res.x[:, k])
        est.predict(u0)
    err = np.array(err[160:])
    rms = np.sqrt((err**2).mean(axis=0))
    std = np.sqrt(np.diag(sensors.noise_covariance))
    for name in ("u", "theta", "z"):
        i = auv.STATES.index(name)
        assert rms[i] < std[sensors.labels.index(name)], name
    # the bias is the plant's acceleration the still-water model misses: f_current − f
    x_end = res.x[:, n - 1]
    miss = auv.state_derivative_in_current(x_end, u0, [-0.2, 0.0, 0.0]) - auv.state_derivative(
        x_end, u0
    )
    assert est.d_hat[0] == pytest.approx(miss[auv.StateIdx.U], rel=0.1)


def test_disturbance_model_rows_and_inputs_by_name():
    # no disturbance rows is the plain estimator's model (the EKF without d of notebook 10)
    plain = DisturbanceModel(rows=())
    assert (plain.nd, plain.n, plain.E.shape) == (0, 12, (12, 0))
    model = DisturbanceModel(rows=["w", "u"], inputs="n")
    assert model.rows == ("w", "u") and model.inputs == ("n",)
    np.testing.assert_array_equal(np.flatnonzero(model.E.T), [8, 18])  # w (index 8), u (6) + 12
    for kwargs, needle in [
        ({"rows": ["theta"]}, "rows: unknown name 'theta'"),
        ({"rows": ["u", "u"]}, "rows: names must be distinct"),
        ({"inputs": ["n", "rudder"]}, "inputs: unknown name 'rudder'"),
        ({"inputs": ["n", "n"]}, "inputs: names must be distinct"),
    ]:
        with pytest.raises(auv.ConfigurationError, match=needle):
            DisturbanceModel(**kwargs)
