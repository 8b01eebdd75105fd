"""The controllers' BLAS thread limit: one thread inside every step, the caller's count outside."""

from __future__ import annotations

import numpy as np
import pytest
from threadpoolctl import threadpool_info, threadpool_limits

import auvlab as auv
from auvlab.mpc import LinearMPC
from auvlab.mpc.threads import BlasThreads


def blas_threads() -> list[int]:
    return [d["num_threads"] for d in threadpool_info() if d["user_api"] == "blas"]


def recording_threads(ctrl, seen):
    """Wrap the controller's QP step so that it records the BLAS threads while the step runs."""
    real = ctrl.horizon.solve

    def solve(*args, **kw):
        seen.append(blas_threads())
        return real(*args, **kw)

    ctrl.horizon.solve = solve


@pytest.fixture
def two_threads():
    """The caller's setting: two BLAS threads (the test suite itself runs with one)."""
    with threadpool_limits(2):
        if not blas_threads() or min(blas_threads()) != 2:
            pytest.skip("this BLAS cannot run two threads here")
        yield


def paper_mpc():
    x0, u0 = auv.trim(speed=1.0, depth=10.0)
    ctrl = auv.MPCController(
        Np=10, Q={"u": 400.0, "theta": 400.0, "q": 400.0}, R={"n": 0.01, "delta_s": 300.0},
        x_ref=auv.state_vector(u=1.2, z=10.0),
        rate_bounds_per_s={"n": 40.0, "delta_s": np.deg2rad(4.0)},
    )  # fmt: skip
    return ctrl, x0, u0


def test_a_user_loop_outside_simulate_steps_with_one_thread_and_keeps_its_own(two_threads):
    ctrl, x, u = paper_mpc()
    seen: list[list[int]] = []
    recording_threads(ctrl, seen)
    for _ in range(3):  # the user's own loop, no simulate_closed_loop
        u, info = ctrl.step(x, u)
        assert info.success
        assert set(blas_threads()) == {2}  # restored between steps
    assert seen and all(set(s) == {1} for s in seen)


def test_linear_mpc_steps_with_one_thread(two_threads):
    ctrl = LinearMPC([[0.9]], [[0.1]], Np=10, Q=[1.0], R=[0.01], x_ref=[1.0])
    seen: list[list[int]] = []
    recording_threads(ctrl, seen)
    ctrl.step([0.0], [0.0])
    assert seen == [[1] * len(seen[0])] and set(blas_threads()) == {2}


def test_blas_threads_none_leaves_the_callers_count(two_threads):
    ctrl, x, u = paper_mpc()
    ctrl.blas_threads = None
    seen: list[list[int]] = []
    recording_threads(ctrl, seen)
    ctrl.step(x, u)
    assert all(set(s) == {2} for s in seen)


def test_the_limit_is_restored_when_the_step_raises(two_threads):
    ctrl, x, u = paper_mpc()
    with pytest.raises(auv.exceptions.DimensionError):
        ctrl.step(x[:5], u)
    assert set(blas_threads()) == {2}


def test_nested_limits_restore_in_order(two_threads):
    outer, inner = BlasThreads(1), BlasThreads(1)
    with outer:
        assert set(blas_threads()) == {1}
        with inner, outer:  # re-entrant: nothing to change inside
            assert set(blas_threads()) == {1}
        assert set(blas_threads()) == {1}
    assert set(blas_threads()) == {2}
