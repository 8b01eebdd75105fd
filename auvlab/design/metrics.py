"""Step-response figures and Table 2 limit checks shared by every controller comparison.

:func:`step_metrics` is the one definition of settling time and overshoot used by
:mod:`auvlab.design` and ``auvlab compare``: the band is a fraction of the **step** from the
initial value to the reference (not of the reference), and a signal has settled at the first
time after which it stays inside the band to the end of the record. :func:`limit_violations`
measures the largest excursion beyond each Table 2 limit on a logged closed loop.

Examples
--------
>>> import numpy as np
>>> t = np.linspace(0.0, 50.0, 5001)
>>> m = step_metrics(t, 1.0 - np.exp(-t / 5.0), y0=0.0, ref=1.0)
>>> round(m.settling_time, 2), m.overshoot_pct      # 5 ln(100) = 23.03 s
(23.03, 0.0)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from .._validation import as_vector, check_real
from ..conventions import INPUTS
from ..exceptions import ConfigurationError, DimensionError

if TYPE_CHECKING:
    from ..paper import PaperScenario
    from ..simulate import ClosedLoopResult

__all__ = ["LIMIT_NAMES", "StepMetrics", "limit_violations", "step_metrics"]

LIMIT_NAMES = (
    "n_bounds",
    "n_rate",
    "delta_s_bounds",
    "delta_s_rate",
    "pitch_bounds_rad",
    "depth_max_m",
)
"""The Table 2 limits of the paper's scenario, in the order of the comparison tables: the
propeller's magnitude [RPM] and rate [RPM per step], the stern plane's magnitude [rad] and rate
[rad per step], the pitch [rad] and the depth [m]."""


@dataclass(frozen=True)
class StepMetrics:
    """Settling time, overshoot and final value of one step response.

    Attributes
    ----------
    settling_time : float or None
        [s] from the first sample; None when the signal is outside the band at the end of the
        record (never settled).
    overshoot_pct : float
        Largest excursion beyond the reference, in the direction of the step, in % of the step
        (0 when the response never passes the reference).
    final_value : float
        The last sample.
    """

    settling_time: float | None
    overshoot_pct: float
    final_value: float


def step_metrics(
    t: ArrayLike, y: ArrayLike, *, y0: float, ref: float, band: float = 0.01
) -> StepMetrics:
    """Settling time (``band`` of the step, and stays) and overshoot of a sampled step response.

    Parameters
    ----------
    t : (N,) array_like
        Increasing sample times [s].
    y : (N,) array_like
        The response at ``t``.
    y0 : float
        The initial value the step starts from (e.g. the initial speed, 0.5 m/s).
    ref : float
        The reference (e.g. 1 m/s); ``ref != y0``.
    band : float, default 0.01
        Half-width of the settling band as a fraction of the step ``|ref − y0|``, in (0, 1).

    Returns
    -------
    StepMetrics

    Raises
    ------
    DimensionError
        ``t`` and ``y`` of different lengths, fewer than two samples, or ``t`` not increasing.
    NonFiniteError
        A NaN or inf in ``t`` or ``y`` (a run stopped early has no settling time).
    ConfigurationError
        ``band`` outside (0, 1) or ``ref == y0``.

    Notes
    -----
    With e_k = |y_k − ref| and the band b = band·|ref − y0|, the settling time is the time at
    which e crosses b for the last time, by linear interpolation between the last sample outside
    the band and the next one (exact to O(Δt²) for a smooth response; the first sample if the
    signal is inside the band from the start). This is the usual "time after which the error
    stays within 1 % of the step" (Franklin, Powell & Emami-Naeini, *Feedback Control of
    Dynamic Systems*, sec. 3.4; Ogata, *Modern Control Engineering*, sec. 5.3). The overshoot
    is max_k (y_k − ref)·sign(ref − y0) / |ref − y0| · 100, floored at 0.

    Examples
    --------
    An underdamped second-order response, ζ = 0.5: the overshoot is exp(−πζ/√(1−ζ²)) = 16.3 %.

    >>> import numpy as np
    >>> z, w = 0.5, 1.0
    >>> wd = w * np.sqrt(1 - z**2)
    >>> t = np.linspace(0.0, 30.0, 30001)
    >>> y = 1 - np.exp(-z * w * t) * (np.cos(wd * t) + z / np.sqrt(1 - z**2) * np.sin(wd * t))
    >>> round(step_metrics(t, y, y0=0.0, ref=1.0).overshoot_pct, 2)
    16.3
    """
    tv = as_vector(t, "t", None)
    yv = as_vector(y, "y", None)
    if tv.size != yv.size:
        raise DimensionError(f"t, y: expected the same length, got {tv.size} and {yv.size}")
    if tv.size < 2:
        raise DimensionError(f"t: expected at least 2 samples, got {tv.size}")
    if np.any(np.diff(tv) <= 0):
        raise DimensionError("t: expected strictly increasing sample times")
    y0 = check_real(y0, "y0")
    ref = check_real(ref, "ref")
    band = check_real(band, "band")
    if not 0.0 < band < 1.0:
        raise ConfigurationError(f"band: expected a fraction in (0, 1), got {band:g}")
    step = ref - y0
    if step == 0.0:
        raise ConfigurationError(f"y0, ref: expected a step (ref != y0), got both {ref:g}")
    width = band * abs(step)
    err = np.abs(yv - ref)
    outside = np.flatnonzero(err > width)
    settle: float | None
    if outside.size == 0:
        settle = float(tv[0])
    elif outside[-1] == tv.size - 1:
        settle = None
    else:
        k = int(outside[-1])
        e1, e2 = err[k], err[k + 1]
        frac = (e1 - width) / (e1 - e2) if e1 != e2 else 1.0
        settle = float(tv[k] + frac * (tv[k + 1] - tv[k]))
    settle = None if settle is None else settle - float(tv[0])
    over = float(np.max((yv - ref) * math.copysign(1.0, step))) / abs(step)
    return StepMetrics(settle, 100.0 * max(0.0, over), float(yv[-1]))


def _excess(values: np.ndarray) -> float:
    """The largest positive entry (0 if none); NaN for a log with non-finite entries."""
    if values.size == 0:
        return 0.0
    if not np.all(np.isfinite(values)):
        return math.nan
    return float(max(0.0, np.max(values)))


def limit_violations(
    result: ClosedLoopResult, scenario: PaperScenario, u_prev0: ArrayLike
) -> dict[str, float]:
    """The largest violation of each Table 2 limit on a logged closed loop (0 when it holds).

    Parameters
    ----------
    result : ClosedLoopResult
        The closed loop (states and applied inputs).
    scenario : PaperScenario
        Its limits: ``n_min_rpm``/``n_max_rpm``, ``n_rate_rpm_per_s``, ``plane_limit_deg``,
        ``plane_rate_deg_per_s``, ``pitch_limit_deg``, ``depth_max``.
    u_prev0 : (5,) array_like
        The input applied before t = 0 (the first move is measured from it).

    Returns
    -------
    dict
        ``{name: violation}`` for :data:`LIMIT_NAMES`, in the limit's unit (RPM, RPM per step,
        rad, rad per step, rad, m); NaN when the log holds non-finite values.

    Examples
    --------
    >>> import auvlab as auv
    >>> from auvlab.paper import PaperScenario
    >>> sc = PaperScenario()
    >>> x0, u0 = sc.initial_condition()
    >>> class Hold:
    ...     dt, vehicle = 0.25, auv.NPSAUV()
    ...     def step(self, x, u_prev):
    ...         return u_prev, None
    >>> res = auv.simulate_closed_loop(Hold(), x0, u0, 2.0)
    >>> limit_violations(res, sc, u0)["n_rate"]
    0.0
    """
    u0 = as_vector(u_prev0, "u_prev0", len(INPUTS))
    applied = np.hstack([u0[:, None], result.u])
    moves = np.diff(applied, axis=1)
    plane = math.radians(scenario.plane_limit_deg)
    plane_rate = math.radians(scenario.plane_rate_deg_per_s) * scenario.dt
    limits = {
        "n": (scenario.n_min_rpm, scenario.n_max_rpm, scenario.n_rate_rpm_per_s * scenario.dt),
        "delta_s": (-plane, plane, plane_rate),
    }
    out: dict[str, float] = {}
    for name, (lo, hi, rate) in limits.items():
        i = INPUTS.index(name)
        out[f"{name}_bounds"] = _excess(np.maximum(result.u[i] - hi, lo - result.u[i]))
        out[f"{name}_rate"] = _excess(np.abs(moves[i]) - rate)
    out["pitch_bounds_rad"] = _excess(
        np.abs(result.state("theta")) - math.radians(scenario.pitch_limit_deg)
    )
    out["depth_max_m"] = _excess(result.state("z") - scenario.depth_max)
    if set(out) != set(LIMIT_NAMES):  # pragma: no cover - a renamed limit
        raise ConfigurationError(f"limit names {sorted(out)} differ from {LIMIT_NAMES}")
    return {name: out[name] for name in LIMIT_NAMES}
