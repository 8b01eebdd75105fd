"""The paper's scenario as data, and the run that reproduces its Figs. 3–7.

Ghenaati & Aghaei (2016) leave several choices open or print them inconsistently. Every choice
auvlab makes is a field of :class:`PaperScenario`, listed here with the reason:

1. **Vehicle** — the paper delegates the hydrodynamics to Healey & Lienard (1993); auvlab uses that
   vehicle as coded in Fossen's MSS ``npsauv.m``, with three sign errors of the current MSS file
   corrected (``vehicle_variant="corrected"``; ``"mss"`` reproduces the file).
2. **Inputs** — the paper moves "propeller speed and rudder" while pitch is driven to zero and y, φ
   stay invariant. The vertical rudder δr has almost no pitch authority and would cause sway, so
   the "rudder" is read as the **stern plane δs** (``inputs=("n", "delta_s")``); the other planes
   are held at zero. ``inputs=("n", "delta_r")`` is the literal reading.
3. **Limits (Table 2)** — planes ±30°, |Δδ| ≤ 4°/s; 0 ≤ n ≤ 1800 RPM, |Δn| ≤ 40 RPM/s (per
   *second*: 1° and 10 RPM per 0.25 s step); pitch ±30°; "depth interaction 11" read as z ≤ 11 m
   (1 m below the 10 m operating depth). Input and rate limits are hard; the pitch and depth bounds
   are **soft** (one slack per output, scaled by its bound, exact penalty ``penalty`` checked at
   every step, :mod:`auvlab.mpc.penalty`): with hard output bounds the QP becomes infeasible at
   short horizons.
4. **Weights** — the paper's Q = [400, 100, 10, 1, 400, 500] has 6 entries for 12 states. Read on
   [u, v, w, p, q, r] alone (``q_reading="literal"``) it leaves the pitch angle unregulated, and the
   vehicle pitches away (tested in ``tests/test_paper.py``). The paper's text says pitch, roll and
   yaw "are expected to reach zero", so the default ``q_reading="rates+pitch"`` keeps the six
   weights on [u, v, w, p, q, r] and adds ``theta_weight`` = 400 per rad² on θ. The third reading,
   ``"motions_rotations"``, puts the six on [u, v, w, φ, θ, ψ]. Positions are not weighted
   (x → 200 m would fight the constant speed; depth is held by its bound).
5. **R = [0.1, 0.01]** has no units; auvlab reads 0.1 per deg² on Δδs and 0.01 per RPM² on Δn, so
   that the two per-step rate limits (1° and 10 RPM) cost the same order.
6. **X_M = [200, 0, 10, 1, 0, …]** is in the paper's order [x, y, z, u, v, w, …]: u = 1 m/s at
   10 m depth; the weighted states' references are 1 m/s and zero.
7. **Terminal weight** P = Q (``terminal="Q"``); ``"dare"`` is offered as an option (notebook 09),
   and ``"lqr"``, the DARE of the Δu-augmented model around a steady-state target, which completes
   the cost (:mod:`auvlab.mpc.terminal`). Beyond the paper: a constant ``current`` (NED, m/s),
   ``sensors="noisy"`` (DVL, depth sensor and AHRS through an EKF, :mod:`auvlab.estimation`,
   seeded by ``seed``) and ``offset_free`` (disturbance estimate + target + ``"lqr"``,
   :mod:`auvlab.mpc.offset_free`).
8. **Initial state** — "unfavourable": slow and pitched, u₀ = 0.5 m/s, θ₀ = 10°, z₀ = 10 m, the
   propeller at the trim speed for u₀ and the planes at zero.
9. **Duration** — the vehicle (5.4 t, thrust ∝ n², 40 RPM/s) is slow: 240 s (960 steps).
10. **Horizons** — Np ∈ {5, 10, 20, 40} with Nc = Np; Δt = 0.25 s (the paper's 250 ms).

Examples
--------
>>> sc = PaperScenario()
>>> sc.inputs, sc.dt, sc.n_steps
(('n', 'delta_s'), 0.25, 960)
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from ._validation import (
    check_choice,
    check_int,
    check_positive,
    check_real,
    check_work_size,
)
from .conventions import INPUTS, STATES, StateIdx, name_indices
from .exceptions import ConfigurationError, SolverError
from .model import TRIM_MAX_SPEED, trim
from .mpc import MPCController
from .simulate import ClosedLoopResult, simulate_closed_loop, step_record_bytes
from .vehicles.npsauv import NPSAUV

if TYPE_CHECKING:
    from multiprocessing.connection import Connection

__all__ = [
    "PAPER_Q",
    "Q_READINGS",
    "PaperRun",
    "PaperScenario",
    "run",
    "summarize",
    "write_outputs",
]

SLACK_USED = 1e-9
"""A slack above this counts as used (``steps_with_slack``); below it is the QP solver's
tolerance (ProxQP returns slacks of order 1e-12 where the exact answer is 0)."""

PAPER_Q = (400.0, 100.0, 10.0, 1.0, 400.0, 500.0)
"""The paper's six state weights, as printed."""

Q_READINGS = ("rates+pitch", "literal", "motions_rotations")
"""How the six weights map onto the 12 states (see the module docstring, item 4)."""

_Q_TARGETS = {
    "rates+pitch": ("u", "v", "w", "p", "q", "r"),
    "literal": ("u", "v", "w", "p", "q", "r"),
    "motions_rotations": ("u", "v", "w", "phi", "theta", "psi"),
}


@dataclass(frozen=True)
class PaperScenario:
    """Every setting of the paper reproduction (defaults = auvlab's reading; see module docs).

    Angles carry ``_deg`` in their names (the paper's Table 2 is in degrees); they are converted
    to radians when the controller is built.
    """

    vehicle_variant: str = "corrected"
    inputs: tuple[str, ...] = ("n", "delta_s")
    dt: float = 0.25
    horizons: tuple[int, ...] = (5, 10, 20, 40)
    t_final: float = 240.0
    speed_ref: float = 1.0
    depth_ref: float = 10.0
    q_reading: str = "rates+pitch"
    q_weights: tuple[float, ...] = PAPER_Q
    theta_weight: float = 400.0
    r_plane_per_deg2: float = 0.1
    r_n_per_rpm2: float = 0.01
    plane_limit_deg: float = 30.0
    plane_rate_deg_per_s: float = 4.0
    n_min_rpm: float = 0.0
    n_max_rpm: float = 1800.0
    n_rate_rpm_per_s: float = 40.0
    pitch_limit_deg: float = 30.0
    depth_max: float = 11.0
    soft_state_bounds: bool = True
    penalty: float = 1e5
    terminal: str = "Q"
    u_initial: float = 0.5
    theta_initial_deg: float = 10.0
    z_initial: float = 10.0
    substeps: int = 5
    solver: str = "proxsuite"
    settle_band: float = 0.01
    extra: dict = field(default_factory=dict)
    current: tuple[float, float, float] = (0.0, 0.0, 0.0)
    sensors: str = "ideal"
    seed: int = 0
    offset_free: bool = False
    control_horizon: int | None = None

    def __post_init__(self) -> None:
        _check_scenario(self)

    @property
    def n_steps(self) -> int:
        """Number of samples simulated."""
        return round(self.t_final / self.dt)

    def vehicle(self) -> NPSAUV:
        """The vehicle model (plant and prediction model)."""
        return NPSAUV(self.vehicle_variant)

    def reference(self) -> np.ndarray:
        """X_M as an auvlab state vector: u = speed_ref at depth_ref, everything else zero."""
        x = np.zeros(len(STATES))
        x[StateIdx.U] = self.speed_ref
        x[StateIdx.Z] = self.depth_ref
        return x

    def state_weights(self) -> dict[str, float]:
        """Q by state name (the paper's six weights placed by ``q_reading``)."""
        Q = dict(zip(_Q_TARGETS[self.q_reading], self.q_weights, strict=True))
        if self.q_reading == "rates+pitch":
            Q["theta"] = self.theta_weight
        return Q

    def move_weights(self) -> dict[str, float]:
        """R by input name, per rad² (planes) and per RPM² (propeller)."""
        per_rad2 = self.r_plane_per_deg2 * (180.0 / math.pi) ** 2
        return {name: (self.r_n_per_rpm2 if name == "n" else per_rad2) for name in self.inputs}

    def initial_condition(self) -> tuple[np.ndarray, np.ndarray]:
        """(x0, u_{−1}): trim at ``u_initial`` and ``z_initial``, then pitched by θ₀."""
        x0, u0 = trim(self.vehicle(), self.u_initial, self.z_initial)
        x0 = x0.copy()
        x0[StateIdx.THETA] = math.radians(self.theta_initial_deg)
        return x0, u0

    def controller(self, Np: int, Nc: int | None = None, **overrides: Any) -> MPCController:
        """The MPC for prediction horizon ``Np`` and control horizon ``Nc``.

        Parameters
        ----------
        Np : int
            Prediction horizon [samples].
        Nc : int, optional
            Control horizon [samples], 1 ≤ Nc ≤ Np (default Np): the input is held after Nc moves.
        **overrides
            Any field of the scenario (``penalty=1e4``, ``q_reading="literal"``,
            ``inputs=("n", "delta_r")``, …), applied to a copy for this controller only.

        Returns
        -------
        MPCController

        Raises
        ------
        ConfigurationError
            An unknown field name (the message lists the fields), or a value that the scenario or
            the controller rejects.

        Examples
        --------
        >>> sc = PaperScenario()
        >>> ctrl = sc.controller(Np=80, Nc=10, penalty=1e4)
        >>> ctrl.Np, ctrl.Nc
        (80, 10)
        """
        if overrides:
            names = {f.name for f in fields(self)}
            unknown = sorted(set(overrides) - names)
            if unknown:
                raise ConfigurationError(
                    f"controller: unknown scenario field(s) {unknown}; expected keyword "
                    f"arguments named after PaperScenario fields: {sorted(names)}"
                )
            return replace(self, **overrides).controller(Np, Nc)
        if Nc is None and self.control_horizon is not None:
            Nc = min(self.control_horizon, Np)  # ``control_horizon`` (CLI --nc), at most Np
        plane = math.radians(self.plane_limit_deg)
        plane_rate = math.radians(self.plane_rate_deg_per_s)
        bounds = {
            name: ((self.n_min_rpm, self.n_max_rpm) if name == "n" else (-plane, plane))
            for name in self.inputs
        }
        rates = {
            name: (self.n_rate_rpm_per_s if name == "n" else plane_rate) for name in self.inputs
        }
        pitch = math.radians(self.pitch_limit_deg)
        return MPCController(
            self.vehicle(),
            inputs=self.inputs,
            Np=Np,
            Nc=Nc,
            dt=self.dt,
            Q=self.state_weights(),
            R=self.move_weights(),
            P=self.terminal,
            x_ref=self.reference(),
            input_bounds=bounds,
            rate_bounds_per_s=rates,
            state_bounds={"theta": (-pitch, pitch), "z": (None, self.depth_max)},
            soft=self.soft_state_bounds,
            penalty=self.penalty,
            solver=self.solver,
        )

    def loop_controller(self, Np: int, x0: np.ndarray) -> Any:
        """The closed loop's controller for horizon ``Np``, per ``sensors`` and ``offset_free``.

        ``sensors="ideal"`` without ``offset_free``: :meth:`controller` itself (the state is
        measured exactly). Otherwise an :class:`~auvlab.mpc.offset_free.OffsetFreeController`
        (sensors → EKF → MPC) around ``controller(Np, terminal="lqr")`` with ``offset_free``, or
        around :meth:`controller` without it; noisy sensors draw from
        ``numpy.random.default_rng([seed, Np])``.
        """
        from .estimation import ideal_sensors, noisy_sensors
        from .mpc.offset_free import OffsetFreeController

        if self.sensors == "ideal" and not self.offset_free:
            return self.controller(Np)
        mpc = self.controller(Np, terminal="lqr") if self.offset_free else self.controller(Np)
        if self.sensors == "ideal":
            return OffsetFreeController(mpc, ideal_sensors(), x0)
        rng = np.random.default_rng([self.seed, Np])
        sensors = noisy_sensors()
        x_est = sensors.measure(x0, rng) @ sensors.C  # the first measurement; x = y = 0
        return OffsetFreeController(mpc, sensors, x_est, rng=rng)


def _check_offset_free_fields(sc: PaperScenario) -> None:
    """The fields of the loop from measurements (current, sensors, seed, offset_free)."""
    check_choice(sc.sensors, "sensors", ("ideal", "noisy"))
    check_int(sc.seed, "seed", minimum=0)
    if sc.control_horizon is not None:
        check_int(sc.control_horizon, "control_horizon", minimum=1)
    if not isinstance(sc.offset_free, bool):
        raise ConfigurationError(f"offset_free: expected True or False, got {sc.offset_free!r}")
    cur = sc.current
    if isinstance(cur, (str, bytes)) or not isinstance(cur, (tuple, list)) or len(cur) != 3:
        raise ConfigurationError(
            f"current: expected (north, east, down) in m/s, got {type(cur).__name__} {cur!r}"
        )
    for i, c in enumerate(cur):
        check_real(c, f"current[{i}]", unit=" m/s")


MAX_PLANE_DEG = 90.0
"""Largest plane, pitch or initial-pitch magnitude [deg] a scenario accepts (±90° is the end of
the physical range for a control plane and the zyx-Euler singularity for the pitch)."""


def _check_scenario(sc: PaperScenario) -> None:
    """Every field of ``sc`` checked at construction, named as written (``plane_limit_deg``).

    Fields in degrees are checked in degrees (no "did you pass degrees?" for them); NaN, complex,
    text and out-of-range values are refused here instead of failing minutes into a run.
    """
    check_choice(sc.vehicle_variant, "vehicle_variant", ("corrected", "mss"))
    check_choice(sc.q_reading, "q_reading", Q_READINGS)
    check_choice(sc.terminal, "terminal", ("Q", "dare", "lqr"))
    _check_offset_free_fields(sc)
    if not isinstance(sc.solver, str) or not sc.solver:
        raise ConfigurationError(
            f"solver: expected a solver name such as 'proxsuite', got {sc.solver!r}"
        )
    for name in ("soft_state_bounds",):
        if not isinstance(getattr(sc, name), bool):
            raise ConfigurationError(f"{name}: expected True or False, got {getattr(sc, name)!r}")
    if not isinstance(sc.extra, dict):
        raise ConfigurationError(f"extra: expected a dict, got {type(sc.extra).__name__}")
    for name, value in (
        ("horizons", sc.horizons),
        ("inputs", sc.inputs),
        ("q_weights", sc.q_weights),
    ):
        if isinstance(value, (str, bytes)) or not isinstance(value, (tuple, list)):
            example = {"horizons": "(5, 10)", "inputs": '("n", "delta_s")', "q_weights": "PAPER_Q"}
            raise ConfigurationError(
                f"{name}: expected a tuple such as {example[name]}, got {type(value).__name__} "
                f"{value!r}" + (f" (write {name}=({value!r},))" if name == "horizons" else "")
            )
    if not sc.horizons:
        raise ConfigurationError("horizons: expected at least one horizon, got none")
    for Np in sc.horizons:
        check_int(Np, "horizons", minimum=1)
    if len(set(sc.horizons)) != len(sc.horizons):
        raise ConfigurationError(f"horizons: expected distinct horizons, got {tuple(sc.horizons)}")
    name_indices(sc.inputs, INPUTS, "inputs")  # known, distinct, at least one
    if len(sc.q_weights) != 6:
        raise ConfigurationError(
            f"q_weights: expected 6 weights (the paper's Q), got {len(sc.q_weights)}"
        )
    for i, w in enumerate(sc.q_weights):
        check_positive(w, f"q_weights[{i}]", allow_zero=True)
    check_positive(sc.dt, "dt", maximum=60.0, unit=" s")
    check_positive(sc.t_final, "t_final", unit=" s")
    check_positive(sc.speed_ref, "speed_ref", maximum=TRIM_MAX_SPEED, unit=" m/s")
    check_positive(sc.u_initial, "u_initial", maximum=TRIM_MAX_SPEED, unit=" m/s")
    for name in ("depth_ref", "depth_max", "z_initial"):
        check_real(getattr(sc, name), name, unit=" m")
    check_positive(sc.theta_weight, "theta_weight", allow_zero=True)
    check_positive(sc.r_plane_per_deg2, "r_plane_per_deg2")
    check_positive(sc.r_n_per_rpm2, "r_n_per_rpm2")
    check_positive(sc.plane_limit_deg, "plane_limit_deg", maximum=MAX_PLANE_DEG, unit=" deg")
    check_positive(sc.pitch_limit_deg, "pitch_limit_deg", maximum=MAX_PLANE_DEG, unit=" deg")
    check_positive(sc.plane_rate_deg_per_s, "plane_rate_deg_per_s", unit=" deg/s")
    check_real(
        sc.theta_initial_deg,
        "theta_initial_deg",
        minimum=-MAX_PLANE_DEG + 1.0,
        maximum=MAX_PLANE_DEG - 1.0,
        unit=" deg",
    )
    check_real(sc.n_min_rpm, "n_min_rpm", unit=" RPM")
    check_positive(sc.n_max_rpm, "n_max_rpm", unit=" RPM")
    if not sc.n_min_rpm < sc.n_max_rpm:
        raise ConfigurationError(
            f"n_min_rpm, n_max_rpm: expected n_min_rpm < n_max_rpm, got {sc.n_min_rpm:g} >= "
            f"{sc.n_max_rpm:g}"
        )
    check_positive(sc.n_rate_rpm_per_s, "n_rate_rpm_per_s", unit=" RPM/s")
    check_positive(sc.penalty, "penalty")
    check_int(sc.substeps, "substeps", minimum=1)
    check_real(sc.settle_band, "settle_band", minimum=0.0, maximum=1.0)
    if not sc.settle_band > 0:
        raise ConfigurationError(
            f"settle_band: expected a fraction in (0, 1], got {sc.settle_band:g}"
        )
    n_steps = round(sc.t_final / sc.dt)
    if n_steps < 1:
        raise ConfigurationError(
            f"t_final: expected at least one sample period (dt = {sc.dt:g} s), got {sc.t_final:g} s"
        )
    nu = len(sc.inputs)
    worst = max(sc.horizons)
    check_work_size(
        "horizons", worst, _qp_bytes(worst, nu), seconds=n_steps * _step_seconds(worst, nu)
    )
    per_step = sum(step_record_bytes(Np) for Np in sc.horizons)
    check_work_size(
        "t_final",
        sc.t_final,
        n_steps * per_step,
        seconds=n_steps * sum(_step_seconds(Np, nu) for Np in sc.horizons),
    )


def _qp_bytes(Np: int, nu: int) -> float:
    """Memory of one horizon's condensed QP: prediction (Np·12 × Np·nu), Hessian, constraints."""
    n_var = Np * nu
    return 8.0 * (Np * len(STATES) * (n_var + 3 * len(STATES)) + n_var**2 + 4 * Np * n_var)


def _step_seconds(Np: int, nu: int) -> float:
    """A rough MPC step time [s]: a fixed part plus a dense QP factorization ∝ (Np·nu)³."""
    return 2e-4 + 1e-9 * (Np * nu) ** 3


@dataclass(frozen=True)
class PaperRun:
    """The closed loops of one scenario: ``results[Np]`` and ``summary[Np]``."""

    scenario: PaperScenario
    results: dict[int, ClosedLoopResult]
    summary: dict[int, dict[str, Any]]

    def table(self, *, timings: bool = True) -> str:
        """The summary as a fixed-width text table (``timings=False`` drops the compute times)."""
        cols = [
            ("Np", "{:>4d}", "Np"),
            ("final u [m/s]", "{:>13.4f}", "final_speed"),
            ("settle [s]", "{:>10}", "settling_time"),
            ("overshoot [%]", "{:>13.2f}", "overshoot_percent"),
            ("θ min/max [deg]", "{:>15}", "_pitch"),
            ("z min/max [m]", "{:>13}", "_depth"),
            ("max slack", "{:>9.2e}", "max_slack"),
            ("QP fail", "{:>7d}", "qp_failures"),
            ("step med/max [ms]", "{:>17}", "_timing"),
        ]
        if not timings:
            cols = cols[:-1]
        lines = ["  ".join(c[0] for c in cols)]
        for Np, s in self.summary.items():
            row = []
            for _, fmt, key in cols:
                if key == "Np":
                    val: Any = Np
                elif key == "settling_time":
                    val = "—" if s[key] is None else f"{s[key]:.2f}"
                elif key == "_pitch":
                    val = f"{s['min_pitch_deg']:.2f} / {s['max_pitch_deg']:.2f}"
                elif key == "_depth":
                    val = f"{s['min_depth']:.3f} / {s['max_depth']:.3f}"
                elif key == "_timing":
                    val = f"{s['step_time_median_ms']:.2f} / {s['step_time_max_ms']:.1f}"
                elif key == "max_slack" and s[key] <= SLACK_USED:
                    val = "<1e-9" if s[key] > 0 else "0"  # at the solver's tolerance: unused
                    fmt = "{:>9}"
                else:
                    val = s[key]
                row.append(fmt.format(val))
            lines.append("  ".join(row))
        return "\n".join(lines)


def _settling_time(t: np.ndarray, y: np.ndarray, ref: float, band: float) -> float | None:
    outside = np.flatnonzero(np.abs(y - ref) > band * abs(ref))
    if outside.size == 0:
        return 0.0
    last = outside[-1]
    return None if last + 1 >= t.size else float(t[last + 1])


def _excess(over: np.ndarray) -> float:
    """The largest violation (0 when the bound holds), NaN when the log has non-finite entries.

    NaN means "not available" (a run stopped early by a non-finite state, with
    ``stop_on_nonfinite=False``): a bare ``max(0.0, nan)`` would report 0.0 for it.
    """
    if over.size == 0:
        return 0.0
    if not np.all(np.isfinite(over)):
        return math.nan
    return float(max(0.0, np.max(over)))


def summarize(result: ClosedLoopResult, scenario: PaperScenario) -> dict[str, Any]:
    """Performance and constraint figures of one closed loop (physical units).

    Violations are measured on the logged trajectory (0 when a bound holds); rate violations
    compare |u_k − u_{k−1}| with the per-step limit, u_{−1} included. The pitch and the depth are
    reported by their extremes over the run (``min_pitch_deg``, ``max_pitch_deg``,
    ``max_abs_pitch_deg``, ``min_depth``, ``max_depth``): a climb shows in ``min_depth``, a dive in
    ``max_depth``.
    """
    u_speed = result.state("u")
    theta = result.state("theta")
    z = result.state("z")
    u_init = scenario.u_initial
    ref = scenario.speed_ref
    step = ref - u_init
    overshoot = 100.0 * max(0.0, float(np.max((u_speed - ref) * np.sign(step)))) / abs(step)
    _, u_prev0 = scenario.initial_condition()
    applied = np.hstack([u_prev0[:, None], result.u])
    moves = np.diff(applied, axis=1)
    plane = math.radians(scenario.plane_limit_deg)
    viol: dict[str, float] = {}
    for name in scenario.inputs:
        i = INPUTS.index(name)
        if name == "n":
            lo, hi, rate = scenario.n_min_rpm, scenario.n_max_rpm, scenario.n_rate_rpm_per_s
        else:
            lo, hi, rate = -plane, plane, math.radians(scenario.plane_rate_deg_per_s)
        vals = result.u[i]
        viol[f"{name}_bounds"] = _excess(np.maximum(vals - hi, lo - vals))
        viol[f"{name}_rate"] = _excess(np.abs(moves[i]) - rate * scenario.dt)
    pitch = math.radians(scenario.pitch_limit_deg)
    viol["pitch_bounds_rad"] = _excess(np.abs(theta) - pitch)
    viol["depth_max_m"] = _excess(z - scenario.depth_max)
    infos = result.info
    totals = np.array([i.timings["total"] for i in infos]) if infos else np.zeros(1)
    settle = _settling_time(result.t, u_speed, ref, scenario.settle_band)
    return {
        "final_speed": float(u_speed[-1]),
        "settling_time": settle,
        "overshoot_percent": overshoot,
        "max_abs_pitch_deg": float(np.rad2deg(np.max(np.abs(theta)))),
        "min_pitch_deg": float(np.rad2deg(np.min(theta))),
        "max_pitch_deg": float(np.rad2deg(np.max(theta))),
        "final_pitch_deg": float(np.rad2deg(theta[-1])),
        "min_depth": float(np.min(z)),
        "max_depth": float(np.max(z)),
        "final_depth": float(z[-1]),
        "violations": viol,
        "max_slack": float(max((i.slack for i in infos if math.isfinite(i.slack)), default=0.0)),
        "steps_with_slack": int(sum(i.slack > SLACK_USED for i in infos)),
        "qp_failures": result.qp_failures,
        "fallbacks": result.fallback_counts,
        "qp_routes": {
            route: sum(getattr(i, "qp_route", "proxsuite") == route for i in infos)
            for route in ("proxsuite", "cold_start", "fallback", "qpsolvers")
        },
        "step_time_median_ms": float(1e3 * np.median(totals)),
        "step_time_max_ms": float(1e3 * np.max(totals)),
        **_tracking_summary(result, scenario),
    }


FINAL_WINDOW_S = 30.0
"""Length [s] of the end of the run over which ``speed_error_final`` is averaged."""


def _tracking_summary(result: ClosedLoopResult, scenario: PaperScenario) -> dict[str, Any]:
    """Speed error over the last 30 s and, from an estimator, the RMS estimation errors.

    ``speed_error_final`` is the mean of u − u_ref over the samples t_k ≥ t_final − 30 s
    (``speed_error_std_final`` their standard deviation), in m/s; with ``sensors="noisy"``,
    ``estimation_rms`` holds the RMS of x̂_{k|k} − x_k for u [m/s], θ [rad] and z [m] over the
    whole run, next to ``sensor_noise_std``, the raw noise of the sensor that measures each.
    """
    u_speed = result.state("u")
    t = result.t
    window = np.isfinite(u_speed) & (t >= t[-1] - FINAL_WINDOW_S - 1e-9)
    err = u_speed[window] - scenario.speed_ref
    out: dict[str, Any] = {
        "speed_error_final": float(np.mean(err)) if err.size else math.nan,
        "speed_error_std_final": float(np.std(err)) if err.size else math.nan,
        "current": [float(c) for c in scenario.current],
        "sensors": scenario.sensors,
        "offset_free": scenario.offset_free,
    }
    estimates = [getattr(i, "estimate", None) for i in result.info]
    if scenario.sensors == "noisy" and estimates and all(e is not None for e in estimates):
        from .estimation import noisy_sensors

        est = np.array(estimates).T
        errors = est - result.x[:, : est.shape[1]]
        sensors = noisy_sensors()
        std = np.sqrt(np.diag(sensors.noise_covariance))
        out["estimation_rms"] = {
            name: float(np.sqrt(np.mean(errors[STATES.index(name)] ** 2)))
            for name in ("u", "theta", "z")
        }
        out["sensor_noise_std"] = {
            name: float(std[sensors.labels.index(name)]) for name in ("u", "theta", "z")
        }
    return out


def run(
    scenario: PaperScenario | None = None,
    *,
    horizons: tuple[int, ...] | None = None,
    t_final: float | None = None,
    progress: bool = False,
    jobs: int | None = 1,
    while_waiting: Callable[[], object] | None = None,
) -> PaperRun:
    """Simulate the paper's closed loop for each horizon.

    Parameters
    ----------
    scenario : PaperScenario, optional
        Default: ``PaperScenario()``.
    horizons : tuple of int, optional
        Override ``scenario.horizons``.
    t_final : float, optional
        Override ``scenario.t_final`` [s].
    progress : bool
        Show a progress bar per horizon (with ``jobs > 1``: one line per finished horizon).
    jobs : int or None, default 1
        Horizons simulated at the same time, each in its own process; ``None`` = one per CPU
        core (at most one per horizon). The results do not depend on it: every horizon is the
        same deterministic computation. On a machine with spare cores, the per-step timings
        recorded in the results are those of the parallel runs.
    while_waiting : callable, optional
        With ``jobs > 1``: called once in this process, while the workers compute, when every
        horizon has been handed to a worker and a CPU core is free of them (with a worker per
        core: when the first one has ended), so that it does not slow a worker down
        (``auvlab paper`` imports its plotting code there).

    Returns
    -------
    PaperRun

    Examples
    --------
    >>> r = run(horizons=(10,), t_final=2.0)
    >>> r.summary[10]["qp_failures"], len(r.results[10].t)
    (0, 9)
    """
    scenario = scenario or PaperScenario()
    changes: dict[str, Any] = {}
    if horizons is not None:
        changes["horizons"] = tuple(horizons)
    if t_final is not None:
        changes["t_final"] = t_final
    if changes:
        scenario = replace(scenario, **changes)
    x0, u0 = scenario.initial_condition()
    if jobs is None:
        jobs = os.cpu_count() or 1
    jobs = min(check_int(jobs, "jobs", minimum=1), len(scenario.horizons))
    done: dict[int, tuple[ClosedLoopResult, dict[str, Any]]] = {}
    if jobs == 1:
        for Np in scenario.horizons:
            done[Np] = _run_one(scenario, Np, x0, u0, progress)
    else:
        done = _run_parallel(scenario, x0, u0, jobs, progress, while_waiting)
    results = {Np: done[Np][0] for Np in scenario.horizons}
    summary = {Np: done[Np][1] for Np in scenario.horizons}
    return PaperRun(scenario=scenario, results=results, summary=summary)


def _run_parallel(
    scenario: PaperScenario,
    x0: np.ndarray,
    u0: np.ndarray,
    jobs: int,
    progress: bool,
    while_waiting: Callable[[], object] | None = None,
) -> dict[int, tuple[ClosedLoopResult, dict[str, Any]]]:
    """Every horizon in its own process, at most ``jobs`` at a time, the longest first.

    One process and one pipe per horizon (no pool, no shared queues or semaphores), so that an
    interrupt (KeyboardInterrupt, or the SIGTERM handler of ``auvlab paper``) can stop them at
    once: whatever ends this function terminates the workers still running and waits for them,
    leaving no process behind. A worker whose parent disappears exits by itself.
    """
    import multiprocessing
    import sys
    import time
    from multiprocessing.connection import wait

    ctx: Any = multiprocessing.get_context(_start_method())
    pending = sorted(scenario.horizons, reverse=True)
    running: dict[Any, tuple[int, Any, Any]] = {}  # result connection -> (Np, process, alive)
    out: dict[int, tuple[ClosedLoopResult, dict[str, Any]]] = {}
    t0 = time.perf_counter()
    try:
        while pending or running:
            while pending and len(running) < jobs:
                Np = pending.pop(0)
                recv, send = ctx.Pipe(duplex=False)
                alive_r, alive_w = ctx.Pipe(duplex=False)  # EOF in the worker: we are gone
                proc = ctx.Process(
                    target=_worker,
                    args=(send, alive_r, os.getpid(), scenario, Np, x0, u0),
                    daemon=True,
                )
                proc.start()
                send.close()
                alive_r.close()
                running[recv] = (Np, proc, alive_w)
            if while_waiting is not None and not pending and len(running) < _cores():
                # after the last fork, on a core no worker uses (with one core per worker,
                # once the first worker has ended): it would slow a worker down otherwise
                while_waiting()
                while_waiting = None
            for conn in cast("list[Connection]", wait(list(running))):
                Np, proc, alive_w = running.pop(conn)
                try:
                    status, value = conn.recv()
                except EOFError:
                    status, value = "died", None
                finally:
                    conn.close()
                proc.join()
                alive_w.close()
                if status == "died":
                    raise SolverError(
                        f"Np = {Np}: the worker process ended without a result (exit code "
                        f"{proc.exitcode})"
                    )
                if status == "error":
                    raise value
                out[Np] = value
                if progress:
                    print(
                        f"Np = {Np}: done after {time.perf_counter() - t0:.1f} s", file=sys.stderr
                    )
        if while_waiting is not None:  # the last workers ended together: now, then
            while_waiting()
    finally:
        _stop_workers(running)
    return out


def _cores() -> int:
    """The CPU cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _start_method() -> str:
    """The start method of the workers: fork on Linux in a single-threaded caller, else spawn.

    A forked worker starts at once with everything imported (a spawned one, or one from a fork
    server, imports auvlab again: about half a second on the critical path of ``auvlab
    paper``). Fork is kept for a single-threaded caller (a notebook kernel or a GUI runs threads
    that may hold locks) and for Linux (macOS system libraries are not fork-safe); OpenBLAS's
    own idle threads stop and restart across a fork (its ``pthread_atfork`` handlers).
    """
    import sys
    import threading

    return "fork" if sys.platform == "linux" and threading.active_count() == 1 else "spawn"


def _stop_workers(running: dict[Any, tuple[int, Any, Any]]) -> None:
    """Terminate and reap the workers still running."""
    for conn, (_, proc, alive_w) in running.items():
        if proc.is_alive():
            proc.terminate()
        conn.close()
        alive_w.close()
    for _, proc, _ in running.values():
        proc.join(timeout=2.0)
        if proc.is_alive():  # pragma: no cover - a worker ignoring SIGTERM
            proc.kill()
            proc.join()
    running.clear()


def _die_with_parent(parent: int) -> None:
    """Linux: SIGKILL this process when its parent (pid ``parent``) dies.

    A parent that died between the fork and the request is seen as a changed ``os.getppid()``.
    """
    import signal

    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)  # PR_SET_PDEATHSIG = 1
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        return
    if os.getppid() != parent:
        os._exit(1)


def _worker(
    conn: Any,
    alive: Any,
    parent: int,
    scenario: PaperScenario,
    Np: int,
    x0: np.ndarray,
    u0: np.ndarray,
) -> None:
    """One horizon in a worker process; sends ("ok", result) or ("error", exception).

    The worker ends when its parent process does, however that ends (SIGKILL included):

    * on Linux, ``prctl(PR_SET_PDEATHSIG, SIGKILL)`` has the kernel kill it when its parent
      dies;
    * elsewhere, a thread waits for EOF on ``alive``, a pipe whose only writer is the main
      process (it needs the interpreter lock to act, which a long computation can hold).
    """
    import signal
    import threading

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides; it terminates us
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not a forked parent's handler
    _die_with_parent(parent)

    def watch() -> None:
        try:
            alive.recv()
        except (EOFError, OSError):
            pass
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()
    try:
        result: tuple[str, Any] = ("ok", _run_one(scenario, Np, x0, u0, False))
    except Exception as exc:  # handed to the parent, which re-raises it
        result = ("error", exc)
    try:
        conn.send(result)
    except Exception as exc:  # e.g. an unpicklable exception
        conn.send(("error", SolverError(f"Np = {Np}: {type(exc).__name__}: {exc}")))
    finally:
        conn.close()


def _run_one(
    scenario: PaperScenario, Np: int, x0: np.ndarray, u0: np.ndarray, progress: bool
) -> tuple[ClosedLoopResult, dict[str, Any]]:
    res = simulate_closed_loop(
        scenario.loop_controller(Np, x0),
        x0,
        u0,
        scenario.t_final,
        substeps=scenario.substeps,
        progress=progress,
        label=f"Np = {Np}",
        current=list(scenario.current) if any(scenario.current) else None,
    )
    summary = summarize(res, scenario)
    summary["Nc"] = min(scenario.control_horizon or Np, Np)
    return res, summary


def write_outputs(paper_run: PaperRun, out_dir: str | Path) -> list[Path]:
    """Write Figs. 3–7 (PNG), ``trajectory_Np{N}.csv`` and ``summary.json`` into ``out_dir``.

    The folder appears complete or not at all: the files are written into a temporary folder
    beside ``out_dir``, which then replaces ``out_dir`` whole (an earlier result there is
    replaced, never mixed with the new one). A second process writing into the same folder at
    the same time is refused.

    ``summary.json`` is strict JSON: a figure that is not available (NaN: e.g. a violation on a
    run stopped by a non-finite state) is written as ``null``, like a settling time that was
    never reached.

    Raises
    ------
    ConfigurationError
        ``out_dir`` is empty, a file, under a file, not writable, or a folder holding other
        files than an earlier result (see :mod:`auvlab._output`).
    OutputBusyError
        Another process is writing into ``out_dir``.
    """
    from ._output import atomic_dir, check_output_dir

    out = check_output_dir(out_dir, "out_dir")
    with atomic_dir(out, "out_dir") as tmp:
        written = _write_files(paper_run, tmp)
    return [out / p.name for p in written]


def _write_files(paper_run: PaperRun, out: Path) -> list[Path]:
    """The files of :func:`write_outputs`, written into the existing folder ``out``.

    Where :func:`_start_method` allows a fork, a forked child draws the first figures and writes
    the trajectories while this process draws the others (a second core halves the ~1 s of
    figures; the child inherits the results, nothing is copied). If the child fails, its share
    is written here.
    """
    import multiprocessing

    from ._output import strict_json
    from .plotting import PAPER_FIGURES

    runs = list(paper_run.results.values())
    csvs = {out / f"trajectory_Np{Np}.csv": res for Np, res in paper_run.results.items()}
    stems = list(PAPER_FIGURES)
    child = None
    if _start_method() == "fork":
        ctx = multiprocessing.get_context("fork")
        child = ctx.Process(target=_write_share, args=(runs, out, stems[:2], csvs, os.getpid()))
        child.start()
    try:
        _write_share(runs, out, stems[2:], {})
        if child is not None:
            child.join()
        if child is None or child.exitcode != 0:
            _write_share(runs, out, stems[:2], csvs)
    finally:
        if child is not None and child.is_alive():
            child.terminate()
            child.join()
    payload = {
        "scenario": asdict(paper_run.scenario),
        "horizons": {str(Np): s for Np, s in paper_run.summary.items()},
    }
    (out / "summary.json").write_text(strict_json(payload))
    return [*(out / f"{stem}.png" for stem in stems), *csvs, out / "summary.json"]


def _write_share(
    runs: list[ClosedLoopResult],
    out: Path,
    stems: list[str],
    csvs: dict[Path, ClosedLoopResult],
    parent: int | None = None,
) -> None:
    """Figures ``stems`` of ``runs`` (PNG, 120 dpi) and the trajectories ``csvs`` into ``out``."""
    if parent is not None:  # forked: the parent decides (it terminates us), not its handlers
        import signal

        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        _die_with_parent(parent)
    import matplotlib.pyplot as plt

    from .plotting import PAPER_FIGURES

    for stem in stems:
        fig: Any = PAPER_FIGURES[stem](runs).figure
        fig.savefig(out / f"{stem}.png", dpi=120)
        plt.close(fig)
    for path, res in csvs.items():
        res.to_csv(path)
