"""Exercise 11's answer key: the design check, the horizon rule, the specification's claims.

The closed loops themselves are graded in ``tests/test_exercises.py`` (the reference design full
marks, each wrong design of ``exercises/ex11_design/mutants`` losing its criterion); the slow
test here (``make test-slow``) checks that the single-criterion mutants lose exactly that one.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

from auvlab.exceptions import ConfigurationError
from auvlab.grading.keys import ex11
from auvlab.model import trim
from auvlab.paper import PaperScenario


def _good(**changes):
    d = ex11.design()
    d.update(changes)
    return d


@pytest.mark.parametrize(
    ("value", "needle"),
    [
        pytest.param([80, 10], "design: expected a dict", id="not a dict"),
        pytest.param(_good(Nq=3), "unknown key(s) ['Nq']", id="unknown key"),
        pytest.param({"Np": 80, "Nc": 10, "Q": {"u": 1.0}}, "missing key(s) ['R']", id="no R"),
        pytest.param(_good(Np=80.0), "design['Np']: expected an integer >= 1", id="float Np"),
        pytest.param(_good(Nc=0), "design['Nc']: expected an integer >= 1", id="Nc 0"),
        pytest.param(_good(Nc=81), "expected 1 <= Nc <= Np = 80, got 81", id="Nc > Np"),
        pytest.param(_good(Q={"speed": 1.0}), "unknown name 'speed'", id="bad state"),
        pytest.param(_good(Q={"u": -1.0}), "expected a finite weight >= 0", id="negative"),
        pytest.param(_good(Q={"u": math.nan}), "expected a finite weight >= 0", id="nan"),
        pytest.param(_good(Q={"u": "400"}), "expected a number, got '400'", id="string"),
        pytest.param(_good(R={"n": 0.01}), "['delta_s'] has none", id="move unweighted"),
        pytest.param(_good(R={"n": 0.01, "delta_r": 1.0}), "unknown name 'delta_r'", id="input"),
        pytest.param(_good(P="DARE"), "design['P']: expected one of ['Q', 'lqr', 'dare']", id="P"),
    ],
)
def test_check_design_names_what_is_wrong(value, needle):
    with pytest.raises(ConfigurationError) as err:
        ex11.check_design(value)
    assert needle in str(err.value)


def test_check_design_normalizes_and_defaults_P():
    d = ex11.design()
    del d["P"]
    d["Np"] = np.int64(80)
    out = ex11.check_design(d)
    assert out["P"] == "Q" and type(out["Np"]) is int and out["Np"] == 80
    assert ex11.compute_size(out) == (2 * out["Nc"], 80)


def test_controller_carries_the_design_and_table_2():
    mpc = ex11.controller(_good(Np=30, Nc=4))
    assert (mpc.Np, mpc.Nc, mpc.dt, mpc.inputs) == (30, 4, 0.25, ("n", "delta_s"))
    # one step from the paper's start: the moves respect the per-sample rate limits
    x0, u0 = PaperScenario().initial_condition()
    u, info = mpc.step(x0, u0)
    assert info.success
    assert abs(u[4] - u0[4]) <= 10.0 + 1e-9
    assert abs(u[1] - u0[1]) <= math.radians(1.0) + 1e-12


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        ((1500.0, 796.0, 40.0, 0.25), 71),  # 704 RPM at 10 RPM per sample: 70.4 -> 71
        ((796.0, 1500.0, 40.0, 0.25), 71),  # symmetric
        ((1400.0, 800.0, 40.0, 0.25), 60),  # exactly 60 samples, no extra one
        ((800.0, 800.0, 40.0, 0.25), 0),
        ((1.0, 0.0, 3.0, 0.1), 4),  # 0.3 per sample: 3.33 -> 4 (0.1 * 3 is not exact)
    ],
)
def test_unwind_samples_counts_whole_samples(args, expected):
    got = ex11.unwind_samples(*args)
    assert got == expected and type(got) is int
    n_peak, n_final, rate, dt = args
    # the defining property, checked independently: N samples cover it, N - 1 do not
    assert got * rate * dt >= abs(n_peak - n_final) - 1e-9
    assert got == 0 or (got - 1) * rate * dt < abs(n_peak - n_final)


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        ((1500.0, 796.0, 0.0, 0.25), "rate_per_s: expected a number > 0"),
        ((1500.0, 796.0, 40.0, -0.25), "dt: expected a number > 0"),
        ((math.inf, 796.0, 40.0, 0.25), "n_peak: expected a finite number"),
        (("1500", 796.0, 40.0, 0.25), "n_peak: expected a finite number"),
    ],
)
def test_unwind_samples_rejects_bad_input(args, needle):
    with pytest.raises(ConfigurationError, match=r".*") as err:
        ex11.unwind_samples(*args)
    assert needle in str(err.value)


def test_the_reference_design_follows_its_own_rule():
    """Np covers the propeller's way back from the paper's peak to the trim for 1 m/s."""
    _, u_trim = trim(speed=1.0, depth=10.0)
    d = ex11.design()
    assert d["Np"] >= ex11.unwind_samples(1500.0, u_trim[4], 40.0, 0.25)
    moves, horizon = ex11.compute_size(d)
    assert moves <= ex11.SPEC.max_move_variables and horizon <= ex11.SPEC.max_horizon


def test_evaluate_is_run_once_per_design_and_returns_copies(monkeypatch):
    calls = []
    real = ex11.simulate_closed_loop

    def counting(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(ex11, "simulate_closed_loop", counting)
    ex11._evaluate.cache_clear()
    d = _good(Np=12, Nc=2)
    first = ex11.evaluate(d, t_final=2.0)
    first.violations["n_rate"] = 99.0
    again = ex11.evaluate(dict(reversed(list(d.items()))), t_final=2.0)  # same design, reordered
    assert len(calls) == 1
    assert again.violations["n_rate"] != 99.0
    assert again.settling_time_s is None and again.finite  # 2 s is far too short to settle
    ex11._evaluate.cache_clear()


@pytest.mark.slow
@pytest.mark.skipif(
    not os.environ.get("AUVLAB_SLOW"), reason="grades three closed loops (~25 s): make test-slow"
)
def test_single_criterion_mutants_lose_exactly_their_criterion():
    """Partial credit: each of these wrong designs misses one criterion and keeps the others."""
    from auvlab.grading import find_exercise
    from auvlab.grading.runner import GradingJob, grade_many

    ex = find_exercise("ex11")
    single = {"short_horizon": "test_overshoot", "longest_horizon": "test_settling_time",
              "many_moves": "test_compute_budget"}  # fmt: skip
    mutants = [m for m in ex.mutants() if m.name in single]
    reports = grade_many([GradingJob(ex, m.path, label=m.name, trusted=True) for m in mutants])
    for m, report in zip(mutants, reports, strict=True):
        failed = {t.name for t in report.tests if t.status != "passed"}
        assert failed == {single[m.name]}, (m.name, report.table())
