"""``auvlab paper --nc N``: the control horizon min(N, Np) for every horizon, checked, recorded."""

from __future__ import annotations

import json

import pytest

from auvlab import cli, paper
from auvlab.exceptions import ConfigurationError


def test_nc_sets_the_control_horizon_of_every_horizon_and_is_in_the_summary(tmp_path):
    out = tmp_path / "res"
    argv = ["paper", "--out", str(out), "--horizons", "5", "8", "--nc", "6", "--t-final", "1"]
    status = cli.main([*argv, "--no-progress", "--jobs", "1", "--q-reading", "literal"])
    assert status == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["horizons"]["5"]["Nc"] == 5  # capped at Np
    assert summary["horizons"]["8"]["Nc"] == 6
    routes = summary["horizons"]["8"]["qp_routes"]
    assert routes["cold_start"] == 1 and sum(routes.values()) == 4  # 1 s = 4 steps


def test_the_scenario_field_builds_controllers_with_that_control_horizon():
    sc = paper.PaperScenario(control_horizon=10)
    assert (sc.controller(80).Nc, sc.controller(5).Nc, sc.controller(80, Nc=3).Nc) == (10, 5, 3)
    assert paper.PaperScenario().controller(20).Nc == 20


@pytest.mark.parametrize("bad", ["0", "-3"])
def test_bad_nc_is_refused_naming_the_flag(bad, tmp_path, capsys):
    status = cli.main(["paper", "--out", str(tmp_path / "r"), "--nc", bad, "--no-progress"])
    assert status != 0
    assert "--nc: expected an integer >= 1" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


def test_bad_control_horizon_field_is_refused():
    with pytest.raises(ConfigurationError, match="control_horizon"):
        paper.PaperScenario(control_horizon=0)
    with pytest.raises(ConfigurationError, match="control_horizon"):
        paper.PaperScenario(control_horizon=2.5)  # type: ignore[arg-type]
