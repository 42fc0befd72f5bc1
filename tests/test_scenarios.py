"""Every shipped scenario loads, validates, builds and simulates for 0.1 s; Meshcat shows it."""

import pytest
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import Simulator

from attn_drake.diagrams.build import build_diagram
from attn_drake.sims.scenario import DEFAULT_SCENARIO, list_scenarios, load_scenario
from attn_drake.systems.hud import HUD_PATH

NAMES = [name for name, _ in list_scenarios()]


def test_default_scenario_is_shipped():
    assert DEFAULT_SCENARIO in NAMES


@pytest.fixture(scope="module")
def meshcat():
    return Meshcat()


@pytest.mark.parametrize("name", NAMES)
def test_scenario_simulates_briefly(name, meshcat):
    """With a Meshcat, as `simulate` builds it (the interactive driver needs one)."""
    _, scenario = load_scenario(name)
    simulator = Simulator(build_diagram(scenario, meshcat=meshcat))
    simulator.AdvanceTo(0.1)
    assert simulator.get_context().get_time() == pytest.approx(0.1)


def test_meshcat_has_the_workcell():
    meshcat = Meshcat()  # a fresh one: nothing left from other scenarios
    _, scenario = load_scenario(DEFAULT_SCENARIO)
    simulator = Simulator(build_diagram(scenario, meshcat=meshcat))
    simulator.AdvanceTo(0.05)
    prefix = "/drake/visualizer"
    for path in ("lwr4/lwr_link_1", "lwr4/lwr_link_7", "gripper", "table", "basket"):
        assert meshcat.HasPath(f"{prefix}/{path}"), path
    for obj in scenario.station.objects:
        assert meshcat.HasPath(f"{prefix}/{obj.name}"), obj.name
    for human in scenario.humans:
        assert meshcat.HasPath(f"{prefix}/{human.name}"), human.name
    assert meshcat.HasPath(HUD_PATH)
