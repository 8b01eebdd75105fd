"""Every controller on the paper's step, side by side, against the time-optimal limit.

:func:`run_comparison` simulates each controller of a registry (:data:`COMPARISON`: a factory
``scenario -> controller`` per name) on the same plant from the paper's initial state, one
joblib (loky) task per controller, and measures each the same way: settling time and overshoot
(:func:`~auvlab.design.metrics.step_metrics` in the band of the time-optimal limit,
``settle_band`` of the reference: 0.01 m/s, the paper's "1 % of 1 m/s"), the largest violation
of every Table 2 limit (:func:`~auvlab.design.metrics.limit_violations`), and the compute time
of each ``step`` call, timed around the call (so every controller is timed alike; with
``jobs > 1`` the timings are those of parallel runs). The references of :data:`REFERENCES`
(the time-optimal limit of :mod:`auvlab.nonlinear`) run as tasks beside them.
:func:`write_comparison` writes the result folder of ``auvlab compare``.

Examples
--------
>>> sorted(COMPARISON)[:3]
['lqr_clipped', 'ltv_mpc', 'nmpc']
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._validation import check_int, check_positive
from ..exceptions import ConfigurationError, MissingDependencyError
from ..paper import PaperScenario
from ..simulate import ClosedLoopResult, simulate_closed_loop
from .metrics import LIMIT_NAMES, limit_violations, step_metrics
from .montecarlo import CONTROLLERS, settle_band

__all__ = [
    "COMPARISON",
    "REFERENCES",
    "Comparison",
    "run_comparison",
    "write_comparison",
]


def _time_optimal(sc: PaperScenario) -> dict[str, Any]:
    """The time-optimal limit (:func:`auvlab.nonlinear.time_optimal.time_optimal`) as a dict."""
    try:
        from ..nonlinear.time_optimal import time_optimal
    except ImportError as exc:
        raise MissingDependencyError(
            f"time_optimal: expected auvlab.nonlinear.time_optimal, got ImportError ({exc})"
        ) from None
    res = time_optimal(sc)
    out: dict[str, Any] = {"time_optimal_s": float(res.time_optimal_s)}
    for key in ("replay_ok", "violations", "solve_time_s", "entry_index"):
        if hasattr(res, key):
            val = getattr(res, key)
            out[key] = (
                {k: _to_json_number(v) for k, v in val.items()}
                if isinstance(val, dict)
                else val
                if isinstance(val, (bool, str))
                else _to_json_number(val)
            )
    return out


def _to_json_number(v: Any) -> Any:
    try:
        return float(v)
    except (TypeError, ValueError):
        return str(v)


COMPARISON: dict[str, Callable[[PaperScenario], Any]] = {
    "paper_mpc_np40": CONTROLLERS["paper_mpc_np40"],
    "tuned_mpc": CONTROLLERS["tuned_mpc"],
    "ltv_mpc": CONTROLLERS["ltv_mpc"],
    "nmpc": CONTROLLERS["nmpc"],
    "pi": CONTROLLERS["pi"],
    "lqr_clipped": CONTROLLERS["lqr_clipped"],
    "unconstrained_clipped": CONTROLLERS["unconstrained_clipped"],
}
"""The controllers of ``auvlab compare``, by name (factories ``scenario -> controller``)."""

REFERENCES: dict[str, Callable[[PaperScenario], dict[str, Any]]] = {
    "time_optimal": _time_optimal,
}
"""The references of ``auvlab compare``: factories ``scenario -> dict`` (``time_optimal_s``)."""


class _Timed:
    """A controller whose every ``step`` call is timed (perf_counter around the call)."""

    def __init__(self, inner: Any) -> None:
        self.inner = inner
        self.dt = inner.dt
        self.vehicle = inner.vehicle
        self.x_ref = getattr(inner, "x_ref", None)
        self.Np = getattr(inner, "Np", None)
        self.seconds: list[float] = []

    def step(self, x: np.ndarray, u_prev: np.ndarray) -> tuple[np.ndarray, Any]:
        t0 = time.perf_counter()
        out = self.inner.step(x, u_prev)
        self.seconds.append(time.perf_counter() - t0)
        return out


def _statuses(info: Sequence[Any]) -> dict[str, int]:
    counts: dict[str, int] = {}
    for i in info:
        s = str(getattr(i, "status", "ok"))
        counts[s] = counts.get(s, 0) + 1
    return counts


def _run_controller(
    sc: PaperScenario, name: str, factory: Callable[[PaperScenario], Any]
) -> tuple[str, str, Any]:
    """One controller's closed loop: ("controller", name, (result without info, entry))."""
    x0, u0 = sc.initial_condition()
    t0 = time.perf_counter()
    try:
        ctrl = _Timed(factory(sc))
        current = list(sc.current) if any(sc.current) else None
        res = simulate_closed_loop(
            ctrl, x0, u0, sc.t_final, substeps=sc.substeps, label=name, current=current,
            stop_on_nonfinite=False,
        )  # fmt: skip
    except Exception as exc:  # reported in the entry, the other controllers go on
        return "controller", name, (None, {"error": f"{type(exc).__name__}: {exc}"})
    speed = res.state("u")
    entry: dict[str, Any]
    if np.all(np.isfinite(speed)):
        m = step_metrics(res.t, speed, y0=sc.u_initial, ref=sc.speed_ref, band=settle_band(sc))
        entry = {"settling_time_s": m.settling_time, "overshoot_pct": m.overshoot_pct,
                 "final_speed": m.final_value}  # fmt: skip
    else:
        entry = {"settling_time_s": None, "overshoot_pct": None, "final_speed": None}
    ms = 1e3 * np.asarray(ctrl.seconds)
    entry.update(
        violations=limit_violations(res, sc, u0),
        step_ms_median=float(np.median(ms)) if ms.size else None,
        step_ms_max=float(np.max(ms)) if ms.size else None,
        failed_steps=int(sum(not getattr(i, "success", True) for i in res.info)),
        statuses=_statuses(res.info),
        stopped=res.meta.get("stopped", ""),
        wall_s=time.perf_counter() - t0,
    )
    return "controller", name, (dataclasses.replace(res, info=()), entry)


def _run_reference(
    sc: PaperScenario, name: str, factory: Callable[[PaperScenario], dict[str, Any]]
) -> tuple[str, str, Any]:
    t0 = time.perf_counter()
    try:
        out = dict(factory(sc))
    except Exception as exc:
        out = {"error": f"{type(exc).__name__}: {exc}", "time_optimal_s": None}
    out["wall_s"] = time.perf_counter() - t0
    return "reference", name, out


@dataclass(frozen=True)
class Comparison:
    """The closed loops of ``auvlab compare`` and their figures.

    Attributes
    ----------
    scenario : PaperScenario
        The scenario (``t_final``, ``current``).
    results : dict of str to ClosedLoopResult
        Each controller's trajectory (without its step infos).
    entries : dict of str to dict
        Each controller's figures (:func:`run_comparison`); ``{"error": ...}`` when it failed.
    references : dict of str to dict
        ``{"time_optimal": {"time_optimal_s": ...}}``.
    wall_s : float
        Wall time of the whole comparison [s].
    jobs : int
        Parallel tasks.
    """

    scenario: PaperScenario
    results: dict[str, ClosedLoopResult]
    entries: dict[str, dict[str, Any]]
    references: dict[str, dict[str, Any]]
    wall_s: float
    jobs: int

    @property
    def time_optimal_s(self) -> float | None:
        """The time-optimal limit [s] (None when not available)."""
        ref = self.references.get("time_optimal", {})
        v = ref.get("time_optimal_s")
        return None if v is None or not math.isfinite(v) else float(v)

    def table(self) -> str:
        """The figures as a fixed-width text table, the time-optimal limit last."""
        head = (f"{'controller':<22} {'settle [s]':>10} {'overshoot [%]':>13} {'final u':>8} "
                f"{'input viol.':>11} {'pitch viol.':>11} {'depth viol.':>11} "
                f"{'step med/max [ms]':>18}")  # fmt: skip
        lines = [head]
        for name, e in self.entries.items():
            if "error" in e:
                lines.append(f"{name:<22} not available: {e['error']}")
                continue
            v = e["violations"]
            inp = max(v[k] for k in LIMIT_NAMES[:4])
            st = "—" if e["settling_time_s"] is None else f"{e['settling_time_s']:.2f}"
            ov = "—" if e["overshoot_pct"] is None else f"{e['overshoot_pct']:.2f}"
            fin = "—" if e["final_speed"] is None else f"{e['final_speed']:.4f}"
            lines.append(
                f"{name:<22} {st:>10} {ov:>13} {fin:>8} {inp:>11.1e} "
                f"{v['pitch_bounds_rad']:>11.1e} {v['depth_max_m']:>11.1e} "
                f"{e['step_ms_median']:>8.2f} / {e['step_ms_max']:>7.1f}"
            )
        t_opt = self.time_optimal_s
        err = self.references.get("time_optimal", {}).get("error")
        lines.append(
            f"{'time_optimal':<22} {t_opt:>10.2f}" if t_opt is not None
            else f"{'time_optimal':<22} not available" + (f": {err}" if err else "")
        )  # fmt: skip
        return "\n".join(lines)


def run_comparison(
    scenario: PaperScenario | None = None,
    *,
    t_final: float | None = None,
    current: Sequence[float] | None = None,
    jobs: int | None = None,
    progress: bool = False,
    controllers: Mapping[str, Callable[[PaperScenario], Any]] | None = None,
    references: Mapping[str, Callable[[PaperScenario], dict[str, Any]]] | None = None,
) -> Comparison:
    """Run every controller and reference in parallel on the paper's step (module docstring).

    Parameters
    ----------
    scenario : PaperScenario, optional
        Default ``PaperScenario()``.
    t_final : float, optional
        Simulated time [s] (default the scenario's, 240 s).
    current : (3,) sequence of float, optional
        A constant current over ground, NED [m/s], in the plant only (the controllers' models
        are in still water).
    jobs : int, optional
        Parallel tasks (default: one per CPU core).
    progress : bool
        Print a line per finished task (stderr).
    controllers, references : mapping, optional
        Registries replacing :data:`COMPARISON` and :data:`REFERENCES` (e.g. to add a design).

    Returns
    -------
    Comparison

    Raises
    ------
    ConfigurationError
        A bad ``t_final``, ``current`` or ``jobs``; an empty registry.
    """
    import os
    import sys

    from joblib import Parallel, delayed

    sc = PaperScenario() if scenario is None else scenario
    changes: dict[str, Any] = {}
    if t_final is not None:
        changes["t_final"] = check_positive(t_final, "t_final", unit=" s")
    if current is not None:
        cur = tuple(float(c) for c in current)
        if len(cur) != 3 or not all(math.isfinite(c) for c in cur):
            raise ConfigurationError(f"current: expected 3 finite speeds in m/s, got {current!r}")
        changes["current"] = cur
    if changes:
        sc = dataclasses.replace(sc, **changes)
    regs = dict(COMPARISON if controllers is None else controllers)
    refs = dict(REFERENCES if references is None else references)
    if not regs:
        raise ConfigurationError("controllers: expected at least one controller, got none")
    jobs = (os.cpu_count() or 1) if jobs is None else check_int(jobs, "jobs", minimum=1)
    # the costly tasks first, so that the cheap ones fill the gaps
    order = ["nmpc", "ltv_mpc", "time_optimal", "tuned_mpc"]
    tasks = [("reference", n, f) for n, f in refs.items()] + [
        ("controller", n, f) for n, f in regs.items()
    ]
    tasks.sort(key=lambda t: order.index(t[1]) if t[1] in order else len(order))
    t0 = time.perf_counter()
    results: dict[str, ClosedLoopResult] = {}
    entries: dict[str, dict[str, Any]] = {}
    ref_out: dict[str, dict[str, Any]] = {}
    calls = [
        delayed(_run_reference if kind == "reference" else _run_controller)(sc, name, f)
        for kind, name, f in tasks
    ]
    for kind, name, value in Parallel(n_jobs=jobs, return_as="generator_unordered")(calls):
        if kind == "reference":
            ref_out[name] = value
        else:
            res, entry = value
            entries[name] = entry
            if res is not None:
                results[name] = res
        if progress:
            print(f"compare: {name} done after {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    entries = {n: entries[n] for n in regs}
    results = {n: results[n] for n in regs if n in results}
    return Comparison(sc, results, entries, {n: ref_out[n] for n in refs},
                      time.perf_counter() - t0, jobs)  # fmt: skip


FIGURES = {
    "compare_speed": ("u", None),
    "compare_pitch": ("theta", "pitch"),
    "compare_stern_plane": ("delta_s", "plane"),
    "compare_propeller": ("n", "n"),
    "compare_depth": ("z", "depth"),
}
"""The figures of :func:`write_comparison`: file stem -> (signal, bounds drawn)."""


def _bounds(sc: PaperScenario, kind: str | None) -> tuple[float | None, float | None] | None:
    if kind == "pitch":
        return (-math.radians(sc.pitch_limit_deg), math.radians(sc.pitch_limit_deg))
    if kind == "plane":
        return (-math.radians(sc.plane_limit_deg), math.radians(sc.plane_limit_deg))
    if kind == "n":
        return (sc.n_min_rpm, sc.n_max_rpm)
    if kind == "depth":
        return (None, sc.depth_max)
    return None


def write_comparison(comp: Comparison, out_dir: str | Path) -> list[Path]:
    """Write ``comparison.json``, ``comparison.csv``, the figures and the trajectories.

    ``comparison.json`` holds, per controller, ``settling_time_s``, ``overshoot_pct``,
    ``final_speed``, ``violations`` (the largest violation of each Table 2 limit),
    ``step_ms_median``, ``step_ms_max``, the step statuses and the wall time; and, at the top,
    ``time_optimal_s`` and the time-optimal reference's details, the scenario and the wall time.
    ``comparison.csv`` has one row per controller. The figures (``compare_speed.png``,
    ``compare_pitch.png``, ``compare_stern_plane.png``, ``compare_propeller.png``,
    ``compare_depth.png``) draw every controller on the same axes with the Table 2 bounds;
    ``trajectory_<name>.csv`` is each closed loop (:meth:`ClosedLoopResult.to_csv`). The folder
    is written aside and swapped in whole (:mod:`auvlab._output`); ``summary.json`` marks it as
    an auvlab result.
    """
    import csv
    import json

    import matplotlib.pyplot as plt

    from .._output import atomic_dir, check_output_dir, strict_json
    from ..plotting import plot_signal

    out = check_output_dir(out_dir, "out_dir")
    sc = comp.scenario
    payload = {
        "scenario": dataclasses.asdict(sc),
        "t_final_s": sc.t_final,
        "current": list(sc.current),
        "time_optimal_s": comp.time_optimal_s,
        "references": comp.references,
        "controllers": comp.entries,
        "wall_s": comp.wall_s,
        "jobs": comp.jobs,
    }
    written: list[str] = []
    with atomic_dir(out, "out_dir") as tmp:
        (tmp / "comparison.json").write_text(strict_json(payload))
        written.append("comparison.json")
        with (tmp / "comparison.csv").open("w", newline="") as fh:
            w = csv.writer(fh)
            head = ["controller", "settling_time_s", "overshoot_pct", "final_speed"]
            w.writerow([*head, *LIMIT_NAMES, "step_ms_median", "step_ms_max", "time_optimal_s"])
            for name, e in comp.entries.items():
                v = e.get("violations", {})
                w.writerow([name, e.get("settling_time_s"), e.get("overshoot_pct"),
                            e.get("final_speed"), *(v.get(k) for k in LIMIT_NAMES),
                            e.get("step_ms_median"), e.get("step_ms_max"),
                            comp.time_optimal_s])  # fmt: skip
        written.append("comparison.csv")
        runs = list(comp.results.values())
        if runs:
            for stem, (signal, kind) in FIGURES.items():
                fig, ax = plt.subplots(figsize=(8.0, 3.6), layout="constrained")
                ref = sc.speed_ref if signal == "u" else None
                plot_signal(runs, signal, ax, bounds=_bounds(sc, kind), reference=ref)
                if signal == "z":
                    ax.invert_yaxis()
                if signal == "u" and comp.time_optimal_s is not None:
                    ax.axvline(comp.time_optimal_s, color="0.3", linestyle="-.", linewidth=1.0,
                               label="time-optimal settling")  # fmt: skip
                    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
                fig.savefig(tmp / f"{stem}.png", dpi=110)
                plt.close(fig)
                written.append(f"{stem}.png")
        for name, res in comp.results.items():
            res.to_csv(tmp / f"trajectory_{name}.csv")
            written.append(f"trajectory_{name}.csv")
        (tmp / "summary.json").write_text(
            json.dumps({"kind": "auvlab compare", "files": written}, indent=2)
        )
        written.append("summary.json")
    return [out / n for n in written]
