"""Settling time and overshoot on analytic step responses; Table 2 violations on a made-up log."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from auvlab.conventions import INPUTS, StateIdx
from auvlab.design import LIMIT_NAMES, limit_violations, step_metrics
from auvlab.exceptions import ConfigurationError, DimensionError, NonFiniteError
from auvlab.paper import PaperScenario
from auvlab.simulate import ClosedLoopResult


@pytest.mark.parametrize(("y0", "ref"), [(0.0, 1.0), (0.5, 1.0), (1.0, 0.5), (-2.0, 3.0)])
def test_first_order_settles_at_tau_ln100(y0, ref):
    tau = 7.0
    t = np.arange(0.0, 80.0, 0.05)
    y = ref + (y0 - ref) * np.exp(-t / tau)
    m = step_metrics(t, y, y0=y0, ref=ref)
    assert m.settling_time == pytest.approx(tau * math.log(100.0), abs=1e-3)
    assert m.overshoot_pct == 0.0
    assert m.final_value == pytest.approx(y[-1])


def test_first_order_band_is_a_fraction_of_the_step():
    tau = 3.0
    t = np.arange(0.0, 60.0, 0.01)
    y = 1.0 - np.exp(-t / tau)
    assert step_metrics(t, y, y0=0.0, ref=1.0, band=0.05).settling_time == pytest.approx(
        tau * math.log(20.0), abs=1e-3
    )
    # the paper's 0.5 -> 1 m/s step: 1 % of the step is 0.005 m/s, not 1 % of the reference
    y2 = 1.0 - 0.5 * np.exp(-t / tau)
    m = step_metrics(t, y2, y0=0.5, ref=1.0)
    assert m.settling_time == pytest.approx(tau * math.log(100.0), abs=1e-3)


def _second_order(t, zeta, wn):
    wd = wn * math.sqrt(1.0 - zeta**2)
    return 1.0 - np.exp(-zeta * wn * t) * (
        np.cos(wd * t) + zeta / math.sqrt(1.0 - zeta**2) * np.sin(wd * t)
    )


@pytest.mark.parametrize("zeta", [0.2, 0.5, 0.7])
def test_second_order_overshoot_and_settling(zeta):
    wn = 0.8
    t = np.arange(0.0, 120.0, 0.01)
    y = _second_order(t, zeta, wn)
    m = step_metrics(t, y, y0=0.0, ref=1.0)
    expected_os = 100.0 * math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta**2))
    assert m.overshoot_pct == pytest.approx(expected_os, abs=1e-3)
    # the last time |y - 1| = 0.01, found by root finding on the analytic response
    fine = np.arange(0.0, 120.0, 1e-3)
    err = np.abs(_second_order(fine, zeta, wn) - 1.0) - 0.01
    last = np.flatnonzero(err > 0)[-1]
    t_s = brentq(lambda s: abs(_second_order(np.array([s]), zeta, wn)[0] - 1.0) - 0.01,
                 fine[last], fine[last + 1])  # fmt: skip
    assert m.settling_time == pytest.approx(t_s, abs=2e-3)
    envelope = math.log(1.0 / (0.01 * math.sqrt(1.0 - zeta**2))) / (zeta * wn)
    assert m.settling_time <= envelope + 1e-9


def test_never_settled_and_settled_from_the_start():
    t = np.linspace(0.0, 10.0, 101)
    assert step_metrics(t, 0.5 * np.ones_like(t), y0=0.0, ref=1.0).settling_time is None
    m = step_metrics(t, np.ones_like(t), y0=0.0, ref=1.0)
    assert m.settling_time == 0.0
    ramp = np.minimum(t / 5.0, 1.0)  # reaches the band at 4.95 s
    assert step_metrics(t, ramp, y0=0.0, ref=1.0).settling_time == pytest.approx(4.95)


def test_bad_input_is_named():
    t = np.linspace(0.0, 1.0, 5)
    with pytest.raises(DimensionError, match="t, y"):
        step_metrics(t, np.zeros(4), y0=0.0, ref=1.0)
    with pytest.raises(ConfigurationError, match="band"):
        step_metrics(t, t, y0=0.0, ref=1.0, band=0.0)
    with pytest.raises(ConfigurationError, match="y0, ref"):
        step_metrics(t, t, y0=1.0, ref=1.0)
    with pytest.raises(NonFiniteError, match="y"):
        step_metrics(t, [0.0, np.nan, 0.0, 0.0, 0.0], y0=0.0, ref=1.0)
    with pytest.raises(DimensionError, match="increasing"):
        step_metrics(t[::-1], t, y0=0.0, ref=1.0)


def test_limit_violations_measure_each_limit():
    sc = PaperScenario()
    n = 6
    x = np.zeros((12, n + 1))
    x[StateIdx.Z] = 10.0
    u = np.zeros((5, n))
    i_n, i_ds = INPUTS.index("n"), INPUTS.index("delta_s")
    u[i_n] = [800.0, 810.0, 825.0, 1795.0, 1805.0, 1795.0]  # a 15 RPM move, 5 over 1800
    u[i_ds] = np.radians([0.0, 1.0, 2.5, 29.0, 30.0, 31.0])  # 1.5 deg move (0.5 over), 31 deg
    x[StateIdx.THETA, 3] = math.radians(31.0)
    x[StateIdx.Z, 4] = 11.5
    res = ClosedLoopResult(t=0.25 * np.arange(n + 1), x=x, u=u, dt=0.25)
    u0 = np.zeros(5)
    u0[i_n] = 800.0
    v = limit_violations(res, sc, u0)
    assert tuple(v) == LIMIT_NAMES
    # 1795 -> 1805 is 10 (allowed) but 825 -> 1795 is 970 RPM: the largest rate excess
    assert v["n_bounds"] == pytest.approx(5.0)
    assert v["n_rate"] == pytest.approx(970.0 - 10.0)
    assert v["delta_s_bounds"] == pytest.approx(math.radians(1.0))
    assert v["delta_s_rate"] == pytest.approx(math.radians(26.5 - 1.0))
    assert v["pitch_bounds_rad"] == pytest.approx(math.radians(1.0))
    assert v["depth_max_m"] == pytest.approx(0.5)
    ok = ClosedLoopResult(t=res.t, x=np.where(np.isfinite(x), 0.0, 0.0), u=np.tile(u0[:, None],
                          (1, n)), dt=0.25)  # fmt: skip
    assert all(val == 0.0 for val in limit_violations(ok, sc, u0).values())
