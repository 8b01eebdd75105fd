"""The Monte Carlo of the LTV and the nonlinear MPC, in parts, until a deadline.

The nonlinear MPC costs about 0.1 s of CPU a step (docs/design/nonlinear.md): 200 runs of 120 s
are about 2.5 h of CPU, more than a study of the other controllers. This script runs the study
of each controller named in ``--part`` in parts (``run_monte_carlo(first_run=k, runs=n)``, one
part of each controller per round, on the same joblib workers), and after every round writes
each controller's merged parts (:meth:`MonteCarloResult.merge`: the records of one call over
runs 0 … N − 1) to ``OUT/<controller>/``; it starts no new round after ``--until`` (UTC,
HH:MM). The runs done are the runs reported::

    .venv/bin/python scripts/nmpc_montecarlo.py --out docs/design --part ltv_mpc=20 nmpc=10 \\
        --until 11:15 --jobs 2
"""

from __future__ import annotations

import argparse
import datetime as dt
import sys
from pathlib import Path

from auvlab.design.montecarlo import MonteCarloResult, run_monte_carlo, write_monte_carlo


def main(argv: list[str] | None = None) -> int:
    """Run rounds of parts until every study has ``--runs`` runs or the deadline; return 0."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True, help="folder of the result folders")
    ap.add_argument("--part", nargs="+", required=True, help="NAME=RUNS_PER_ROUND ...")
    ap.add_argument("--runs", type=int, default=200, help="runs per controller (200)")
    ap.add_argument("--until", required=True, help="start no round after HH:MM UTC")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args(argv)
    h, m = (int(v) for v in args.until.split(":"))
    now = dt.datetime.now(dt.UTC)
    deadline = now.replace(hour=h, minute=m, second=0, microsecond=0)
    parts: dict[str, list[MonteCarloResult]] = {}
    sizes = {name: int(n) for name, n in (p.split("=") for p in args.part)}
    while dt.datetime.now(dt.UTC) < deadline:
        todo = {n: s for n, s in sizes.items() if sum(p.runs for p in parts.get(n, [])) < args.runs}
        if not todo:
            break
        for name, size in todo.items():
            done = sum(p.runs for p in parts.get(name, []))
            part = run_monte_carlo(
                runs=min(size, args.runs - done), first_run=done, controllers=(name,),
                jobs=args.jobs,
            )  # fmt: skip
            parts.setdefault(name, []).append(part)
            merged = MonteCarloResult.merge(parts[name])
            write_monte_carlo(merged, args.out / f"montecarlo_{name}")
            print(f"{dt.datetime.now(dt.UTC):%H:%M:%S} {name}: {merged.runs} runs, "
                  f"{merged.wall_s:.0f} s", file=sys.stderr, flush=True)  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
