"""ProxQP warm from the previous answer as it is, against the answer shifted one sample.

The QPs: every QP the paper's controller solves on its closed loop (60 s of it; the first 10 s
at Np = Nc = 160, which hold the transient), captured once, at Np = Nc = 10 … 160 and at
shorter control horizons. Each sequence is then solved in order by two ``ProxQP`` wrappers with
the controllers' settings, one with ``shift_warm_start=False`` (the warm start is the previous
answer and multipliers as they are) and one with ``True`` (both moved one sample
by the builder's :class:`~auvlab.mpc.qp.SampleShift`: move j from move j + 1, each bound row
from the row of the next step, 0 for what continues nothing). Both start from DAQP's answer to
the first QP (a seeded workspace, as the controllers' cold route; not timed), then alternate QP
by QP (which goes first alternates too); the CPU time of this thread is recorded per solve
(the shift included). Reported per horizon: medians, largest and total, the median ratio, the
iterations (sum and largest), the QPs ProxQP did not solve (each then answered by DAQP, which
seeds the workspace, as in the controller; not timed) and the largest difference of the first
moves from DAQP's (in units of the per-step rate limit), and whether the default
``shift_warm_start="auto"`` shifts (``proxqp.SHIFT_MIN_MOVES``).

Run alone: ``python benchmarks/bench_shift.py [--quick]`` (about 4 minutes; quick: 20 s of the
loop, 5 s at 160); writes ``benchmarks/RESULTS_shift.md``.
"""

from __future__ import annotations

import copy
import sys
import time

import _common as C
import numpy as np
from threadpoolctl import threadpool_limits

from auvlab.mpc.solvers import proxqp
from auvlab.mpc.solvers.exact import solve_exact_dual

CASES = (
    (10, 10), (20, 20), (30, 30), (40, 40), (80, 80), (160, 160),
    (20, 10), (80, 40), (160, 40), (160, 10),
)  # fmt: skip


def measure(qps: list, ctrl, repeats: int) -> dict:
    cpu: dict[bool, list[float]] = {False: [], True: []}
    iters: dict[bool, list[int]] = {False: [], True: []}
    failed = {False: 0, True: 0}
    worst = {False: 0.0, True: 0.0}
    nu = ctrl.nu
    exact = [solve_exact_dual(qp, "daqp") for qp in qps]
    for r in range(repeats):
        solvers = {}
        for shift in (False, True):
            settings = copy.copy(ctrl.solver)
            settings.shift_warm_start = shift
            solvers[shift] = proxqp.ProxQP(settings)
            z0, st, duals, _ = exact[0]
            assert st == "solved" and duals is not None
            solvers[shift].seed(qps[0], z0, *duals)  # the first QP as the controller: DAQP
        for k, qp in enumerate(qps[1:], start=1):
            for shift in (False, True) if (k + r) % 2 == 0 else (True, False):
                c0 = time.thread_time()
                z, status, it, _ = solvers[shift].solve(qp)
                cpu[shift].append(time.thread_time() - c0)
                if r == 0:
                    iters[shift].append(it)
                if status != "solved":  # as the controller: DAQP answers and seeds
                    failed[shift] += r == 0
                    z, st, duals, _ = exact[k]
                    assert st == "solved" and duals is not None
                    solvers[shift].seed(qp, z, *duals)
                # z is ΔU over the rate limit: the first moves in units of the rate limit
                err = float(np.max(np.abs(z[:nu] - exact[k][0][:nu])))
                worst[shift] = max(worst[shift], err)
    out: dict = {
        "n": len(qps) - 1, "failed": failed, "worst": worst,
        "auto": proxqp.shifts(qps[0].shift, "auto"),
    }  # fmt: skip
    for shift in (False, True):
        t = np.array(cpu[shift])
        out[shift] = {
            "median_us": 1e6 * float(np.median(t)),
            "max_ms": 1e3 * float(t.max()),
            "total_ms": 1e3 * float(t.sum()) / repeats,
            "iters": int(np.sum(iters[shift])),
            "max_iters": int(np.max(iters[shift])),
        }
    out["ratio"] = out[False]["median_us"] / out[True]["median_us"]
    out["total_ratio"] = out[False]["total_ms"] / out[True]["total_ms"]
    return out


def main(argv: list[str] | None = None) -> int:
    quick, t_loop, t_long, repeats = C.loop_settings(__doc__, argv)
    started = time.time()
    results = {}
    with threadpool_limits(1):
        for Np, Nc in CASES:
            qps, ctrl = C.loop_qps(Np, t_long if Np > 80 and Nc == Np else t_loop, Nc)
            results[Np, Nc] = measure(qps, ctrl, repeats)
            print(Np, Nc, results[Np, Nc], file=sys.stderr, flush=True)

    def both(r: dict, key: str, fmt: str) -> str:
        return f"{format(r[False][key], fmt)} / {format(r[True][key], fmt)}"

    header = [
        "Np/Nc", "QPs", "median [µs]: previous / shifted", "largest [ms]", "total [ms]",
        "median ratio", "total ratio", "iterations: sum", "iterations: largest",
        "not solved by ProxQP", "first move vs DAQP (largest)", "shifted by default",
    ]  # fmt: skip
    rows = []
    for (Np, Nc), r in results.items():
        rows.append([
            f"{Np}/{Nc}", r["n"], both(r, "median_us", ".1f"), both(r, "max_ms", ".2f"),
            both(r, "total_ms", ".1f"), f"{r['ratio']:.2f}", f"{r['total_ratio']:.2f}",
            both(r, "iters", "d"), both(r, "max_iters", "d"),
            f"{r['failed'][False]} / {r['failed'][True]}",
            f"{r['worst'][False]:.1e} / {r['worst'][True]:.1e}", "yes" if r["auto"] else "no",
        ])  # fmt: skip
    intro = (
        f"`python benchmarks/bench_shift.py{' --quick' if quick else ''}` (the QPs of "
        f"{t_loop:g} s of the paper's loop, {t_long:g} s at Np = Nc = 160, each sequence solved "
        f"{repeats} times per warm start, alternating QP by QP; one BLAS thread; CPU time of "
        f"the thread; load at the end {C.load_average()}; {time.time() - started:.0f} s). "
        "*previous*: ProxQP warm from the previous answer and multipliers as they are; "
        "*shifted*: from both moved one sample (`QPSolver(shift_warm_start=True)`). A ratio "
        "above 1 is the shift's gain; its time includes the shift. The controllers' default, "
        '`shift_warm_start="auto"`, shifts from `proxqp.SHIFT_MIN_MOVES` = '
        f"{proxqp.SHIFT_MIN_MOVES} moves when 2 Nc >= Np (last column)."
    )
    lines = [
        "# ProxQP: warm start from the previous answer, or from it shifted one sample", "",
        intro, "", C.table(header, rows),
    ]  # fmt: skip
    return C.write_report("RESULTS_shift", lines, quick)


if __name__ == "__main__":
    raise SystemExit(main())
