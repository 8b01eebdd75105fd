"""Run auvlab's benchmarks and write benchmarks/RESULTS.md (and RESULTS.json).

    python benchmarks/run_all.py            # everything (about 15-25 minutes on 2 cores)
    python benchmarks/run_all.py --quick    # a short version (under 2 minutes), RESULTS-quick.md
    python benchmarks/run_all.py --only solvers alternatives

Everything runs in this one process with one BLAS thread (``threadpool_limits(1)``, entered
after every numerical library is imported). These are measurements, not tests: nothing is
asserted, and the goals are reported as met or not met.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import _common as C
import numpy as np

HERE = Path(__file__).resolve().parent
PARTS = ("step", "horizons", "solvers", "alternatives", "paper", "offset_free")
ORDER = (
    "breakdown", "profile", "scaling", "horizons", "solvers", "alternatives", "paper",
    "offset_free",
)  # fmt: skip


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    return obj


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Run auvlab's benchmarks and write RESULTS.md.")
    ap.add_argument("--quick", action="store_true", help="short version (< 2 minutes)")
    ap.add_argument("--only", nargs="+", choices=PARTS, help="run only these parts")
    ap.add_argument(
        "--out",
        type=Path,
        help="Markdown file to write (default benchmarks/RESULTS.md, RESULTS-quick.md with "
        "--quick); the raw figures go to the same name with .json",
    )
    args = ap.parse_args(argv)
    out = args.out or HERE / ("RESULTS-quick.md" if args.quick else "RESULTS.md")
    parts = args.only or PARTS
    command = (
        "python benchmarks/run_all.py"
        + (" " + " ".join(argv if argv is not None else sys.argv[1:])).rstrip()
    )

    warnings.simplefilter("ignore")  # solver chatter (qpsolvers, do-mpc's optional features)
    C.preload()
    from threadpoolctl import threadpool_info, threadpool_limits

    machine = C.machine_report()
    load_start = C.load_average()
    started = dt.datetime.now(dt.timezone.utc)
    t0 = time.perf_counter()
    sections: list[C.Section] = []
    with threadpool_limits(1):
        limited = [f"{d['internal_api']}: {d['num_threads']}" for d in threadpool_info()]
        for part in parts:
            print(f"[bench] {part} ...", flush=True)
            tp = time.perf_counter()
            if part == "step":
                import bench_step as mod
            elif part == "solvers":
                import bench_solvers as mod
            elif part == "alternatives":
                import bench_alternatives as mod
            elif part == "offset_free":
                import bench_offset_free as mod
            elif part == "horizons":
                import bench_horizons as mod
            else:
                import bench_paper as mod
            try:
                secs = mod.run(args.quick)
            except Exception as exc:  # one broken part must not lose the others' results
                import traceback

                traceback.print_exc()
                secs = [
                    C.Section(part, f"{part} (failed)", f"This part raised `{exc!r}`.", {}, 0.0)
                ]
            sections.extend(secs)
            print(f"[bench] {part} done in {time.perf_counter() - tp:.0f} s", flush=True)
    total = time.perf_counter() - t0
    load_end = C.load_average()
    sections.sort(key=lambda s: ORDER.index(s.key) if s.key in ORDER else len(ORDER))

    pk = machine["packages"]
    lines = [
        "# auvlab benchmarks" + (" (quick)" if args.quick else ""),
        "",
        f"Command: `{command}` (from the repository root; `make bench` runs it without options). "
        f"Started {started:%Y-%m-%d %H:%M} UTC, took {total / 60:.1f} min.",
        "",
        "## Machine and versions",
        "",
        f"- nproc: {machine['nproc']}; CPU: {machine['cpu_model']}; memory: {machine['memory']}; "
        f"{machine['platform']}",
        f"- load average (1/5/15 min) at the start: {load_start}; at the end: {load_end} — the "
        "machine is shared, so absolute times are noisy; ratios come from interleaved runs",
        f"- Python {machine['python']}; " + ", ".join(f"{name} {ver}" for name, ver in pk.items()),
        "- BLAS: " + "; ".join(machine["blas"]),
        "- **One BLAS thread**: everything ran inside `threadpoolctl.threadpool_limits(1)` "
        "(entered after importing scipy.linalg and the solvers, so that their OpenBLAS copies "
        "are limited too; in the limit: " + ", ".join(limited) + ")",
        "- Timings are `time.perf_counter()` wall-clock; medians of many repetitions unless said.",
        "",
    ]
    goals = [g for s in sections for g in s.goals]
    if goals:
        lines += [
            "## Headline: goals (reported, not asserted)",
            "",
            C.table(
                ["goal", "measured", "status"],
                [[g, m, C.goal(ok)] for g, m, ok in goals],
            ),
            "",
        ]
    for s in sections:
        lines += [f"## {s.title}", "", s.body, "", f"*({s.seconds:.0f} s)*", ""]
    if not args.quick and not args.only:
        lines += carried()
    out.write_text("\n".join(lines))
    payload = {
        "command": command,
        "started_utc": started.isoformat(),
        "total_s": total,
        "machine": machine,
        "load_average": {"start": load_start, "end": load_end},
        "sections": {s.key: s.data for s in sections},
        "goals": [{"goal": g, "measured": m, "met": ok} for g, m, ok in goals],
    }
    out.with_suffix(".json").write_text(json.dumps(_jsonable(payload), indent=1, default=str))
    print(f"[bench] wrote {out} and {out.with_suffix('.json').name} ({total:.0f} s)")
    return 0


CARRIED = ("RESULTS_revisions.md",)
"""Reports of benchmarks that need another revision (run by hand, see their first lines), copied
into the full report, so that a new full run keeps them."""


def carried() -> list[str]:
    """The CARRIED reports as sections of RESULTS.md (their headings one level down)."""
    lines: list[str] = []
    for name in CARRIED:
        path = HERE / name
        if path.is_file():
            for line in path.read_text().splitlines():
                lines.append("#" + line if line.startswith("#") else line)
            lines += ["", f"*(recorded in `benchmarks/{name}`)*", ""]
    return lines


if __name__ == "__main__":
    raise SystemExit(main())
