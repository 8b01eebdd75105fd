"""Cold QPs by DAQP on every row against DAQP on screened rows (auvlab's cold route).

The QPs: those the paper's controllers solve cold, i.e. without a warm ProxQP workspace — the
first step of the paper's loop and steps at states of the loop taken in random order, each
after ``reset()`` — at Np = Nc = 20, 40, 80, 160. Each QP is solved by
``solve_exact_dual(qp, "daqp", screen=False)`` (DAQP given every row, as the lean floor of
``bench_horizons.py`` calls it) and ``screen=True`` (rows brought in when violated), alternating
which goes first; the CPU time of this thread is recorded per solve. Reported per horizon: the
medians and the largest of each, the median ratio, DAQP's iterations (summed over the rounds),
the rows the screened solve kept against all rows, and the largest difference of the
solutions (in units of the per-step rate limit).

A second table times the whole first step of a fresh ``PaperScenario().controller(Np)`` from
the paper's start (built before the clock starts), with the controllers' default and with
screening switched off (``exact.SCREEN_MIN_SIZE`` raised), alternating, CPU time, at Np = Nc =
40, 80, 160: medians and the largest of each, and the median ratio; the active-set Newton
iterations that the cold route runs first from ``exact.NEWTON_MIN_SIZE`` are switched off here
(``bench_newton.py`` measures them).

Run alone: ``python benchmarks/bench_screening.py [--quick]`` (about 1 minute; quick: 4 states
per horizon); writes ``benchmarks/RESULTS_screening.md``.
"""

from __future__ import annotations

import argparse
import sys
import time

import _common as C
import numpy as np
from threadpoolctl import threadpool_limits

from auvlab.mpc.solvers import exact
from auvlab.mpc.solvers.exact import solve_exact_dual
from auvlab.paper import PaperScenario
from auvlab.simulate import simulate_closed_loop

HORIZONS = (20, 40, 80, 160)


def cold_qps(Np: int, n_states: int) -> list:
    """The QPs of the first step and of ``n_states`` loop states, each solved after reset()."""
    sc = PaperScenario()
    x0, u0 = sc.initial_condition()
    res = simulate_closed_loop(sc.controller(Np), x0, u0, 60.0, substeps=sc.substeps)
    order = np.random.default_rng(Np).permutation(res.u.shape[1] - 1)[:n_states]
    states = [(x0, u0)] + [(res.x[:, k + 1], res.u[:, k]) for k in order]
    ctrl = sc.controller(Np)
    captured: list = []
    real = ctrl.solver.solve
    ctrl.solver.solve = lambda qp: captured.append(qp) or real(qp)
    for x, u in states:
        ctrl.reset()
        ctrl.step(x, u)
    return captured


def cold_runs(measure, horizons: tuple[int, ...], n_states: int, repeats: int) -> dict:
    """``measure(cold_qps(Np, n_states), repeats)`` per horizon, each result also on stderr."""
    results = {}
    for Np in horizons:
        results[Np] = measure(cold_qps(Np, n_states), repeats)
        print(Np, results[Np], file=sys.stderr, flush=True)
    return results


def rows_kept(qp) -> int:
    """The rows the screened solve holds at its last round."""
    kept: list[int] = []
    real = exact._daqp

    def spy(q, rows, h, b, working=None):
        kept.append(rows.shape[0])
        return real(q, rows, h, b, working)

    exact._daqp = spy
    try:
        solve_exact_dual(qp, "daqp", screen=True)
    finally:
        exact._daqp = real
    return kept[-1]


def measure(qps: list, repeats: int) -> dict:
    cpu: dict[bool, list[float]] = {False: [], True: []}
    iters: dict[bool, list[int]] = {False: [], True: []}
    worst = 0.0
    for k, qp in enumerate(qps):
        for r in range(repeats):
            order = (False, True) if (k + r) % 2 == 0 else (True, False)
            z = {}
            for screen in order:
                c0 = time.thread_time()
                z[screen], status, _, it = solve_exact_dual(qp, "daqp", screen=screen)
                cpu[screen].append(time.thread_time() - c0)
                assert status == "solved"
                if r == 0:
                    iters[screen].append(it)
            worst = max(worst, float(np.max(np.abs(z[True][:2] - z[False][:2]))))
    ratios = np.array(cpu[False]) / np.array(cpu[True])
    return {
        "full_ms": 1e3 * float(np.median(cpu[False])),
        "full_max_ms": 1e3 * max(cpu[False]),
        "screened_ms": 1e3 * float(np.median(cpu[True])),
        "screened_max_ms": 1e3 * max(cpu[True]),
        "ratio": float(np.median(ratios)),
        "iters_full": int(np.median(iters[False])),
        "iters_screened": int(np.median(iters[True])),
        "rows": (int(np.median([rows_kept(qp) for qp in qps])), int(qps[0].G.shape[0])),
        "worst": worst,
        "n": len(qps),
    }


def first_steps(Np: int, pairs: int) -> dict:
    """CPU time of the first step of fresh controllers, screened (default) and not."""
    sc = PaperScenario()
    x0, u0 = sc.initial_condition()
    sc.controller(Np).step(x0, u0)  # whatever is made once per process, outside the clock
    cpu: dict[bool, list[float]] = {False: [], True: []}
    default = exact.SCREEN_MIN_SIZE
    newton = exact.NEWTON_MIN_SIZE
    exact.NEWTON_MIN_SIZE = np.iinfo(np.int64).max  # DAQP's routes only (bench_newton.py)
    try:
        for k in range(pairs):
            for screen in (True, False) if k % 2 == 0 else (False, True):
                exact.SCREEN_MIN_SIZE = default if screen else np.iinfo(np.int64).max
                ctrl = sc.controller(Np)
                c0 = time.thread_time()
                _, info = ctrl.step(x0, u0)
                cpu[screen].append(time.thread_time() - c0)
                assert info.success and info.qp_route == "cold_start"
    finally:
        exact.SCREEN_MIN_SIZE = default
        exact.NEWTON_MIN_SIZE = newton
    return {
        "full_ms": 1e3 * float(np.median(cpu[False])),
        "full_max_ms": 1e3 * max(cpu[False]),
        "screened_ms": 1e3 * float(np.median(cpu[True])),
        "screened_max_ms": 1e3 * max(cpu[True]),
        "ratio": float(np.median(cpu[False]) / np.median(cpu[True])),
        "n": pairs,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="4 states per horizon")
    args = ap.parse_args(argv)
    n_states, repeats = (4, 3) if args.quick else (15, 5)
    started = time.time()
    with threadpool_limits(1):
        results = cold_runs(measure, HORIZONS, n_states, repeats)
        steps = {Np: first_steps(Np, 4 if args.quick else 10) for Np in (40, 80, 160)}
        print(steps, file=sys.stderr, flush=True)
    header = [
        "Np = Nc", "QPs", "every row: median / max [ms]", "screened: median / max [ms]",
        "median ratio", "DAQP iterations (median)", "rows kept (median) / all",
        "largest difference of the first moves",
    ]  # fmt: skip
    rows = [
        [
            Np,
            r["n"],
            f"{r['full_ms']:.2f} / {r['full_max_ms']:.2f}",
            f"{r['screened_ms']:.2f} / {r['screened_max_ms']:.2f}",
            f"{r['ratio']:.2f}",
            f"{r['iters_full']} / {r['iters_screened']}",
            f"{r['rows'][0]} / {r['rows'][1]}",
            f"{r['worst']:.1e}",
        ]
        for Np, r in results.items()
    ]
    intro = (
        f"`python benchmarks/bench_screening.py{' --quick' if args.quick else ''}` "
        f"({n_states} loop states + the first step per horizon, each QP {repeats} times per "
        f"variant, alternating; one BLAS thread; CPU time of the thread; load at the end "
        f"{C.load_average()}; {time.time() - started:.0f} s). *every row* is DAQP as the lean "
        "floor calls it, *screened* is auvlab's cold route and exact fallback from "
        f"{exact.SCREEN_MIN_SIZE} entries of G (Np = Nc ≥ 40 here)."
    )
    lines = [
        "# Cold QPs: DAQP on every row against DAQP on screened rows", "", intro, "",
        C.table(header, rows),
        "",
        f"The first step of a fresh controller from the paper's start ({steps[40]['n']} "
        "controllers per variant and horizon, alternating, CPU time of the step):",
        "",
        C.table(
            ["Np = Nc", "every row: median / max [ms]", "screened: median / max [ms]", "ratio"],
            [
                [
                    Np,
                    f"{r['full_ms']:.1f} / {r['full_max_ms']:.1f}",
                    f"{r['screened_ms']:.1f} / {r['screened_max_ms']:.1f}",
                    f"{r['ratio']:.2f}",
                ]
                for Np, r in steps.items()
            ],
        ),
    ]  # fmt: skip
    return C.write_report("RESULTS_screening", lines, args.quick)


if __name__ == "__main__":
    raise SystemExit(main())
