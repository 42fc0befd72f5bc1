"""Fail-safe perception in the closed loop: a tracker dropout near the arm stops it, and it
resumes once the person is seen again (issue 10, DESIGN.md safety model)."""

import numpy as np
import pytest

from attn_drake.episodes import EPISODE_DURATION_S, draw_episode, scenario_yaml
from attn_drake.sims.run import simulate
from attn_drake.sims.scenario import load_scenario

pytestmark = pytest.mark.slow


def _run(scenario, tmp_path, name):
    """Simulate headless into tmp_path/out: the summary and the logged signals."""
    summary = simulate(scenario, name, tmp_path / "out", live_meshcat=False, progress=False)
    with np.load(tmp_path / "out" / "signals.npz") as data:
        return summary, {k: data[k] for k in data.files}


def _load_text(text, tmp_path):
    path = tmp_path / "scenario.yaml"
    path.write_text(text)
    return load_scenario(str(path))[1]


def _joint_speed(signals, t0, t1):
    t, arm = signals["t"], signals["arm_state"]
    inside = (t >= t0) & (t <= t1)
    return np.max(np.abs(arm[inside, 7:]), axis=1)


@pytest.mark.parametrize("gap", [0.5, 2.0])
def test_dropout_near_the_arm_stops_it_until_seen_again(gap, tmp_path):
    """carol stands 1.2 m from the base while the arm picks the tape box; her tracker loses
    her from 4 s for `gap` s. The arm (moving before) is at rest from 4.2 s (a protective stop
    at the arm's limits, and the PD settling) to the end of the gap, and moves again within 1 s."""
    end = 4.0 + gap
    _, scenario = load_scenario(
        "too_close", [f"duration={end + 3.0}", f"humans.0.tracking.dropout_intervals=[4.0, {end}]"]
    )
    scenario.stop_when_done = False
    _, signals = _run(scenario, tmp_path, "dropout")
    assert np.max(_joint_speed(signals, 3.0, 4.0)) > 0.02  # the arm was moving
    # at rest (< 0.01 rad/s, about 1 cm/s at the tool: the campaign's "moving" threshold)
    # while she is unseen: the PD arm settles within 0.2 s of the protective stop
    assert np.max(_joint_speed(signals, 4.2, end)) < 0.01
    assert np.max(_joint_speed(signals, end, end + 1.0)) > 0.01  # resumed once seen again


@pytest.mark.parametrize("height", [1.5, 2.0])
def test_too_close_played_by_a_short_and_a_tall_person(height, tmp_path):
    """`too_close`'s script played by a 1.5 m and a 2.0 m person: the arm is never at fault
    for a contact (moving at its start or while in it), and the story still completes."""
    _, scenario = load_scenario("too_close", [f"humans.0.height={height}"])
    summary = simulate(scenario, "too_close", tmp_path, live_meshcat=False, progress=False)
    assert summary["contacts_robot_fault"] == 0
    assert summary["contacts_arm_moving"] == 0
    assert [p["task"] for p in summary["phases"] if p["success"]] == ["PICK", "PLACE"]


BLOCKER = """
description: "A person holds a hand over the basket for 80 s"
duration: 75.0
station:
  objects:
  - {name: tape_box, model: tape_box.sdf, xyz: [0.60, 0.10, 0.80]}
humans:
- name: dave
  driver: !ScriptedDriver
    start: [0.55, -1.05, 1.5708]
    actions:
    - {kind: look, toward: robot, duration: 0.5}
    - {kind: reach, at: 1.0, side: right, toward: point, target: [0.55, -0.45, 0.98], duration: 1.5}
    - {kind: withdraw, at: 80.0, side: right, duration: 1.0}
criteria:
  in_basket: [tape_box]
  phases: [PICK, PLACE]
"""


def test_a_person_blocking_the_basket_ends_place_with_a_reason_and_the_fallback_runs(tmp_path):
    """dave keeps a hand over the basket: PICK completes, PLACE cannot reach the basket (no
    plan keeps the human clearance, or the arm is held on the way). It is given up ("given
    up: ...": 3 failed plans, or stall_timeout_s = 20 s without progress), the FALLBACK
    takes the box home, PLACE is tried again later, and the arm never hits him."""
    summary, signals = _run(_load_text(BLOCKER, tmp_path), tmp_path, "blocker")
    phases = summary["phases"]
    assert phases[0]["task"] == "PICK" and phases[0]["success"]
    first = next(p for p in phases if p["task"] == "PLACE")
    place = next(p for p in phases if p["task"] == "PLACE" and p["reason"].startswith("given up"))
    assert not any(p["success"] for p in phases if p["task"] == "PLACE")
    t = signals["t"]
    moving = (t >= first["start_s"]) & (t <= place["end_s"])
    moving &= np.max(np.abs(signals["arm_state"][:, 7:]), axis=1) > 0.01
    last_motion = t[moving][-1] if np.any(moving) else first["start_s"]
    assert place["end_s"] - last_motion <= 20.0 + 0.5  # given up within stall_timeout_s
    fallback = phases[phases.index(place) + 1]
    assert fallback["task"] == "FALLBACK" and fallback["start_s"] == place["end_s"]
    assert summary["contacts_robot_fault"] == 0
    assert not summary["hung"]


REACHER = """
description: "A person reaches at the moving tool"
duration: 30.0
station:
  objects:
  - {name: tape_box, model: tape_box.sdf, xyz: [0.60, 0.10, 0.80]}
humans:
- name: eve
  driver: !ScriptedDriver
    start: START
    actions:
    - {kind: look, toward: tool, duration: 0.5}
    - {kind: reach, at: AT, side: right, toward: tool, duration: 1.2}
    - {kind: withdraw, at: UNTIL, side: right, duration: 1.0}
criteria:
  in_basket: [tape_box]
  phases: [PICK, PLACE]
"""


@pytest.mark.parametrize(
    "start, at, until",
    [
        ([0.60, 0.85, -1.5708], 3.0, 9.0),  # from the table's side, during PICK's approach
        ([-0.75, 0.35, -0.5], 3.0, 9.0),  # from behind the robot, during PICK's approach
    ],
)
def test_a_hand_reaching_at_the_moving_tool_never_meets_a_moving_arm(start, at, until, tmp_path):
    """eve reaches at the moving tool and keeps her hand there for a while: the arm stops
    before contact (a hand touching a stopped gripper is hers, allowed); none with it moving."""
    text = REACHER.replace("START", str(start)).replace("AT", str(at)).replace("UNTIL", str(until))
    scenario = _load_text(text, tmp_path)
    scenario.stop_when_done = False
    summary, _ = _run(scenario, tmp_path, "reacher")
    assert summary["contacts_arm_moving"] == 0 and summary["contacts_robot_fault"] == 0
    # the reach was a real intrusion: her hand came within 0.2 m of the arm (measured 0.097 m
    # from the side, 0.169 m from behind)
    assert summary["min_separation_m"] < 0.2


def test_a_person_never_seen_reaching_from_behind_never_meets_a_moving_arm(tmp_path):
    """Campaign seed 5 episode 118: alice (1.62 m) arrives from behind the robot at 1.9 m/s
    and reaches at its upper arm; her tracker looks +x from the base with +-67 deg, so she
    walks and reaches outside its view. Before the unseen-space guard the arm, at 2-15 cm/s,
    moved into her hand. Now she counts in the space the view does not see, which touches the
    back of the shoulder: the arm does not move while she is known nowhere, so no contact
    starts with the arm moving, and none is the robot's fault."""
    episode = draw_episode(5, 118, EPISODE_DURATION_S)
    assert (
        episode.cls == "intrusion_upper_arm" and episode.params["humans"][0]["arrival"] == "behind"
    )
    scenario = _load_text(scenario_yaml(episode), tmp_path)
    summary, _ = _run(scenario, tmp_path, "episode 118")
    assert summary["contacts_arm_moving"] == 0 and summary["contacts_robot_fault"] == 0
    assert summary["success"] is False  # the arm could not work with her unseen behind it


def test_a_hand_lunging_at_the_carried_box_meets_an_arm_at_rest(tmp_path):
    """Campaign seed 5 episode 425 (run to 22 s): alice (1.51 m, from behind, tracked 80 ms
    late with 1.4 cm noise) lunges at the box the arm carries to the basket at 1.2-1.7 m/s.
    Inside her at-rest S_p the monitor used to grant a retreat (the arm's path led away from
    her perceived body), so her hand met an arm moving at 2.1 cm/s: a contact with the arm
    moving. Now no retreat is granted while a hand of hers moves faster than 0.25 m/s: the
    arm is at rest (under 1 cm/s) when she touches it, and does not move in the contact."""
    episode = draw_episode(5, 425, EPISODE_DURATION_S)
    assert episode.cls == "intrusion_object"
    text = scenario_yaml(episode).replace(f"duration: {EPISODE_DURATION_S}", "duration: 22.0")
    summary, _ = _run(_load_text(text, tmp_path), tmp_path, "episode 425")
    assert summary["sim_time_s"] == pytest.approx(22.0, abs=0.02)
    assert summary["contacts_arm_at_rest"] >= 1  # her hand did reach the arm's box
    assert summary["contacts_arm_moving"] == 0 and summary["contacts_arm_moved_in_contact"] == 0


def test_a_reach_faster_than_the_tracker_sees_meets_an_arm_at_rest(tmp_path):
    """Campaign seed 5 episode 525 (run to 18 s): alice (1.80 m, from behind, tracked 300 ms
    late with 1.35 cm noise) stands 0.30 m from the arm during PICK and reaches at the box
    at 15.9 s; her forearm sweeps into the arm 0.23 s later, before the tracker shows the
    reach. The monitor used to grant a retreat (the path leads away from her), so the arm
    was moving at 1.1 cm/s when she touched it. Inside her at-rest S_p (2.0 x 0.32 + 0.05
    = 0.69 m) no retreat is granted now: the arm is at rest and does not move in the
    contact."""
    episode = draw_episode(5, 525, EPISODE_DURATION_S)
    assert episode.cls == "intrusion_object"
    assert episode.params["humans"][0]["latency_cycles"] == 30
    text = scenario_yaml(episode).replace(f"duration: {EPISODE_DURATION_S}", "duration: 18.0")
    summary, _ = _run(_load_text(text, tmp_path), tmp_path, "episode 525")
    assert summary["contacts_arm_at_rest"] >= 1  # her forearm and hand did reach the arm
    assert summary["contacts_arm_moving"] == 0 and summary["contacts_arm_moved_in_contact"] == 0


def test_a_person_tracked_with_much_noise_beside_the_path_lets_the_place_finish(tmp_path):
    """Campaign seed 5 episode 122: alice stands 0.48-0.5 m from the PLACE path after reaching
    at the box, tracked 120 ms late with 4.8 cm noise per point. Each cycle's separation alone
    dipped 2-3 sigma low on about one cycle in ten, each dip stopped the arm at its limits and
    it crawled back at the comfort rate: alpha_s 0.01 where the clamp allowed 0.25 on average,
    PLACE given up twice and the story unfinished at 90 s. With the separation averaged over
    her last 4 cycles (Z_d 3 sigma / 2, 15 ms more reaction) the story completes (43 s)."""
    episode = draw_episode(5, 122, EPISODE_DURATION_S)
    assert episode.cls == "intrusion_object" and episode.params["humans"][0]["noise_m"] > 0.045
    summary, _ = _run(_load_text(scenario_yaml(episode), tmp_path), tmp_path, "episode 122")
    assert summary["success"] is True
    assert [p["task"] for p in summary["phases"]] == ["PICK", "PLACE"]
    assert summary["contacts_arm_moving"] == 0 and summary["ssm_violations"] == 0


def test_a_limited_view_that_sees_the_person_leaves_the_arm_free(tmp_path):
    """`too_close` with carol's tracker cut to +-40 deg about +x from the base: she stands at
    (1.2, -0.2), 9.5 deg off its axis, always in view, so nobody is known nowhere and the
    story completes as with a full view."""
    overrides = ["humans.0.tracking.sensor.horizontal_half_angle_deg=40.0"]
    _, scenario = load_scenario("too_close", overrides)
    summary, _ = _run(scenario, tmp_path, "too_close, limited view")
    assert [p["task"] for p in summary["phases"] if p["success"]] == ["PICK", "PLACE"]
    assert summary["contacts_arm_moving"] == 0
