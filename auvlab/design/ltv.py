"""LTV MPC: the model linearized along the previous plan instead of once at the current state.

The paper's controller (:class:`~auvlab.mpc.MPCController`) linearizes the vehicle once per
sample, at (x_k, u_{k−1}), and predicts the whole horizon with that one affine model. Over a
long horizon on a transient (the speed doubles, the propeller speed with it) that model is
wrong far from x_k. :class:`LTVMPCController` instead

1. takes the previous sample's plan of inputs, shifted by one step (its last input held), as
   the **nominal inputs** ū_0 … ū_{Np−1} (u_{k−1} held on the first sample);
2. simulates the nonlinear model from x_k under them (RK4): the **nominal trajectory**
   x̄_0 = x_k, x̄_1, …, x̄_Np;
3. linearizes and discretizes (ZOH) at every point (x̄_j, ū_j): F_j, G_j
   (:meth:`auvlab._fast.FastModel.linearize`, :func:`auvlab.discretize`);
4. predicts x_{j+1} = x̄_{j+1} + F_j (x_j − x̄_j) + G_j (u_j − ū_j), condensed into
   X = X_free + S ΔU with the time-varying blocks (:func:`ltv_prediction`);
5. solves the same QP (weights, Table 2 rows, soft outputs, solver, fallbacks) through the
   base controller's :class:`~auvlab.mpc.horizon.RecedingHorizon`.

This is the linear time-varying MPC of, e.g., Falcone et al., "Predictive active steering
control for autonomous vehicle systems", *IEEE TCST* 15(3), 2007, and one iteration of the
real-time iteration scheme (Gros, Zanon, Quirynen, Bemporad & Diehl, "From linear to nonlinear
MPC: bridging the gap via the real-time iteration", *Int. J. Control* 93(1), 2020), with the
nominal trajectory simulated rather than taken from the previous linear prediction.
:func:`prediction_errors` measures what it buys: the error of each prediction against the
nonlinear model over the horizon.

Examples
--------
>>> from auvlab.paper import PaperScenario
>>> sc = PaperScenario()
>>> ltv = LTVMPCController.from_scenario(sc, Np=10)
>>> x0, u0 = sc.initial_condition()
>>> u, info = ltv.step(x0, u0)
>>> info.status, bool(0.0 < u[4] - u0[4] <= 10.0)   # within the 10 RPM-per-step rate limit
('solved', True)
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from .._fast import FastModel
from .._validation import as_matrix, as_vector, check_int, check_plane_angles, check_positive
from ..conventions import INPUTS, N_INPUTS, N_STATES, STATES, StateIdx
from ..discretization import discretize
from ..dynamics import check_vehicle
from ..exceptions import ConfigurationError
from ..mpc import MPCController, StepInfo
from ..prediction import state_prediction
from ..vehicles.npsauv import NPSAUV

if TYPE_CHECKING:
    from ..paper import PaperScenario

__all__ = ["LTVMPCController", "LTVPrediction", "PredictionErrors", "ltv_prediction",
           "prediction_errors"]  # fmt: skip


def _rollout(
    model: FastModel, x: np.ndarray, U: np.ndarray, dt: float, substeps: int
) -> np.ndarray:
    """States (12, N+1) of the nonlinear model from x under the (5, N) inputs held (RK4)."""
    n = U.shape[1]
    X = np.empty((N_STATES, n + 1))
    X[:, 0] = x
    f = model.f
    h = dt / substeps
    for j in range(n):
        xj, u = X[:, j], U[:, j]
        for _ in range(substeps):
            k1 = f(xj, u)
            k2 = f(xj + 0.5 * h * k1, u)
            k3 = f(xj + 0.5 * h * k2, u)
            k4 = f(xj + h * k3, u)
            xj = xj + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        X[:, j + 1] = xj
    return X


@dataclass(frozen=True)
class LTVPrediction:
    """The time-varying condensed prediction ``X = X_free + S ΔU`` along a nominal trajectory.

    Attributes
    ----------
    X_free : (Np*12,) ndarray
        Predicted states x_1 … x_Np (time-major) for ΔU = 0 (u_j = u_{k−1}).
    S : (Np*12, Nc*nu) ndarray
        Their sensitivity to the moves (the input held after Nc moves).
    X_nominal : (12, Np+1) ndarray
        The nominal trajectory x̄_0 = x_k … x̄_Np (nonlinear model, nominal inputs).
    F, G : (Np, 12, 12), (Np, 12, nu) ndarray
        The discretized linearizations at (x̄_j, ū_j).
    """

    X_free: np.ndarray
    S: np.ndarray
    X_nominal: np.ndarray
    F: np.ndarray
    G: np.ndarray


def ltv_prediction(
    model: FastModel,
    inputs: tuple[int, ...],
    x: np.ndarray,
    u_prev: np.ndarray,
    nominal: np.ndarray,
    dt: float,
    Nc: int,
    substeps: int = 2,
) -> LTVPrediction:
    """Linearize along the nominal trajectory and condense the time-varying prediction.

    Parameters
    ----------
    model : FastModel
        The prediction model (``FastModel.of(vehicle)``).
    inputs : tuple of int
        Positions of the controlled inputs in the (5,) input vector.
    x : (12,) ndarray
        The state x_k.
    u_prev : (5,) ndarray
        u_{k−1}; the inputs that are not controlled are held at its values.
    nominal : (5, Np) ndarray
        The nominal inputs ū_0 … ū_{Np−1} (full vectors).
    dt : float
        Sample time [s].
    Nc : int
        Control horizon (moves), 1 ≤ Nc ≤ Np.
    substeps : int, default 2
        RK4 steps per sample of the nominal trajectory.

    Returns
    -------
    LTVPrediction

    Notes
    -----
    With δx_j = x_j − x̄_j (δx_0 = 0) and u_j = u_{k−1} + Σ_{m ≤ min(j, Nc−1)} Δu_m,
    δx_{j+1} = F_j δx_j + G_j (u_{k−1} − ū_j) + G_j M_j ΔU, where M_j sums the first
    min(j, Nc−1) + 1 moves. So δx_j = a_j + S_j ΔU with a_{j+1} = F_j a_j + G_j (u_{k−1} − ū_j),
    S_{j+1} = F_j S_j + G_j M_j: Np products of (12 × 12) by (12 × Nc·nu). With the nominal
    inputs equal to the planned ones the prediction is the nonlinear trajectory itself (to the
    RK4 error); the linearization error grows only with the distance from the nominal plan.
    """
    idx = np.asarray(inputs, dtype=int)
    nu = idx.size
    Np = nominal.shape[1]
    Xn = _rollout(model, x, nominal, dt, substeps)
    F = np.empty((Np, N_STATES, N_STATES))
    G = np.empty((Np, N_STATES, nu))
    a = np.zeros(N_STATES)
    S = np.zeros((N_STATES, Nc * nu))
    X_free = np.empty((Np, N_STATES))
    S_all = np.empty((Np, N_STATES, Nc * nu))
    up_sel = u_prev[idx]
    for j in range(Np):
        A, B, _ = model.linearize(Xn[:, j], nominal[:, j], inputs)
        disc = discretize(A, B, dt)
        F[j], G[j] = disc.F, disc.G
        a = disc.F @ a + disc.G @ (up_sel - nominal[idx, j])
        S = disc.F @ S
        m = min(j, Nc - 1) + 1
        S[:, : m * nu] += np.tile(disc.G, (1, m))
        X_free[j] = Xn[:, j + 1] + a
        S_all[j] = S
    return LTVPrediction(
        X_free=X_free.reshape(-1), S=S_all.reshape(Np * N_STATES, Nc * nu), X_nominal=Xn, F=F,
        G=G,
    )  # fmt: skip


class LTVMPCController:
    """The paper's MPC with the prediction linearized along the shifted previous plan.

    Parameters
    ----------
    base : MPCController
        Supplies the vehicle model, Δt, horizons, weights, Table 2 limits, reference, solver and
        its receding-horizon step (QP, fallbacks); only the prediction is replaced.
    substeps : int, default 2
        RK4 steps per sample of the nominal trajectory.

    Attributes
    ----------
    last_prediction : LTVPrediction or None
        The prediction of the last step (for plots and for :func:`prediction_errors`).

    Notes
    -----
    The first sample (or the one after :meth:`reset`) has no plan: the nominal inputs are u_{k−1}
    held, so its nominal trajectory is the free response, and it differs from the per-step
    linearization only in following that trajectory. The plan kept is the step info's planned
    inputs (the QP's, or the fallback's), held after Nc moves. With ``P="lqr"`` the terminal
    cost is the DARE of the last linearization (F_{Np−1}, G_{Np−1}), the model where the
    terminal state is. Cost per step: Np linearizations and matrix exponentials more than the
    base controller (module docstring).
    """

    def __init__(self, base: MPCController, *, substeps: int = 1) -> None:
        if not isinstance(base, MPCController):
            raise ConfigurationError(
                f"base: expected an auvlab.MPCController, got {type(base).__name__}"
            )
        self.base = base
        self.substeps = check_int(substeps, "substeps", minimum=1)
        self.vehicle = base.vehicle
        self.dt = base.dt
        self.Np, self.Nc = base.Np, base.Nc
        self._idx = tuple(int(i) for i in base.input_indices)
        self._fixed = [i for i in range(N_INPUTS) if i not in self._idx]
        self._plan: np.ndarray | None = None  # (5, Np) planned inputs from this step on
        self.last_prediction: LTVPrediction | None = None

    @classmethod
    def from_scenario(
        cls, scenario: PaperScenario, Np: int, Nc: int | None = None, **overrides: Any
    ) -> LTVMPCController:
        """The LTV variant of ``scenario.controller(Np, Nc, **overrides)``, solved by DAQP.

        The QP solver is ``"daqp"`` unless ``solver=`` is given: on the LTV QP, warm-started
        from the shifted plan, ProxQP (the base controller's default) took 30–280 iterations a
        step and often fell back to DAQP, against 5–8 on the per-step QP; DAQP, the exact
        active-set method the default solver falls back to, solved every step of the paper's
        loop in 1–10 ms.
        """
        overrides.setdefault("solver", "daqp")
        return cls(scenario.controller(Np, Nc, **overrides))

    @property
    def x_ref(self) -> np.ndarray:
        """The reference X_M (12,)."""
        return self.base.x_ref

    def reset(self) -> None:
        """Forget the plan, the solver's warm start and the target."""
        self._plan = None
        self.base.reset()

    def nominal_inputs(self, u_prev: np.ndarray) -> np.ndarray:
        """The (5, Np) nominal inputs of the next step: the shifted plan, or u_{k−1} held."""
        if self._plan is None:
            return np.tile(u_prev[:, None], (1, self.Np))
        nominal = np.empty_like(self._plan)
        nominal[:, :-1] = self._plan[:, 1:]
        nominal[:, -1] = self._plan[:, -1]
        return nominal

    def step(self, x: ArrayLike, u_prev: ArrayLike) -> tuple[np.ndarray, StepInfo]:
        """One LTV-MPC sample: the input for [t_k, t_k + dt) and the step info.

        Parameters
        ----------
        x : (12,) array_like
            Measured state x_k.
        u_prev : (5,) array_like
            The input applied on the previous interval.

        Returns
        -------
        u : (5,) ndarray
            Within the hard input and rate limits (as :meth:`MPCController.step`).
        info : StepInfo
        """
        t0 = time.perf_counter()
        xv = as_vector(x, "x", N_STATES, labels=STATES)
        up = as_vector(u_prev, "u_prev", N_INPUTS, labels=INPUTS)
        check_plane_angles(up, "u_prev", INPUTS)
        if abs(math.cos(xv[StateIdx.THETA])) < 1e-3:
            raise ConfigurationError("x['theta']: expected a pitch away from ±pi/2")
        base = self.base
        nominal = self.nominal_inputs(up)
        nominal[self._fixed] = up[self._fixed, None]  # the inputs the MPC does not move
        pred = ltv_prediction(
            base.model, self._idx, xv, up, nominal, self.dt, self.Nc, self.substeps
        )
        self.last_prediction = pred
        target = None
        if base.tracker is not None:
            base.target = base.tracker.update(base.x_ref, base.disturbance, up)
            target = (base.target.x_s, base.target.u_s)
        t1 = time.perf_counter()
        timings = {"linearize": t1 - t0, "discretize": 0.0, "predict": 0.0}
        sel = up[base.input_indices]
        u_sel, info = base.horizon.solve(
            pred.X_free, pred.S, sel, pred.F[-1], pred.G[-1], timings, target=target
        )
        if base.target is not None:
            info = dataclasses.replace(info, target=base.target.status)
        u_new = up.copy()
        u_new[base.input_indices] = u_sel
        plan = np.tile(up[:, None], (1, self.Np))
        U = np.asarray(info.planned_inputs)  # (nu, Nc), held after Nc
        plan[base.input_indices, : self.Nc] = U
        plan[base.input_indices, self.Nc :] = U[:, -1:]
        plan[base.input_indices, 0] = u_sel
        self._plan = plan
        timings["total"] = time.perf_counter() - t0
        return u_new, info


@dataclass(frozen=True)
class PredictionErrors:
    """Errors of two predictions of the same input plan against the nonlinear model.

    Attributes
    ----------
    t : (N,) ndarray
        Prediction times j·Δt, j = 1 … N [s].
    per_step : (12, N) ndarray
        x_pred − x_true of the per-step linearization at (x_k, u_{k−1}) (the paper's MPC).
    ltv : (12, N) ndarray
        x_pred − x_true of the linearization along the nominal trajectory.
    true : (12, N+1) ndarray
        The nonlinear model's trajectory under the plan (RK4, 5 substeps).
    """

    t: np.ndarray
    per_step: np.ndarray
    ltv: np.ndarray
    true: np.ndarray

    def rms(self, name: str) -> tuple[float, float]:
        """RMS over the horizon of the error in state ``name``: (per-step, LTV)."""
        i = STATES.index(name)
        return (
            float(np.sqrt(np.mean(self.per_step[i] ** 2))),
            float(np.sqrt(np.mean(self.ltv[i] ** 2))),
        )


def prediction_errors(
    vehicle: NPSAUV,
    x: ArrayLike,
    u_prev: ArrayLike,
    plan: ArrayLike,
    nominal: ArrayLike,
    *,
    inputs: tuple[str, ...] = ("n", "delta_s"),
    dt: float = 0.25,
) -> PredictionErrors:
    """How far each linear prediction of ``plan`` is from the nonlinear model over the horizon.

    Parameters
    ----------
    vehicle : NPSAUV
        The model (the "truth" here, so the errors are linearization errors only).
    x : (12,) array_like
        The state x_k.
    u_prev : (5,) array_like
        u_{k−1}: the per-step linearization point with x_k.
    plan : (5, N) array_like
        The inputs u_0 … u_{N−1} to predict; only the controlled ``inputs`` may move.
    nominal : (5, N) array_like
        The LTV prediction's nominal inputs (e.g. the previous plan, shifted).
    inputs : tuple of str
        The controlled inputs.
    dt : float
        Sample time [s].

    Returns
    -------
    PredictionErrors

    Examples
    --------
    The propeller ramped at its rate limit from the paper's start, the nominal plan a ramp
    one step late: the LTV prediction of the speed is far closer to the nonlinear model.

    >>> import numpy as np, auvlab as auv
    >>> from auvlab.paper import PaperScenario
    >>> x0, u0 = PaperScenario().initial_condition()
    >>> plan = np.tile(u0[:, None], (1, 80))
    >>> plan[4] = np.minimum(u0[4] + 10.0 * np.arange(1, 81), 1400.0)
    >>> nominal = plan.copy()
    >>> nominal[4] = np.minimum(u0[4] + 10.0 * np.arange(0, 80), 1400.0)
    >>> e = prediction_errors(auv.NPSAUV(), x0, u0, plan, nominal)
    >>> per_step, ltv = e.rms("u")
    >>> bool(ltv < 0.1 * per_step)
    True
    """
    vehicle = check_vehicle(vehicle)
    dt = check_positive(dt, "dt", unit=" s")
    xv = as_vector(x, "x", N_STATES, labels=STATES)
    up = as_vector(u_prev, "u_prev", N_INPUTS, labels=INPUTS)
    U = as_matrix(plan, "plan", (N_INPUTS, None))
    Un = as_matrix(nominal, "nominal", (N_INPUTS, U.shape[1]))
    for name in inputs:
        if name not in INPUTS:
            raise ConfigurationError(f"inputs: unknown name {name!r}; expected {list(INPUTS)}")
    idx = tuple(INPUTS.index(n) for n in inputs)
    fixed = [i for i in range(N_INPUTS) if i not in idx]
    if not np.allclose(U[fixed], up[fixed, None]) or not np.allclose(Un[fixed], up[fixed, None]):
        raise ConfigurationError(
            f"plan, nominal: only the inputs {list(inputs)} may differ from u_prev"
        )
    N = U.shape[1]
    model = FastModel.of(vehicle)
    true = _rollout(model, xv, U, dt, 5)
    du = np.diff(np.hstack([up[list(idx), None], U[list(idx)]]), axis=1).T.reshape(-1)
    A, B, d = model.linearize(xv, up, idx)
    disc = discretize(A, B, dt, d)
    sp = state_prediction(disc.F, disc.G, N, N, disc.h)
    X_ps = (sp.c + sp.Sdu @ du).reshape(N, N_STATES).T + xv[:, None]
    lp = ltv_prediction(model, idx, xv, up, Un, dt, N, substeps=5)
    X_ltv = (lp.X_free + lp.S @ du).reshape(N, N_STATES).T
    return PredictionErrors(
        t=dt * np.arange(1, N + 1), per_step=X_ps - true[:, 1:], ltv=X_ltv - true[:, 1:],
        true=true,
    )  # fmt: skip
