"""ProxQP on the rows as they are against row pairs as two-sided rows (``proxqp.RowForm``).

The QPs: every QP the paper's controller solves warm on its closed loop (60 s of it at
Np = Nc = 10 … 80, the first 10 s at 160), captured once. Each sequence is then solved in order
by two ``ProxQP`` wrappers with the controllers' settings: one that hands ProxQP every row
one-sided (``G z <= h``, as before two-sided rows), and one that hands it each pair
``G_j = −G_i`` (the input bounds) as one row ``−h_j <= G_i z <= h_i``. Both start from
DAQP's answer to the first QP (a seeded workspace, as the controllers' cold route; not
timed), then alternate QP by QP (which goes first alternates too); the CPU time of this
thread is recorded per solve (``update`` and ``solve``, with the pairs'
check and the row copies of the two-sided form). Reported per horizon: ProxQP's rows in each
form, the medians and totals, the median ratio, the iterations summed over the sequence, and
the QPs ProxQP did not solve (each then answered by DAQP, which seeds the workspace, as in the
controller; not timed) and the largest difference of the first moves (in units of the per-step
rate limit). The default
(``TWO_SIDED_MIN_SIZE`` entries of G) is marked.

Run alone: ``python benchmarks/bench_two_sided.py [--quick]`` (about 1 minute; quick: 20 s of
the loop, 5 s at 160); writes ``benchmarks/RESULTS_two_sided.md``.
"""

from __future__ import annotations

import sys
import time

import _common as C
import numpy as np
from threadpoolctl import threadpool_limits

from auvlab.mpc.solvers import proxqp
from auvlab.mpc.solvers.exact import solve_exact_dual

HORIZONS = (10, 20, 40, 80, 160)
NEVER = np.iinfo(np.int64).max


def measure(qps: list, ctrl, repeats: int) -> dict:
    default = proxqp.TWO_SIDED_MIN_SIZE
    cpu: dict[bool, list[float]] = {False: [], True: []}
    iters = {False: 0, True: 0}
    failed = {False: 0, True: 0}
    rows = {}
    worst = 0.0
    try:
        for r in range(repeats):
            solvers = {paired: proxqp.ProxQP(ctrl.solver) for paired in (False, True)}
            z0, st, duals, _ = solve_exact_dual(qps[0], "daqp")
            assert st == "solved" and duals is not None
            for paired, pq in solvers.items():  # the first QP as the controller: DAQP seeds
                proxqp.TWO_SIDED_MIN_SIZE = 0 if paired else NEVER
                pq.seed(qps[0], z0, *duals)
                ws, _ = pq._workspaces[pq._key(qps[0])]
                rows[paired] = ws.model.n_in
            for k, qp in enumerate(qps[1:]):
                z = {}
                for paired in (False, True) if (k + r) % 2 == 0 else (True, False):
                    proxqp.TWO_SIDED_MIN_SIZE = 0 if paired else NEVER
                    c0 = time.thread_time()
                    z[paired], status, it, _ = solvers[paired].solve(qp)
                    cpu[paired].append(time.thread_time() - c0)
                    if r == 0:
                        iters[paired] += it
                    if status != "solved":  # as the controller: DAQP answers and seeds
                        failed[paired] += r == 0
                        z[paired], st, duals, _ = solve_exact_dual(qp, "daqp")
                        assert st == "solved" and duals is not None
                        solvers[paired].seed(qp, z[paired], *duals)
                nu = ctrl.nu
                # z is ΔU over the rate limit: the first moves in units of the rate limit
                worst = max(worst, float(np.max(np.abs(z[True][:nu] - z[False][:nu]))))
    finally:
        proxqp.TWO_SIDED_MIN_SIZE = default
    one, two = np.array(cpu[False]), np.array(cpu[True])
    return {
        "rows": (rows[False], rows[True]),
        "one_us": 1e6 * float(np.median(one)),
        "two_us": 1e6 * float(np.median(two)),
        "one_total_ms": 1e3 * float(one.sum()) / repeats,
        "two_total_ms": 1e3 * float(two.sum()) / repeats,
        "ratio": float(np.median(one) / np.median(two)),
        "iters": (iters[False], iters[True]),
        "failed": (failed[False], failed[True]),
        "worst": worst,
        "n": len(qps) - 1,
        "default": qps[0].G.size >= default,
    }


def main(argv: list[str] | None = None) -> int:
    quick, t_loop, t_long, repeats = C.loop_settings(__doc__, argv)
    started = time.time()
    results = {}
    with threadpool_limits(1):
        for Np in HORIZONS:
            qps, ctrl = C.loop_qps(Np, t_long if Np > 80 else t_loop)
            results[Np] = measure(qps, ctrl, repeats)
            print(Np, results[Np], file=sys.stderr, flush=True)
    header = [
        "Np = Nc", "warm QPs", "ProxQP rows: one-sided / two-sided",
        "one-sided: median [µs] / total [ms]", "two-sided: median [µs] / total [ms]",
        "median ratio", "iterations (sum)", "not solved by ProxQP",
        "largest difference of the first moves",
        "two-sided by default",
    ]  # fmt: skip
    rows = [
        [
            Np,
            r["n"],
            f"{r['rows'][0]} / {r['rows'][1]}",
            f"{r['one_us']:.1f} / {r['one_total_ms']:.1f}",
            f"{r['two_us']:.1f} / {r['two_total_ms']:.1f}",
            f"{r['ratio']:.2f}",
            f"{r['iters'][0]} / {r['iters'][1]}",
            f"{r['failed'][0]} / {r['failed'][1]}",
            f"{r['worst']:.1e}",
            "yes" if r["default"] else "no",
        ]
        for Np, r in results.items()
    ]
    intro = (
        f"`python benchmarks/bench_two_sided.py{' --quick' if quick else ''}` (the warm "
        f"QPs of {t_loop:g} s of the paper's loop, {t_long:g} s at Np = 160, each sequence "
        f"solved {repeats} times per form, alternating QP by QP; one BLAS thread; CPU time of "
        f"the thread; load at the end {C.load_average()}; {time.time() - started:.0f} s). "
        "*one-sided* hands ProxQP every row as it is, *two-sided* each pair G_j = −G_i (the "
        "input bounds) as one row; the controllers do the latter from "
        f"`proxqp.TWO_SIDED_MIN_SIZE` = {proxqp.TWO_SIDED_MIN_SIZE} entries of G. A ratio "
        "above 1 is the two-sided form's gain; its time includes checking the pairs and "
        "copying the rows."
    )
    lines = [
        "# ProxQP: one-sided rows against two-sided row pairs", "", intro, "",
        C.table(header, rows),
    ]  # fmt: skip
    return C.write_report("RESULTS_two_sided", lines, quick)


if __name__ == "__main__":
    raise SystemExit(main())
