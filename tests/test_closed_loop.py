"""Every shipped scenario with success criteria runs to its end headless and meets them."""

import json

import pytest

from attn_drake.diagrams.scenario import Criteria
from attn_drake.sims.run import simulate
from attn_drake.sims.scenario import list_scenarios, load_scenario

CLOSED_LOOP = [
    name for name, _ in list_scenarios() if load_scenario(name)[1].criteria != Criteria()
]


@pytest.mark.slow
@pytest.mark.parametrize("name", CLOSED_LOOP)
def test_scenario_meets_its_criteria(name, tmp_path):
    _, scenario = load_scenario(name)
    summary = simulate(scenario, name, tmp_path, live_meshcat=False, progress=False)
    written = json.loads((tmp_path / "summary.json").read_text())
    assert written["success"] == summary["success"]
    failed = {k: v for k, v in summary["criteria"].items() if not v}
    assert summary["success"], f"{name}: criteria not met: {failed}; phases {summary['phases']}"
    assert summary["contacts"] == 0
    assert summary["sim_time_s"] <= scenario.duration + 1e-6
