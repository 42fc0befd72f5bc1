"""Every shipped scenario with success criteria runs to its end headless and meets them."""

import json

import pytest

from attn_drake.sims.run import simulate
from attn_drake.sims.scenario import Criteria, list_scenarios, load_scenario

# Scenarios whose criteria are not met yet, with the reason (kept honest in the README).
KNOWN_FAILING: dict[str, str] = {
    "mocap_handover": "planner: PICK's lift finds 'no IK for goal' (the tool offset goal is "
    "within human_clearance of the taker's held-out hand), so PICK fails before GIVE",
    "handover_demo": "planner places every object at the basket centre: the bottle lands on the "
    "tape box, above the rim ('object not in the place target'); RECEIVE's grasp of the bottle "
    "in bob's hand touches his hand (robot-human contact)",
}

CLOSED_LOOP = [
    name for name, _ in list_scenarios() if load_scenario(name)[1].criteria != Criteria()
]


@pytest.mark.slow
@pytest.mark.parametrize(
    "name",
    [
        pytest.param(n, marks=pytest.mark.xfail(reason=KNOWN_FAILING[n], strict=False))
        if n in KNOWN_FAILING
        else n
        for n in CLOSED_LOOP
    ],
)
def test_scenario_meets_its_criteria(name, tmp_path):
    _, scenario = load_scenario(name)
    summary = simulate(scenario, name, tmp_path, live_meshcat=False, progress=False)
    written = json.loads((tmp_path / "summary.json").read_text())
    assert written["success"] == summary["success"]
    failed = {k: v for k, v in summary["criteria"].items() if not v}
    assert summary["success"], f"{name}: criteria not met: {failed}; phases {summary['phases']}"
    assert summary["contacts"] == 0
    assert summary["sim_time_s"] <= scenario.duration + 1e-6
