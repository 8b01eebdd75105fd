"""Per-step cost of auvlab's MPC on the paper's scenario, its scaling with Np, and a profile.

Three parts, each run with one BLAS thread (the caller sets ``threadpool_limits(1)``):

* **breakdown** — the paper's closed loop (``PaperScenario().controller(Np)`` and
  ``simulate_closed_loop``) at Np = 10, 20, 40; medians of ``StepInfo.timings`` over every step,
  and the plant (RK4) time per sample measured in the same run;
* **scaling** — the states and inputs of the Np = 20 loop replayed through controllers with
  Np = 5 … 80, interleaved (each step: every controller once, in rotating order), so the ratios
  between horizons come from the same moments on the same machine;
* **profile** — cProfile of the Np = 20 controller on the replayed states: which stage takes
  the time and how many Python-level calls one step makes.

Run alone: ``python benchmarks/bench_step.py [--quick]``.
"""

from __future__ import annotations

import cProfile
import pstats
import time
from typing import Any

import _common as C
import numpy as np

STAGES = ("linearize", "discretize", "predict", "build", "qp", "total")


def closed_loops(horizons: tuple[int, ...], t_final: float) -> dict[int, Any]:
    """The paper's closed loop for each horizon, with wall time and the plant time per sample."""
    from auvlab.paper import PaperScenario
    from auvlab.simulate import rk4_step, simulate_closed_loop

    sc = PaperScenario()
    x0, u0 = sc.initial_condition()
    out: dict[int, Any] = {}
    for Np in horizons:
        ctrl = sc.controller(Np)
        t0 = time.perf_counter()
        res = simulate_closed_loop(ctrl, x0, u0, t_final, substeps=sc.substeps)
        wall = time.perf_counter() - t0
        # The plant alone on the same trajectory (one RK4 sample per step).
        veh = ctrl.vehicle
        n = res.u.shape[1]
        plant = []
        for k in range(n):
            t1 = time.perf_counter()
            rk4_step(res.x[:, k], res.u[:, k], sc.dt, veh, sc.substeps)
            plant.append(time.perf_counter() - t1)
        out[Np] = {"result": res, "wall": wall, "plant": plant, "steps": n}
    return out


def breakdown_section(loops: dict[int, Any]) -> C.Section:
    rows = []
    data: dict[str, Any] = {}
    for Np, lp in loops.items():
        infos = lp["result"].info
        med = {s: C.median(i.timings[s] for i in infos) for s in STAGES}
        tot = [i.timings["total"] for i in infos]
        p90, mx = C.quantile(tot, 0.9), max(tot)
        parts = sum(med[s] for s in STAGES[:-1])
        plant = C.median(lp["plant"])
        iters = C.median(i.iterations or 0 for i in infos)
        fails = sum(not i.success for i in infos)
        rows.append(
            [Np]
            + [C.fmt_ms(med[s]) for s in STAGES]
            + [
                C.fmt_ms(med["total"] - parts),
                C.fmt_ms(p90),
                C.fmt_ms(mx),
                f"{iters:.0f}",
                fails,
                C.fmt_ms(plant),
                f"{lp['wall']:.2f} s / {lp['steps']}",
            ]
        )
        data[str(Np)] = {
            "median_s": med,
            "total_p90_s": p90,
            "total_max_s": mx,
            "plant_median_s": plant,
            "wall_s": lp["wall"],
            "steps": lp["steps"],
            "qp_iterations_median": iters,
            "qp_failures": fails,
        }
    header = (
        ["Np"]
        + [f"{s} [ms]" for s in STAGES]
        + [
            "total − Σ stages [ms]",
            "total p90",
            "total max",
            "QP iters",
            "QP fails",
            "plant RK4 [ms]",
            "closed-loop wall / steps",
        ]
    )
    n_steps = next(iter(loops.values()))["steps"]
    body = (
        f"Medians over every step of the paper's closed loop ({n_steps} steps per horizon, "
        "`PaperScenario().controller(Np)` + `simulate_closed_loop`, RK4 plant with 5 substeps), "
        "from `StepInfo.timings`. *total − Σ stages* = the median total minus the sum of the "
        "stage medians: argument validation, the move check and StepInfo, plus, on a loaded "
        "machine, preemptions (the medians of a bimodal total do not add up). *plant RK4* is "
        "one sample of the plant, timed on the same trajectory: it is not part of the "
        "controller step but it is part of every closed-loop run.\n\n" + C.table(header, rows)
    )
    sec = C.Section("breakdown", "Per-step breakdown on the paper's closed loop", body, data)
    med20 = data.get("20", {}).get("median_s", {}).get("total")
    if med20 is not None:
        body += (
            f"\n\nGoal: whole MPC step at Np = 20 median ≤ 1 ms — measured "
            f"{med20 * 1e3:.3f} ms: {C.goal(med20 <= 1e-3)}."
        )
        sec.body = body
        sec.goals.append(
            ("MPC step at Np = 20, median ≤ 1 ms", f"{med20 * 1e3:.3f} ms", med20 <= 1e-3)
        )
    return sec


def replay(
    horizons: tuple[int, ...], x: np.ndarray, u_prev: np.ndarray, n: int
) -> dict[int, dict[str, list[float]]]:
    """Step controllers of several horizons through the same (x_k, u_{k-1}), interleaved."""
    from auvlab.paper import PaperScenario

    sc = PaperScenario()
    ctrls = {Np: sc.controller(Np) for Np in horizons}
    times: dict[int, dict[str, list[float]]] = {
        Np: {s: [] for s in (*STAGES, "wall")} for Np in horizons
    }
    order = list(horizons)
    clock = time.perf_counter
    for k in range(n):
        r = k % len(order)
        for Np in order[r:] + order[:r]:
            t0 = clock()
            _, info = ctrls[Np].step(x[:, k], u_prev[:, k])
            times[Np]["wall"].append(clock() - t0)
            for s in STAGES:
                times[Np][s].append(info.timings[s])
    return times


def scaling_section(times: dict[int, dict[str, list[float]]], n: int) -> C.Section:
    rows = []
    data: dict[str, Any] = {}
    base = C.median(times[min(times)]["total"])
    for Np, t in times.items():
        med = {s: C.median(t[s]) for s in (*STAGES, "wall")}
        rows.append(
            [Np]
            + [C.fmt_ms(med[s]) for s in STAGES]
            + [C.fmt_ms(med["wall"]), C.fmt_ms(max(t["total"])), f"{med['total'] / base:.2f}"]
        )
        data[str(Np)] = {"median_s": med, "max_total_s": max(t["total"])}
    header = (
        ["Np"]
        + [f"{s} [ms]" for s in STAGES]
        + ["step() wall [ms]", "max total [ms]", f"total / Np={min(times)}"]
    )
    body = (
        f"The states and inputs of the Np = 20 closed loop ({n} steps) replayed through one "
        "controller per horizon (Nc = Np), interleaved step by step in rotating order; medians. "
        "*step() wall* is timed around the call (includes building the StepInfo).\n\n"
        + C.table(header, rows)
    )
    return C.Section("scaling", "Scaling of the step with the horizon", body, data)


def _stage_calls(ctrl: Any, x: np.ndarray, up: np.ndarray, reps: int) -> dict[str, float]:
    """Python-level calls (cProfile's count, builtins included) per call of each stage."""
    from auvlab.discretization import discretize
    from auvlab.prediction import state_prediction

    idx = tuple(int(i) for i in ctrl.input_indices)
    A, B, drift = ctrl.model.linearize(x, up, idx)  # what MPCController.step calls
    disc = discretize(A, B, ctrl.dt, drift)
    pred = state_prediction(disc.F, disc.G, ctrl.Np, ctrl.Nc, disc.h)
    X_free = np.tile(x, ctrl.Np) + pred.c
    u_sel = up[ctrl.input_indices]
    qp = ctrl.builder.build(X_free, pred.Sdu, ctrl.x_ref, u_sel)
    calls = {
        "linearize": lambda: ctrl.model.linearize(x, up, idx),
        "discretize": lambda: discretize(A, B, ctrl.dt, drift),
        "predict": lambda: state_prediction(disc.F, disc.G, ctrl.Np, ctrl.Nc, disc.h),
        "build": lambda: ctrl.builder.build(X_free, pred.Sdu, ctrl.x_ref, u_sel),
        "qp": lambda: ctrl.solver.solve(qp),
    }
    out = {}
    for name, fn in calls.items():
        fn()
        prof = cProfile.Profile()
        prof.enable()
        for _ in range(reps):
            fn()
        prof.disable()
        out[name] = pstats.Stats(prof).total_calls / reps
    return out


def dominant(cum_s_per_step: dict[str, float], profiled_step_s: float, calls: float) -> str:
    """One sentence naming the stages of a profiled step by their share of it."""
    stages = ("linearize", "discretize", "predict", "build (QP data)", "solve (QPSolver)")
    ranked = sorted(stages, key=lambda k: -cum_s_per_step.get(k, 0.0))
    shares = [f"{k} {100 * cum_s_per_step[k] / profiled_step_s:.0f} %" for k in ranked]
    model = cum_s_per_step.get("state_derivative_batch", 0.0) / profiled_step_s
    top = cum_s_per_step.get(ranked[0], 0.0) / profiled_step_s
    verdict = (
        f"{ranked[0]} dominates the step."
        if top > 0.5
        else f"No stage dominates: the step is spread over ~{calls:.0f} small calls, so it is "
        "bound by Python and numpy call overhead more than by arithmetic."
    )
    return (
        f"Largest stage: **{ranked[0]}**; in order: " + ", ".join(shares) + f". The vehicle "
        f"model evaluations inside linearize take {100 * model:.0f} % of the step. " + verdict
    )


def profile_section(x: np.ndarray, u_prev: np.ndarray, n: int, Np: int = 20) -> C.Section:
    from auvlab.paper import PaperScenario
    from auvlab.simulate import rk4_step

    sc = PaperScenario()
    ctrl = sc.controller(Np)
    ctrl.step(x[:, 0], u_prev[:, 0])
    prof = cProfile.Profile()
    prof.enable()
    for k in range(1, n + 1):
        ctrl.step(x[:, k], u_prev[:, k])
    prof.disable()
    st = pstats.Stats(prof)
    calls_per_step = st.total_calls / n
    prim_per_step = st.prim_calls / n
    total_tt = st.total_tt
    # Cumulative time of the stage functions (profiled; cProfile inflates Python-heavy code).
    # (a path fragment, the function name): robust to auvlab's modules being split or renamed.
    wanted = {
        "linearize": ("auvlab/", "linearize|exact_jacobian"),
        "discretize": ("auvlab/", "discretize"),
        "predict": ("auvlab/", "state_prediction"),
        "build (QP data)": ("auvlab/qp", "build|_build"),
        "terminal weight": ("auvlab/", "_terminal"),
        "solve (QPSolver)": ("auvlab/qp", "solve|_solve"),
        "ProxQP init/update+solve": ("auvlab/mpc/solvers/proxqp", "solve"),
        "state_derivative_batch": ("auvlab/", "state_derivative_batch"),
        "scipy.linalg.expm": ("scipy/linalg/", "expm"),
        "as_vector / as_matrix": ("auvlab/_validation", "as_*"),
    }
    stats: dict[tuple, tuple] = st.stats  # type: ignore[attr-defined]
    cum: dict[str, float] = {}
    for label, (frag, func) in wanted.items():
        # Several separate helpers (as_*): sum; alternative names of one stage, where the public
        # one may call the private one (build -> _build): the outermost, i.e. the largest.
        found = []
        for (file, _line, name), (_cc, _nc, _tt, ct, _callers) in stats.items():
            hit = name.startswith(func[:-1]) if func.endswith("*") else name in func.split("|")
            if hit and frag in file.replace("\\", "/"):
                found.append(ct)
        cum[label] = (sum(found) if func.endswith("*") else max(found)) if found else 0.0
    top = sorted(stats.items(), key=lambda kv: kv[1][2], reverse=True)[:15]
    top_rows = []
    for (file, line, name), (_cc, nc, tt, ct, _callers) in top:
        short = file.split("site-packages/")[-1].split("/main/")[-1]
        loc = f"{short}:{line}" if line else "(built-in)"
        top_rows.append([f"`{name}`", loc, f"{nc / n:.1f}", C.fmt_ms(tt / n), C.fmt_ms(ct / n)])
    stage_calls = _stage_calls(ctrl, x[:, n], u_prev[:, n], reps=50)
    # The plant, for comparison: calls per RK4 sample.
    prof2 = cProfile.Profile()
    prof2.enable()
    for k in range(50):
        rk4_step(x[:, k], u_prev[:, k + 1], sc.dt, ctrl.vehicle, sc.substeps)
    prof2.disable()
    plant_calls = pstats.Stats(prof2).total_calls / 50

    cum_rows = [[k, C.fmt_ms(v / n), f"{100 * v / total_tt:.0f} %"] for k, v in cum.items()]
    summary = dominant({k: v / n for k, v in cum.items()}, total_tt / n, calls_per_step)
    body = (
        f"cProfile of `controller(Np={Np}).step` over {n} replayed steps of the paper's loop "
        f"(profiling slows Python-heavy code, so read the shares, not the absolute times). "
        f"One step makes **{calls_per_step:.0f} function calls** ({prim_per_step:.0f} "
        f"primitive) counted by cProfile, builtins and numpy C functions included; per stage: "
        + ", ".join(f"{k} {v:.0f}" for k, v in stage_calls.items())
        + f". One RK4 plant sample (5 substeps × 4 evaluations) makes {plant_calls:.0f} calls.\n\n"
        "Cumulative time per stage (profiled):\n\n"
        + C.table(["stage / function", "ms per step", "share of step"], cum_rows)
        + "\n\n"
        + summary
        + "\n\nTop 15 functions by own time:\n\n"
        + C.table(["function", "where", "calls/step", "own ms/step", "cum ms/step"], top_rows)
    )
    data = {
        "calls_per_step": calls_per_step,
        "primitive_calls_per_step": prim_per_step,
        "stage_calls": stage_calls,
        "plant_calls_per_sample": plant_calls,
        "cumulative_s_per_step": {k: v / n for k, v in cum.items()},
        "profiled_step_s": total_tt / n,
    }
    return C.Section("profile", "Where the time goes (cProfile)", body, data)


def run(quick: bool = False) -> list[C.Section]:
    """Breakdown, scaling and profile sections (quick: 30 s loops instead of 240 s)."""
    t_final = 20.0 if quick else 240.0
    t0 = time.perf_counter()
    loops = closed_loops((10, 20, 40), t_final)
    sec_b = breakdown_section(loops)
    sec_b.seconds = time.perf_counter() - t0

    res20 = loops[20]["result"]
    from auvlab.paper import PaperScenario

    _, u_init = PaperScenario().initial_condition()
    u_prev = np.hstack([u_init[:, None], res20.u])  # u_{k-1} for step k
    n = res20.u.shape[1]
    t0 = time.perf_counter()
    times = replay((5, 10, 20, 40, 80), res20.x, u_prev, n)
    sec_s = scaling_section(times, n)
    sec_s.seconds = time.perf_counter() - t0

    t0 = time.perf_counter()
    n_prof = min(n - 1, 50 if quick else 300)
    sec_p = profile_section(res20.x, u_prev, n_prof)
    sec_p.seconds = time.perf_counter() - t0
    return [sec_b, sec_s, sec_p]


if __name__ == "__main__":
    C.run_alone(__doc__, run)
