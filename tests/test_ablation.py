"""Ablations are scenario changes: fixed-period clocks, removed behaviours, executive knobs."""

import numpy as np
from pydrake.systems.analysis import Simulator

from attn_drake.behaviors import BEHAVIORS
from attn_drake.diagrams.build import build_diagram
from attn_drake.sims.outcome import collect_signals
from attn_drake.sims.scenario import load_scenario


def _signals(overrides, seconds=0.5):
    _, scenario = load_scenario("pick_give", overrides)
    diagram = build_diagram(scenario)
    simulator = Simulator(diagram)
    simulator.AdvanceTo(seconds)
    return diagram, collect_signals(diagram, simulator.get_context())


def test_fixed_period_one_activates_every_behaviour_every_cycle():
    _, signals = _signals(["behaviors.fixed_period_all=1"])
    for name in BEHAVIORS:
        activated = signals[f"behavior.{name}"][1:, 1]  # the first sample precedes the first cycle
        assert activated.size >= 49
        assert np.all(activated == 1.0), name


def test_attentional_clock_activates_less():
    _, signals = _signals([])
    rate = np.mean(signals["behavior.search"][1:, 1])
    assert 0.05 < rate < 0.15  # SEARCH: period 10, one activation in ten cycles


def test_a_removed_behaviour_is_absent_and_the_loop_still_runs():
    diagram, signals = _signals(["behaviors.enabled=[search, track, pick, place, give, receive]"])
    assert not diagram.HasSubsystemNamed("behavior_avoid")
    assert "behavior.avoid" not in signals
    assert np.max(signals["executive"][:, 0]) >= 1  # the executive still started PICK


def test_executive_knobs_are_scenario_fields():
    _, scenario = load_scenario(
        "pick_give", ["attention.executive.k_new_old=5", "attention.executive.repeat_activations=7"]
    )
    assert scenario.attention.executive.k_new_old == 5
    assert scenario.attention.executive.repeat_activations == 7
