"""A controller builds its per-size tables when it is constructed, not in its first step.

The index tables of the move prediction and of the block-Toeplitz Hessian and the scan of the
loaded BLAS libraries are made once per size (per process for the scan) and cached; a first
step that made them cost 42 ms more than the next at Np = Nc = 160. Checked through the caches'
own counters: constructing the controller fills them, and the first step adds no miss.
"""

from __future__ import annotations

import pytest

from auvlab import prediction
from auvlab.mpc import qp as qp_module
from auvlab.mpc import threads
from auvlab.paper import PaperScenario


@pytest.mark.parametrize("Np, Nc", [(61, 61), (67, 7)])  # sizes no other test uses
def test_first_step_builds_no_table(Np, Nc):
    sc = PaperScenario()
    x, u = sc.initial_condition()
    threads._libraries.cache_clear()  # as in a fresh process
    ctrl = sc.controller(Np, Nc)
    assert threads._libraries.cache_info().currsize == 1  # scanned by the constructor
    toeplitz = ctrl.builder.n_du >= qp_module.TOEPLITZ_MIN_MOVES
    before = (
        prediction._move_index.cache_info().misses,
        qp_module._toeplitz_gather.cache_info().misses,
    )
    _, info = ctrl.step(x, u)
    assert info.success
    after = (
        prediction._move_index.cache_info().misses,
        qp_module._toeplitz_gather.cache_info().misses,
    )
    assert after == before  # every table the step used was there
    assert prediction._move_index.cache_info().hits >= 1
    if toeplitz:
        assert qp_module._toeplitz_gather.cache_info().hits >= 1
