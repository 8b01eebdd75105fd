"""Shared helpers of the benchmarks: machine and version report, timing, QP capture, tables.

Nothing here is imported by auvlab or by the test suite; the scripts in this folder are run on
demand (``make bench`` or ``python benchmarks/run_all.py``).
"""

from __future__ import annotations

import importlib.metadata
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

PACKAGES = (
    "auvlab",
    "numpy",
    "scipy",
    "proxsuite",
    "qpsolvers",
    "control",
    "daqp",
    "quadprog",
    "osqp",
    "clarabel",
    "piqp",
    "do-mpc",
    "casadi",
    "threadpoolctl",
)


@dataclass
class Section:
    """One benchmark's outcome: a Markdown body for RESULTS.md and the raw figures."""

    key: str
    title: str
    body: str
    data: dict[str, Any] = field(default_factory=dict)
    seconds: float = 0.0
    goals: list[tuple[str, str, bool]] = field(default_factory=list)
    """(goal, what was measured, met?) — reported in the headline, never asserted."""


def version(dist: str) -> str:
    """Installed version of a distribution, or "not installed"."""
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def cpu_model() -> str:
    """The CPU model name from /proc/cpuinfo (or platform.processor())."""
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def memory_total() -> str:
    """MemTotal from /proc/meminfo, in GiB."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemTotal:"):
                    kib = float(line.split()[1])
                    return f"{kib / 2**20:.1f} GiB"
    except OSError:
        pass
    return "unknown"


def blas_info() -> list[str]:
    """The BLAS/OpenMP libraries numpy uses, with their thread counts (threadpoolctl)."""
    from threadpoolctl import threadpool_info

    return [
        f"{d.get('internal_api')} {d.get('version')} "
        f"({os.path.basename(d.get('filepath', ''))}): {d.get('num_threads')} threads"
        for d in threadpool_info()
    ]


def machine_report() -> dict[str, Any]:
    """nproc, CPU model, memory, OS, Python and package versions."""
    nproc = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return {
        "nproc": nproc,
        "cpu_model": cpu_model(),
        "memory": memory_total(),
        "platform": platform.platform(),
        "python": sys.version.split()[0],
        "packages": {name: version(name) for name in PACKAGES},
        "blas": blas_info(),
    }


def preload() -> None:
    """Import every numerical library the benchmarks use, before the BLAS limit is applied.

    ``threadpool_limits`` only reaches the BLAS libraries that are loaded when it is entered;
    scipy.linalg loads its own OpenBLAS on first import. Imported later, it keeps its default
    thread count (2 here), and one ``expm`` of the 15×15 ZOH matrix was then measured at 24 ms
    instead of 15 µs on this shared machine.
    """
    import importlib

    for mod in (
        "numpy",
        "scipy.linalg",
        "scipy.optimize",
        "scipy.sparse",
        "auvlab",
        "auvlab.paper",
        "control",
        "qpsolvers",
        "proxsuite",
    ):
        importlib.import_module(mod)
    for mod in ("daqp", "quadprog", "osqp", "clarabel", "piqp", "casadi", "do_mpc"):
        try:
            importlib.import_module(mod)
        except ImportError:
            pass


def load_average() -> str:
    """The 1/5/15-minute load averages (the machine is shared)."""
    try:
        return " / ".join(f"{v:.2f}" for v in os.getloadavg())
    except OSError:
        return "unknown"


def interleaved(
    fns: dict[str, Callable[[], object]], rounds: int, *, warmup: int = 1
) -> dict[str, list[float]]:
    """Time each callable ``rounds`` times, interleaved (one call of each per round).

    The order inside a round is rotated from one round to the next, so no candidate always runs
    right after another (cache and frequency effects on a shared machine). Returns seconds per
    call, one list per name.
    """
    names = list(fns)
    for _ in range(warmup):
        for name in names:
            fns[name]()
    out: dict[str, list[float]] = {name: [] for name in names}
    clock = time.perf_counter
    for r in range(rounds):
        k = r % len(names)
        for name in names[k:] + names[:k]:
            fn = fns[name]
            t0 = clock()
            fn()
            out[name].append(clock() - t0)
    return out


def median(values: Iterable[float]) -> float:
    """Median of a non-empty sequence (NaN when empty)."""
    vals = list(values)
    return statistics.median(vals) if vals else float("nan")


def quantile(values: Sequence[float], q: float) -> float:
    """The q-quantile (NaN when empty)."""
    return float(np.quantile(values, q)) if len(values) else float("nan")


def fmt_time(seconds: float) -> str:
    """A duration with a unit that keeps 3 significant digits (µs, ms or s)."""
    if not np.isfinite(seconds):
        return "—"
    if seconds < 1e-3:
        return f"{seconds * 1e6:.1f} µs"
    if seconds < 1.0:
        return f"{seconds * 1e3:.3g} ms"
    return f"{seconds:.3g} s"


def fmt_ms(seconds: float) -> str:
    """Milliseconds with 3 decimals."""
    return "—" if not np.isfinite(seconds) else f"{seconds * 1e3:.3f}"


def fmt_err(value: float) -> str:
    """A small error in scientific notation."""
    if value is None or not np.isfinite(value):
        return "—"
    return "0" if value == 0 else f"{value:.1e}"


def table(header: Sequence[str], rows: Iterable[Sequence[object]]) -> str:
    """A Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def write_report(stem: str, lines: Sequence[str], quick: bool = False) -> int:
    """Write ``lines`` to ``benchmarks/<stem>.md`` (``<stem>-quick.md`` for a quick run), print
    its path and return 0 (the exit status of a benchmark's ``main``)."""
    from pathlib import Path

    out = Path(__file__).resolve().parent / (f"{stem}-quick.md" if quick else f"{stem}.md")
    out.write_text("\n".join(lines) + "\n")
    print(out)
    return 0


def loop_qps(Np: int, t_final: float, Nc: int | None = None) -> tuple[list[Any], Any]:
    """The QPs ``PaperScenario().controller(Np, Nc)`` solves on the paper's loop, and it."""
    from auvlab.paper import PaperScenario
    from auvlab.simulate import simulate_closed_loop

    sc = PaperScenario()
    x0, u0 = sc.initial_condition()
    ctrl = sc.controller(Np, Nc)
    captured: list[Any] = []
    real = ctrl.solver.solve
    ctrl.solver.solve = lambda qp: captured.append(qp) or real(qp)
    simulate_closed_loop(ctrl, x0, u0, t_final, substeps=sc.substeps)
    return captured, ctrl


def loop_settings(doc: str | None, argv: list[str] | None) -> tuple[bool, float, float, int]:
    """``--quick`` of a benchmark on the loop's QPs: (quick, seconds of the loop, seconds at
    Np = 160, repeats): 60 s, 10 s and 3 repeats; quick 20 s, 5 s and 2."""
    import argparse

    ap = argparse.ArgumentParser(description=(doc or "").splitlines()[0] if doc else None)
    ap.add_argument("--quick", action="store_true", help="20 s of the loop (5 s at Np = 160)")
    quick = bool(ap.parse_args(argv).quick)
    return (quick, 20.0, 5.0, 2) if quick else (quick, 60.0, 10.0, 3)


def goal(ok: bool) -> str:
    """'met' / 'not met' for a goal line (reported, never asserted)."""
    return "met" if ok else "**not met**"


def run_alone(doc: str | None, run: Callable[[bool], list[Section]]) -> None:
    """``python benchmarks/bench_X.py [--quick]``: one part, printed, on one BLAS thread."""
    import argparse
    import warnings

    from threadpoolctl import threadpool_limits

    ap = argparse.ArgumentParser(description=(doc or "").splitlines()[0] if doc else None)
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    warnings.simplefilter("ignore")  # solver chatter, as in run_all.py
    preload()
    with threadpool_limits(1):
        for sec in run(args.quick):
            print(f"## {sec.title}\n\n{sec.body}\n")
