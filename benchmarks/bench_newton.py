"""The cold-start route with active-set Newton iterations first, against screened DAQP alone.

The QPs: those the paper's controllers solve cold (the first step of the paper's loop and steps
at states of the loop in random order, each after ``reset()``; ``bench_screening.cold_qps``) at
Np = Nc = 40, 80, 160. Each QP is solved by ``exact.solve_cold(qp, "daqp")`` (auvlab's cold
route: the Newton iterations where ``exact.newton_applies`` says so — forced here at every
horizon, so that Np = 40, below ``NEWTON_MIN_SIZE``, shows why it is the threshold — certified
by ``polish_with_duals``, else screened DAQP from their last active set) and by
``solve_exact_dual(qp, "daqp")`` (screened DAQP alone), alternating which goes first, CPU time
of this thread. Reported per horizon: medians and the largest of each, the median of the
per-QP ratios, how many QPs the Newton iterations answered and in how many iterations, and the
largest difference of the answers (all of them, in units of the per-step rate limit).

Run alone: ``python benchmarks/bench_newton.py [--quick]`` (about a minute; quick: 4 states
per horizon); writes ``benchmarks/RESULTS_newton.md``.
"""

from __future__ import annotations

import argparse
import time
from collections import Counter

import _common as C
import numpy as np
from bench_screening import cold_runs
from threadpoolctl import threadpool_limits

from auvlab.mpc.solvers import exact

HORIZONS = (40, 80, 160)


def measure(qps: list, repeats: int) -> dict:
    cpu: dict[str, list[float]] = {"cold": [], "daqp": []}
    methods: Counter[str] = Counter()
    newton_iters: list[int] = []
    worst = 0.0
    default = exact.NEWTON_MIN_SIZE
    exact.NEWTON_MIN_SIZE = 0  # the iterations at every horizon measured
    try:
        for k, qp in enumerate(qps):
            for r in range(repeats):
                order = ("cold", "daqp") if (k + r) % 2 == 0 else ("daqp", "cold")
                z = {}
                for who in order:
                    c0 = time.thread_time()
                    if who == "cold":
                        z[who], status, _, it, method = exact.solve_cold(qp, "daqp")
                    else:
                        z[who], status, _, _ = exact.solve_exact_dual(qp, "daqp")
                    cpu[who].append(time.thread_time() - c0)
                    assert status == "solved"
                    if r == 0 and who == "cold":
                        methods[method] += 1
                        if method == "newton":
                            newton_iters.append(int(it))
                worst = max(worst, float(np.max(np.abs(z["cold"] - z["daqp"]))))
    finally:
        exact.NEWTON_MIN_SIZE = default
    ratios = np.array(cpu["daqp"]) / np.array(cpu["cold"])
    return {
        "cold_ms": 1e3 * float(np.median(cpu["cold"])),
        "cold_max_ms": 1e3 * max(cpu["cold"]),
        "daqp_ms": 1e3 * float(np.median(cpu["daqp"])),
        "daqp_max_ms": 1e3 * max(cpu["daqp"]),
        "ratio": float(np.median(ratios)),
        "newton": methods["newton"],
        "iters": sorted(Counter(newton_iters).items()),
        "worst": worst,
        "n": len(qps),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="4 states per horizon")
    args = ap.parse_args(argv)
    n_states, repeats = (4, 3) if args.quick else (19, 4)
    started = time.time()
    with threadpool_limits(1):
        results = cold_runs(measure, HORIZONS, n_states, repeats)
    header = [
        "Np = Nc", "QPs", "Newton, then DAQP: median / max [ms]",
        "screened DAQP alone: median / max [ms]", "median ratio (DAQP / route)",
        "answered by Newton", "its iterations (count)", "largest difference of the answers",
    ]  # fmt: skip
    rows = [
        [
            Np,
            r["n"],
            f"{r['cold_ms']:.2f} / {r['cold_max_ms']:.2f}",
            f"{r['daqp_ms']:.2f} / {r['daqp_max_ms']:.2f}",
            f"{r['ratio']:.2f}",
            f"{r['newton']} of {r['n']}",
            ", ".join(f"{i}: {c}" for i, c in r["iters"]) or "—",
            f"{r['worst']:.1e}",
        ]
        for Np, r in results.items()
    ]
    intro = (
        f"`python benchmarks/bench_newton.py{' --quick' if args.quick else ''}` "
        f"({n_states} loop states + the first step per horizon, each QP {repeats} times per "
        f"variant, alternating; one BLAS thread; CPU time of the thread; load at the end "
        f"{C.load_average()}; {time.time() - started:.0f} s). The controllers take the Newton "
        f"iterations from {exact.NEWTON_MIN_SIZE} entries of G (Np = Nc ≥ 80 here); at "
        "Np = 40 they are measured to show why."
    )
    lines = [
        "# Cold QPs: active-set Newton iterations, then DAQP, against screened DAQP alone",
        "", intro, "", C.table(header, rows),
    ]  # fmt: skip
    return C.write_report("RESULTS_newton", lines, args.quick)


if __name__ == "__main__":
    raise SystemExit(main())
