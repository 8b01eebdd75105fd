"""The navigation sensors of an AUV: a DVL, a pressure depth sensor and an AHRS.

A real vehicle does not measure its state. It carries (Fossen 2021, ch. 13–14; Paull et al.
2014, "AUV navigation and localization: a review", IEEE J. Ocean. Eng. 39(1)):

- a **Doppler velocity log** (DVL) in bottom track: the body velocities over ground u, v, w;
- a **pressure sensor**: the depth z;
- an **attitude and heading reference system** (AHRS): the Euler angles φ, θ, ψ and the body
  rates p, q, r (its gyros).

The positions x, y over ground are not measured (no GPS under water, no acoustic positioning
here). Each sensor adds zero-mean white Gaussian noise with a standard deviation per sample,
drawn from the generator it is given (``rng: np.random.Generator``), and delivers a sample at its
own rate. Biases, outliers, lever arms and DVL dropouts are left out on purpose.

The default noise levels (:func:`noisy_sensors`) are representative one-sample values, not one
device's datasheet:

- **DVL** u, v, w: σ = 0.01 m/s, 5 Hz — single-ping bottom-track noise of 300–600 kHz DVLs
  (about 0.3–1 cm/s at 1 m/s; Teledyne RDI Workhorse Navigator and Nortek DVL1000
  specifications).
- **pressure** z: σ = 0.02 m, 10 Hz — 0.01–0.05 % of a 100 m (10 bar) full scale
  (piezo-resistive sensors such as Keller's series 33X).
- **AHRS attitude** φ, θ: σ = 0.2° (3.5e-3 rad), 100 Hz — dynamic roll/pitch accuracy of a MEMS
  AHRS of the Xsens MTi-300 class; **heading** ψ: σ = 1° (1.7e-2 rad).
- **AHRS gyros** p, q, r: σ = 0.1 °/s (1.7e-3 rad/s), 100 Hz — a noise density of about
  0.007 °/s/√Hz (Xsens MTi-1 class) over a ≈ 200 Hz bandwidth.

A controller sampling at Δt = 0.25 s (4 Hz) takes the latest sample of each sensor at each
control instant: the 5, 10 and 100 Hz sensors deliver one at every instant, one sample each (no
averaging between instants). A slower sensor (``rate_hz < 1/Δt``) delivers only at the instants
where a new sample is due (:meth:`SensorModel.available`), and the filter then updates with the
rows it has.

Examples
--------
>>> import numpy as np, auvlab as auv
>>> from auvlab.estimation import noisy_sensors
>>> sensors = noisy_sensors()
>>> x0, _ = auv.trim(speed=1.0, depth=10.0)
>>> y = sensors.measure(x0, np.random.default_rng(0))
>>> sensors.labels
('z', 'phi', 'theta', 'psi', 'u', 'v', 'w', 'p', 'q', 'r')
>>> bool(abs(y[sensors.labels.index("u")] - 1.0) < 0.05)
True
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .._validation import as_vector, check_int, check_positive
from ..conventions import N_STATES, STATES
from ..exceptions import ConfigurationError

__all__ = ["Sensor", "SensorModel", "ideal_sensors", "noisy_sensors"]


@dataclass(frozen=True)
class Sensor:
    """One instrument: which states it measures, its noise and its sample rate.

    Attributes
    ----------
    name : str
        E.g. ``"dvl"``.
    states : tuple of str
        The measured states (names of :data:`auvlab.STATES`), measured directly.
    std : tuple of float
        Noise standard deviation per sample of each, in the state's unit (m, rad, m/s, rad/s);
        0 for an exact measurement.
    rate_hz : float
        Sample rate [Hz].
    """

    name: str
    states: tuple[str, ...]
    std: tuple[float, ...]
    rate_hz: float

    def __post_init__(self) -> None:
        if not self.states:
            raise ConfigurationError(f"states: sensor {self.name!r} measures no state")
        for s in self.states:
            if s not in STATES:
                raise ConfigurationError(
                    f"states: sensor {self.name!r} names unknown state {s!r}; expected names "
                    f"from {list(STATES)}"
                )
        if len(self.std) != len(self.states):
            raise ConfigurationError(
                f"std: sensor {self.name!r} expected {len(self.states)} values (one per state), "
                f"got {len(self.std)}"
            )
        for sd in self.std:
            check_positive(sd, f"std of sensor {self.name!r}", allow_zero=True)
        check_positive(self.rate_hz, f"rate_hz of sensor {self.name!r}")


@dataclass(frozen=True)
class SensorModel:
    """A set of sensors, measured at the control instants t_k = k·Δt.

    Attributes
    ----------
    sensors : tuple of Sensor
        No state may be measured by two sensors.

    Notes
    -----
    The measurement is linear, ``y = C x + v`` with C the rows of the identity for
    :attr:`labels` and v ~ N(0, :attr:`noise_covariance`) (the sensors are independent).
    """

    sensors: tuple[Sensor, ...]

    def __post_init__(self) -> None:
        seen: list[str] = []
        for sensor in self.sensors:
            for s in sensor.states:
                if s in seen:
                    raise ConfigurationError(
                        f"sensors: state {s!r} is measured twice (sensor {sensor.name!r})"
                    )
                seen.append(s)
        if not seen:
            raise ConfigurationError("sensors: expected at least one sensor, got none")

    @property
    def labels(self) -> tuple[str, ...]:
        """Measured states, in :data:`auvlab.STATES` order."""
        measured = {s for sensor in self.sensors for s in sensor.states}
        return tuple(s for s in STATES if s in measured)

    @property
    def index(self) -> np.ndarray:
        """(ny,) int: the state index of each measurement."""
        return np.array([STATES.index(s) for s in self.labels])

    @property
    def C(self) -> np.ndarray:
        """(ny, 12) measurement matrix (rows of the identity)."""
        return np.eye(N_STATES)[self.index]

    def _std(self) -> np.ndarray:
        std = {
            s: sd
            for sensor in self.sensors
            for s, sd in zip(sensor.states, sensor.std, strict=True)
        }
        return np.array([std[s] for s in self.labels], dtype=float)

    @property
    def noise_covariance(self) -> np.ndarray:
        """(ny, ny) diagonal covariance of the measurement noise [unit²]."""
        return np.diag(self._std() ** 2)

    def available(self, k: int, dt: float) -> np.ndarray:
        """(ny,) bool: which measurements have a new sample at the control instant k·Δt.

        A sensor of rate f delivers at instant k if a sample time j/f lies in ((k−1)Δt, kΔt]
        (every sensor delivers at k = 0); with f·Δt >= 1 that is every instant.
        """
        k = check_int(k, "k", minimum=0)
        dt = check_positive(dt, "dt")
        due: dict[str, bool] = {}
        for sensor in self.sensors:
            if k == 0 or sensor.rate_hz * dt >= 1.0:
                fresh = True
            else:
                fresh = math.floor(k * dt * sensor.rate_hz + 1e-9) > math.floor(
                    (k - 1) * dt * sensor.rate_hz + 1e-9
                )
            due.update({s: fresh for s in sensor.states})
        return np.array([due[s] for s in self.labels])

    def measure(self, x: ArrayLike, rng: np.random.Generator | None = None) -> np.ndarray:
        """A measurement ``y = C x + v`` (ny,) of the true state ``x`` (12,).

        Parameters
        ----------
        x : (12,) array_like
            True state.
        rng : numpy.random.Generator, optional
            Source of the noise; required when a sensor is noisy.

        Returns
        -------
        y : (ny,) ndarray
            In the order of :attr:`labels`.
        """
        xv = as_vector(x, "x", N_STATES, labels=STATES)
        y = xv[self.index].copy()
        std = self._std()
        if np.any(std > 0):
            if not isinstance(rng, np.random.Generator):
                raise ConfigurationError(
                    f"rng: expected a numpy.random.Generator for noisy sensors, got "
                    f"{type(rng).__name__}"
                )
            y += std * rng.standard_normal(std.size)
        return y


_DVL = ("u", "v", "w")
_AHRS_ATT = ("phi", "theta", "psi")
_AHRS_RATES = ("p", "q", "r")


def noisy_sensors(
    *,
    dvl_std: float = 0.01,
    depth_std: float = 0.02,
    attitude_std: float = math.radians(0.2),
    heading_std: float = math.radians(1.0),
    rate_std: float = math.radians(0.1),
    dvl_rate_hz: float = 5.0,
    depth_rate_hz: float = 10.0,
    ahrs_rate_hz: float = 100.0,
) -> SensorModel:
    """The DVL, depth sensor and AHRS with the module's default noise levels and rates.

    Parameters
    ----------
    dvl_std : float
        σ of u, v, w [m/s].
    depth_std : float
        σ of z [m].
    attitude_std, heading_std : float
        σ of φ, θ and of ψ [rad].
    rate_std : float
        σ of p, q, r [rad/s].
    dvl_rate_hz, depth_rate_hz, ahrs_rate_hz : float
        Sample rates [Hz].

    Returns
    -------
    SensorModel
        Measures z, φ, θ, ψ, u, v, w, p, q, r (not x, y).
    """
    return SensorModel(
        (
            Sensor("dvl", _DVL, (dvl_std,) * 3, dvl_rate_hz),
            Sensor("pressure", ("z",), (depth_std,), depth_rate_hz),
            Sensor(
                "ahrs",
                _AHRS_ATT + _AHRS_RATES,
                (attitude_std, attitude_std, heading_std) + (rate_std,) * 3,
                ahrs_rate_hz,
            ),
        )
    )


def ideal_sensors(states: Sequence[str] = STATES) -> SensorModel:
    """Exact measurements of ``states`` (default all 12) at every instant: the paper's setting."""
    return SensorModel((Sensor("ideal", tuple(states), (0.0,) * len(states), 1e6),))
