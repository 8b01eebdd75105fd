"""Offset-free MPC from measurements: sensors → EKF with disturbance states → target → MPC.

:class:`OffsetFreeController` closes the loop from measurements. At each sample k it

1. measures the true state through a :class:`~auvlab.estimation.SensorModel` (its own seeded
   ``rng``; the positions x, y are not measured),
2. updates the EKF of the disturbance-augmented vehicle (:class:`~auvlab.estimation.AUVEstimator`)
   with the sensors that delivered: x̂_{k|k}, d̂_k,
3. gives the MPC the estimate and, when the MPC has ``P="lqr"``, the disturbance E d̂: the
   prediction's drift becomes f(x̂, u_{k−1}) + E d̂, the target (x_s, u_s) is the vehicle's level
   steady state at the reference speed for this d̂ (:class:`~auvlab.mpc.target.SteadyStateTracker`),
   and the terminal cost is the DARE of the Δu-augmented model around it
   (:mod:`auvlab.mpc.terminal`),
4. applies the MPC's input and predicts the EKF with it.

It has ``dt``, ``vehicle`` and ``step(x, u_prev)``, so :func:`auvlab.simulate_closed_loop` runs it
like any controller (the simulator hands it the true state, which only the sensors see). Why the
loop is then offset-free, and the detectability condition: :mod:`auvlab.estimation.disturbance`.

**Which target.** The steady state of the prediction model linearized at the current state is a
poor target far from trim (from the paper's start, u = 0.5 m/s, θ = 10°, that linear model's level
steady state at 1 m/s needs θ_s ≈ −27° and δ_s ≈ 70°); the target is therefore the vehicle's
nonlinear steady state, followed by one Newton step per sample. The two agree once the state is
at the target, which is where offset-freeness is decided.

Examples
--------
>>> import numpy as np, auvlab as auv
>>> from auvlab.estimation import ideal_sensors
>>> from auvlab.mpc.offset_free import OffsetFreeController
>>> sc = auv.paper.PaperScenario()
>>> x0, u0 = auv.trim(speed=1.0, depth=10.0)
>>> ctl = OffsetFreeController(sc.controller(10, terminal="lqr"), ideal_sensors(), x0)
>>> res = auv.simulate_closed_loop(ctl, x0, u0, 5.0, current=[-0.2, 0.0, 0.0])
>>> res.info[-1].terminal, res.info[-1].target, bool(ctl.history[-1].d_hat[0] < 0)
('lqr', 'optimal', True)
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from .._validation import as_vector
from ..conventions import N_STATES, STATES
from ..estimation import AUVEstimator, SensorModel
from ..exceptions import ConfigurationError
from .controller import MPCController
from .info import StepInfo

__all__ = ["EstimationStep", "OffsetFreeController"]


@dataclasses.dataclass(frozen=True)
class EstimationStep:
    """What the estimator did in one sample (:attr:`OffsetFreeInfo.estimation`)."""

    x_hat: np.ndarray
    d_hat: np.ndarray
    error: np.ndarray
    target_status: str


class OffsetFreeController:
    """Observer + target + MPC, from measurements (see the module docstring).

    Parameters
    ----------
    mpc : MPCController
        The MPC. With ``P="lqr"`` it also receives the disturbance estimate (offset-free:
        target, disturbance in the prediction, the Δu-model terminal cost); otherwise only the
        state estimate.
    sensors : SensorModel
        What is measured.
    x0 : (12,) array_like
        The initial estimate (e.g. the first measurement completed with x = y = 0).
    rng : numpy.random.Generator, optional
        Measurement noise (required for noisy sensors).
    disturbance_rows : sequence of str or None, optional
        Acceleration biases estimated (default: all six with ``P="lqr"``, none otherwise).
    **estimator_options
        Passed to :class:`~auvlab.estimation.AUVEstimator`.

    Attributes
    ----------
    estimator : AUVEstimator
    history : list of EstimationStep
        One per step: x̂, d̂, the estimation error x̂ − x and the target status.
    """

    def __init__(
        self,
        mpc: MPCController,
        sensors: SensorModel,
        x0: ArrayLike,
        *,
        rng: np.random.Generator | None = None,
        disturbance_rows: Sequence[str] | str | None = "auto",
        **estimator_options: object,
    ) -> None:
        if not isinstance(mpc, MPCController):
            raise ConfigurationError(
                f"mpc: expected an auvlab.MPCController, got {type(mpc).__name__}"
            )
        self.mpc = mpc
        self.dt = mpc.dt
        self.vehicle = mpc.vehicle
        self.sensors = sensors
        self.rng = rng
        self.offset_free = mpc.horizon.problem.terminal == "lqr"
        if disturbance_rows == "auto":
            disturbance_rows = ("u", "v", "w", "p", "q", "r") if self.offset_free else None
        self.estimator = AUVEstimator(
            sensors,
            x0,
            dt=mpc.dt,
            vehicle=mpc.vehicle,
            inputs=mpc.inputs,
            disturbance_rows=disturbance_rows,
            **estimator_options,  # type: ignore[arg-type]
        )
        self.history: list[EstimationStep] = []
        self._k = 0

    @property
    def x_ref(self) -> np.ndarray:
        """The MPC's reference."""
        return self.mpc.x_ref

    def step(self, x: ArrayLike, u_prev: ArrayLike) -> tuple[np.ndarray, StepInfo]:
        """Measure the true state ``x``, estimate, control, predict; returns (u_k, info)."""
        xv = as_vector(x, "x", N_STATES, labels=STATES)
        y = self.sensors.measure(xv, self.rng)
        x_hat = self.estimator.update(y, self._k)
        self._k += 1
        d_hat = self.estimator.d_hat
        if self.offset_free:
            self.mpc.set_disturbance(self.estimator.model.E @ d_hat)
        u, info = self.mpc.step(x_hat, u_prev)
        self.estimator.predict(u)
        status = self.mpc.target.status if self.mpc.target is not None else ""
        self.history.append(EstimationStep(x_hat, d_hat, x_hat - xv, status))
        return u, dataclasses.replace(info, estimate=x_hat)

    def estimation_errors(self) -> np.ndarray:
        """(12, N) the estimation error x̂_{k|k} − x_k of every step."""
        return np.array([h.error for h in self.history]).T
