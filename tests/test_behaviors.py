"""The seven behaviours against values worked out by hand with Table 1."""

from dataclasses import replace

import pytest

from attn_drake.assessment import Assessment, HandAssessment, HumanAssessment, ObjectAssessment
from attn_drake.behaviors import (
    BEHAVIORS,
    BehaviorStatus,
    Target,
    make_behavior,
    step,
)
from attn_drake.clock import AttentionalClock, FixedPeriod
from attn_drake.params import AttentionParams

P = AttentionParams()


def human(d, d_hr=None, visib=0.2, hands=(), name="bob"):
    return HumanAssessment(
        name=name, tracked=True, c_dist_rp=d, c_dist_hr=d_hr, c_visib_hr=visib, hands=hands
    )


def run(name, assessments, clock=None):
    """Step a behaviour once per assessment; return the statuses of the activations."""
    behavior = make_behavior(name, P)
    status = behavior.initial_status()
    fired = []
    for a in assessments:
        status = step(behavior, clock or AttentionalClock(), status, a)
        if status.activated:
            fired.append(status)
    return fired


def first(name, a):
    return run(name, [a])[0]


def test_make_behavior_names():
    assert {make_behavior(n, P).name for n in BEHAVIORS} == set(BEHAVIORS)
    with pytest.raises(ValueError, match="unknown behaviour"):
        make_behavior("dance", P)


def test_search_constant_period_always_released():
    s = first("search", Assessment())
    assert (s.period, s.released, s.target) == (10, True, Target())
    fired = run("search", [Assessment(humans=(human(2.0),))] * 25)
    assert [f.clock.t for f in fired] == [1, 11, 21]
    assert fired[-1].target == Target(human="bob") and fired[-1].sigma == (2.0,)


@pytest.mark.parametrize("d, period", [(3.01, 2), (4.0, 6), (5.0, 10)])
def test_track_still_far_workspace(d, period):
    # f = 4.5 d - 11.5: 3.01 -> 2.045, 4 -> 6.5, 5 -> 11 (clipped to 10)
    fired = run("track", [Assessment(humans=(human(d),))] * 25)
    assert fired[-1].period == period and fired[-1].released


def test_track_not_released_outside_far_workspace():
    for d in (2.0, 5.5):
        s = first("track", Assessment(humans=(human(d),)))
        assert not s.released and s.period == 10


@pytest.mark.parametrize("d2, period", [(3.99, 5), (4.2, 7), (4.41, 9)])
def test_track_approaching_and_receding(d2, period):
    # Activation 1 at d = 4.2: f = 7.4 -> period 7. Activation 2 after 0.07 s at d2:
    # approaching 3 m/s: 17.955 - 0.99 - 11.5 = 5.465 -> 5 (still at 3.99 it would be 6);
    # still: 7.4 -> 7; receding 3 m/s: 19.845 + 0.99 - 11.5 = 9.335 -> 9 (still: 8).
    a1 = Assessment(humans=(human(4.2),))
    a2 = Assessment(humans=(human(d2),))
    fired = run("track", [a1] * 7 + [a2])
    assert [f.period for f in fired] == [7, period]


def test_avoid_half_metre_visible_and_not():
    # f = 2.01 * 0.5 + 1.08 * 0.3 + 1.67 = 2.999 -> 2; alpha = 2 / 10
    s = first("avoid", Assessment(humans=(human(0.5, 0.3, visib=0.2),)))
    assert (s.period, s.released, s.alpha) == (2, True, pytest.approx(0.2))
    s = first("avoid", Assessment(humans=(human(0.5, 0.3, visib=0.7),)))
    assert (s.period, s.released, s.alpha) == (2, True, 0.0)
    s = first("avoid", Assessment(humans=(human(0.5, 0.3, visib=None),)))
    assert s.alpha == 0.0


def test_avoid_interaction_space_and_most_dangerous():
    # bob: 2.01*2 + 1.08*1.5 + 1.67 = 7.31 -> 7; ann closer (1.2, 0.8): 2.412+0.864+1.67 = 4.946
    bob, ann = human(2.0, 1.5), human(1.2, 0.8, name="ann")
    s = first("avoid", Assessment(humans=(bob,)))
    assert (s.period, s.alpha) == (7, pytest.approx(0.7))
    s = first("avoid", Assessment(humans=(bob, ann)))
    assert (s.target, s.period) == (Target(human="ann"), 4)
    s = first("avoid", Assessment(humans=(human(3.5, 3.0),)))
    assert not s.released and s.alpha == 1.0


def test_avoid_stop_below_stop_distance():
    s = first("avoid", Assessment(humans=(human(0.05, 0.5),)))  # pelvis < 0.1 m (eq. 13)
    assert s.released and s.alpha == 0.0
    s = first("avoid", Assessment(humans=(human(1.0, None),)))  # unknown body distance: 0
    assert s.released and s.alpha == 0.0


def test_avoid_protective_stop_on_a_closing_body_distance_with_hysteresis():
    # pelvis 1 m, visible, sensing every cycle (10 ms); body distance sigma[2] per cycle:
    # 0.5: f = 2.01 + 0.54 + 1.67 = 4.22 -> 4, alpha 0.4; 0.15 < 0.2, closing at 35 m/s: stop;
    # 0.15 again (static, e.g. the arm stopped by a hand held still): not closing, the stop
    # lifts: f = 2.01 + 0.162 + 1.67 = 3.842 -> 3, alpha 0.3; 0.12 (closing 3 m/s): stop;
    # 0.18 (opening, inside resume 0.3): lifts, 3.86 -> 0.3; 0.04 (< contact 0.05): stop;
    # 0.04 again, static: still stopped (contact)
    d_hr = [0.5, 0.15, 0.15, 0.12, 0.18, 0.04, 0.04]
    fired = run("avoid", [Assessment(humans=(human(1.0, d),)) for d in d_hr], clock=FixedPeriod(1))
    assert [f.alpha for f in fired] == pytest.approx([0.4, 0.0, 0.3, 0.0, 0.3, 0.0, 0.0])
    assert all(f.released for f in fired)
    # a first sighting within the stop distance: stop (unknown motion)
    assert first("avoid", Assessment(humans=(human(1.0, 0.15),))).alpha == 0.0


def test_avoid_offered_hand_is_an_obstacle_outside_a_handover():
    # body 0.15 m with the right hand held out (offering), no handover running: stop
    out = HandAssessment("right", c_dist_rt=0.3, offering=True)
    s = first("avoid", Assessment(humans=(human(1.0, 0.15, hands=(out,)),)))
    assert s.sigma == (1.0, 0.15, 0.2, 0.0, 0.0) and s.alpha == 0.0


def handover_human(d_rt=0.3, exempt=0.35, approach=0.0, name="bob"):
    hand = HandAssessment("right", c_dist_rt=d_rt, offering=True, approach_speed=approach)
    return replace(human(1.0, 0.15, hands=(hand,), name=name), c_dist_hr_exempt=exempt)


def test_avoid_exempts_only_the_handover_hand_in_final_approach():
    # handover (bob, right), hand 0.3 m from the tool (<= 0.5): sigma[2] = the body without
    # that hand, 0.35: f = 2.01 + 1.08 * 0.35 + 1.67 = 4.058 -> 4, alpha 0.4
    a = Assessment(humans=(handover_human(),), handover=("bob", "right"))
    s = first("avoid", a)
    assert s.sigma == (1.0, 0.35, 0.2, 0.0, 1.0) and s.alpha == pytest.approx(0.4)
    # the hand 0.6 m from the tool (not the final approach): the whole body, 0.15: stop
    s = first("avoid", replace(a, humans=(handover_human(d_rt=0.6),)))
    assert s.sigma[1] == 0.15 and s.alpha == 0.0
    # the handover is with the left hand: the right one is an obstacle
    s = first("avoid", replace(a, handover=("bob", "left")))
    assert s.alpha == 0.0
    # the forearm (in the exempt distance) within 0.2 m on a first sighting, so "closing":
    # no stop in the final approach (the arm closes on the person by design); within the
    # contact distance 0.05 m: stop. Outside a handover the same 0.12 m is a stop.
    s = first("avoid", replace(a, humans=(handover_human(exempt=0.12),)))
    assert s.sigma[4] == 1.0 and s.alpha == pytest.approx(0.3)  # 2.01 + 0.13 + 1.67 -> 3
    s = first("avoid", replace(a, humans=(handover_human(exempt=0.04),)))
    assert s.alpha == 0.0
    s = first("avoid", replace(a, humans=(human(1.0, 0.12),), handover=None))
    assert s.sigma[4] == 0.0 and s.alpha == 0.0
    # the exempt hand moving at the tool at 0.8 m/s (> grab_speed 0.5): stop
    s = first("avoid", replace(a, humans=(handover_human(approach=0.8),)))
    assert s.sigma[3] == 1.0 and s.alpha == 0.0
    # at 0.2 m/s: no stop 0.3 m from the tool; within yield_radius 0.15 m (at 0.1 m, > the
    # yield speed 0.15 m/s) the arm holds still while the hand comes to it
    s = first("avoid", replace(a, humans=(handover_human(approach=0.2),)))
    assert s.sigma[3] == 0.0 and s.alpha == pytest.approx(0.4)
    s = first("avoid", replace(a, humans=(handover_human(d_rt=0.1, approach=0.2),)))
    assert s.sigma[3] == 1.0 and s.alpha == 0.0
    s = first("avoid", replace(a, humans=(handover_human(d_rt=0.1, approach=0.1),)))
    assert s.sigma[3] == 0.0
    assert not make_behavior("avoid", P).blind_only(s.sigma)


def test_avoid_yields_to_the_handover_hand_moving_at_any_part_of_the_arm():
    """The exempt hand 0.3 m from the tool, not approaching it, but 0.1 m from the arm
    (`c_dist_hand_arm`, within yield_radius 0.15 m) and moving at it at 0.2 m/s (> the yield
    speed 0.15 m/s): the arm holds still (campaign seed 5 episode 445, a hand that turned from
    the gripper to the forearm). At 0.1 m/s, 0.2 m away, or its approach unknown: no stop."""
    a = Assessment(handover=("bob", "right"))

    def avoid(distance, approach):
        h = replace(handover_human(), c_dist_hand_arm=distance, hand_arm_approach=approach)
        return first("avoid", replace(a, humans=(h,)))

    s = avoid(0.1, 0.2)
    assert s.sigma[3] == 1.0 and s.alpha == 0.0
    for distance, approach in ((0.1, 0.1), (0.2, 0.2), (0.1, None)):
        s = avoid(distance, approach)
        assert s.sigma[3] == 0.0 and s.alpha == pytest.approx(0.4)


def test_avoid_picks_the_human_in_the_stop_band():
    # bob is in a handover (exempt, 0.35 m); alice's body is 0.18 m from the arm, her pelvis
    # farther (2.5 m): AVOID targets her and stops
    alice = human(2.5, 0.18, name="alice")
    a = Assessment(humans=(handover_human(), alice), handover=("bob", "right"))
    s = first("avoid", a)
    assert s.target == Target(human="alice") and s.alpha == 0.0


def test_avoid_stops_for_a_lost_human_and_never_as_blind_only():
    # lost (fail-safe distances, visibility unknown) at 1.5 m, body 0.8 m: a full stop
    lost = HumanAssessment(name="bob", tracked=False, c_dist_rp=1.5, c_dist_hr=0.8, lost_s=0.2)
    s = first("avoid", Assessment(humans=(lost,)))
    assert s.released and s.alpha == 0.0 and s.target == Target(human="bob")
    assert not make_behavior("avoid", P).blind_only(s.sigma)
    # a lost human is not sensed by the other behaviours
    assert first("search", Assessment(humans=(lost,))).target == Target()


def test_avoid_resumes_once_visible_beyond_resume_distance():
    # stopped for an unseen robot (visib 0.7), then seen at d_hr 0.25: inside the resume
    # band, still stopped; at 0.5: f = 4.22 -> 4, alpha 0.4
    seq = [human(1.0, 0.5, visib=0.7), human(1.0, 0.25), human(1.0, 0.5)]
    fired = run("avoid", [Assessment(humans=(h,)) for h in seq], clock=FixedPeriod(1))
    assert [f.alpha for f in fired] == pytest.approx([0.0, 0.0, 0.4])


def test_avoid_approach_speeds_up():
    # 1: d = 2, d_hr = 1.5 -> 7.31 -> 7. 2: after 0.07 s at d = 1.79 (3 m/s towards):
    # 3.5979 + 1.62 - 0.99 + 1.67 = 5.8979 -> 5
    fired = run(
        "avoid",
        [Assessment(humans=(human(2.0, 1.5),))] * 7 + [Assessment(humans=(human(1.79, 1.5),))],
    )
    assert [f.period for f in fired] == [7, 5]


def box(name="tape_box", d_go=0.35, reach=0.2, **kw):
    return ObjectAssessment(name=name, d_go=d_go, c_reach_ro=reach, **kw)


def test_pick_period_and_alpha():
    # f = 9 * 0.35 / 0.7 + 1 = 5.5 -> 5; alpha 0.5
    s = first("pick", Assessment(objects=(box(),)))
    assert (s.period, s.released, s.alpha, s.target) == (5, True, 0.5, Target(object="tape_box"))
    s = first("pick", Assessment(objects=(box(d_go=1.5),)))
    assert (s.period, s.alpha) == (10, 1.0)


def test_pick_target_and_releaser():
    near_unreachable = box("cup", d_go=0.2, reach=0.6)
    placed = box("ball", d_go=0.1, placed=True)
    s = first("pick", Assessment(objects=(near_unreachable, placed, box())))
    assert s.target == Target(object="tape_box")
    assert not first("pick", Assessment(objects=(box(),), holding="cup")).released
    assert not first("pick", Assessment(objects=(box(d_go=3.5),))).released
    assert not first("pick", Assessment(objects=(box(reach=None),))).released


def test_place():
    s = first("place", Assessment(holding="tape_box", d_gt=0.14, c_reach_rt=0.1))
    # 9 * 0.14 / 0.7 + 1 = 2.8 -> 2
    assert (s.period, s.released, s.alpha) == (2, True, 0.2)
    assert s.target == Target(object="tape_box", place="basket")
    assert not first("place", Assessment(d_gt=0.14)).released
    assert not first("place", Assessment(holding="tape_box")).released


def offering(name="right", d=0.35, reach=0.3, holding=None):
    return HandAssessment(name=name, c_dist_rt=d, c_reach_ht=reach, offering=True, holding=holding)


def give_scene(hand_d=0.35, visib=0.2, hands=None, holding="tape_box"):
    hands = hands or (offering(d=hand_d),)
    return Assessment(
        humans=(human(1.8, 1.0, visib=visib, hands=hands),),
        objects=(box(d_go=0.0, held_by="robot"),),
        holding=holding,
    )


def test_give_period_velocity_and_looking_away():
    # d_max = 1.5. 1: f1 = 9 * 0.35 / 1.5 + 1 = 3.1, v = 0 -> f2 = 10; 0.8 * 3.1 + 2 = 4.48 -> 4
    # 2: after 0.04 s at 0.32: v = 0.5 * 0.03 / 0.04 = 0.375, f1 = 2.92, f2 = 6.625,
    #    0.8 * 2.92 + 0.2 * 6.625 = 3.661 -> 3
    # 3: still at 0.32 (v = 0): 2.336 + 2 = 4.336 -> 4; looking away: released, alpha -1
    scenes = [give_scene()] * 4 + [give_scene(0.32)] * 3 + [give_scene(0.32, visib=0.8)]
    fired = run("give", scenes)
    assert [f.clock.t for f in fired] == [1, 5, 8]
    assert [f.period for f in fired] == [4, 3, 4]
    assert [f.alpha for f in fired] == [pytest.approx(0.4), pytest.approx(0.3), -1.0]
    assert all(f.released for f in fired)
    assert fired[0].target == Target(human="bob", hand="right", object="tape_box")
    assert fired[0].sigma == (1.8, 0.2, 0.35, 0.3, 0.0)


def moving(speed):
    return HandAssessment(name="right", c_dist_rt=0.35, c_reach_ht=0.3, offering=True, speed=speed)


def test_handover_released_hand_may_move():
    # stillness is the offer model's (a new offer); once released, the hand may move
    scenes = [give_scene(hands=(moving(0.05),))] * 4 + [give_scene(hands=(moving(0.5),))] * 4
    fired = run("give", scenes, clock=FixedPeriod(4))
    assert [f.released for f in fired] == [True, True]


def test_give_releaser():
    assert not first("give", give_scene(visib=0.8)).released  # never engaged, looking away
    assert not first("give", give_scene(holding=None)).released  # nothing to give
    with_box = Assessment(
        humans=give_scene().humans, objects=(box(),), holding=None
    )  # a pickable object: pick it to give it
    assert first("give", with_box).released
    left = offering("left", reach=0.1)
    s = first("give", give_scene(hands=(offering(), left)))
    assert s.target.hand == "left"
    busy = offering(holding="cup")
    assert first("give", give_scene(hands=(busy,))).target is None
    proximity = Assessment(humans=(human(0.9, 0.5, hands=(offering(),)),), holding="tape_box")
    assert not first("give", proximity).released


def test_receive():
    hand = offering(d=0.35, holding="cup")
    a = Assessment(
        humans=(human(0.9, 0.4, hands=(hand,)),), objects=(ObjectAssessment("cup", d_go=0.36),)
    )
    # f1 = 9 * 0.35 / 1.5 + 1 = 3.1; 0.75 * 3.1 + 0.25 * 10 = 4.825 -> 4
    s = first("receive", a)
    assert (s.period, s.released, s.alpha) == (4, True, pytest.approx(0.4))
    assert s.target == Target(human="bob", hand="right", object="cup")
    assert s.sigma[4] == 0.36
    not_visible = Assessment(humans=(human(0.9, 0.4, visib=0.9, hands=(hand,)),))
    assert not first("receive", not_visible).released
    far = Assessment(humans=(human(3.2, 3.0, hands=(hand,)),))
    assert not first("receive", far).released


def test_untracked_human_is_unknown_except_to_avoid():
    ghost = HumanAssessment(name="bob", tracked=False, c_dist_rp=1.0, c_visib_hr=0.1)
    for name in ("track", "give", "receive"):
        s = first(name, Assessment(humans=(ghost,), holding="tape_box"))
        assert not s.released and s.period == 10
    # AVOID: a lost human (fail-safe distances) counts; its unknown body distance counts as 0
    s = first("avoid", Assessment(humans=(ghost,)))
    assert s.released and s.alpha == 0.0
    # a human never seen has no distances: nobody for AVOID
    never = HumanAssessment(name="bob", tracked=False)
    assert not first("avoid", Assessment(humans=(never,))).released


def test_fixed_period_keeps_level_and_alpha():
    a = Assessment(objects=(box(),))
    fired = run("pick", [a] * 5, FixedPeriod(1))
    assert len(fired) == 5
    assert all((f.period, f.level, f.alpha) == (1, 5, 0.5) for f in fired)


def test_status_between_activations_keeps_last_values():
    behavior = make_behavior("pick", P)
    s1 = step(behavior, AttentionalClock(), behavior.initial_status(), Assessment(objects=(box(),)))
    s2 = step(behavior, AttentionalClock(), s1, Assessment())
    assert isinstance(s2, BehaviorStatus)
    assert (s2.activated, s2.released, s2.alpha, s2.period) == (False, True, 0.5, 5)
