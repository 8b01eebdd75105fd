"""Randomized short closed loops of the paper's controller: hard limits and step-info consistency.

Each case is one seed of a stored list; ``sample_case(seed)`` draws, from
``np.random.default_rng([BASE_SEED, seed])``, a start inside the envelope below, a horizon and a
number of steps. ``run_case(seed)`` runs one loop through :func:`auvlab.simulate_closed_loop` (RK4
plant); ``run_cases(seeds)`` runs a chunk of them side by side, each through its own controller,
with the RK4 plants of all the cases in one batched evaluation per stage (48 states for the cost
of eight single-point evaluations; the same moves as ``run_case`` to round-off, tested). At every
step the test checks, independently of the controller's own bookkeeping:

- the applied input: 0 ≤ n ≤ 1800 RPM, |δs| ≤ 30°, |Δn| ≤ 10 RPM, |Δδs| ≤ 1° (to 1e-7), the other
  planes unchanged, everything finite;
- the step info: ``success`` ⇔ no fallback ⇔ (status "solved" and a finite cost), fallbacks are
  "shifted_plan" (the new input is the previous plan's next input) or "hold";
- for a solved step, the plan itself: its inputs and moves within the Table 2 limits, the slack
  equal to the largest excess of the predicted pitch/depth over their bounds, the reported
  ``max_violation`` equal to the violation measured here from the plan and the slack, and the
  reported cost equal to eq. (15) evaluated here on the plan (plus the slack penalty).

Envelope (SI, radians): u ∈ [0, 2] m/s, θ ∈ [−25°, 25°], z ∈ [5, 15] m, v ∈ ±0.1 m/s,
w ∈ ±0.2 m/s, φ ∈ ±5°, p, r ∈ ±0.05 rad/s, q ∈ ±0.1 rad/s, ψ ∈ ±180°, x ∈ [0, 100] m,
y ∈ ±10 m; u_{−1}: n ∈ [0, 1800] RPM, δs ∈ ±30° (each on a bound with probability 0.1 per side),
other planes 0; Np ∈ {3, …, 30} (Nc = Np); 8 to 12 steps of Δt = 0.25 s.

The default run uses the first ``DEFAULT_LOOPS`` seeds. ``AUVLAB_ROBUST_FULL=1`` (or the pytest
option ``--robust-full``, registered in ``tests/conftest.py``; ``make test-robust``) runs all
``FULL_LOOPS``.
Reproduce one case with ``run_case(seed)``.
"""

from __future__ import annotations

import math
import os
from collections import Counter
from dataclasses import dataclass

import numpy as np
import pytest

from auvlab._fast import FastModel
from auvlab.conventions import INPUTS, STATES
from auvlab.model import trim
from auvlab.mpc import MPCController, StepInfo
from auvlab.simulate import SINGULAR_PITCH, ClosedLoopResult, _rk4_plant, simulate_closed_loop
from auvlab.vehicles import NPSAUV

BASE_SEED = 20160907
FULL_LOOPS = 1000
DEFAULT_LOOPS = 48
CHUNK = 48
SEEDS = tuple(range(FULL_LOOPS))
"""The stored seed list: case ``i`` uses ``np.random.default_rng([BASE_SEED, SEEDS[i]])``."""

DT = 0.25
N, DS = INPUTS.index("n"), INPUTS.index("delta_s")
OTHER_PLANES = [INPUTS.index(name) for name in ("delta_r", "delta_bp", "delta_bs")]
THETA, Z = STATES.index("theta"), STATES.index("z")
D30, D1 = math.radians(30.0), math.radians(1.0)
N_MAX, N_RATE = 1800.0, 40.0 * DT  # RPM, RPM per step
PENALTY = 1e5
TOL = 1e-7
Q_PAPER = {"u": 400.0, "v": 100.0, "w": 10.0, "p": 1.0, "q": 400.0, "r": 500.0, "theta": 400.0}
R_PAPER = {"n": 0.01, "delta_s": 0.1 * (180.0 / math.pi) ** 2}
X_REF = trim(speed=1.0, depth=10.0)[0]
VEHICLE = NPSAUV()
"""One vehicle for every controller: its fast model is fitted once (a fifth of a construction)."""


def full_run(config: pytest.Config | None = None) -> bool:
    """True when the full seed list is requested (option or environment variable)."""
    if config is not None and config.getoption("--robust-full", default=False):
        return True
    return os.environ.get("AUVLAB_ROBUST_FULL", "") == "1"


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    if "seed_chunk" in metafunc.fixturenames:
        n = FULL_LOOPS if full_run(metafunc.config) else DEFAULT_LOOPS
        chunks = [SEEDS[i : i + CHUNK] for i in range(0, n, CHUNK)]
        ids = [f"seeds{c[0]}-{c[-1]}" for c in chunks]
        metafunc.parametrize("seed_chunk", chunks, ids=ids)


# ---------------------------------------------------------------------------------------------
# Cases
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Case:
    seed: int
    Np: int
    n_steps: int
    x0: np.ndarray
    u_prev: np.ndarray


def _on_bounds(rng: np.random.Generator, lo: float, hi: float) -> float:
    r = rng.uniform()
    return lo if r < 0.1 else hi if r < 0.2 else float(rng.uniform(lo, hi))


def sample_case(seed: int) -> Case:
    """Draw one start, horizon and length from the documented envelope."""
    rng = np.random.default_rng([BASE_SEED, seed])
    Np = int(rng.integers(3, 31))
    n_steps = int(rng.integers(8, 13))
    x = np.zeros(len(STATES))
    d = math.radians
    for name, lo, hi in (
        ("x", 0.0, 100.0),
        ("y", -10.0, 10.0),
        ("z", 5.0, 15.0),
        ("phi", -d(5.0), d(5.0)),
        ("theta", -d(25.0), d(25.0)),
        ("psi", -math.pi, math.pi),
        ("u", 0.0, 2.0),
        ("v", -0.1, 0.1),
        ("w", -0.2, 0.2),
        ("p", -0.05, 0.05),
        ("q", -0.1, 0.1),
        ("r", -0.05, 0.05),
    ):
        x[STATES.index(name)] = rng.uniform(lo, hi)
    u = np.zeros(len(INPUTS))
    u[N] = _on_bounds(rng, 0.0, N_MAX)
    u[DS] = _on_bounds(rng, -D30, D30)
    return Case(seed, Np, n_steps, x, u)


def paper_controller(Np: int, **kw: object) -> MPCController:
    """The paper's controller (Table 2 limits, soft pitch/depth bounds)."""
    return MPCController(
        VEHICLE,
        inputs=("n", "delta_s"),
        Np=Np,
        dt=DT,
        Q=Q_PAPER,
        R=R_PAPER,
        x_ref=X_REF,
        input_bounds={"n": (0.0, N_MAX), "delta_s": (-D30, D30)},
        rate_bounds_per_s={"n": 40.0, "delta_s": math.radians(4.0)},
        state_bounds={"theta": (-D30, D30), "z": (None, 11.0)},
        penalty=PENALTY,
        **kw,
    )


_CONTROLLERS: dict[tuple[int, int], MPCController] = {}


def controller_for(Np: int, copy: int = 0) -> MPCController:
    """Controller number ``copy`` of horizon ``Np``, reused across cases and reset before each."""
    if (Np, copy) not in _CONTROLLERS:
        _CONTROLLERS[Np, copy] = paper_controller(Np)
    mpc = _CONTROLLERS[Np, copy]
    mpc.reset()
    return mpc


def run_case(seed: int) -> tuple[Case, ClosedLoopResult]:
    """Run case ``seed`` (simulate_closed_loop runs it with one BLAS thread)."""
    case = sample_case(seed)
    res = simulate_closed_loop(controller_for(case.Np), case.x0, case.u_prev, case.n_steps * DT)
    return case, res


def run_cases(seeds: tuple[int, ...]) -> list[tuple[Case, ClosedLoopResult]]:
    """The loops of ``seeds`` side by side: :func:`run_case`'s steps, the plants batched.

    Sample k of every case still running: each controller steps from its own state, then one
    RK4 step (simulate's, 5 substeps) advances all of them, its stages evaluated by
    ``FastModel.f_batch`` on the stacked states instead of the single-point form.
    """
    cases = [sample_case(s) for s in seeds]
    copies: Counter[int] = Counter()
    ctrls = []
    for c in cases:
        ctrls.append(controller_for(c.Np, copies[c.Np]))  # a case of its own per controller
        copies[c.Np] += 1
    f = FastModel.of(ctrls[0].vehicle).f_batch
    xs = [np.full((len(STATES), c.n_steps + 1), np.nan) for c in cases]
    us = [np.full((len(INPUTS), c.n_steps), np.nan) for c in cases]
    infos: list[list[StepInfo]] = [[] for _ in cases]
    for x, c in zip(xs, cases, strict=True):
        x[:, 0] = c.x0
    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(max(c.n_steps for c in cases)):
            live = [i for i, c in enumerate(cases) if k < c.n_steps]
            for i in live:
                u_prev = us[i][:, k - 1] if k else cases[i].u_prev
                u_k, info = ctrls[i].step(xs[i][:, k], u_prev)
                us[i][:, k] = u_k
                infos[i].append(info)
            X = np.stack([xs[i][:, k] for i in live], axis=1)
            U = np.stack([us[i][:, k] for i in live], axis=1)
            X = _rk4_plant(lambda _, X, U: f(X, U), 0.0, X, U, DT, 5)
            ok = np.all(np.isfinite(X), axis=0) & (np.abs(X[THETA]) <= SINGULAR_PITCH)
            assert ok.all(), f"seeds {[seeds[i] for i in live]}: state problem at step {k + 1}"
            for j, i in enumerate(live):
                xs[i][:, k + 1] = X[:, j]
    return [
        (c, ClosedLoopResult(t=DT * np.arange(c.n_steps + 1), x=x, u=u, dt=DT, info=tuple(i)))
        for c, x, u, i in zip(cases, xs, us, infos, strict=True)
    ]


# ---------------------------------------------------------------------------------------------
# Independent checks
# ---------------------------------------------------------------------------------------------


def plan_measurements(info: StepInfo, u_prev: np.ndarray) -> dict[str, float]:
    """Violation, slack need and cost of the plan in ``info``, computed from scratch."""
    U = info.planned_inputs  # rows n, delta_s
    X = info.predicted_states
    # one slack per soft output (z, θ in state order), each a fraction of its bound 11 m, 30°
    s_z, s_th = info.slacks if info.slacks else (0.0, 0.0)
    moves = np.diff(np.hstack([u_prev[[N, DS]][:, None], U]), axis=1)
    theta, z = X[THETA], X[Z]
    input_viol = max(
        0.0,
        float(np.max(U[0] - N_MAX)),
        float(np.max(-U[0])),
        float(np.max(np.abs(U[1]) - D30)),
        float(np.max(np.abs(moves[0]) - N_RATE)),
        float(np.max(np.abs(moves[1]) - D1)),
    )
    excess_th = max(0.0, float(np.max(theta - D30)), float(np.max(-D30 - theta)))
    excess_z = max(0.0, float(np.max(z - 11.0)))
    need = (excess_z / 11.0, excess_th / D30)  # the slack each output needs
    state_viol = max(0.0, excess_z - 11.0 * s_z, excess_th - D30 * s_th)
    err = X - X_REF[:, None]
    cost = sum(w * float(err[STATES.index(k)] @ err[STATES.index(k)]) for k, w in Q_PAPER.items())
    cost += R_PAPER["n"] * float(moves[0] @ moves[0])
    cost += R_PAPER["delta_s"] * float(moves[1] @ moves[1])
    for sj in (s_z, s_th):
        cost += PENALTY * sj + 0.5 * sj * sj  # exact penalty + the builder's ½·1·s² regularizer
    return {
        "violation": max(input_viol, state_viol),
        "input_violation": input_viol,
        "need": need,
        "cost": cost,
    }


def check_loop(case: Case, res: ClosedLoopResult) -> list[str]:
    """Every problem found in one loop, as messages naming the seed, horizon and step."""
    problems: list[str] = []

    def bad(k: int, what: str) -> None:
        problems.append(f"seed {case.seed} (Np={case.Np}) step {k}: {what}")

    if len(res.info) != case.n_steps or res.u.shape != (len(INPUTS), case.n_steps):
        bad(-1, f"expected {case.n_steps} steps, got {len(res.info)} infos, u {res.u.shape}")
        return problems
    if not np.all(np.isfinite(res.x)) or not np.all(np.isfinite(res.u)):
        bad(-1, "non-finite state or input in the trajectory")
    u_prev = case.u_prev
    prev_info: StepInfo | None = None
    for k, info in enumerate(res.info):
        u = res.u[:, k]
        dn, dd = u[N] - u_prev[N], u[DS] - u_prev[DS]
        if not (-TOL <= u[N] <= N_MAX + TOL) or abs(u[DS]) > D30 + TOL:
            bad(k, f"input outside its bounds: n = {u[N]!r}, delta_s = {u[DS]!r}")
        if abs(dn) > N_RATE + TOL or abs(dd) > D1 + TOL:
            bad(k, f"rate limit broken: dn = {dn!r} RPM, d delta_s = {dd!r} rad")
        if np.any(u[OTHER_PLANES] != u_prev[OTHER_PLANES]):
            bad(k, "an uncontrolled plane moved")
        # --- step info: types, shapes and the success/fallback logic ------------------------
        if info.predicted_states.shape != (len(STATES), case.Np):
            bad(k, f"predicted_states shape {info.predicted_states.shape}")
            continue
        if info.planned_inputs.shape != (2, case.Np):
            bad(k, f"planned_inputs shape {info.planned_inputs.shape}")
            continue
        if not (
            np.all(np.isfinite(info.predicted_states)) and np.isfinite(info.planned_inputs).all()
        ):
            bad(k, "non-finite plan")
        if not np.allclose(info.planned_inputs[:, 0], u[[N, DS]], rtol=0, atol=1e-12):
            bad(k, f"first planned input {info.planned_inputs[:, 0]} != applied {u[[N, DS]]}")
        if info.success != (info.fallback is None):
            bad(k, f"success = {info.success} but fallback = {info.fallback!r}")
        if info.success and (info.status != "solved" or not np.isfinite(info.cost)):
            bad(k, f"success with status {info.status!r}, cost {info.cost}")
        if not info.success:
            if info.status == "solved" or not (np.isnan(info.cost) and np.isnan(info.slack)):
                bad(k, f"failure with status {info.status!r}, cost {info.cost}")
            if info.fallback not in ("shifted_plan", "hold"):
                bad(k, f"unknown fallback {info.fallback!r}")
            elif info.fallback == "hold" and not np.array_equal(u, u_prev):
                bad(k, f"'hold' applied {u[[N, DS]]}, previous {u_prev[[N, DS]]}")
            elif info.fallback == "shifted_plan":
                if prev_info is None or prev_info.planned_inputs.shape[1] < 2:
                    bad(k, "'shifted_plan' without a previous plan")
                elif not np.allclose(u[[N, DS]], prev_info.planned_inputs[:, 1], atol=1e-9):
                    bad(k, f"'shifted_plan' applied {u[[N, DS]]}, plan had "
                        f"{prev_info.planned_inputs[:, 1]}")  # fmt: skip
        if info.terminal != "Q" or set(info.timings) < {"linearize", "qp", "total"}:
            bad(k, f"terminal {info.terminal!r}, timings {sorted(info.timings)}")
        # --- a solved step: the plan measured from scratch ----------------------------------
        m = plan_measurements(info, u_prev)
        if m["input_violation"] > 1e-6:
            bad(k, f"plan breaks an input/rate limit by {m['input_violation']:.3g}")
        if info.success:
            if not isinstance(info.iterations, int) or info.iterations < 0:
                bad(k, f"iterations {info.iterations!r}")
            if len(info.slacks) != 2 or info.slack != max(info.slacks):
                bad(k, f"slacks {info.slacks!r} (slack {info.slack!r}): expected one per output")
            elif any(
                sj < 0 or abs(sj - nj) > TOL for sj, nj in zip(info.slacks, m["need"], strict=True)
            ):
                bad(k, f"slacks {info.slacks!r} but the plan needs {m['need']!r}")
            if abs(info.max_violation - m["violation"]) > TOL or info.max_violation > 1e-6:
                bad(k, f"reported violation {info.max_violation!r}, measured {m['violation']!r}")
            # The objective is evaluated at the raw solver output, whose slack may be a round-off
            # below zero (bounded by max_violation); that moves the penalty term by ρ·|s|.
            tol_cost = 1e-7 * max(1.0, abs(m["cost"])) + PENALTY * max(info.max_violation, TOL)
            if abs(info.cost - m["cost"]) > tol_cost:
                bad(k, f"reported cost {info.cost!r}, eq. (15) on the plan {m['cost']!r}")
        prev_info = info
        u_prev = u
    return problems


# ---------------------------------------------------------------------------------------------
# Tests
# ---------------------------------------------------------------------------------------------


def test_seed_list_is_stored_and_cases_cover_the_envelope():
    cases = [sample_case(s) for s in SEEDS[:200]]
    assert len(set(SEEDS)) == FULL_LOOPS >= 1000
    assert sample_case(3).x0.tolist() == sample_case(3).x0.tolist()
    Nps = {c.Np for c in cases}
    assert min(Nps) == 3 and max(Nps) == 30
    assert {c.n_steps for c in cases} == set(range(8, 13))
    speeds = np.array([c.x0[STATES.index("u")] for c in cases])
    pitch = np.array([c.x0[THETA] for c in cases])
    depth = np.array([c.x0[Z] for c in cases])
    assert speeds.min() < 0.05 and speeds.max() > 1.95
    assert np.rad2deg(np.abs(pitch).max()) > 24.0 and np.rad2deg(np.abs(pitch).max()) <= 25.0
    assert depth.min() < 5.1 and depth.max() > 14.9
    n_prev = np.array([c.u_prev[N] for c in cases])
    assert np.any(n_prev == 0.0) and np.any(n_prev == N_MAX)


def test_check_loop_catches_a_broken_rate_limit():
    """The checker itself can fail: a doctored trajectory with a 20 RPM move is reported."""
    case, res = run_case(SEEDS[0])
    assert check_loop(case, res) == []
    u = res.u.copy()
    u[N, 3] = u[N, 2] + 2 * N_RATE if u[N, 2] < N_MAX / 2 else u[N, 2] - 2 * N_RATE
    doctored = ClosedLoopResult(t=res.t, x=res.x, u=u, dt=res.dt, info=res.info)
    problems = check_loop(case, doctored)
    assert any("rate limit broken" in p for p in problems)
    assert any("first planned input" in p for p in problems)


def test_side_by_side_loops_are_simulate_closed_loop_to_round_off():
    """run_cases (the batched plants) applies run_case's moves on cases with shared horizons."""
    seeds = (0, 1, 2, 3, 5, 8, 13, 21)  # Np 4, 9, 8, 17, 15, 8, 9, 11: two cases at 8 and at 9
    assert len({sample_case(s).Np for s in seeds}) < len(seeds)
    for (case, fast), seed in zip(run_cases(seeds), seeds, strict=True):
        _, plain = run_case(seed)
        assert case.seed == seed
        assert [i.qp_route for i in fast.info] == [i.qp_route for i in plain.info]
        assert [i.fallback for i in fast.info] == [i.fallback for i in plain.info]
        np.testing.assert_allclose(fast.u[N], plain.u[N], rtol=0, atol=1e-8 * N_RATE)
        np.testing.assert_allclose(fast.u[DS], plain.u[DS], rtol=0, atol=1e-8 * D1)
        np.testing.assert_allclose(fast.x, plain.x, rtol=0, atol=1e-10)


def test_random_closed_loops(seed_chunk):
    problems: list[str] = []
    for case, res in run_cases(seed_chunk):
        problems += check_loop(case, res)
    assert not problems, "\n".join(problems[:20])
