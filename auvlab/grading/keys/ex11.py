"""Answer key of exercise 11: an MPC designed to a specification, and the horizon rule.

The student's design is data — horizons, weights by name, a terminal cost — and this module turns
it into the controller (the paper's vehicle, Δt and Table 2 limits, :class:`~auvlab.paper.
PaperScenario`), runs it in closed loop from the paper's start and measures what the
specification :data:`SPEC` asks for. The graded tests call :func:`evaluate` once per design and
check each criterion on the same run.

Examples
--------
>>> unwind_samples(1500.0, 796.0, 40.0, 0.25)  # the paper's Np = 40 propeller peak
71
>>> sorted(check_design(design()))
['Nc', 'Np', 'P', 'Q', 'R']
>>> moves, horizon = compute_size(check_design(design()))
>>> moves <= SPEC.max_move_variables, horizon <= SPEC.max_horizon
(True, True)
"""

from __future__ import annotations

import copy
import functools
import json
import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ...conventions import INPUTS, STATES
from ...exceptions import ConfigurationError
from ...mpc import MPCController
from ...paper import PaperScenario, summarize
from ...simulate import simulate_closed_loop

__all__ = [
    "SPEC",
    "DesignEvaluation",
    "Specification",
    "check_design",
    "compute_size",
    "controller",
    "design",
    "evaluate",
    "unwind_samples",
]

TERMINALS = ("Q", "lqr", "dare")
"""The terminal costs a design may choose (:class:`~auvlab.mpc.MPCController`'s ``P``)."""

_KEYS = ("Np", "Nc", "Q", "R", "P")


@dataclass(frozen=True)
class Specification:
    """What the closed loop from the paper's start must achieve (exercise 11's README).

    Attributes
    ----------
    settling_max_s : float
        Settling time of the speed [s]: from then on |u − 1 m/s| ≤ 1 % of 1 m/s, to the end of
        the run.
    overshoot_max_pct : float
        Largest speed above 1 m/s, in % of the step 0.5 → 1 m/s.
    max_move_variables : int
        Compute budget: the QP's move variables Nc·nu (half the paper's Np = Nc = 40 design).
    max_horizon : int
        Compute budget: the prediction horizon Np [samples] (40 s).
    t_final_s : float
        Length of the graded run [s].
    input_tol : float
        Tolerance on the input and rate limits, in their units (RPM, rad).
    pitch_tol_rad, depth_tol_m : float
        Tolerances on the pitch bound ±30° and the depth bound z ≤ 11 m (soft in the QP).
    """

    settling_max_s: float = 60.0
    overshoot_max_pct: float = 1.0
    max_move_variables: int = 40
    max_horizon: int = 160
    t_final_s: float = 120.0
    input_tol: float = 1e-6
    pitch_tol_rad: float = 1e-4
    depth_tol_m: float = 1e-3


SPEC = Specification()
"""The specification exercise 11 grades against."""


def design() -> dict[str, Any]:
    """A design that meets :data:`SPEC` with margin (the reference answer).

    Horizon by the rule of :func:`unwind_samples`: the paper's Np = 40 design drives the
    propeller to about 1500 RPM and needs 71 samples (17.6 s) at 40 RPM/s to bring it back to
    the 796 RPM of 1 m/s, so Np = 80 (20 s) lets the plan see the whole unwinding. Nc = 10 moves
    (20 QP variables). Weights by Bryson's rule, 1/(largest acceptable value)²: 0.01 m/s on u
    (the 1 % band), 0.05 m/s on w, 5° on θ, 2°/s on q; a move of 10 RPM and of 1° per sample
    (the rate limits). It settles in about 48 s with no overshoot.

    Returns
    -------
    design : dict
        ``{"Np", "Nc", "Q", "R", "P"}``: Q by state name (per unit²), R by input name (per
        RPM², per rad²), P one of ``"Q"``, ``"lqr"``, ``"dare"``.
    """
    deg = math.pi / 180.0
    return {
        "Np": 80,
        "Nc": 10,
        "Q": {
            "u": 1.0 / 0.01**2,
            "w": 1.0 / 0.05**2,
            "theta": 1.0 / (5.0 * deg) ** 2,
            "q": 1.0 / (2.0 * deg) ** 2,
        },
        "R": {"n": 1.0 / 10.0**2, "delta_s": 1.0 / (1.0 * deg) ** 2},
        "P": "Q",
    }


def unwind_samples(n_peak: float, n_final: float, rate_per_s: float, dt: float) -> int:
    """Samples needed to bring an input back from ``n_peak`` to ``n_final`` at its rate limit.

    The horizon rule: a plan that cannot see the input return from an excursion will drive it
    too far (the paper's overshoot), so Np ≥ ⌈|n_peak − n_final| / (rate·Δt)⌉.

    Parameters
    ----------
    n_peak, n_final : float
        The input's peak and its final (steady) value, in its unit (e.g. RPM).
    rate_per_s : float
        Its rate limit per second (e.g. 40 RPM/s), > 0.
    dt : float
        Sample time [s], > 0.

    Returns
    -------
    samples : int
        The smallest integer N with N·rate·Δt ≥ |n_peak − n_final| (0 when they are equal).

    Raises
    ------
    ConfigurationError
        If ``rate_per_s`` or ``dt`` is not a finite number > 0, or a value is not finite.
    """
    values = {"n_peak": n_peak, "n_final": n_final, "rate_per_s": rate_per_s, "dt": dt}
    for name, value in values.items():
        if not isinstance(value, numbers.Real) or not math.isfinite(float(value)):
            raise ConfigurationError(f"{name}: expected a finite number, got {value!r}")
    for name in ("rate_per_s", "dt"):
        if float(values[name]) <= 0.0:
            raise ConfigurationError(f"{name}: expected a number > 0, got {values[name]!r}")
    per_step = float(rate_per_s) * float(dt)
    excursion = abs(float(n_peak) - float(n_final))
    # a quotient that is an integer up to round-off (704 RPM / 10 RPM = 70.4, 700 / 10 = 70)
    # must not become one sample more
    return math.ceil(excursion / per_step - 1e-9)


def _weights(value: object, name: str, names: tuple[str, ...]) -> dict[str, float]:
    if not isinstance(value, Mapping) or not value:
        raise ConfigurationError(
            f"{name}: expected a dict {{name: weight}} with names from {list(names)}, got {value!r}"
        )
    out: dict[str, float] = {}
    for key, w in value.items():
        if key not in names:
            raise ConfigurationError(f"{name}: unknown name {key!r}; expected one of {list(names)}")
        if isinstance(w, bool) or not isinstance(w, numbers.Real):
            raise ConfigurationError(f"{name}[{key!r}]: expected a number, got {w!r}")
        if not (math.isfinite(float(w)) and float(w) >= 0.0):
            raise ConfigurationError(f"{name}[{key!r}]: expected a finite weight >= 0, got {w!r}")
        out[str(key)] = float(w)
    return out


def check_design(value: object, scenario: PaperScenario | None = None) -> dict[str, Any]:
    """Validate a design and return it normalized (ints, floats, ``P`` filled in).

    Parameters
    ----------
    value : dict
        ``{"Np": int, "Nc": int, "Q": {state: weight}, "R": {input: weight}}`` and optionally
        ``"P"`` (``"Q"`` by default, or ``"lqr"``, ``"dare"``).
    scenario : PaperScenario, optional
        Whose inputs R must name (default ``PaperScenario()``: ``"n"`` and ``"delta_s"``).

    Raises
    ------
    ConfigurationError
        Naming the key and what was expected: not a dict, an unknown or missing key, a horizon
        that is not an integer with 1 ≤ Nc ≤ Np, a weight that is negative or not a number, R
        without a weight for each input, an unknown terminal cost.
    """
    sc = PaperScenario() if scenario is None else scenario
    if not isinstance(value, Mapping):
        raise ConfigurationError(
            f"design: expected a dict with keys {list(_KEYS)}, got {type(value).__name__}"
        )
    unknown = sorted(str(k) for k in value if k not in _KEYS)
    if unknown:
        raise ConfigurationError(f"design: unknown key(s) {unknown}; expected {list(_KEYS)}")
    missing = [k for k in ("Np", "Nc", "Q", "R") if k not in value]
    if missing:
        raise ConfigurationError(f"design: missing key(s) {missing}")
    out: dict[str, Any] = {}
    for key in ("Np", "Nc"):
        v = value[key]
        if isinstance(v, bool) or not isinstance(v, numbers.Integral) or int(v) < 1:
            raise ConfigurationError(f"design[{key!r}]: expected an integer >= 1, got {v!r}")
        out[key] = int(v)
    if out["Nc"] > out["Np"]:
        raise ConfigurationError(
            f"design['Nc']: expected 1 <= Nc <= Np = {out['Np']}, got {out['Nc']}"
        )
    out["Q"] = _weights(value["Q"], "design['Q']", STATES)
    out["R"] = _weights(value["R"], "design['R']", tuple(sc.inputs))
    lacking = [n for n in sc.inputs if out["R"].get(n, 0.0) <= 0.0]
    if lacking:
        raise ConfigurationError(
            f"design['R']: expected a weight > 0 on every move {list(sc.inputs)}; "
            f"{lacking} has none (an unweighted move makes the QP's Hessian singular)"
        )
    P = value.get("P", "Q")
    if not isinstance(P, str):  # e.g. a matrix: P names the terminal cost, not its value
        raise ConfigurationError(
            f"design['P']: expected one of {list(TERMINALS)} (the name of the terminal cost; "
            f"the grader computes its matrix), got {type(P).__name__}"
        )
    if P not in TERMINALS:
        raise ConfigurationError(f"design['P']: expected one of {list(TERMINALS)}, got {P!r}")
    out["P"] = P
    return out


def controller(value: object, scenario: PaperScenario | None = None) -> MPCController:
    """The MPC of a design with the scenario's vehicle, Δt, reference and Table 2 limits.

    Input and rate limits are hard, the pitch and depth bounds soft with the scenario's exact
    penalty — the same as :meth:`PaperScenario.controller`, with the design's Np, Nc, Q, R, P.
    """
    sc = PaperScenario() if scenario is None else scenario
    d = check_design(value, sc)
    plane = math.radians(sc.plane_limit_deg)
    pitch = math.radians(sc.pitch_limit_deg)
    return MPCController(
        sc.vehicle(),
        inputs=sc.inputs,
        Np=d["Np"],
        Nc=d["Nc"],
        dt=sc.dt,
        Q=d["Q"],
        R=d["R"],
        P=d["P"],
        x_ref=sc.reference(),
        input_bounds={
            n: ((sc.n_min_rpm, sc.n_max_rpm) if n == "n" else (-plane, plane)) for n in sc.inputs
        },
        rate_bounds_per_s={
            n: (sc.n_rate_rpm_per_s if n == "n" else math.radians(sc.plane_rate_deg_per_s))
            for n in sc.inputs
        },
        state_bounds={"theta": (-pitch, pitch), "z": (None, sc.depth_max)},
        soft=sc.soft_state_bounds,
        penalty=sc.penalty,
        solver=sc.solver,
    )


def compute_size(value: object, scenario: PaperScenario | None = None) -> tuple[int, int]:
    """(move variables Nc·nu, horizon Np) of a design: what :data:`SPEC`'s budget bounds."""
    sc = PaperScenario() if scenario is None else scenario
    d = check_design(value, sc)
    return d["Nc"] * len(sc.inputs), d["Np"]


@dataclass(frozen=True)
class DesignEvaluation:
    """What the closed loop of a design achieved (physical units).

    Attributes
    ----------
    settling_time_s : float or None
        First time from which the speed stays within the band to the end (None: never).
    overshoot_pct : float
        Largest speed above the reference, in % of the step.
    final_speed : float
        u at the end [m/s] (NaN when the run stopped on a non-finite state).
    last_outside_s : float
        Last sample time the speed was outside the band (−inf when never).
    peak_speed_time_s : float
        When the speed peaked [s].
    violations : dict of str to float
        Largest excess over each limit (0 when it holds): ``n_bounds``, ``n_rate`` [RPM],
        ``delta_s_bounds``, ``delta_s_rate`` [rad], ``pitch_bounds_rad``, ``depth_max_m``.
    violation_times : dict of str to float
        When each largest excess happened [s] (NaN when there is none).
    qp_failures : int
        Steps whose QP failed (the controller's fallback was applied).
    step_ms_median : float
        Median controller step time [ms] (information only: never graded).
    finite : bool
        False when the state became non-finite.
    first_in_band_s : float or None
        First sample time the speed is within the band (None: never, the design does not make
        the step; the graded tests then withhold the overshoot, limits and compute criteria).
    peak_speed : float
        The largest speed of the run [m/s] (NaN when non-finite).
    """

    settling_time_s: float | None
    overshoot_pct: float
    final_speed: float
    last_outside_s: float
    peak_speed_time_s: float
    violations: dict[str, float]
    violation_times: dict[str, float] = field(default_factory=dict)
    qp_failures: int = 0
    step_ms_median: float = math.nan
    finite: bool = True
    first_in_band_s: float | None = None
    peak_speed: float = math.nan


def _time_of_worst(t: np.ndarray, excess: np.ndarray) -> float:
    if excess.size == 0 or not np.any(np.isfinite(excess)):
        return math.nan
    k = int(np.nanargmax(excess))
    return float(t[k]) if excess[k] > 0.0 else math.nan


def evaluate(value: object, *, t_final: float | None = None) -> DesignEvaluation:
    """Run a design in closed loop from the paper's start and measure it against :data:`SPEC`.

    The run is remembered per (normalized design, ``t_final``) in this process, so the graded
    tests of one submission (and the submissions of one grading run that share a design) run it
    once.

    Parameters
    ----------
    value : dict
        A design (:func:`check_design`).
    t_final : float, optional
        Simulated time [s] (default ``SPEC.t_final_s``).

    Returns
    -------
    DesignEvaluation
        A copy: changing it does not change what the next call returns.

    Raises
    ------
    ConfigurationError
        If the design is not valid (:func:`check_design`).
    """
    T = SPEC.t_final_s if t_final is None else float(t_final)
    key = json.dumps(check_design(value), sort_keys=True)
    return copy.deepcopy(_evaluate(key, T))


@functools.lru_cache(maxsize=16)
def _evaluate(key: str, T: float) -> DesignEvaluation:
    sc = PaperScenario(t_final=T)
    mpc = controller(json.loads(key), sc)
    x0, u0 = sc.initial_condition()
    result = simulate_closed_loop(mpc, x0, u0, T, substeps=sc.substeps, stop_on_nonfinite=False)
    s = summarize(result, sc)
    speed = result.state("u")
    finite = bool(np.all(np.isfinite(result.x)))
    in_band = np.abs(speed - sc.speed_ref) <= sc.settle_band * sc.speed_ref
    outside = np.flatnonzero(~in_band)
    inside = np.flatnonzero(in_band)
    t = result.t
    # when each largest violation happened (input k is applied from t_k on)
    applied = np.hstack([u0[:, None], result.u])
    plane = math.radians(sc.plane_limit_deg)
    times: dict[str, float] = {}
    for name in sc.inputs:
        i = INPUTS.index(name)
        lo, hi = (sc.n_min_rpm, sc.n_max_rpm) if name == "n" else (-plane, plane)
        rate = sc.n_rate_rpm_per_s if name == "n" else math.radians(sc.plane_rate_deg_per_s)
        u_i = result.u[i]
        times[f"{name}_bounds"] = _time_of_worst(t[:-1], np.maximum(u_i - hi, lo - u_i))
        times[f"{name}_rate"] = _time_of_worst(t[:-1], np.abs(np.diff(applied[i])) - rate * sc.dt)
    pitch = math.radians(sc.pitch_limit_deg)
    times["pitch_bounds_rad"] = _time_of_worst(t, np.abs(result.state("theta")) - pitch)
    times["depth_max_m"] = _time_of_worst(t, result.state("z") - sc.depth_max)
    return DesignEvaluation(
        settling_time_s=s["settling_time"] if finite else None,
        overshoot_pct=float(s["overshoot_percent"]) if finite else math.nan,
        final_speed=float(speed[-1]),
        last_outside_s=float(t[outside[-1]]) if outside.size else -math.inf,
        peak_speed_time_s=float(t[int(np.nanargmax(speed))]),
        violations={k: float(v) for k, v in s["violations"].items()},
        violation_times=times,
        qp_failures=int(s["qp_failures"]),
        step_ms_median=float(s["step_time_median_ms"]),
        finite=finite,
        first_in_band_s=float(t[inside[0]]) if finite and inside.size else None,
        peak_speed=float(np.nanmax(speed)) if finite else math.nan,
    )
