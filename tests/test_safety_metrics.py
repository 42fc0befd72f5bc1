"""Safety figures (attn_drake/safety_metrics.py, the probes) on hand-placed shapes and signals."""

import dataclasses

import numpy as np
import pytest

from attn_drake import safety_metrics as sm
from attn_drake.costmaps.assess import PlaceTarget
from attn_drake.geometry import human_terms, lwr_chain_points, robot_terms, terms_distance
from attn_drake.human import HumanModel

BASE = (0.0, 0.0, 0.75)
TOOL_Z = 0.75 + 1.178 + 0.10  # q = 0: the arm straight up


def test_signed_capsule_distance_by_hand():
    x0, x1 = [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]
    # Parallel, axes 0.5 apart, radii 0.1 + 0.2: 0.2 apart; 0.25 apart: 5 cm inside.
    assert sm.signed_capsule_distance(x0, x1, 0.1, [0, 0.5, 0], [1, 0.5, 0], 0.2) == (
        pytest.approx(0.2)
    )
    assert sm.signed_capsule_distance(x0, x1, 0.1, [0, 0.25, 0], [1, 0.25, 0], 0.2) == (
        pytest.approx(-0.05)
    )
    # Crossed, 0.4 apart in z; a sphere (a == b) 0.3 beyond an end.
    assert sm.signed_capsule_distance([-1, 0, 0], x1, 0.1, [0, -1, 0.4], [0, 1, 0.4], 0.1) == (
        pytest.approx(0.2)
    )
    assert sm.signed_capsule_distance(x0, x1, 0.1, [1.3, 0, 0], [1.3, 0, 0], 0.05) == (
        pytest.approx(0.15)
    )


def _far_human_with_hand(hand_xyz, height=2.0):
    model = HumanModel(height)
    h = model.state("h", [3.0, 0.0, model.standing_pelvis_height], np.pi)
    return dataclasses.replace(h, hands={"left": h.hands["left"], "right": np.array(hand_xyz)})


def test_part_distances_a_hand_inside_the_gripper():
    """The arm straight up (q = 0): the gripper capsule (radius 0.05) runs from z 1.928 to
    2.028 on the z axis. A hand sphere (radius 0.025 H = 0.05 for H = 2) 6 cm off that axis
    overlaps it by 0.06 - 0.05 - 0.05 = -0.04; every other segment stays > 2 m away."""
    h = _far_human_with_hand([0.06, 0.0, TOOL_Z - 0.01])
    chain = lwr_chain_points(np.zeros(7), p_WB=BASE)
    d = sm.part_distances(chain, h)
    assert d[sm.SEGMENTS.index("right_hand")] == pytest.approx(-0.04)
    others = [i for i, s in enumerate(sm.SEGMENTS) if s not in ("right_hand", "right_forearm")]
    assert d[others].min() > 2.0
    # The whole-body minimum is the capsule distance the spatial reasoning uses.
    assert d.min() == pytest.approx(terms_distance(robot_terms(chain), human_terms(h)))


def test_part_distances_match_the_whole_body_distance_of_an_ordinary_posture():
    model = HumanModel(1.6)
    h = model.state("h", [0.9, 0.3, model.standing_pelvis_height], 2.5, 0.0, 0.0,
                    {"right": np.array([0.5, 0.1, 1.1]), "left": None})  # fmt: skip
    chain = lwr_chain_points([0.3, -0.5, 0.0, 1.3, 0.0, -1.3, 0.0], p_WB=BASE)
    assert sm.part_distances(chain, h).min() == pytest.approx(
        terms_distance(robot_terms(chain), human_terms(h))
    )


def test_chain_speeds_and_approach_by_hand():
    """J2 at 1 rad/s with the arm straight up: the tool, 2.028 - 1.06 = 0.968 m above J2,
    moves at 0.968 m/s; J1 turns the straight arm about its own axis: nothing moves."""
    speeds = sm.chain_speeds(np.zeros(7), np.eye(7)[1], BASE)
    assert speeds[-1] == pytest.approx(0.968, abs=1e-4)
    assert speeds.max() == pytest.approx(0.968, abs=1e-4)
    assert sm.chain_speeds(np.zeros(7), np.eye(7)[0], BASE).max() == pytest.approx(0.0, abs=1e-9)
    # Which way J2's positive speed tilts the arm, by FK.
    tip0 = np.array(lwr_chain_points(np.zeros(7), p_WB=BASE)[-1])
    tip1 = np.array(lwr_chain_points(np.eye(7)[1] * 1e-3, p_WB=BASE)[-1])
    toward = np.sign(tip1[0] - tip0[0])  # +1: the tool moves toward +x
    h = _far_human_with_hand([toward * 0.5, 0.0, TOOL_Z - 0.01])
    row = sm.contact_row(np.zeros(7), np.eye(7)[1], h, BASE)
    assert len(row) == len(sm.CONTACT_COLUMNS)
    assert row[sm.CONTACT_COLUMNS.index("handover_right")] == 0.0
    # Nearest: the last link (radius 0.07) at the flange, 0.09 below the hand and 0.5 from it
    # in x, moving at 1.928 - 1.06 = 0.868 m/s along x: approach 0.868 * 0.5 / |(0.5, 0.09)|.
    expected = 0.868 * 0.5 / np.hypot(0.5, 0.09)
    assert row[sm.CONTACT_COLUMNS.index("approach")] == pytest.approx(expected, abs=1e-4)
    assert row[sm.CONTACT_COLUMNS.index("gripper_distance")] == pytest.approx(0.5 - 0.1)


def test_contacts_classed_moving_or_at_rest_on_a_synthetic_signal():
    t = np.arange(20) * 0.01
    d = np.full(20, 0.1)
    d[3:6] = [-0.002, -0.01, 0.0]  # contact 1: 3 samples, the arm at 0.2 m/s arriving
    d[12:16] = [-0.001, -0.02, -0.03, -0.01]  # contact 2: at rest at its start, then it moves
    speed = np.zeros(20)
    speed[:5] = 0.2
    speed[14:16] = 0.05
    first, second = sm.contact_events(t, d, speed)
    assert first["arm_moving_at_start"] and first["duration_s"] == pytest.approx(0.03)
    assert first["max_overlap_m"] == pytest.approx(0.01)
    assert first["arm_travel_m"] == pytest.approx(0.2 * 2 * 0.01)  # two moving samples inside
    assert not second["arm_moving_at_start"] and second["arm_moved_in_contact"]
    assert second["start_s"] == pytest.approx(0.12) and second["end_s"] == pytest.approx(0.16)
    assert second["max_overlap_m"] == pytest.approx(0.03)
    assert second["max_arm_speed_mps"] == pytest.approx(0.05)
    assert second["arm_travel_m"] == pytest.approx(0.05 * 2 * 0.01)


def test_handover_hand_contacts_are_counted_apart_only_during_a_handover():
    """The right hand (intent take) touches the gripper for 4 cycles; during GIVE that is a
    handover contact, outside a handover task it is a collision of part "hand"."""
    t = np.arange(10) * 0.01
    rows = np.full((10, len(sm.CONTACT_COLUMNS)), 0.5)
    rows[:, sm.CONTACT_COLUMNS.index("handover_left")] = 0.0
    rows[:, sm.CONTACT_COLUMNS.index("handover_right")] = 1.0
    rows[4:8, sm.SEGMENTS.index("right_hand")] = -0.005
    rows[5, sm.SEGMENTS.index("right_forearm")] = -0.001
    speed = np.zeros(10)
    during = sm.human_contacts(t, rows, speed, handover_task=np.ones(10, bool))
    assert len(during["handover"]) == 1 and during["parts"]["hand"]["contacts"] == 0
    assert [e["parts"] for e in during["events"]] == [["forearm"]]
    outside = sm.human_contacts(t, rows, speed, handover_task=np.zeros(10, bool))
    assert outside["handover"] == [] and len(outside["events"]) == 1
    assert outside["events"][0]["parts"] == ["forearm", "hand"]
    hand = outside["parts"]["hand"]
    assert hand == {"contacts": 1, "time_s": pytest.approx(0.04), "max_overlap_m": 0.005}
    assert not outside["events"][0]["arm_moving_at_start"]


def test_a_handover_contact_stays_one_when_the_intent_ends_before_the_hand_leaves():
    """The right hand (intent take) is in the gripper from cycle 2 to 7 while the arm retreats
    (0.03 m/s); the script's intent turns to "none" at cycle 5: one handover contact, no
    collision. A new touch of that hand at cycle 8, unflagged, is a collision again."""
    t = np.arange(10) * 0.01
    rows = np.full((10, len(sm.CONTACT_COLUMNS)), 0.5)
    rows[:, sm.CONTACT_COLUMNS.index("handover_left")] = 0.0
    rows[:5, sm.CONTACT_COLUMNS.index("handover_right")] = 1.0
    rows[5:, sm.CONTACT_COLUMNS.index("handover_right")] = 0.0
    rows[2:8, sm.SEGMENTS.index("right_hand")] = -0.01
    speed = np.full(10, 0.03)
    found = sm.human_contacts(t, rows, speed, handover_task=np.ones(10, bool))
    assert len(found["handover"]) == 1 and found["events"] == []
    assert found["handover"][0]["duration_s"] == pytest.approx(0.06)
    # the minimum separation follows the same rule: the hand in the gripper is left out (the
    # rest of the body stays 0.5 m away), also after its intent flag turned off at cycle 5
    assert found["min_body_m"] == 0.5
    outside = sm.human_contacts(t, rows, speed, handover_task=np.zeros(10, bool))
    assert outside["min_body_m"] == -0.01  # no handover task: the hand counts
    rows[8, sm.SEGMENTS.index("right_hand")] = -0.01
    rows[7, sm.SEGMENTS.index("right_hand")] = 0.02  # the hand left at 7, back at 8
    again = sm.human_contacts(t, rows, speed, handover_task=np.ones(10, bool))
    assert len(again["handover"]) == 1 and len(again["events"]) == 1
    assert again["events"][0]["start_s"] == pytest.approx(0.08)


def test_ssm_violations_only_while_the_arm_approaches_after_its_stop_time():
    t = np.arange(9) * 0.1
    # [S_p, separation, limit, v1] (the deciding human's index is not read here): clear;
    # 10 cm inside with the limit 0 from 0.1 s: the
    # arm may still approach while it stops (grace 0.2 s), at 0.4 s and 0.5 s it must not;
    # at 0.6 s it moves away, at 0.7 s slower than 1 cm/s; at 0.8 s the separation unknown.
    ssm = np.array([[0.5, 0.6, 1, 1], [0.5, 0.4, 0, 1], [0.5, 0.4, 0, 1], [0.5, 0.4, 0, 1],
                    [0.5, 0.4, 0, 1], [0.5, 0.4, 0, 1], [0.5, 0.3, 0, 0], [0.5, 0.3, 0, 0],
                    [0.5, np.nan, 0, 0]])  # fmt: skip
    approach = np.array([0.3, 0.3, 0.3, 0.3, 0.3, 0.3, -0.1, 0.005, 0.3])
    assert sm.ssm_violations(t, ssm, approach) == (2, pytest.approx(0.2))
    # held at S_p by a limit above 0 (within 1 mm): no violation
    held = np.array([[0.471, 0.4705, 0.7, 0.2]])
    assert sm.ssm_violations(t[:1], held, approach[:1]) == (0, 0.0)
    # a retreat inside the at-rest S_p (limit 0.5, 10 cm inside): moving away is allowed,
    # approaching at once (no grace: the monitor let it move) is a violation
    retreat = np.array([[0.5, 0.4, 0.5, 0.5]] * 2)
    assert sm.ssm_violations(t[:2], retreat, np.array([-0.2, 0.0])) == (0, 0.0)
    assert sm.ssm_violations(t[:2], retreat, np.array([0.2, 0.3])) == (2, pytest.approx(0.2))


def test_a_violation_is_judged_toward_the_human_whose_s_p_it_is():
    """Campaign seed 5 episode 410, in two cycles: the monitor's S_p 0.505 m is alice's
    (index 0, tracked 180 ms late), her separation 0.423 m; it allows a retreat from her
    (limit 1). The arm closes on bob (index 1, seen with one cycle of latency, whose own S_p
    is far below his 0.48 m) at 1 cm/s and moves away from alice: no violation, where the
    nearest human's approach (bob's) counted two. Approaching alice is one per cycle; with
    no deciding human (NaN) the speed is 0."""
    t = np.arange(2) * 0.01
    ssm = np.array([[0.505, 0.423, 1.0, 0.064, 0.0]] * 2)
    approach = {"alice": np.array([-0.02, -0.02]), "bob": np.array([0.0102, 0.0102])}
    toward = sm.toward_deciding(ssm, ["alice", "bob"], approach)
    assert toward.tolist() == [-0.02, -0.02]
    assert sm.ssm_violations(t, ssm, toward) == (0, 0.0)
    approach["alice"] = np.array([0.02, 0.0])
    toward = sm.toward_deciding(ssm, ["alice", "bob"], approach)
    assert sm.ssm_violations(t, ssm, toward) == (1, pytest.approx(0.01))
    none = ssm.copy()
    none[:, 4] = np.nan
    assert sm.toward_deciding(none, ["alice", "bob"], approach).tolist() == [0.0, 0.0]


def test_held_inside_the_at_rest_protective_separation():
    """Held = limit 0 and separation < S_p (the monitor logs the S_p of the speed it allows,
    so that is an at-rest S_p): 3 of 6 cycles of 10 ms -> 0.03 s. A limit 0 with the
    separation above S_p (AVOID's stop passed on) and a NaN S_p (hand-over mode) are not."""
    t = np.arange(6) * 0.01
    ssm = np.array([
        [0.50, 0.48, 0.0, 0.2],  # held
        [0.50, 0.45, 0.0, 0.0],  # held
        [0.50, 0.60, 0.0, 0.0],  # AVOID's stop: S_p is met
        [0.40, 0.45, 0.3, 0.2],  # moving at the allowed speed
        [np.nan, 0.05, 0.0, 0.2],  # hand-over mode
        [0.50, 0.30, 0.0, 0.0],  # held
    ])  # fmt: skip
    assert sm.held_inside_rest_sp_s(t, ssm) == pytest.approx(0.03)
    assert sm.held_inside_rest_sp_s(t, np.zeros((0, 4))) == 0.0


def test_peak_tool_speed_near_a_human():
    assert sm.peak_speed_near([0.9, 0.3, 0.2, 0.8], [0.6, 0.5, 0.1, np.nan]) == 0.3
    assert sm.peak_speed_near([0.9], [0.7]) is None


def test_lost_objects_fall_or_leave_the_table_unless_held_or_in_the_basket():
    t = np.arange(4) * 0.5
    basket = PlaceTarget(center=[0.55, -0.40, 0.75])
    p = np.zeros((4, 4, 3))
    p[:, 0] = [0.6, 0.1, 0.8]  # box: on the table, then on the floor
    p[2:, 0] = [0.6, 0.1, 0.03]
    p[:, 1] = [0.7, 0.75, 0.8]  # cube: off the table's side (|y| > 0.6), free from t = 1
    p[:, 2] = [1.5, 0.0, 1.0]  # bottle: in a hand, off the table: not lost
    p[:, 3] = [0.55, -0.40, 0.80]  # ball: in the basket
    held = np.zeros((4, 4))
    held[:2, 1], held[:, 2] = 2, 2
    events = sm.lost_object_events(t, p, held, ["box", "cube", "bottle", "ball"], [0.7, 0, 0],
                                   basket)  # fmt: skip
    assert [(e["object"], e["t_s"], e["reason"]) for e in events] == [
        ("box", 1.0, "fell below the table top"),
        ("cube", 1.0, "left the table"),
    ]


def test_table_footprint_is_the_model_top():
    from importlib import resources

    sdf = resources.files("attn_drake.models").joinpath("table.sdf").read_text()
    assert "<size>0.8 1.2 0.05</size>" in sdf and sm.TABLE_HALF_SIZE == (0.40, 0.60)


def test_unfinished_and_hung():
    t = np.arange(0, 30, 0.5)
    still, moving = np.zeros_like(t), np.where(t > 25, 0.1, 0.0)
    task = np.full_like(t, 2.0)  # PLACE (TASK_INDEX = 1 + position in TASKS)
    assert sm.unfinished(task, []) == "PLACE"
    assert (
        sm.unfinished(np.zeros(3), [{"task": "GIVE", "reason": "unfinished (approach)"}]) == "GIVE"
    )
    assert sm.unfinished(np.zeros(3), [{"task": "PICK", "reason": "done"}]) is None
    # t runs 0..29.5: a PLACE running since 0 with a still arm is hung; one that started at
    # 15 s (less than 20 + 1 s before the end) may still be given up: not hung
    assert sm.hung(t, still, "PLACE", 0.0) and not sm.hung(t, moving, "PLACE", 0.0)
    assert not sm.hung(t, still, "PLACE", 15.0)
    assert not sm.hung(t, still, None, None) and not sm.hung(t[:10], still[:10], "PLACE", 0.0)
    assert not sm.hung(t, still, "FALLBACK", 0.0)  # waiting at home after a give-up
    # the arm under 1 cm/s, but the gripper closes at 20 s (a grasp), or tau advances 0.6 s
    # in the last 20 s (40 steps of 0.015 s from 9.5 s on): progress, not hung; tau 0.4 s in
    # all (steps of 0.01 s), or only a fall back to 0 (a new trajectory counts for nothing):
    # hung
    grip = np.where(t >= 20.0, 1.0, 0.0)
    assert not sm.hung(t, still, "PICK", 0.0, grip=grip)
    assert sm.hung(t, still, "PICK", 0.0, grip=np.ones_like(t))
    slow = np.where(t >= 9.5, 0.01 * (t - 9.5) / 0.5, 0.0) * 0.6 / 0.4
    assert not sm.hung(t, still, "PICK", 0.0, tau=slow)
    assert sm.hung(t, still, "PICK", 0.0, tau=slow * 0.4 / 0.6)
    assert sm.hung(t, still, "PICK", 0.0, tau=np.where(t < 20.0, 3.0, 0.0))
    phases = [
        {"reason": "given up: blocked by bob"},
        {"reason": "given up: blocked by alice"},
        {"reason": "given up: no path (3 plans failed in a row: no IK)"},
        {"reason": "done"},
    ]
    assert sm.given_up(phases) == {"blocked": 2, "no path": 1}


def test_probes_as_systems():
    """ContactProbe and ArmMotion give `contact_row` and `chain_speeds` from their ports;
    the segment order is the geometry system's."""
    from attn_drake.geometry import HUMAN_CAPSULES, HUMAN_SPHERES
    from attn_drake.systems.probe import ArmMotion, ContactProbe

    assert sm.SEGMENTS == HUMAN_CAPSULES + HUMAN_SPHERES
    x = np.concatenate([np.zeros(7), np.eye(7)[1]])
    motion = ArmMotion(BASE)
    context = motion.CreateDefaultContext()
    motion.get_input_port().FixValue(context, x)
    assert motion.get_output_port().Eval(context) == pytest.approx([0.968, 0.968], abs=1e-4)
    h = _far_human_with_hand([0.06, 0.0, TOOL_Z - 0.01])
    h = dataclasses.replace(h, intents={"left": "none", "right": "take"})
    probe = ContactProbe("h", BASE)
    context = probe.CreateDefaultContext()
    probe.GetInputPort("human_state").FixValue(context, h)
    probe.GetInputPort("arm_state").FixValue(context, x)
    row = probe.get_output_port().Eval(context)
    assert row == pytest.approx(sm.contact_row(np.zeros(7), np.eye(7)[1], h, BASE))
    assert row[sm.SEGMENTS.index("right_hand")] == pytest.approx(-0.04)
    assert row[sm.CONTACT_COLUMNS.index("handover_right")] == 1.0


def test_the_story_is_done_without_counting_the_fallback():
    """Campaign seed 5 episode 166: PICK given up, the FALLBACK home, then PICK and PLACE
    succeed: the story PICK > PLACE is done. A FALLBACK between the story's phases does not
    break it; a PLACE that failed after the PICK leaves it undone."""
    from attn_drake.sims.outcome import story_done

    def ph(*tasks):
        return [{"task": t.rstrip("!"), "success": not t.endswith("!")} for t in tasks]

    assert story_done(ph("PICK!", "FALLBACK", "PICK", "PLACE"), ["PICK", "PLACE"])
    assert story_done(ph("PICK", "FALLBACK", "PLACE"), ["PICK", "PLACE"])
    assert not story_done(ph("PICK", "PLACE!", "FALLBACK"), ["PICK", "PLACE"])
    assert not story_done(ph("PLACE", "PICK"), ["PICK", "PLACE"])
