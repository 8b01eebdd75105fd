"""``make test-robust`` now against a baseline revision: the same 1000 closed loops, timed in pairs.

The test file of each revision (``tests/test_robustness.py --robust-full``: 1000 randomized closed
loops, every step checked) is run by pytest in a fresh process, the baseline from a ``git
archive`` of ``--base`` (default e89e052, the revision issue #19 measured) with that revision's
``auvlab`` first on ``PYTHONPATH``, the current one from this checkout. The two alternate
(baseline, current, baseline, ...), ``--pairs`` times; each run's CPU time (user + system of the
pytest process and its children) and wall time are recorded, and the report gives the median of
the per-pair ratios baseline / current. Every run must pass (its exit status is checked).

Run alone: ``python benchmarks/bench_robust.py [--pairs 3] [--base REV]`` (about 5 minutes on 2
cores with 3 pairs); writes ``benchmarks/RESULTS_robust.md``.
"""

from __future__ import annotations

import argparse
import io
import os
import resource
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

import _common as C

HERE = Path(__file__).resolve().parent
TOP = HERE.parent
BASE = "e89e052"


def timed_run(tree: Path) -> tuple[float, float]:
    """(CPU seconds, wall seconds) of the robust suite of ``tree`` in a fresh pytest process."""
    env = dict(os.environ, PYTHONPATH=str(tree), MPLBACKEND="Agg")
    cmd = [sys.executable, "-m", "pytest", "tests/test_robustness.py", "--robust-full", "-q",
           "-p", "no:cacheprovider"]  # fmt: skip
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run(cmd, cwd=tree, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise SystemExit(f"{tree}: the robust suite failed:\n{done.stdout[-2000:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return cpu, wall


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", default=BASE, help=f"baseline revision ({BASE})")
    ap.add_argument("--pairs", type=int, default=3, help="baseline/current pairs (3)")
    args = ap.parse_args(argv)
    archive = subprocess.run(
        ["git", "archive", "--format=tar", args.base, "auvlab", "tests", "pyproject.toml"],
        cwd=TOP, capture_output=True, check=True,
    ).stdout  # fmt: skip
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(tmp)
        with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
            tar.extractall(base, filter="data")
        for tree in (base, TOP):  # byte-compile both outside the timed runs
            subprocess.run([sys.executable, "-m", "compileall", "-q", "auvlab", "tests"],
                           cwd=tree, check=True)  # fmt: skip
        for i in range(args.pairs):
            b = timed_run(base)
            c = timed_run(TOP)
            rows.append((b, c))
            print(f"pair {i}: baseline {b[0]:.1f} s CPU, current {c[0]:.1f} s CPU",
                  file=sys.stderr, flush=True)  # fmt: skip
    cpu = statistics.median(b[0] / c[0] for b, c in rows)
    wall = statistics.median(b[1] / c[1] for b, c in rows)
    lines = [
        f"# `make test-robust`: {args.base} against the current checkout",
        "",
        f"`python benchmarks/bench_robust.py --pairs {args.pairs} --base {args.base}` "
        f"(load average at the end {os.getloadavg()[0]:.1f}; issue #19's goal: 1.5× faster).",
        "",
        "| pair | baseline CPU [s] | current CPU [s] | CPU ratio | baseline wall [s] "
        "| current wall [s] | wall ratio |",
        "|---|---|---|---|---|---|---|",
    ]
    for i, (b, c) in enumerate(rows):
        lines.append(
            f"| {i} | {b[0]:.1f} | {c[0]:.1f} | {b[0] / c[0]:.2f} | {b[1]:.1f} | {c[1]:.1f} "
            f"| {b[1] / c[1]:.2f} |"
        )
    lines += ["", f"Median ratio: **{cpu:.2f}× CPU**, {wall:.2f}× wall."]
    return C.write_report("RESULTS_robust", lines)


if __name__ == "__main__":
    raise SystemExit(main())
