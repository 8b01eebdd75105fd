"""Wall time of the whole paper reproduction: ``auvlab.paper.run()`` and the ``auvlab paper`` CLI.

``paper.run()`` with the default horizons (5, 10, 20, 40) and 240 s each simulates
4 × 960 closed-loop steps (controller + RK4 plant), in turn; the CLI adds the interpreter start,
the imports, the five figures and the CSV/JSON files, and by default runs the horizons in
parallel processes (one per core) — it is timed that way and with ``--jobs 1``, alternately,
``REPEATS`` times each (the median is reported, with the load average at the start and the end).
The split between the controller (the sum of ``StepInfo.timings["total"]``) and the rest (mostly
the RK4 plant) comes from the same run.

Run alone: ``python benchmarks/bench_paper.py [--quick]``.
"""

from __future__ import annotations

import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import _common as C

REPEATS = 5
"""CLI runs per variant (one with --quick)."""


def _auvlab_cli() -> list[str]:
    exe = shutil.which("auvlab", path=str(Path(sys.executable).parent))
    return [exe] if exe else [sys.executable, "-c", "from auvlab.cli import main; main()"]


def run(quick: bool = False) -> list[C.Section]:
    from auvlab import paper

    t_start = time.perf_counter()
    kwargs: dict[str, Any] = {}
    cli_extra: list[str] = []
    if quick:
        kwargs = {"horizons": (10, 20), "t_final": 20.0}
        cli_extra = ["--horizons", "10", "20", "--t-final", "20"]
    t0 = time.perf_counter()
    pr = paper.run(**kwargs)
    wall = time.perf_counter() - t0
    rows = []
    data: dict[str, Any] = {"run_wall_s": wall, "horizons": {}}
    ctrl_total = 0.0
    for Np, res in pr.results.items():
        ctrl = sum(i.timings["total"] for i in res.info)
        ctrl_total += ctrl
        s = pr.summary[Np]
        rows.append(
            [
                Np,
                len(res.info),
                f"{ctrl:.2f} s",
                f"{s['step_time_median_ms']:.3f}",
                f"{s['step_time_max_ms']:.1f}",
                s["qp_failures"],
            ]
        )
        data["horizons"][str(Np)] = {
            "steps": len(res.info),
            "controller_s": ctrl,
            "step_median_ms": s["step_time_median_ms"],
            "step_max_ms": s["step_time_max_ms"],
            "qp_failures": s["qp_failures"],
        }
    data["controller_s"] = ctrl_total

    env = dict(os.environ, MPLBACKEND="Agg")
    walls: dict[str, list[float]] = {"default": [], "jobs1": []}
    cli: dict[str, tuple[float, int, str]] = {}
    load0 = os.getloadavg()[0]
    for _ in range(1 if quick else REPEATS):
        for label, jobs in (("default", []), ("jobs1", ["--jobs", "1"])):
            with tempfile.TemporaryDirectory() as tmp:
                cmd = [*_auvlab_cli(), "paper", "--out", tmp, "--no-progress", *cli_extra, *jobs]
                t0 = time.perf_counter()
                proc = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
                walls[label].append(time.perf_counter() - t0)
                shown = " ".join(["auvlab", *cmd[1:]]).replace(tmp, "DIR")
                if proc.returncode != 0:
                    shown += f" — failed:\n\n```\n{proc.stderr[-2000:]}\n```"
                if label not in cli or proc.returncode != 0:
                    cli[label] = (0.0, proc.returncode, shown)
    for label, (_, rc, shown) in cli.items():
        cli[label] = (statistics.median(walls[label]), rc, shown)
    load = (load0, os.getloadavg()[0])
    cli_wall, rc, shown = cli["default"]
    cli1_wall, rc1, shown1 = cli["jobs1"]
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import auvlab.paper"], env=env, check=False)
    import_wall = time.perf_counter() - t0
    data.update(
        {
            "cli_wall_s": cli_wall,
            "cli_walls_s": walls,
            "load_average": load,
            "cli_rc": rc,
            "cli_jobs1_wall_s": cli1_wall,
            "cli_jobs1_rc": rc1,
            "import_wall_s": import_wall,
            "cpu_count": os.cpu_count(),
        }
    )
    scope = (
        "default horizons (5, 10, 20, 40), 240 s each"
        if not quick
        else "**shortened for --quick**: horizons 10 and 20, 20 s each"
    )
    body = (
        f"`auvlab.paper.run()` ({scope}): **{wall:.1f} s** wall, of which the controller steps "
        f"took {ctrl_total:.1f} s ({100 * ctrl_total / wall:.0f} %); the rest is the RK4 plant "
        f"(5 substeps × 4 model evaluations per sample) and the loop.\n\n"
        + C.table(
            ["Np", "steps", "controller total", "step median [ms]", "step max [ms]", "QP fails"],
            rows,
        )
        + f"\n\nCLI `{shown}` (MPLBACKEND=Agg, a fresh process; by default the horizons run in "
        f"parallel, one process per CPU core, {os.cpu_count()} here): **{cli_wall:.1f} s** wall, "
        f"the median of {len(walls['default'])} runs (exit status {rc}). The same with the "
        f"horizons in turn, `{shown1}`: {cli1_wall:.1f} s (exit status {rc1}). Load average "
        f"{load[0]:.2f} before, {load[1]:.2f} after. `python -c 'import auvlab.paper'` alone: "
        f"{import_wall:.2f} s."
    )
    sec = C.Section("paper", "The whole `auvlab paper` run", body, data)
    if not quick:
        sec.goals.append(
            (
                "`auvlab paper` (default horizons and jobs) under 5 s end to end (#19)",
                f"CLI {cli_wall:.1f} s (--jobs 1: {cli1_wall:.1f} s), paper.run() {wall:.1f} s",
                cli_wall < 5.0 and rc == 0,
            )
        )
    sec.seconds = time.perf_counter() - t_start
    return [sec]


if __name__ == "__main__":
    C.run_alone(__doc__, run)
