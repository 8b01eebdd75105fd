"""Part 2 with the trim at the speed over ground: the still-water steady state, so d = 0."""

from __future__ import annotations

import numpy as np

from auvlab.dynamics import state_derivative
from auvlab.grading.keys.ex10 import ekf_step, target_calculation
from auvlab.model import trim
from auvlab.vehicles.npsauv import NPSAUV

__all__ = ["ekf_step", "settled_disturbance", "target_calculation"]

CAUGHT_BY = ["test_settled_disturbance", "test_settled_disturbance_makes_the_model_the_plant"]
MESSAGE_CONTAINS = {"test_settled_disturbance": ["largest error", "speed over ground"]}


def settled_disturbance(speed, current_north, depth=10.0):
    """-f_nu at the still-water trim at `speed`: zero up to the trim's round-off."""
    x_ss, u_ss = trim(NPSAUV(), speed, depth)
    return -np.asarray(state_derivative(x_ss, u_ss))[6:]
