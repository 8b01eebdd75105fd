"""The disturbance-augmented vehicle model, its detectability, and the state estimator of the loop.

**Which disturbance.** auvlab models the unknown constant disturbance as a bias on the body
accelerations,

    ν̇ = f_ν(x, u) + d,   η̇ = J(η) ν,   ḋ = 0,     d = [d_u, d_v, d_w, d_p, d_q, d_r],

in m/s² and rad/s² (an *input* disturbance in the sense of Pannocchia & Rawlings 2003: it enters
where the forces do, not on the measurements). Why this one:

- it is what a constant current does to a vehicle whose model ignores it: at the vehicle's
  steady state in the current the true accelerations are zero while the still-water model
  predicts f_ν(x_ss, u_ss) ≠ 0, so d = −f_ν(x_ss, u_ss) makes the model exact **at that steady
  state**, whatever the direction of the current (six components for six degrees of freedom;
  the kinematics η̇ = J(η)ν are exact, since the state holds the velocity over ground);
- it enters the prediction linearly and exactly through the drift: the controller's affine model
  at (x̂_k, u_{k−1}) has drift f(x̂_k, u_{k−1}) + E d̂ (:meth:`DisturbanceModel.linearization`), so
  its steady states are those of the disturbed plant;
- an output disturbance on the speed alone would also remove the speed offset, but its steady
  state is inconsistent with the kinematics (the depth rate of a pitched, biased speed); water-
  current states would be the physical model, but their effect is nonlinear (relative velocity)
  and would need a second Jacobian.

**Why the loop is then offset-free** (Muske & Badgwell 2002; Pannocchia & Rawlings 2003; Maeder,
Borrelli & Morari 2009): suppose the closed loop (plant, EKF with integrating d, target, MPC)
settles. The estimate is stationary, so the innovation is zero in the directions the filter
integrates — and because a stationary model state that reproduces every measurement exists
(x̂ = x_ss, d̂ = −f_ν(x_ss, u_ss)) and the filter's error dynamics are stable, that is the one it
settles at: ŷ = y. The target (:class:`auvlab.mpc.target.SteadyStateTracker`) puts the
model's steady state at the reference for exactly this d̂, and the MPC (with the terminal cost of
the Δu-augmented model) applies Δu = 0 only at its target. So the measured speed equals the
reference.

**Detectability.** The augmented pair is detectable iff (F, C) is detectable and
rank [[I − F, −F_d], [C, 0]] = n_x + n_d (Pannocchia & Rawlings 2003, Lemma 1), which needs
n_d ≤ n_y. With the DVL measuring u, v, w and the AHRS p, q, r, the six accelerations are
observable through the velocities they change. The positions x, y over ground are not measured
and influence nothing else: they are unobservable pure integrators (the filter dead-reckons them;
the controller does not weight them), so :func:`detectability` is evaluated on the other states.

Examples
--------
>>> import numpy as np, auvlab as auv
>>> from auvlab.estimation import DisturbanceModel, detectability, noisy_sensors
>>> dm = DisturbanceModel()
>>> x0, u0 = auv.trim(speed=1.0, depth=10.0)
>>> lin = dm.linearization(np.concatenate([x0, np.zeros(6)]), u0)
>>> keep = [i for i, s in enumerate(auv.STATES) if s not in ("x", "y")]
>>> d = detectability(lin.A, lin.E, noisy_sensors().C, dt=0.25, keep=keep)
>>> d.rank, d.required, d.detectable
(16, 16, True)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .._validation import as_matrix, as_vector, check_positive
from ..conventions import INPUTS, N_INPUTS, N_STATES, STATES, name_indices
from ..discretization import discretize
from ..dynamics import check_vehicle, state_derivative
from ..exceptions import ConfigurationError
from ..linearization import jacobian
from ..vehicles.npsauv import NPSAUV
from .ekf import ExtendedKalmanFilter
from .sensors import SensorModel

__all__ = [
    "DISTURBANCE_STATES",
    "AUVEstimator",
    "AugmentedLinearization",
    "Detectability",
    "DisturbanceModel",
    "detectability",
]

DISTURBANCE_STATES = ("d_u", "d_v", "d_w", "d_p", "d_q", "d_r")
"""Names of the acceleration-bias states (m/s², rad/s²) of :class:`DisturbanceModel`."""

_NU_ROWS = ("u", "v", "w", "p", "q", "r")
_ANGLES = ("phi", "theta", "psi")


@dataclass(frozen=True)
class AugmentedLinearization:
    """The augmented model ``ξ̇ = [f(x, u) + E d; 0]`` linearized at (ξ, u).

    Attributes
    ----------
    A : (12 + nd, 12 + nd) ndarray
        [[∂f/∂x, E], [0, 0]].
    B : (12 + nd, nu) ndarray
        [∂f/∂u; 0] for the selected inputs.
    f : (12 + nd,) ndarray
        [f(x, u) + E d; 0].
    E : (12, nd) ndarray
        Where d enters (columns of the identity on the velocity rows).
    """

    A: np.ndarray
    B: np.ndarray
    f: np.ndarray
    E: np.ndarray


class DisturbanceModel:
    """The vehicle with constant acceleration biases d on some velocity rows (module docstring).

    Parameters
    ----------
    vehicle : NPSAUV, optional
        Default ``NPSAUV()``.
    rows : sequence of str, default ("u", "v", "w", "p", "q", "r")
        The velocity states whose acceleration carries a bias (a subset of ν).
    inputs : sequence of str, default ("n", "delta_s")
        The inputs whose columns form B.
    """

    def __init__(
        self,
        vehicle: NPSAUV | None = None,
        *,
        rows: Sequence[str] = _NU_ROWS,
        inputs: Sequence[str] = ("n", "delta_s"),
    ) -> None:
        self.vehicle = check_vehicle(vehicle)
        rows = tuple(rows)  # () is a model without disturbance states
        self.rows = rows = (
            tuple(_NU_ROWS[i] for i in name_indices(rows, _NU_ROWS, "rows")) if rows else ()
        )
        self.inputs = tuple(INPUTS[i] for i in name_indices(inputs, INPUTS, "inputs"))
        self.nd = len(rows)
        self.n = N_STATES + self.nd
        self.E = np.zeros((N_STATES, self.nd))
        for j, r in enumerate(rows):
            self.E[STATES.index(r), j] = 1.0

    def linearization(self, xi: ArrayLike, u: ArrayLike) -> AugmentedLinearization:
        """Exact Jacobian and derivative of the augmented model at (ξ, u).

        Parameters
        ----------
        xi : (12 + nd,) array_like
            [x; d].
        u : (5,) array_like
            Full input vector (planes rad, n RPM).
        """
        xv = as_vector(xi, "xi", self.n)
        uv = as_vector(u, "u", N_INPUTS, labels=INPUTS)
        x, d = xv[:N_STATES], xv[N_STATES:]
        A, B = jacobian(x, uv, self.vehicle, list(self.inputs))
        f = state_derivative(x, uv, self.vehicle) + self.E @ d
        n = self.n
        Aa = np.zeros((n, n))
        Aa[:N_STATES, :N_STATES] = A
        Aa[:N_STATES, N_STATES:] = self.E
        Ba = np.zeros((n, B.shape[1]))
        Ba[:N_STATES] = B
        fa = np.zeros(n)
        fa[:N_STATES] = f
        return AugmentedLinearization(A=Aa, B=Ba, f=fa, E=self.E.copy())

    def ekf_model(self, xi: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(A, B, f)`` for :class:`~auvlab.estimation.ExtendedKalmanFilter`."""
        lin = self.linearization(xi, u)
        return lin.A, lin.B, lin.f


@dataclass(frozen=True)
class Detectability:
    """The result of :func:`detectability`.

    Attributes
    ----------
    rank : int
        rank [[I − F, −F_d], [C, 0]].
    required : int
        n_x + n_d.
    plant_detectable : bool
        (F, C) has no unobservable mode with |λ| >= 1 (PBH test).
    detectable : bool
        The augmented pair is detectable: ``plant_detectable and rank == required``.
    """

    rank: int
    required: int
    plant_detectable: bool
    detectable: bool


def detectability(
    A: ArrayLike,
    E: ArrayLike,
    C: ArrayLike,
    *,
    dt: float,
    keep: Sequence[int] | None = None,
    tol: float = 1e-9,
) -> Detectability:
    """Test whether the disturbance-augmented model is detectable from y = C x.

    Parameters
    ----------
    A : (n, n) or (n + nd, n + nd) array_like
        Continuous ∂f/∂x (or the augmented matrix of :class:`AugmentedLinearization`, whose
        leading n×n block is used).
    E : (n, nd) array_like
        Where the disturbance enters.
    C : (ny, n) array_like
        Measurement matrix.
    dt : float
        Sample time; F, F_d come from the exact ZOH of (A, E).
    keep : sequence of int, optional
        Analyse only these states (e.g. all but the unobservable positions x, y; their columns
        must not influence the kept rows).
    tol : float
        Relative rank tolerance.

    Returns
    -------
    Detectability
    """
    Em = as_matrix(E, "E", (None, None))
    n, nd = Em.shape
    Am = as_matrix(A, "A", (None, None))[:n, :n]
    if Am.shape != (n, n):
        raise ConfigurationError(f"A: expected at least ({n}, {n}) to match E, got {Am.shape}")
    Cm = as_matrix(C, "C", (None, n))
    dt = check_positive(dt, "dt")
    disc = discretize(Am, Em, dt)
    F, Fd = disc.F, disc.G
    idx = np.arange(n) if keep is None else np.asarray(keep, dtype=int)
    F, Fd, Cm = F[np.ix_(idx, idx)], Fd[idx], Cm[:, idx]
    m = idx.size
    M = np.block([[np.eye(m) - F, -Fd], [Cm, np.zeros((Cm.shape[0], nd))]])
    s = np.linalg.svd(M, compute_uv=False)
    rank = int(np.sum(s > tol * max(1.0, s[0])))
    ok = True
    for lam in np.linalg.eigvals(F):
        if abs(lam) >= 1.0 - 1e-9:
            pbh = np.vstack([lam * np.eye(m) - F, Cm])
            sv = np.linalg.svd(pbh, compute_uv=False)
            if np.sum(sv > tol * max(1.0, sv[0])) < m:
                ok = False
    return Detectability(
        rank=rank, required=m + nd, plant_detectable=ok, detectable=ok and rank == m + nd
    )


class AUVEstimator:
    """The loop's estimator: an EKF of the disturbance-augmented vehicle fed by sensors.

    Parameters
    ----------
    sensors : SensorModel
        What is measured (:func:`auvlab.estimation.noisy_sensors`, ...).
    x0 : (12,) array_like
        Initial state estimate (e.g. the first measurement completed with x = y = 0).
    dt : float
        Sample time [s].
    vehicle : NPSAUV, optional
        The model (default ``NPSAUV()``).
    inputs : sequence of str
        Inputs of B (only used in the discretization; the prediction uses the full input).
    disturbance_rows : sequence of str or None
        Velocity rows with an acceleration bias (:class:`DisturbanceModel`); None or () for a
        plain state EKF.
    accel_std : float, default 1e-4
        Process noise on the velocity rows [m/s² or rad/s² per √s]: Q_d = accel_std²·Δt.
    disturbance_std : float, default 1e-4
        Random-walk intensity of d [m/s² per √s]: Q_d = disturbance_std²·Δt.
    kinematic_std : float, default 1e-5
        Process noise on the positions and angles [m, rad per √s].
    initial_std : (12,) array_like, optional
        Standard deviations of the initial state estimate (default: 1 m on x, y; the sensor
        noise, or 0.01, on the measured states).
    min_noise_std : float, default 1e-6
        Floor on the measurement standard deviations: exact sensors are filtered as if their
        noise were this small, which keeps the innovation covariance invertible.

    Notes
    -----
    The cycle at instant k: :meth:`update` with y_k (the rows of the sensors that delivered),
    then the controller uses :attr:`x_hat`, :attr:`d_hat`, then :meth:`predict` with the input
    applied, u_k.
    """

    def __init__(
        self,
        sensors: SensorModel,
        x0: ArrayLike,
        *,
        dt: float,
        vehicle: NPSAUV | None = None,
        inputs: Sequence[str] = ("n", "delta_s"),
        disturbance_rows: Sequence[str] | None = _NU_ROWS,
        accel_std: float = 1e-4,
        disturbance_std: float = 1e-4,
        kinematic_std: float = 1e-5,
        initial_std: ArrayLike | None = None,
        min_noise_std: float = 1e-6,
    ) -> None:
        if not isinstance(sensors, SensorModel):
            raise ConfigurationError(
                f"sensors: expected an auvlab.estimation.SensorModel, got {type(sensors).__name__}"
            )
        self.sensors = sensors
        self.dt = check_positive(dt, "dt")
        rows = tuple(disturbance_rows or ())
        self.model = DisturbanceModel(vehicle, rows=rows, inputs=inputs)
        nd, n = self.model.nd, self.model.n
        xv = as_vector(x0, "x0", N_STATES, labels=STATES)
        std_meas = np.maximum(np.sqrt(np.diag(sensors.noise_covariance)), min_noise_std)
        if initial_std is None:
            s0 = np.full(N_STATES, 0.01)
            s0[[STATES.index("x"), STATES.index("y")]] = 1.0
            s0[sensors.index] = np.maximum(std_meas, 1e-3)
        else:
            s0 = as_vector(initial_std, "initial_std", N_STATES, labels=STATES)
        P0 = np.diag(np.concatenate([s0**2, np.full(nd, 1e-2**2)]))
        for name, val in (
            ("accel_std", accel_std),
            ("disturbance_std", disturbance_std),
            ("kinematic_std", kinematic_std),
        ):
            check_positive(val, name, allow_zero=True)
        q = np.full(N_STATES, kinematic_std**2)
        q[[STATES.index(r) for r in _NU_ROWS]] = accel_std**2
        Qd = np.diag(np.concatenate([q, np.full(nd, disturbance_std**2)])) * self.dt
        C = np.zeros((sensors.index.size, n))
        C[:, :N_STATES] = sensors.C
        angle_rows = [i for i, s in enumerate(sensors.labels) if s in _ANGLES]
        self.ekf = ExtendedKalmanFilter(
            self.model.ekf_model,
            x0=np.concatenate([xv, np.zeros(nd)]),
            P0=P0,
            Q=Qd,
            C=C,
            R=np.diag(std_meas**2),
            dt=self.dt,
            angle_rows=angle_rows,
        )
        self._k = 0

    @property
    def x_hat(self) -> np.ndarray:
        """(12,) current state estimate."""
        return self.ekf.x[:N_STATES].copy()

    @property
    def d_hat(self) -> np.ndarray:
        """(nd,) current disturbance estimate."""
        return self.ekf.x[N_STATES:].copy()

    @property
    def std(self) -> np.ndarray:
        """(12 + nd,) standard deviations of the estimate (√diag P)."""
        return np.sqrt(np.clip(np.diag(self.ekf.P), 0.0, None))

    def update(self, y: ArrayLike, k: int | None = None) -> np.ndarray:
        """Measurement update with y_k at instant k (default: one more than last time).

        Returns the state estimate x̂_{k|k} (12,).
        """
        k = self._k if k is None else k
        avail = self.sensors.available(k, self.dt)
        self.ekf.update(y, avail)
        self._k = k + 1
        return self.x_hat

    def predict(self, u: ArrayLike) -> np.ndarray:
        """Time update with the input u_k (5,) applied until the next instant; returns x̂⁻."""
        uv = as_vector(u, "u", N_INPUTS, labels=INPUTS)
        return self.ekf.predict(uv)[:N_STATES]
