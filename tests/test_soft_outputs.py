"""One slack per soft output, scaled by its bound, and the run-time exact-penalty check."""

from __future__ import annotations

import numpy as np
import pytest

import auvlab as auv


def _two_outputs(penalty=1e4, **kw):
    """x⁺ = x + u, two outputs: x_0 ≤ 0 cannot be met soon (x_0 = 5, |Δu| ≤ 0.1), x_1 ≤ 1 can."""
    return auv.LinearMPC(
        np.eye(2), np.eye(2), Np=5, Q=[1.0, 1.0], R=[0.01, 0.01], x_ref=[0.0, 3.0],
        du_min=[-0.1, -0.1], du_max=[0.1, 0.1], state_index=[0, 1], x_min=[-np.inf, -np.inf],
        x_max=[0.0, 1.0], soft=True, penalty=penalty, solver="daqp", **kw,
    )  # fmt: skip


def test_relaxing_one_output_leaves_the_other_bound_intact():
    mpc = _two_outputs()
    _, info = mpc.step([5.0, 0.0], [0.0, 0.0])
    assert info.success
    X = info.predicted_states
    assert X[0].max() > 0.5  # output 0 must be relaxed (its hard bound is infeasible)
    assert X[1].max() <= 1.0 + 1e-9  # output 1 keeps its own bound (one shared slack: 3 > 1)
    assert len(info.slacks) == 2 and info.slacks[0] > 0.1 and info.slacks[1] <= 1e-9
    assert info.slack == pytest.approx(max(info.slacks))
    assert info.penalty_exact is True
    assert 0.0 <= info.penalty_margin <= 1.0


def test_slack_is_a_fraction_of_its_bound():
    mpc = auv.LinearMPC(
        [[1.0]], [[1.0]], Np=3, Q=[1.0], R=[0.01], x_ref=[0.0], du_min=[-0.1], du_max=[0.1],
        state_index=[0], x_max=[2.0], soft=True, solver="daqp",
    )  # fmt: skip
    assert mpc.builder.slack_scale.tolist() == [2.0]
    _, info = mpc.step([5.0], [0.0])
    X = info.predicted_states
    # the relaxed bound is 2·(1 + s): the largest predicted state sits on it
    assert X[0].max() == pytest.approx(2.0 * (1.0 + info.slacks[0]), abs=1e-7)


def test_a_too_small_penalty_is_reported():
    mpc = _two_outputs(penalty=1e-3)
    _, info = mpc.step([5.0, 0.0], [0.0, 0.0])
    assert info.success and info.slacks[1] > 1e-6  # output 1 relaxed although it need not be
    assert info.penalty_exact is False


def test_paper_controller_reports_the_margin():
    sc = auv.paper.PaperScenario()
    x0, u0 = sc.initial_condition()
    mpc = sc.controller(10)
    assert mpc.builder.n_slack == 2  # pitch and depth
    np.testing.assert_allclose(mpc.builder.slack_scale, [11.0, np.deg2rad(30.0)])  # z, θ
    _, info = mpc.step(x0, u0)
    assert info.penalty_exact is True and info.penalty_margin is not None


def _pinned(penalty):
    """x⁺ = x + u, one soft output x ≤ 1 with the reference beyond it: the bound is active at
    zero slack when the penalty is large enough, and relaxed below the exact penalty."""
    return auv.LinearMPC(
        [[1.0]], [[1.0]], Np=4, Q=[1.0], R=[0.01], x_ref=[3.0], du_min=[-0.5], du_max=[0.5],
        state_index=[0], x_max=[1.0], soft=True, penalty=penalty, solver="daqp",
    )  # fmt: skip


def test_the_margin_is_the_distance_to_the_exact_penalty():
    """The margin m says how far ρ is above the smallest exact penalty ρ* = ρ (1 − m): a
    controller with a penalty a little above ρ* keeps the slack at zero, one a little below
    relaxes the bound (the exact-penalty theorem; independent of how m is computed)."""
    _, info = _pinned(1e3).step([0.9], [0.0])
    assert info.success and info.slacks[0] <= 1e-9
    m = info.penalty_margin
    assert m is not None and 0.0 < m < 1.0  # the soft row is active: m comes from multipliers
    rho_star = 1e3 * (1.0 - m)
    _, above = _pinned(1.05 * rho_star).step([0.9], [0.0])
    _, below = _pinned(0.95 * rho_star).step([0.9], [0.0])
    assert above.slacks[0] <= 1e-9
    assert below.slacks[0] > 1e-6


def test_the_margin_is_one_when_no_soft_row_is_active():
    mpc = _pinned(1e3)
    mpc.set_reference([0.0])  # toward the interior: the bound x ≤ 1 is not reached
    _, info = mpc.step([0.2], [0.0])
    assert info.success and info.penalty_margin == 1.0
