"""The Np = 10 pitch–heave episode of the paper's closed loop (notebook 08, section 3.1).

Claims checked: the loop of one sample is locally stable in level flight without a speed error and
unstable with one, only because the prediction model carries the stern-plane terms of the surge
force; and in closed loop those terms (in the prediction model alone) are what produce the episode,
which starts once the vehicle is more than 0.1 m/s too fast.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from threadpoolctl import threadpool_limits

import auvlab as auv
from auvlab import paper

# the stern-plane terms of X: delta_s^2 drag, q*delta_s, w*delta_s and their propeller versions
PLANE_SURGE_TERMS = ("Xdsds", "Xdsdsn", "Xqds", "Xwds", "Xqdsn", "Xwdsn")


class _NoPlaneSurgeTerms(paper.PaperScenario):
    def vehicle(self) -> auv.NPSAUV:
        return auv.NPSAUV(**dict.fromkeys(PLANE_SURGE_TERMS, 0.0))


class _PredictsWith:
    """An MPC with its own prediction model, in closed loop with ``plant``."""

    def __init__(self, mpc: auv.MPCController, plant: auv.NPSAUV) -> None:
        self.mpc, self.dt, self.vehicle = mpc, mpc.dt, plant

    def step(self, x, u_prev):
        return self.mpc.step(x, u_prev)


def _sample_jacobian(ctrl: auv.MPCController, x: np.ndarray, u_prev: np.ndarray) -> np.ndarray:
    """d(x_{k+1}, u_k) / d(x_k, u_{k-1}) of one closed-loop sample, the plant the full vehicle."""
    plant, idx = auv.NPSAUV(), ctrl.input_indices

    def sample(z: np.ndarray) -> np.ndarray:
        u_in = u_prev.copy()
        u_in[idx] = z[12:]
        u_k, _ = ctrl.step(z[:12], u_in)
        return np.concatenate([auv.rk4_step(z[:12], u_k, ctrl.dt, plant, 5), u_k[idx]])

    z0 = np.concatenate([x, u_prev[idx]])
    J = np.empty((z0.size, z0.size))
    for j in range(z0.size):
        dz = np.zeros(z0.size)
        dz[j] = 1e-6 * max(1.0, abs(z0[j]))
        J[:, j] = (sample(z0 + dz) - sample(z0 - dz)) / (2 * dz[j])
    return J


def _moving_part(J: np.ndarray) -> np.ndarray:
    """J without x, y, z, psi (nothing depends on them: unit columns, eigenvalue 1 each)."""
    pos = [auv.state_index(s) for s in ("x", "y", "z", "psi")]
    keep = [i for i in range(J.shape[0]) if i not in pos]
    np.testing.assert_allclose(J[np.ix_(keep, pos)], 0.0, atol=1e-8)
    return J[np.ix_(keep, keep)]


def test_level_flight_loop_loses_stability_with_a_speed_error_through_the_plane_terms():
    vehicle = auv.NPSAUV()
    x, u = auv.trim(vehicle, 1.0, 10.0)
    # the terms vanish to first order in level flight: both models linearize identically there
    lin_full = auv.linearize(vehicle, x, u, inputs=("n", "delta_s"))
    lin_cut = auv.linearize(_NoPlaneSurgeTerms().vehicle(), x, u, inputs=("n", "delta_s"))
    np.testing.assert_allclose(lin_full.A, lin_cut.A, atol=1e-9)
    np.testing.assert_allclose(lin_full.B, lin_cut.B, atol=1e-9)
    # ... but not to second order: at a deflected plane the full model brakes harder
    u_defl = u.copy()
    u_defl[auv.InputIdx.DELTA_S] = math.radians(-10.0)
    b_full = auv.linearize(vehicle, x, u_defl, inputs=("n", "delta_s")).B[auv.StateIdx.U, 1]
    b_cut = auv.linearize(_NoPlaneSurgeTerms().vehicle(), x, u_defl, inputs=("n", "delta_s"))
    assert b_full > 2.0 * b_cut.B[auv.StateIdx.U, 1] > 0.0

    radius = {}
    with threadpool_limits(1):
        for label, scenario_cls in (("full", paper.PaperScenario), ("cut", _NoPlaneSurgeTerms)):
            for e in (0.0, 0.2):
                ctrl = scenario_cls(speed_ref=1.0 - e, solver="daqp").controller(10)  # exact QPs
                J = _moving_part(_sample_jacobian(ctrl, x, u))
                ev = np.linalg.eigvals(J)
                radius[label, e] = ev[np.argmax(np.abs(ev))]
    assert abs(radius["full", 0.0]) < 1.0
    assert abs(radius["full", 0.0]) == pytest.approx(abs(radius["cut", 0.0]), abs=1e-6)
    # 0.2 m/s too fast: a growing oscillation (complex pair) with the plane terms, none without
    assert abs(radius["full", 0.2]) > 1.03 and abs(radius["full", 0.2].imag) > 1e-3
    assert abs(radius["cut", 0.2]) < 1.0


def test_np10_episode_comes_from_the_plane_terms_of_the_prediction_model():
    sc = paper.PaperScenario()
    x0, u0 = sc.initial_condition()
    t_final = 110.0
    default = paper.run(sc, horizons=(10,), t_final=t_final).results[10]
    cut = auv.simulate_closed_loop(
        _PredictsWith(_NoPlaneSurgeTerms().controller(10), sc.vehicle()), x0, u0, t_final
    )
    dare = paper.run(dataclasses.replace(sc, terminal="dare"), horizons=(10,), t_final=t_final)
    for r in (default, cut, dare.results[10]):
        assert all(i.status == "solved" and i.slack <= 1e-9 for i in r.info)  # no bound involved
    after30 = default.t[:-1] >= 30.0

    def plane_deg(r: auv.ClosedLoopResult) -> np.ndarray:
        return np.rad2deg(np.abs(r.input("delta_s")))

    assert plane_deg(default)[after30].max() > 15.0
    assert np.rad2deg(np.abs(default.state("theta")[:-1][after30])).max() > 8.0
    # the same controller predicting without the plane terms (plant unchanged): no episode
    assert plane_deg(cut)[after30].max() < 3.0
    assert np.rad2deg(np.abs(cut.state("theta")[:-1][after30])).max() < 2.0
    # with the DARE terminal weight there is still one; each starts while 0.1 m/s too fast
    for r in (default, dare.results[10]):
        onset = np.flatnonzero(after30 & (plane_deg(r) > 5.0))
        assert onset.size > 0
        assert r.state("u")[onset[0]] - sc.speed_ref > 0.1
