"""Nonlinear references on the full 12-state model: CasADi model, nonlinear MPC, time-optimal limit.

Needs the optional ``design`` extra (CasADi with IPOPT): ``pip install "auvlab[design]"``.
Importing this package does not import CasADi; the first function that needs it does, and raises
:class:`~auvlab.exceptions.MissingDependencyError` when it is missing.

- :mod:`~auvlab.nonlinear.model`: ẋ = f(x, u) in CasADi symbols, written from the equations of
  ``docs/vehicle.md`` (:func:`casadi_dynamics`, :func:`casadi_rk4`).
- :mod:`~auvlab.nonlinear.controller`: :class:`NonlinearMPC`, the paper's MPC cost and limits on
  the nonlinear model (multiple shooting, IPOPT).
- :mod:`~auvlab.nonlinear.time_optimal`: :func:`time_optimal`, the minimum time to reach and hold
  the speed band under Table 2's limits (the floor every design is measured against).

The formulations and measurements are in ``docs/design/nonlinear.md``.
"""

from __future__ import annotations

from .controller import IPOPT_OPTIONS, NMPCStepInfo, NonlinearMPC, closed_loop_cost
from .model import casadi_dynamics, casadi_rk4, casadi_rk4_lifted, symbolic_state_derivative
from .time_optimal import TimeOptimalResult, time_optimal

__all__ = [
    "IPOPT_OPTIONS",
    "NMPCStepInfo",
    "NonlinearMPC",
    "TimeOptimalResult",
    "casadi_dynamics",
    "casadi_rk4",
    "casadi_rk4_lifted",
    "closed_loop_cost",
    "symbolic_state_derivative",
    "time_optimal",
]
