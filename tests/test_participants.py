"""Simulated participants (attn_drake/participants.py) and their driver (systems/participant.py):
seeded traits, the reactive policy's timing worked out by hand, smooth tremor."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from attn_drake import participants as pm
from attn_drake.human import INTENT_NONE, INTENT_TAKE, HumanModel

DT = 0.01


def run_policy(traits, draws, robot_holds, i_hold=lambda t: (), releases=lambda t: 1, until=60.0):
    """Steps the policy every 10 ms with the observations the functions give."""
    protocol, memory = pm.Protocol(), pm.Memory()
    for k in range(1, round(until / DT) + 1):
        t = k * DT
        obs = pm.Observation(t, robot_holds(t), i_hold(t), releases(t))
        memory = pm.step(traits, protocol, draws, memory, obs)
    return memory


def events(memory, name):
    return [t for t, e in memory.log if e == name]


def test_traits_are_seeded_per_participant_and_in_their_ranges():
    assert pm.draw_traits(0, 3) == pm.draw_traits(0, 3)
    assert pm.draw_traits(0, 3) != pm.draw_traits(0, 4)
    assert pm.draw_traits(0, 3) != pm.draw_traits(1, 3)
    drawn = [pm.draw_traits(0, k) for k in range(200)]
    for t in drawn:
        t.validate()
        assert 1.5 <= t.height <= 1.95 and 0.9 <= t.walk_speed <= 1.4
        assert 6.0 <= t.patience_s <= 15.0 and 0.0 < t.reaction_median_s < 2.0
    median = np.median([t.reaction_median_s for t in drawn])
    assert median == pytest.approx(0.5, abs=0.05)  # lognormal around 0.5 s
    assert 5 <= sum(t.side == "left" for t in drawn) <= 40  # ~10 % left-handed
    a, b = pm.draw_trial(drawn[0], 1), pm.draw_trial(drawn[0], 2)
    assert a == pm.draw_trial(drawn[0], 1) and a.reactions != b.reactions


def test_a_later_presentation_is_answered_later_by_the_reaction_time():
    traits = pm.Traits(gaze_lapse_rate_hz=0.0)
    draws = pm.draw_trial(traits, seed=5)
    # the robot places its first object at 1 s (releases 1): arrival 1.01 + delay, walk in
    walk = pm.walk_time(pm.Protocol(), traits, draws)
    arrive = 1.0 + DT + draws.arrival_delay_s + walk
    assert arrive < 20.0
    takes = []
    for present in (20.0, 30.0):
        memory = run_policy(traits, draws, lambda t, p=present: t >= p - 1e-9, until=35.0)
        takes.append(events(memory, "take")[:1])  # (a retry follows once patience runs out)
    # the first reaction used is the take's: at = the first step seeing it + reactions[0]
    assert takes[0] == [pytest.approx(20.0 + draws.reactions[0], abs=1e-6)]
    assert takes[1] == [pytest.approx(30.0 + draws.reactions[0], abs=1e-6)]
    assert takes[1][0] - takes[0][0] == pytest.approx(10.0, abs=1e-6)


def test_patience_running_out_withdraws_and_retries():
    traits = pm.Traits(patience_s=6.0, retry_pause_s=2.0, gaze_lapse_rate_hz=0.0)
    draws = pm.draw_trial(traits, seed=1)
    memory = run_policy(traits, draws, lambda t: t >= 20.0, until=50.0)  # never handed over
    take1 = 20.0 + draws.reactions[0]
    withdraw1 = take1 + 1.0 + 6.0  # the hand out (1 s) then the patience
    retry = withdraw1 + 1.0 + 2.0 + draws.reactions[1]  # back in (1 s), pause, reaction
    takes = events(memory, "take")
    withdraws = events(memory, "patience: withdraw the take")
    # each decision waits for the next 10 ms step: the withdraw and the end of the pause
    assert takes[:2] == [pytest.approx(take1, abs=1e-6), pytest.approx(retry + 0.01, abs=0.011)]
    assert withdraws[0] == pytest.approx(withdraw1, abs=0.011)
    assert len(takes) == len(withdraws) + 1 or len(takes) == len(withdraws)
    assert memory.attempts == len(takes)


def test_the_story_take_keep_give_back_leave():
    traits = pm.Traits(hold_s=3.0, gaze_lapse_rate_hz=0.0)
    draws = pm.draw_trial(traits, seed=2)
    r = draws.reactions
    take = 20.0 + r[0]
    got, gone = 25.0, 40.0  # the cube is in my hand from 25 s; the robot takes it at 40 s
    memory = run_policy(
        traits, draws,
        robot_holds=lambda t: 20.0 <= t < got or t >= gone,
        i_hold=lambda t: ("cube",) if got <= t < gone else (),
        until=60.0,
    )  # fmt: skip
    assert events(memory, "take") == [pytest.approx(take, abs=1e-6)]
    assert events(memory, "withdraw with the object") == [pytest.approx(got + r[1], abs=1e-6)]
    # holding from got + r1; 3 s later the robot's gripper is free: offer after a reaction
    offer = got + r[1] + 3.0 + r[2]
    assert events(memory, "offer") == [pytest.approx(offer, abs=0.011)]
    assert events(memory, "withdraw and leave") == [pytest.approx(gone + r[3], abs=1e-6)]
    assert memory.mode == pm.LEAVING
    kinds = [a.kind for a in memory.actions]
    assert kinds == ["walk", "look", "take", "withdraw", "offer", "withdraw", "leave"]


def test_tremor_is_smooth_and_bounded_and_lapses_turn_the_head():
    traits = pm.Traits(tremor_m=0.005, tremor_hz=0.5, gaze_lapse_rate_hz=0.05)
    draws = pm.draw_trial(traits, seed=3)
    t = np.arange(0.0, 60.0, DT)
    x = np.array([pm.tremor(traits, draws, s)[0] for s in t])
    assert np.abs(x).max() <= 2 * 0.005 + 1e-12  # sum of 3 unit sines / 1.5
    assert np.abs(x).max() > 0.002
    step = np.abs(np.diff(x)).max()  # peak speed <= A/1.5 * 2 pi f (0.3+0.5+0.7) = 0.016 m/s
    assert step / DT <= 0.005 / 1.5 * 2 * math.pi * 0.5 * 3.0 + 1e-9
    assert np.corrcoef(x[:-1], x[1:])[0, 1] > 0.99  # not white noise
    start = draws.lapses[0]
    assert pm.lapse_weight(traits, draws, start - 0.01) == 0.0
    assert pm.lapse_weight(traits, draws, start + pm.LOOK_BLEND_S + 0.01) == 1.0
    assert pm.lapse_weight(traits, draws, start + traits.gaze_lapse_s + 2 * pm.LOOK_BLEND_S) == 0


def test_driver_holds_the_hand_out_a_reaction_after_the_robot_presents():
    from attn_drake.systems.participant import ParticipantHuman

    traits = pm.Traits(gaze_lapse_rate_hz=0.0)
    protocol = pm.Protocol(start=[1.3, 0.0, math.pi], stand=[1.3, 0.0, math.pi],
                           arrive_after_places=0)  # fmt: skip
    config = pm.ParticipantDriver(traits=traits, protocol=protocol)
    driver = ParticipantHuman("p", HumanModel(traits.height, traits.body_mass), config, seed=4)
    simulator = Simulator(driver)
    context = simulator.get_mutable_context()
    port = driver.GetInputPort("held_by")
    port.FixValue(context, {"cube": None})
    simulator.AdvanceTo(1.0)
    state = driver.GetOutputPort("human_state").Eval(context)
    assert state.intents["right"] == INTENT_NONE
    port.FixValue(context, {"cube": "robot"})  # the robot presents at 1 s
    draws = pm.draw_trial(traits, 4)
    simulator.AdvanceTo(1.0 + draws.reactions[0] + 0.02)
    assert driver.GetOutputPort("human_state").Eval(context).intents["right"] == INTENT_TAKE
    memory = driver.memory(context)
    assert memory.mode == pm.TAKING
    assert events(memory, "take") == [pytest.approx(1.01 + draws.reactions[0], abs=1e-6)]


def test_patience_waits_for_a_robot_that_is_coming():
    """The tool closing in 3 cm a second on the hand keeps the participant waiting; once it
    stops (at 30 s, 0.3 m away), the patience runs out `patience_s` after its last progress."""
    traits = pm.Traits(patience_s=6.0, gaze_lapse_rate_hz=0.0)
    draws = pm.draw_trial(traits, seed=1)
    protocol, memory = pm.Protocol(), pm.Memory()
    for k in range(1, 5001):
        t = k * DT
        d = 0.9 - 0.03 * (min(t, 30.0) - 10.0) if t > 10.0 else None
        obs = pm.Observation(t, t >= 5.0, (), 1, d)
        memory = pm.step(traits, protocol, draws, memory, obs)
    withdraws = events(memory, "patience: withdraw the take")
    # progress is counted per 2 cm, i.e. every 2/3 s at 3 cm/s: the last one came in
    # [29.33, 30] s, the withdraw 6 s later (not 6 s after the hand went out, at ~12 s)
    assert withdraws and 35.33 - 0.011 <= withdraws[0] <= 36.0 + 0.011
