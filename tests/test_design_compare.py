"""auvlab compare and auvlab montecarlo: the writer with stubbed references, the draws."""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import os

import numpy as np
import pytest

from auvlab.cli import main
from auvlab.design import LQRController, PIController
from auvlab.design import montecarlo as mc
from auvlab.design.compare import run_comparison, write_comparison
from auvlab.design.metrics import step_metrics
from auvlab.design.montecarlo import (
    ADDED_MASS,
    DRAG,
    MonteCarloResult,
    draw_mismatch,
    mismatched_vehicle,
    run_monte_carlo,
    write_monte_carlo,
)
from auvlab.disturbances import current_plant
from auvlab.exceptions import ConfigurationError
from auvlab.paper import PaperScenario, summarize
from auvlab.simulate import simulate_closed_loop
from auvlab.vehicles.npsauv import NPSAUV

SLOW = pytest.mark.skipif(
    not os.environ.get("AUVLAB_SLOW"), reason="minutes of closed loops: AUVLAB_SLOW=1"
)


class _Hold:
    """A stand-in for the nonlinear MPC: holds its input."""

    def __init__(self, sc):
        self.dt, self.vehicle = sc.dt, sc.vehicle()

    def step(self, x, u_prev):
        return u_prev, None


def _broken(sc):
    raise RuntimeError("no solver")


def test_writer_with_stubbed_references(tmp_path):
    comp = run_comparison(
        t_final=5.0,
        jobs=1,
        controllers={"pi": PIController.from_scenario, "nmpc": _Hold,
                     "lqr_clipped": LQRController.from_scenario, "broken": _broken},
        references={"time_optimal": lambda sc: {"time_optimal_s": 42.5}},
    )  # fmt: skip
    out = tmp_path / "cmp"
    written = write_comparison(comp, out)
    assert all(p.exists() for p in written)
    data = json.loads((out / "comparison.json").read_text())
    assert data["time_optimal_s"] == 42.5
    assert list(data["controllers"]) == ["pi", "nmpc", "lqr_clipped", "broken"]
    e = data["controllers"]["pi"]
    for key in ("settling_time_s", "overshoot_pct", "final_speed", "step_ms_median",
                "step_ms_max"):  # fmt: skip
        assert key in e
    assert set(e["violations"]) == {"n_bounds", "n_rate", "delta_s_bounds", "delta_s_rate",
                                    "pitch_bounds_rad", "depth_max_m"}  # fmt: skip
    assert e["settling_time_s"] is None  # 5 s is not enough to settle
    assert e["step_ms_median"] > 0
    # the held input never moves: the stand-in's speed decays from 0.5 m/s only by the pitch
    assert data["controllers"]["nmpc"]["violations"]["n_rate"] == 0.0
    assert "RuntimeError: no solver" in data["controllers"]["broken"]["error"]
    rows = list(csv.DictReader((out / "comparison.csv").open()))
    assert [r["controller"] for r in rows] == ["pi", "nmpc", "lqr_clipped", "broken"]
    assert float(rows[0]["time_optimal_s"]) == 42.5
    for stem in ("speed", "pitch", "stern_plane", "propeller", "depth"):
        assert (out / f"compare_{stem}.png").stat().st_size > 1000
    assert "not available: RuntimeError" in comp.table()
    # the folder is an auvlab result: a second run replaces it
    write_comparison(comp, out)


def test_settling_uses_the_band_of_the_paper_summary_and_the_time_optimal_limit():
    """settling_time_s is measured in the band T* is (1 % of 1 m/s), not 1 % of the 0.5 m/s step."""
    sc = PaperScenario()
    comp = run_comparison(sc, t_final=160.0, jobs=1,
                          controllers={"paper_np40": lambda s: s.controller(40)},
                          references={})  # fmt: skip
    res = comp.results["paper_np40"]
    by_summary = summarize(res, sc)["settling_time"]
    got = comp.entries["paper_np40"]["settling_time_s"]
    assert by_summary is not None and got is not None
    # summarize takes the first sample after the last one outside, compare interpolates
    assert by_summary - sc.dt <= got <= by_summary
    # and the band of the step (0.005 m/s) would settle measurably later
    tighter = step_metrics(res.t, res.state("u"), y0=sc.u_initial, ref=sc.speed_ref)
    assert tighter.settling_time > got + 1.0


def test_compare_cli_refuses_bad_options(capsys):
    assert main(["compare", "--out", "x", "--t-final", "-1"]) == 2
    assert "--t-final" in capsys.readouterr().err
    assert main(["montecarlo", "--out", "x", "--runs", "0"]) == 2
    assert "--runs" in capsys.readouterr().err


def test_draws_are_seeded_and_within_the_ranges():
    a = draw_mismatch(np.random.default_rng([3, 7]))
    b = draw_mismatch(np.random.default_rng([3, 7]))
    assert a == b
    assert a != draw_mismatch(np.random.default_rng([3, 8]))
    assert set(a["added_mass"]) == set(ADDED_MASS) and set(a["drag"]) == set(DRAG)
    assert 0.0 <= math.hypot(*a["current"][:2]) <= 0.2 and a["current"][2] == 0.0
    veh = mismatched_vehicle(a)
    base = NPSAUV("mss")
    assert veh.variant == "mss"
    for name, f in {**a["added_mass"], **a["drag"]}.items():
        assert getattr(veh, name) == pytest.approx(f * getattr(base, name))
    with pytest.raises(ConfigurationError, match="rng"):
        draw_mismatch(0)


def test_monte_carlo_is_reproducible_and_independent_of_the_jobs(tmp_path):
    kw = {"runs": 2, "controllers": ("lqr_clipped",), "t_final": 5.0, "seed": 4}
    one = run_monte_carlo(jobs=1, **kw)
    two = run_monte_carlo(jobs=2, **kw)
    strip = [{k: v for k, v in r.items() if k != "wall_s"} for r in one.records]
    assert strip == [{k: v for k, v in r.items() if k != "wall_s"} for r in two.records]
    s = one.summary()["lqr_clipped"]
    assert s["runs"] == 2 and s["hard_violation_fraction"] == 0.0
    written = write_monte_carlo(one, tmp_path / "mc")
    data = json.loads(written[0].read_text())
    assert data["runs"] == 2 and len(data["records"]) == 2
    assert "lqr_clipped" in one.table()


def test_summary_counts_violations_and_percentiles():
    sc = PaperScenario()
    ok = dict.fromkeys(("n_bounds", "n_rate", "delta_s_bounds", "delta_s_rate",
                        "pitch_bounds_rad", "depth_max_m"), 0.0)  # fmt: skip
    recs = []
    for i, (settle, viol) in enumerate([(40.0, {}), (50.0, {"n_rate": 0.5}),
                                        (None, {"depth_max_m": 0.2}), (60.0, {})]):  # fmt: skip
        recs.append({"controller": "c", "run": i, "settling_time_s": settle,
                     "overshoot_pct": float(i), "final_speed": 1.0,
                     "violations": {**ok, **viol}, "stopped": "", "current": [0, 0]})  # fmt: skip
    s = MonteCarloResult(sc, 0, 4, tuple(recs), controllers=("c",)).summary()["c"]
    assert s["hard_violation_fraction"] == 0.25
    assert s["any_violation_fraction"] == 0.5
    assert s["settled_fraction"] == 0.75
    assert s["settling_time_s"]["p50"] == 50.0
    assert s["overshoot_pct"]["p50"] == 1.5


def test_monte_carlo_rejects_unknown_controllers():
    with pytest.raises(ConfigurationError, match="controllers"):
        run_monte_carlo(runs=1, controllers=("nope",))


@SLOW
def test_monte_carlo_on_a_local_dask_cluster():
    kw = {"runs": 2, "controllers": ("pi",), "t_final": 5.0, "seed": 1}
    a = run_monte_carlo(jobs=2, dask="local", **kw)
    b = run_monte_carlo(jobs=1, **kw)
    assert a.backend.startswith("dask")
    assert [r["final_speed"] for r in a.records] == [r["final_speed"] for r in b.records]


@SLOW
def test_compare_end_to_end(tmp_path):
    out = tmp_path / "cmp"
    assert main(["compare", "--out", str(out), "--no-progress"]) == 0
    data = json.loads((out / "comparison.json").read_text())
    names = {"paper_mpc_np40", "tuned_mpc", "ltv_mpc", "nmpc", "pi", "lqr_clipped",
             "unconstrained_clipped"}  # fmt: skip
    assert set(data["controllers"]) == names
    for name, e in data["controllers"].items():
        assert "error" not in e, (name, e)
        assert e["final_speed"] is not None and math.isfinite(e["final_speed"])
        assert all(v is not None and math.isfinite(v) for v in e["violations"].values())
    assert set(data["controllers"]["nmpc"]["statuses"]) == {"solved"}
    tuned = data["controllers"]["tuned_mpc"]
    assert tuned["overshoot_pct"] <= 1.0
    for name in ("pi", "lqr_clipped", "unconstrained_clipped"):
        other = data["controllers"][name]["settling_time_s"]
        assert other is None or tuned["settling_time_s"] < other
    assert data["time_optimal_s"] is not None and data["time_optimal_s"] > 0


def test_parts_of_a_study_merge_into_the_whole():
    kw = {"controllers": ("lqr_clipped",), "t_final": 5.0, "seed": 4, "jobs": 1}
    whole = run_monte_carlo(runs=2, **kw)
    parts = [run_monte_carlo(runs=1, first_run=k, **kw) for k in (1, 0)]
    merged = MonteCarloResult.merge(parts)
    assert merged.runs == 2
    strip = [{k: v for k, v in r.items() if k != "wall_s"} for r in merged.records]
    assert strip == [{k: v for k, v in r.items() if k != "wall_s"} for r in whole.records]
    with pytest.raises(ConfigurationError, match="more than one part"):
        MonteCarloResult.merge([parts[0], parts[0]])


def test_monte_carlo_settles_in_the_band_of_compare():
    """A run's settling_time_s is in 1 % of 1 m/s (as compare, summarize and T*), the tighter
    1 % of the step is kept beside it."""
    sc = dataclasses.replace(PaperScenario(), t_final=150.0)
    rec = mc._one_run(sc, "pi", 2, 0, 1)
    draw = draw_mismatch(np.random.default_rng([0, 2]))
    plant = current_plant(draw["current"], mismatched_vehicle(draw))
    x0, u0 = sc.initial_condition()
    res = simulate_closed_loop(PIController.from_scenario(sc), x0, u0, sc.t_final, plant=plant)
    by_summary = summarize(res, sc)["settling_time"]
    assert by_summary is not None and rec["settling_time_step_band_s"] is not None
    assert by_summary - sc.dt <= rec["settling_time_s"] <= by_summary
    assert rec["settling_time_step_band_s"] > rec["settling_time_s"]
    assert mc.settle_band(sc) == pytest.approx(0.02)


def test_the_nmpc_is_built_once_per_process_and_reset_before_each_run(monkeypatch):
    built, resets = [], []

    class Fake:
        def __init__(self, sc):
            built.append(sc)

        def reset(self):
            resets.append(1)

    monkeypatch.setitem(mc.CONTROLLERS, "nmpc", Fake)
    monkeypatch.setattr(mc, "_BUILT", {})
    sc = PaperScenario()
    a, b = mc._controller("nmpc", sc), mc._controller("nmpc", sc)
    assert a is b and len(built) == 1 and len(resets) == 2
    assert mc._controller("nmpc", dataclasses.replace(sc, t_final=10.0)) is not a
    assert isinstance(mc._controller("pi", sc), PIController)  # the others: one per run


@SLOW
def test_a_reused_nmpc_runs_as_a_fresh_one(monkeypatch):
    monkeypatch.setattr(mc, "_BUILT", {})
    sc = dataclasses.replace(PaperScenario(), t_final=3.0)
    first, again = (mc._one_run(sc, "nmpc", 3, 0, 1) for _ in range(2))
    mc._BUILT.clear()
    fresh = mc._one_run(sc, "nmpc", 3, 0, 1)
    for key in first.keys() - {"wall_s"}:
        assert first[key] == again[key] == fresh[key], key
