"""Monte Carlo robustness: every controller against plants that differ from its model.

Each run draws one plant (:func:`draw_mismatch`, seeded by ``numpy.random.default_rng([seed,
run])``, so a run does not depend on how many jobs there are or in which order they finish):

- the MSS variant of the vehicle (``NPSAUV("mss")``, the file's three sign errors included),
  while every controller predicts with the corrected one;
- its six diagonal added-mass coefficients (X_u̇, Y_v̇, Z_ẇ, K_ṗ, M_q̇, N_ṙ) and its three drag
  coefficients (the surge C_d0 and the cross-flow C_dy, C_dz) each scaled by a factor drawn
  uniformly in [0.8, 1.2];
- a constant horizontal current of speed uniform in [0, 0.2] m/s and direction uniform in
  [0, 2π) (NED), through the relative-velocity model (:func:`auvlab.current_plant`).

Every controller then runs the paper's step (from u = 0.5 m/s, θ = 10°) on that plant, and the
run records its settling time and overshoot (:func:`~auvlab.design.metrics.step_metrics`) and
the largest violation of each Table 2 limit. :class:`MonteCarloResult` summarizes per controller
the fraction of runs that break a **hard** limit (input magnitude or rate, beyond 1e-6 of its
per-step limit), the fraction that break any Table 2 limit (pitch and depth included), and the
percentiles of the settling time (over the runs that settle) and of the overshoot.

The runs are independent tasks for joblib (default backend loky, ``jobs`` processes) or, with
``dask=``, for a dask.distributed cluster through joblib's dask backend ("local" starts a
``LocalCluster`` of ``jobs`` single-threaded worker processes; any other string is the address
of a running scheduler).

Examples
--------
>>> d = draw_mismatch(np.random.default_rng([0, 0]))
>>> sorted(d)
['added_mass', 'current', 'drag']
>>> bool(all(0.8 <= f <= 1.2 for f in d["added_mass"].values()))
True
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._validation import check_int, check_positive
from ..disturbances import current_plant
from ..exceptions import ConfigurationError, MissingDependencyError
from ..paper import PaperScenario
from ..simulate import simulate_closed_loop
from ..vehicles.npsauv import NPSAUV
from .baselines import LQRController, PIController, SaturatedMPC
from .ltv import LTVMPCController
from .metrics import LIMIT_NAMES, limit_violations, step_metrics
from .tuned import bryson_overrides, tuned_controller

__all__ = [
    "CONTROLLERS",
    "DEFAULT_MONTE_CARLO",
    "MonteCarloResult",
    "draw_mismatch",
    "mismatched_vehicle",
    "run_monte_carlo",
]

ADDED_MASS = ("Xudot", "Yvdot", "Zwdot", "Kpdot", "Mqdot", "Nrdot")
"""The diagonal added-mass coefficients scaled by the mismatch."""

DRAG = ("Cd0", "Cdy", "Cdz")
"""The drag coefficients scaled by the mismatch (surge and cross-flow)."""

SPREAD = 0.2
"""Half-width of the uniform factor on each coefficient (±20 %)."""

MAX_CURRENT = 0.2
"""Largest current speed drawn [m/s]."""

HARD_TOL = 1e-6
"""A hard-limit excess counts as a violation beyond this fraction of the per-step rate limit."""

PERCENTILES = (5, 25, 50, 75, 95)
"""The percentiles reported."""


def _tuned_ltv(sc: PaperScenario) -> LTVMPCController:
    return LTVMPCController.from_scenario(sc, 80, 20, terminal="lqr", **bryson_overrides())


def _nmpc(sc: PaperScenario) -> Any:
    """The nonlinear MPC at the paper's horizon Np = 40 (:mod:`auvlab.nonlinear`)."""
    from ..nonlinear import NonlinearMPC

    return NonlinearMPC.from_scenario(sc, Np=40)


CONTROLLERS: dict[str, Callable[[PaperScenario], Any]] = {
    "paper_mpc_np40": lambda sc: sc.controller(40),
    "tuned_mpc": tuned_controller,
    "ltv_mpc": _tuned_ltv,
    "nmpc": _nmpc,
    "pi": PIController.from_scenario,
    "lqr_clipped": LQRController.from_scenario,
    "unconstrained_clipped": lambda sc: SaturatedMPC(sc, 40),
}
"""The controllers by name: a factory ``scenario -> controller`` each. ``ltv_mpc`` is the
tuned design with the LTV prediction, ``nmpc`` the nonlinear MPC of the paper's cost."""

DEFAULT_MONTE_CARLO = (
    "paper_mpc_np40",
    "tuned_mpc",
    "pi",
    "lqr_clipped",
    "unconstrained_clipped",
)
"""The controllers of a Monte Carlo run by default (a step of ``ltv_mpc`` costs about 6 times the
tuned MPC's, of ``nmpc`` 16 times, in ``auvlab compare``; name them to include them)."""

MPC_NAMES = ("paper_mpc_np40", "tuned_mpc", "ltv_mpc", "nmpc")
"""The constrained MPCs (their hard limits must never break)."""


REUSED = ("nmpc",)
"""Controllers built once per worker process and ``reset()`` before each run (the NLP and its
solver take seconds to build; a reset one is the fresh one: the warm start is its only state)."""

_BUILT: dict[str, tuple[PaperScenario, Any]] = {}


def settle_band(scenario: PaperScenario) -> float:
    """The settling band of ``auvlab compare`` and the time-optimal limit, per unit of step.

    ``settle_band`` of the reference (0.01 m/s for the paper's 1 m/s, its "1 %"), written as a
    fraction of the step |ref − u₀| for :func:`~auvlab.design.metrics.step_metrics` (0.02 on the
    paper's 0.5 → 1 m/s step).
    """
    sc = scenario
    return sc.settle_band * abs(sc.speed_ref) / abs(sc.speed_ref - sc.u_initial)


def _controller(name: str, scenario: PaperScenario) -> Any:
    if name not in REUSED:
        return CONTROLLERS[name](scenario)
    if name not in _BUILT or _BUILT[name][0] != scenario:
        _BUILT[name] = (scenario, CONTROLLERS[name](scenario))
    ctrl = _BUILT[name][1]
    ctrl.reset()
    return ctrl


def draw_mismatch(rng: np.random.Generator) -> dict[str, Any]:
    """One plant–model mismatch: coefficient factors and a current (module docstring).

    Parameters
    ----------
    rng : numpy.random.Generator

    Returns
    -------
    dict
        ``{"added_mass": {name: factor}, "drag": {name: factor}, "current": [n, e, d]}``.
    """
    if not isinstance(rng, np.random.Generator):
        raise ConfigurationError(
            f"rng: expected a numpy.random.Generator, got {type(rng).__name__}"
        )
    am = {n: float(rng.uniform(1 - SPREAD, 1 + SPREAD)) for n in ADDED_MASS}
    drag = {n: float(rng.uniform(1 - SPREAD, 1 + SPREAD)) for n in DRAG}
    speed = float(rng.uniform(0.0, MAX_CURRENT))
    heading = float(rng.uniform(0.0, 2.0 * math.pi))
    current = [speed * math.cos(heading), speed * math.sin(heading), 0.0]
    return {"added_mass": am, "drag": drag, "current": current}


def mismatched_vehicle(draw: dict[str, Any]) -> NPSAUV:
    """The MSS-variant vehicle with the drawn coefficient factors applied."""
    base = NPSAUV("mss")
    changes = {n: getattr(base, n) * f for n, f in {**draw["added_mass"], **draw["drag"]}.items()}
    return dataclasses.replace(base, **changes)


def _one_run(
    scenario: PaperScenario, name: str, run: int, seed: int, substeps: int
) -> dict[str, Any]:
    """Controller ``name`` on the plant of ``run``: the figures of one closed loop."""
    from ..simulate import one_blas_thread

    draw = draw_mismatch(np.random.default_rng([seed, run]))
    plant = current_plant(draw["current"], mismatched_vehicle(draw))
    x0, u0 = scenario.initial_condition()
    t0 = time.perf_counter()
    with one_blas_thread():
        ctrl = _controller(name, scenario)
        res = simulate_closed_loop(
            ctrl, x0, u0, scenario.t_final, substeps=substeps, plant=plant,
            stop_on_nonfinite=False,
        )  # fmt: skip
    out: dict[str, Any] = {"controller": name, "run": run, "current": draw["current"]}
    stopped = res.meta.get("stopped", "")
    speed = res.state("u")
    if stopped or not np.all(np.isfinite(speed)):
        out.update(settling_time_s=None, settling_time_step_band_s=None, overshoot_pct=None,
                   final_speed=None)  # fmt: skip
    else:
        y0, ref = scenario.u_initial, scenario.speed_ref
        m = step_metrics(res.t, speed, y0=y0, ref=ref, band=settle_band(scenario))
        step_band = step_metrics(res.t, speed, y0=y0, ref=ref).settling_time
        out.update(settling_time_s=m.settling_time, overshoot_pct=m.overshoot_pct,
                   final_speed=m.final_value, settling_time_step_band_s=step_band)  # fmt: skip
    out["violations"] = limit_violations(res, scenario, u0)
    out["stopped"] = stopped
    out["qp_failures"] = res.qp_failures
    out["wall_s"] = time.perf_counter() - t0
    return out


def _hard_violation(v: dict[str, float], scenario: PaperScenario) -> bool:
    """An input magnitude or rate limit broken beyond HARD_TOL of its per-step rate limit."""
    n_tol = HARD_TOL * scenario.n_rate_rpm_per_s * scenario.dt
    ds_tol = HARD_TOL * math.radians(scenario.plane_rate_deg_per_s) * scenario.dt
    checks = (("n_bounds", n_tol), ("n_rate", n_tol), ("delta_s_bounds", ds_tol),
              ("delta_s_rate", ds_tol))  # fmt: skip
    return any(not (v[k] <= tol) for k, tol in checks)  # NaN counts as broken


def _any_violation(v: dict[str, float], scenario: PaperScenario) -> bool:
    """Any Table 2 limit broken (pitch and depth beyond 1e-6 rad, m, included)."""
    return _hard_violation(v, scenario) or any(
        not (v[k] <= HARD_TOL) for k in ("pitch_bounds_rad", "depth_max_m")
    )


def _percentiles(values: Sequence[float]) -> dict[str, float | None]:
    if not values:
        return {f"p{p}": None for p in PERCENTILES}
    arr = np.percentile(np.asarray(values, dtype=float), PERCENTILES)
    return {f"p{p}": float(a) for p, a in zip(PERCENTILES, arr, strict=True)}


@dataclass(frozen=True)
class MonteCarloResult:
    """The runs of a Monte Carlo study and their summary per controller.

    Attributes
    ----------
    scenario : PaperScenario
        The scenario (its ``t_final`` is the length of each run).
    seed : int
        The seed of the draws.
    runs : int
        Number of plants drawn.
    records : tuple of dict
        One per (run, controller): settling time, overshoot, final speed, violations, ...
    wall_s : float
        Wall time of the study [s].
    backend : str
        "loky" or "dask" (with the address).
    controllers : tuple of str
        The controllers, in the order of the records.
    substeps : int
        RK4 steps per sample of the plant.
    """

    scenario: PaperScenario
    seed: int
    runs: int
    records: tuple[dict[str, Any], ...]
    wall_s: float = 0.0
    backend: str = "loky"
    controllers: tuple[str, ...] = field(default=())
    substeps: int = 1

    @classmethod
    def merge(cls, parts: Sequence[MonteCarloResult]) -> MonteCarloResult:
        """One result from parts of a study (same scenario, seed and controllers).

        Raises
        ------
        ConfigurationError
            No parts, parts of different studies, or a run that appears twice.
        """
        if not parts:
            raise ConfigurationError("parts: expected at least one MonteCarloResult, got none")
        first = parts[0]
        for p in parts[1:]:
            if (p.scenario, p.seed, p.controllers, p.substeps) != (
                first.scenario, first.seed, first.controllers, first.substeps,
            ):  # fmt: skip
                raise ConfigurationError("parts: expected parts of one study (scenario, seed, "
                                         "controllers and substeps alike)")  # fmt: skip
        order = first.controllers
        records = sorted((r for p in parts for r in p.records),
                         key=lambda r: (r["run"], order.index(r["controller"])))  # fmt: skip
        keys = [(r["run"], r["controller"]) for r in records]
        if len(set(keys)) != len(keys):
            raise ConfigurationError("parts: a run appears in more than one part")
        return dataclasses.replace(
            first, runs=sum(p.runs for p in parts), records=tuple(records),
            wall_s=sum(p.wall_s for p in parts),
        )  # fmt: skip

    def summary(self) -> dict[str, dict[str, Any]]:
        """Per controller: violation fractions and percentiles of settling time and overshoot.

        Keys per controller: ``runs``, ``hard_violation_fraction`` (input magnitude or rate),
        ``any_violation_fraction`` (any Table 2 limit), ``settled_fraction``,
        ``settling_time_s`` (percentiles over the settled runs; in the band of
        :func:`settle_band`), ``settled_fraction_step_band`` and ``settling_time_step_band_s``
        (the same in 1 % of the step, half as wide), ``overshoot_pct``
        (percentiles), ``max_violation`` (the largest of each limit over the runs).
        """
        out: dict[str, dict[str, Any]] = {}
        for name in self.controllers:
            recs = [r for r in self.records if r["controller"] == name]
            n = len(recs)
            settle = [r["settling_time_s"] for r in recs if r["settling_time_s"] is not None]
            tight = [t for r in recs if (t := r.get("settling_time_step_band_s")) is not None]
            over = [r["overshoot_pct"] for r in recs if r["overshoot_pct"] is not None]
            out[name] = {
                "runs": n,
                "hard_violation_fraction": sum(
                    _hard_violation(r["violations"], self.scenario) for r in recs
                ) / max(n, 1),
                "any_violation_fraction": sum(
                    _any_violation(r["violations"], self.scenario) for r in recs
                ) / max(n, 1),
                "settled_fraction": len(settle) / max(n, 1),
                "settling_time_s": _percentiles(settle),
                "settled_fraction_step_band": len(tight) / max(n, 1),
                "settling_time_step_band_s": _percentiles(tight),
                "overshoot_pct": _percentiles(over),
                "max_violation": {
                    k: float(np.nanmax([r["violations"][k] for r in recs])) if recs else None
                    for k in LIMIT_NAMES
                },
                "stopped_runs": sum(bool(r["stopped"]) for r in recs),
            }  # fmt: skip
        return out

    def table(self) -> str:
        """The summary as a fixed-width text table."""
        head = (f"{'controller':<22} {'hard viol.':>10} {'any viol.':>9} {'settled':>7} "
                f"{'settle p5/p50/p95 [s]':>23} {'overshoot p50/p95 [%]':>22}")  # fmt: skip
        lines = [head]

        def f(v: float | None) -> str:
            return "—" if v is None else f"{v:.1f}"

        for name, s in self.summary().items():
            st, ov = s["settling_time_s"], s["overshoot_pct"]
            lines.append(
                f"{name:<22} {s['hard_violation_fraction']:>10.3f} "
                f"{s['any_violation_fraction']:>9.3f} {s['settled_fraction']:>7.3f} "
                f"{f(st['p5']) + ' / ' + f(st['p50']) + ' / ' + f(st['p95']):>23} "
                f"{f(ov['p50']) + ' / ' + f(ov['p95']):>22}"
            )
        return "\n".join(lines)


def _check_controllers(controllers: Sequence[str]) -> tuple[str, ...]:
    if isinstance(controllers, str):
        controllers = (controllers,)
    names = tuple(controllers)
    if not names:
        raise ConfigurationError("controllers: expected at least one controller name, got none")
    for n in names:
        if n not in CONTROLLERS:
            raise ConfigurationError(
                f"controllers: unknown name {n!r}; expected names from {sorted(CONTROLLERS)}"
            )
    return names


def run_monte_carlo(
    scenario: PaperScenario | None = None,
    *,
    runs: int = 200,
    first_run: int = 0,
    controllers: Sequence[str] = DEFAULT_MONTE_CARLO,
    t_final: float = 120.0,
    seed: int = 0,
    substeps: int = 1,
    jobs: int | None = None,
    dask: str | None = None,
    progress: bool = False,
) -> MonteCarloResult:
    """Run every controller on ``runs`` mismatched plants (module docstring).

    Parameters
    ----------
    scenario : PaperScenario, optional
        Default ``PaperScenario()`` (its ``current`` is replaced by each run's).
    runs : int, default 200
        Number of plants drawn.
    first_run : int, default 0
        Index of the first run: the runs are first_run … first_run + runs − 1, so a study can be
        split into parts (on several machines or sessions) whose records are those of one
        call (:meth:`MonteCarloResult.merge` joins them).
    controllers : sequence of str
        Names from :data:`CONTROLLERS` (default :data:`DEFAULT_MONTE_CARLO`).
    t_final : float, default 120 s
        Length of each closed loop (the tuned MPC settles in about 45 s, the PI loop in about
        130 s: a run that has not settled by then is counted as not settled).
    substeps : int, default 1
        RK4 steps per sample of the plant. The MSS-variant plant has no compiled single-point
        form (about 10× the cost of an evaluation of the corrected one), so one RK4 step of
        0.25 s: its local error on this vehicle (slowest-decaying fast mode about 0.5 rad/s,
        h·|λ| ≈ 0.13–0.5) is below 1e-4 of the state change per sample, far below the ±20 %
        mismatch studied.
    seed : int, default 0
        Run i draws from ``numpy.random.default_rng([seed, i])``.
    jobs : int, optional
        Worker processes (default: one per CPU core).
    dask : str, optional
        Run on dask.distributed: ``"local"`` for a LocalCluster of ``jobs`` workers, else a
        scheduler address (``"tcp://host:8786"``).
    progress : bool
        Print one line per 10 % of the tasks done (stderr).

    Returns
    -------
    MonteCarloResult

    Raises
    ------
    ConfigurationError
        Unknown controller, ``runs`` < 1, ``t_final`` <= 0, ``seed`` < 0, ``jobs`` < 1.
    MissingDependencyError
        ``dask`` given without dask.distributed installed.
    """
    import os
    import sys

    from joblib import Parallel, delayed, parallel_config

    sc = PaperScenario() if scenario is None else scenario
    runs = check_int(runs, "runs", minimum=1)
    first_run = check_int(first_run, "first_run", minimum=0)
    seed = check_int(seed, "seed", minimum=0)
    t_final = check_positive(t_final, "t_final", unit=" s")
    substeps = check_int(substeps, "substeps", minimum=1)
    names = _check_controllers(controllers)
    jobs = (os.cpu_count() or 1) if jobs is None else check_int(jobs, "jobs", minimum=1)
    sc = dataclasses.replace(sc, t_final=t_final, current=(0.0, 0.0, 0.0))
    tasks = [(name, i) for i in range(first_run, first_run + runs) for name in names]
    t0 = time.perf_counter()
    records: list[dict[str, Any]] = []
    client = cluster = None
    backend = "loky"
    if dask is not None:
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError:
            raise MissingDependencyError(
                'dask: expected dask.distributed to be installed; pip install "auvlab[cluster]"'
            ) from None
        if dask == "local":
            cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True)
            client = Client(cluster)
        else:
            client = Client(dask)
        backend = f"dask ({dask})"
    try:
        with parallel_config(backend="dask" if client is not None else "loky",
                             n_jobs=jobs if client is None else -1):  # fmt: skip
            gen = Parallel(return_as="generator_unordered")(
                delayed(_one_run)(sc, name, i, seed, substeps) for name, i in tasks
            )
            step = max(1, len(tasks) // 10)
            for k, rec in enumerate(gen, 1):
                records.append(rec)
                if progress and (k % step == 0 or k == len(tasks)):
                    print(
                        f"montecarlo: {k}/{len(tasks)} closed loops "
                        f"({time.perf_counter() - t0:.0f} s)",
                        file=sys.stderr,
                    )
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    records.sort(key=lambda r: (r["run"], names.index(r["controller"])))
    return MonteCarloResult(
        scenario=sc, seed=seed, runs=runs, records=tuple(records),
        wall_s=time.perf_counter() - t0, backend=backend, controllers=names, substeps=substeps,
    )  # fmt: skip


def write_monte_carlo(result: MonteCarloResult, out_dir: str | Path) -> list[Path]:
    """Write ``montecarlo.json`` (summary and every run), ``montecarlo_runs.csv`` into a folder.

    The folder is written as ``auvlab paper`` writes its results: checked first, then filled
    aside and swapped in whole (:mod:`auvlab._output`); a ``summary.json`` marks it as an
    auvlab result.
    """
    import csv
    import json

    from .._output import atomic_dir, check_output_dir, strict_json

    out = check_output_dir(out_dir, "out_dir")
    summary = result.summary()
    payload = {
        "runs": result.runs,
        "seed": result.seed,
        "t_final_s": result.scenario.t_final,
        "plant_substeps": result.substeps,
        "backend": result.backend,
        "wall_s": result.wall_s,
        "mismatch": {
            "vehicle_variant": "mss",
            "added_mass": list(ADDED_MASS),
            "drag": list(DRAG),
            "factor_range": [1 - SPREAD, 1 + SPREAD],
            "current_speed_max_m_per_s": MAX_CURRENT,
        },
        "controllers": summary,
        "records": list(result.records),
    }
    with atomic_dir(out, "out_dir") as tmp:
        (tmp / "montecarlo.json").write_text(strict_json(payload))
        with (tmp / "montecarlo_runs.csv").open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["run", "controller", "settling_time_s", "overshoot_pct", "final_speed",
                        *LIMIT_NAMES, "current_n", "current_e"])  # fmt: skip
            for r in result.records:
                w.writerow([r["run"], r["controller"], r["settling_time_s"], r["overshoot_pct"],
                            r["final_speed"], *(r["violations"][k] for k in LIMIT_NAMES),
                            r["current"][0], r["current"][1]])  # fmt: skip
        (tmp / "summary.json").write_text(
            json.dumps(
                {"kind": "auvlab montecarlo", "files": ["montecarlo.json", "montecarlo_runs.csv"]},
                indent=2,
            )
        )
    return [out / "montecarlo.json", out / "montecarlo_runs.csv", out / "summary.json"]
