"""The executive: task selection, switching (K_new,old, repeat filter), alpha, sub-steps."""

import pytest

from attn_drake.assessment import Assessment, HandAssessment, HumanAssessment, ObjectAssessment
from attn_drake.behaviors import BEHAVIORS, BehaviorStatus, Target, make_behavior
from attn_drake.behaviors import step as behavior_step
from attn_drake.clock import AttentionalClock
from attn_drake.executive import Executive, ExecutiveState
from attn_drake.params import AttentionParams
from attn_drake.tasks import (
    FAILED,
    GIVE,
    GOAL_CONFIG,
    GOAL_GRASP,
    GOAL_HANDOVER,
    GOAL_OFFSET,
    GOAL_PLACE,
    GOAL_RETREAT,
    IDLE,
    PICK,
    PLACE,
    PLANNING,
    READY,
    RECEIVE,
    PlanResult,
)

HOME = (0.0, 0.3, 0.0, -1.2, 0.0, 0.8, 0.0)
EX = Executive(AttentionParams(), HOME)
BOX = Target(object="tape_box")
PLACE_T = Target(object="tape_box", place="basket")
BOB = Target(human="bob", hand="right", object="tape_box")
CUP = Target(human="bob", hand="right", object="cup")
IDLE_PROGRESS = (0.0, 0.0, 0.0, 0.0)


class Traj:
    duration = 2.0


RUNNING, DONE = (1.0, 2.0, 1.0, 0.0), (2.0, 2.0, 1.0, 1.0)


def st(name, level=10, alpha=1.0, target=None, released=True, activated=True):
    """A status as of an activation (`activated`: this cycle, as at fixed period 1)."""
    return name, BehaviorStatus(
        name, activated=activated, released=released, level=level, alpha=alpha, target=target
    )


def statuses(*items):
    return dict(items)


BOB_OFFERS = HumanAssessment("bob", tracked=True, hands=(HandAssessment("right", offering=True),))


def scene(holding=None, held_by=None, d_go=0.3, placed=False, obj="tape_box", humans=()):
    o = ObjectAssessment(obj, d_go=d_go, c_reach_ro=0.2, held_by=held_by, placed=placed)
    return Assessment(objects=(o,), holding=holding, humans=humans)


class Driver:
    """Steps the executive cycle by cycle, t = 10 ms * cycle."""

    def __init__(self, state=None):
        self.state, self.cycle, self.out = state or ExecutiveState(), 0, None

    def step(self, stats, a, plan=None, progress=IDLE_PROGRESS, n=1):
        for _ in range(n):
            self.cycle += 1
            self.state, self.out = EX.step(
                self.state, stats, a, plan, progress, round(self.cycle * 0.01, 6)
            )
        return self.state

    def ready(self):
        return PlanResult(self.state.request.request_id, READY, trajectory=Traj())

    def finish_motion(self, stats, a):
        """READY, one cycle running, then done."""
        self.step(stats, a, self.ready(), RUNNING)
        self.step(stats, a, self.ready(), RUNNING)
        return self.step(stats, a, self.ready(), DONE)


def test_idle_to_pick_after_repeated_indication():
    d, s = Driver(), statuses(st("pick", 5, 0.5, BOX))
    assert [d.step(s, scene()).task for _ in range(3)] == [IDLE, IDLE, PICK]
    assert d.state.step == "approach" and d.state.target == BOX
    req = d.out.plan_request
    assert (req.request_id, req.task, req.step, req.goal.kind) == (1, PICK, "approach", GOAL_GRASP)
    assert req.goal.object == "tape_box" and req.holding is None
    assert d.out.alpha == 0.0  # waiting for the plan
    d.step(s, scene(), PlanResult(1, PLANNING))
    assert d.out.alpha == 0.0
    d.step(s, scene(), d.ready())
    assert d.out.alpha == 0.5


def test_the_repeat_filter_counts_activations_not_cycles():
    """A status persists between activations: one activation at level 5 stands for 5 cycles
    and must not pass a 3-activation filter alone; the third activation starts the task."""
    d, a = Driver(), scene()
    once, between = (
        statuses(st("pick", 5, 0.5, BOX)),
        statuses(st("pick", 5, 0.5, BOX, activated=False)),
    )
    tasks = [d.step(once, a).task] + [d.step(between, a).task for _ in range(4)]
    assert tasks == [IDLE] * 5
    assert d.step(once, a).task == IDLE and d.step(between, a).task == IDLE
    assert d.step(once, a).task == PICK
    # an indication that lapses for a cycle starts the count again
    d = Driver()
    d.step(once, a), d.step(once, a)
    d.step(statuses(st("pick", 5, 0.5, BOX, released=False)), a)
    assert [d.step(once, a).task for _ in range(3)] == [IDLE, IDLE, PICK]


def test_no_task_stays_idle_and_search_alone_does_nothing():
    d = Driver()
    d.step(statuses(st("search", 10, target=Target())), Assessment(), n=10)
    assert d.state.task == IDLE and d.out.plan_request is None and d.out.alpha == 0.0


def placing(place_level=8):
    d = Driver()
    s = statuses(st("place", place_level, 0.8, PLACE_T))
    d.step(s, scene(holding="tape_box", held_by="robot"), n=3)
    assert d.state.task == PLACE and d.state.step == "approach"
    return d


@pytest.mark.parametrize(
    "give_level, switch_cycle",
    [(4, 3), (3, 3), (5, None), (8, None)],  # gap 4, 5 switch; gap 3 == K and 0 do not
)
def test_place_to_give_needs_gap_above_k(give_level, switch_cycle):
    d = placing(8)
    s = statuses(st("place", 8, 0.8, PLACE_T), st("give", give_level, 0.4, BOB))
    a = scene(holding="tape_box", held_by="robot")
    tasks = [d.step(s, a).task for _ in range(6)]
    if switch_cycle is None:
        assert tasks == [PLACE] * 6
        assert d.state.phases == ()
    else:
        assert tasks.index(GIVE) == switch_cycle - 1
        assert d.state.target == BOB and d.state.step == "reach"
        req = d.out.plan_request
        assert (req.request_id, req.goal.kind, req.goal.human, req.goal.hand) == (
            2,
            GOAL_HANDOVER,
            "bob",
            "right",
        )
        assert req.holding == "tape_box"
        record = d.state.phases[-1]
        assert (record.task, record.success, record.reason) == (PLACE, False, "switched to GIVE")
        assert d.out.alpha == 0.0  # old motion stopped until the new plan is ready


def test_no_back_and_forth_under_noise():
    d = placing(8)
    a = scene(holding="tape_box", held_by="robot")
    for k in range(40):  # GIVE flickers between 4 and 6: never 3 cycles in a row above K
        level = 4 if k % 3 != 2 else 6
        d.step(statuses(st("place", 8, 0.8, PLACE_T), st("give", level, 0.4, BOB)), a)
        assert d.state.task == PLACE


def test_alpha_min_and_avoid_bypass():
    d = placing(8)
    a = scene(holding="tape_box", held_by="robot")
    d.step(statuses(st("place", 8, 0.8, PLACE_T)), a, d.ready())
    assert d.out.alpha == 0.8
    d.step(statuses(st("place", 8, 0.8, PLACE_T), st("avoid", 3, 0.3, Target("bob"))), a)
    assert d.out.alpha == 0.3
    d.step(statuses(st("place", 8, 0.8, PLACE_T), st("avoid", 10, 1.0, released=False)), a)
    assert d.out.alpha == 0.8


def giving():
    d = Driver()
    a = scene(holding="tape_box", held_by="robot", d_go=0.0, humans=(BOB_OFFERS,))
    d.step(statuses(st("give", 5, 0.5, BOB)), a, n=3)
    d.step(statuses(st("give", 5, 0.5, BOB)), a, d.ready())
    assert d.state.task == GIVE and d.out.alpha == 0.5
    return d, a


def test_give_looking_away_backwards_unless_avoid_stops():
    d, a = giving()
    d.step(statuses(st("give", 5, -1.0, BOB), st("avoid", 5, 0.5, Target("bob"))), a)
    assert d.out.alpha == -1.0
    d.step(statuses(st("give", 5, -1.0, BOB), st("avoid", 2, 0.0, Target("bob"))), a)
    assert d.out.alpha == 0.0


@pytest.mark.parametrize(
    "sigma, alpha",
    [
        ((1.2, 0.5, 0.8, 0.0), -1.0),  # only unseen: eq. (18) backs off (min(0, -1))
        ((1.2, 0.25, 0.8, 0.0), -1.0),  # body 0.25 m (no contact): still only unseen
        ((1.2, 0.04, 0.8, 0.0), 0.0),  # body within the contact distance: protective stop
        ((1.2, 0.5, 0.8, 1.0), 0.0),  # the exempt hand grabs at the tool: stop
        ((0.05, 0.5, 0.8, 0.0), 0.0),  # pelvis within 0.1 m (eq. 13)
        ((1.2, None, 0.8, 0.0), 0.0),  # unknown body distance: stop
        ((1.2, 0.5, None, 0.0), 0.0),  # unknown visibility (a lost human): stop
    ],
)
def test_avoid_blind_stop_lets_give_back_off(sigma, alpha):
    d, a = giving()
    avoid = BehaviorStatus("avoid", released=True, level=4, alpha=0.0, sigma=sigma)
    d.step({"give": st("give", 5, -1.0, BOB)[1], "avoid": avoid}, a)
    assert d.out.alpha == alpha


def test_give_taken_during_the_reach_opens_at_once():
    d, a = giving()
    s = statuses(st("give", 5, 0.5, BOB))
    d.step(s, a, d.ready(), RUNNING)
    assert (d.state.step, d.out.alpha) == ("reach", 0.5)
    taken = scene(held_by="bob/right", d_go=0.0, humans=(BOB_OFFERS,))
    d.step(statuses(st("give", 5, 0.5, BOB, released=False)), taken, d.ready(), RUNNING)
    # not aborted although GIVE is no longer released; the arm holds while the gripper opens
    assert (d.state.task, d.state.step, d.out.grip, d.out.alpha) == (GIVE, "open", 0.0, 0.0)
    d.step(s, taken, n=50)
    assert d.state.step == "retract"
    d.finish_motion(s, taken)
    r = d.state.phases[-1]
    assert (r.task, r.success, r.reason) == (GIVE, True, "done")


def test_receive_object_between_fingers_during_the_reach_closes_at_once():
    d = Driver()
    s = statuses(st("receive", 4, 0.4, CUP))
    d.step(s, scene(obj="cup", d_go=0.2, humans=(BOB_OFFERS,)), n=3)
    d.step(s, scene(obj="cup", d_go=0.2, humans=(BOB_OFFERS,)), d.ready(), RUNNING)
    assert d.state.step == "reach"
    d.step(s, scene(obj="cup", d_go=0.02, humans=(BOB_OFFERS,)), d.ready(), RUNNING)
    assert (d.state.step, d.out.grip, d.out.alpha) == ("close", 1.0, 0.0)


def test_abort_when_dominant_no_longer_released():
    """A flicker shorter than release_grace_s (0.3 s) holds the arm (alpha 0) and goes on;
    0.3 s without the release aborts."""
    d, a = giving()
    unreleased = statuses(st("give", 10, 1.0, BOB, released=False))
    d.step(unreleased, a, n=29)  # 0.28 s
    assert d.state.task == GIVE and d.out.alpha == 0.0
    d.step(statuses(st("give", 5, 0.5, BOB)), a)  # back: the grace clock resets
    assert d.state.task == GIVE and d.state.unreleased_s is None
    d.step(unreleased, a, n=30)
    assert d.state.task == GIVE
    d.step(unreleased, a)  # 0.30 s without the release
    assert d.state.task == IDLE
    assert d.state.phases[-1].reason == "dominant behaviour no longer released"
    assert d.state.grip == 1.0  # still holding


def test_pick_sequence_success():
    d, s = Driver(), statuses(st("pick", 5, 0.5, BOX))
    d.step(s, scene(), n=3)
    d.finish_motion(s, scene(d_go=0.0))
    assert (d.state.step, d.out.grip) == ("close", 1.0)
    d.step(s, scene(d_go=0.0), n=5)
    assert d.state.step == "close"
    held = scene(holding="tape_box", held_by="robot", d_go=0.0)
    d.step(statuses(st("pick", 10, released=False), st("give", 3, 0.3, BOB)), held)
    assert d.state.step == "lift"  # committed: GIVE does not interrupt
    req = d.out.plan_request
    assert (req.request_id, req.goal.kind, req.goal.offset, req.holding) == (
        2,
        GOAL_OFFSET,
        (0.0, 0.0, 0.15),
        "tape_box",
    )
    d.finish_motion(statuses(), held)
    assert d.state.task == IDLE and d.out.grip == 1.0
    r = d.state.phases[-1]
    assert (r.task, r.object, r.success, r.reason) == (PICK, "tape_box", True, "done")
    assert r.start_s == 0.03 and r.end_s == pytest.approx(d.cycle * 0.01)


def test_a_give_gives_what_the_robot_holds_whatever_its_status_says():
    # GIVE's status comes from an activation before the grasp (object None): the task gives
    # the box the robot holds, so the hand taking it during the reach opens the gripper
    d = Driver()
    held = scene(holding="tape_box", held_by="robot")
    asked = statuses(st("give", 3, 0.3, Target(human="bob", hand="right")))
    d.step(asked, held, n=3)
    assert d.state.task == GIVE and d.state.target == BOB and d.state.step == "reach"
    assert d.out.plan_request.holding == "tape_box"
    d.step(statuses(st("give", 10, released=False)), scene(held_by="bob/right", d_go=0.0))
    assert d.state.step == "open"


def test_the_first_sub_step_follows_the_target_the_dominant_behaviour_suggests():
    """The paper: the executive "always enables the target suggested by the dominant
    behavior". GIVE reaching for bob's right hand; GIVE now suggests his left: after three
    activations standing, the reach is planned again toward it (request 2), in the same
    phase; a one-activation flicker does not re-target; after the reach it is fixed."""
    d, held = Driver(), scene(holding="tape_box", held_by="robot")
    d.step(statuses(st("give", 3, 0.3, BOB)), held, n=3)
    assert (d.state.step, d.out.plan_request.request_id) == ("reach", 1)
    left = Target(human="bob", hand="left", object="tape_box")
    d.step(statuses(st("give", 3, 0.3, left)), held, d.ready(), RUNNING)
    d.step(statuses(st("give", 3, 0.3, BOB)), held, d.ready(), RUNNING, n=3)
    assert d.state.target == BOB and d.out.plan_request.request_id == 1
    now_left = [statuses(st("give", 3, 0.3, left, activated=k % 3 == 0)) for k in range(7)]
    for k, s in enumerate(now_left):
        d.step(s, held, d.ready(), RUNNING)
        assert d.state.target == (left if k == 6 else BOB)
    req = d.out.plan_request
    assert (req.request_id, req.step, req.goal.hand, req.holding) == (
        2,
        "reach",
        "left",
        "tape_box",
    )
    assert d.state.phases == () and d.out.alpha == 0.0  # waiting for the new plan
    d.finish_motion(statuses(st("give", 3, 0.3, left)), held)
    assert d.state.step == "wait_take"
    d.step(statuses(st("give", 3, 0.3, BOB)), held, n=5)
    assert d.state.target == left


def test_replans_that_never_get_the_arm_moving_still_end_in_the_give_up():
    """A person keeps standing in the rest of PLACE's path: every new plan is READY, then
    FAILED "replan: ..." a few cycles later, and tau never advances. Each replan is a new
    request, READY each time, but the stall timer runs on: given up after 20 s."""
    d = placing()
    s, a = statuses(st("place", 8, 0.8, PLACE_T)), scene(holding="tape_box", held_by="robot")
    d.step(s, a, d.ready(), (0.0, 2.0, 1.0, 0.0))  # the first plan READY: the timer starts
    start, requests = d.cycle, set()
    for k in range(2100):
        rid = d.state.request.request_id
        requests.add(rid)
        plan = d.ready() if k % 5 else PlanResult(rid, FAILED, "replan: path blocked by fay")
        d.step(s, a, plan, (0.0, 2.0, 1.0, 0.0))
        if d.state.task != PLACE:
            break
    assert len(requests) > 300
    record = d.state.phases[-1]
    assert (record.task, record.success) == (PLACE, False) and "given up" in record.reason
    assert record.end_s == pytest.approx(start * 0.01 + 20.0, abs=0.05)


def test_an_arm_creeping_at_the_monitor_boundary_is_given_up_from_where_its_creep_began():
    """Campaign seed 5 episode 344: PLACE's plan READY at t0, then tau creeps 0.51 s in 7 s
    (alpha_s 0.07, the arm under 1 cm/s) and 0.06 s in the 16 s after. The advance past
    progress_tau_s (0.5) is dated from where it began, t0: given up at t0 + 20 s. Dating it
    at its end (t0 + 7 s) restarted the timer, a give-up due only at t0 + 27 s. A replan
    restarts the trajectory at tau 0: its mark too, so tau 0 is no advance (before, the new
    plan's tau 0 against the old mark 1.2 read as progress)."""
    d = placing()
    s, a = statuses(st("place", 8, 0.8, PLACE_T)), scene(holding="tape_box", held_by="robot")
    d.step(s, a, d.ready(), (0.0, 2.0, 0.0, 0.0))  # READY: the timer starts at t0
    t0 = d.cycle * 0.01
    for k in range(1, 3000):
        tau = 0.51 * min(k, 700) / 700 + 0.06 * max(0, k - 700) / 1600
        d.step(s, a, d.ready(), (tau, 2.0, 0.07 if k <= 700 else 0.004, 0.0))
        if d.state.task != PLACE:
            break
    record = d.state.phases[-1]
    # alpha_s 0.004 under the executive's 0.8 on 80 % of the stall: the monitor's
    assert (record.task, record.reason) == (PLACE, "given up: held by the separation monitor")
    assert record.end_s == pytest.approx(t0 + 20.0, abs=0.05)
    # steady motion: an advance of 0.5 s takes 0.5 / rate, and the next one must end within
    # 20 s of where the last one began, so a rate (alpha_s) of 0.05 is the least that goes
    # on: at 0.06 (8.3 s per advance) PLACE runs on for 40 s; at 0.04 (12.5 s) it is given
    # up 20 s after the first advance began, at t0 + 20 s
    for rate, running in ((0.06, True), (0.04, False)):
        d = placing()
        d.step(s, a, d.ready(), (0.0, 2.0, 0.0, 0.0))
        t0 = d.cycle * 0.01
        for k in range(1, 4001):
            d.step(s, a, d.ready(), (0.01 * rate * k, 200.0, rate, 0.0))
            if d.state.task != PLACE:
                break
        assert (d.state.task == PLACE) is running
        if not running:
            assert d.state.phases[-1].end_s == pytest.approx(t0 + 20.0, abs=0.05)
    # a replan at tau 1.2: the new plan's tau 0 does not count as an advance of 1.2
    d = placing()
    d.step(s, a, d.ready(), (0.0, 2.0, 0.0, 0.0))
    for k in range(1, 121):
        d.step(s, a, d.ready(), (0.01 * k, 2.0, 1.0, 0.0))  # tau 1.2 after 1.2 s: progress
    rid = d.state.request.request_id
    d.step(s, a, PlanResult(rid, FAILED, "replan: path blocked by fay"), (1.2, 2.0, 0.0, 0.0))
    marked = d.state.progress_s
    # the new plan READY while the time scaling still reports the old one's tau 1.2 for two
    # cycles (as in the diagram: campaign seed 5 episode 652), then its own from 0: neither
    # the 1.2 nor the drop back to 0 is an advance
    for tau in (1.2, 1.2, *([0.0] * 30)):
        d.step(s, a, d.ready(), (tau, 2.0, 0.0, 0.0))
    assert d.state.progress_s == marked
    for k in range(1, 61):  # the new trajectory advancing 0.6 s from 0: progress again
        d.step(s, a, d.ready(), (0.01 * k, 2.0, 1.0, 0.0))
    assert d.state.progress_s > marked


def test_targets_flickering_between_two_hands_still_end_in_the_give_up():
    """GIVE's suggested hand alternates right / left every 3 activations (at fixed period 1):
    the reach is re-planned each time and the arm never moves, but the stall timer runs on
    through the re-targets, so the GIVE is given up after stall_timeout_s (20 s)."""
    d, held = Driver(), scene(holding="tape_box", held_by="robot")
    left = Target(human="bob", hand="left", object="tape_box")
    d.step(statuses(st("give", 3, 0.3, BOB)), held, n=3)
    start, requests = d.cycle, set()
    for k in range(2100):
        hand = BOB if (k // 3) % 2 else left
        d.step(statuses(st("give", 3, 0.3, hand)), held, d.ready(), (0.0, 2.0, 0.0, 0.0))
        if d.state.task != GIVE:
            break
        requests.add(d.state.request.request_id)
    assert len(requests) > 300  # re-planned again and again
    record = d.state.phases[-1]
    assert (record.task, record.success) == (GIVE, False) and "given up" in record.reason
    assert record.end_s == pytest.approx(start * 0.01 + 20.0, abs=0.05)


def test_stale_done_is_ignored():
    d, s = Driver(), statuses(st("pick", 5, 0.5, BOX))
    d.step(s, scene(), n=3)
    d.step(s, scene(), d.ready(), DONE)  # first sight of READY: progress is the old one
    assert d.state.step == "approach"
    d.step(s, scene(), d.ready(), (1.0, 1.0, 1.0, 1.0))  # shorter than the plan: stale
    assert d.state.step == "approach"
    d.step(s, scene(), d.ready(), DONE)
    assert d.state.step == "close"


def test_jerk_stretched_trajectory_completes():
    # TimeScaling may run the plan stretched (duration 3.0 for the plan's 2.0)
    d, s = Driver(), statuses(st("pick", 5, 0.5, BOX))
    d.step(s, scene(), n=3)
    d.step(s, scene(), d.ready(), RUNNING)
    d.step(s, scene(), d.ready(), (3.0, 3.0, 1.0, 1.0))
    assert d.state.step == "close"


def test_grasp_timeout_and_planning_failure():
    d, s = Driver(), statuses(st("pick", 5, 0.5, BOX))
    d.step(s, scene(), n=3)
    d.finish_motion(s, scene(d_go=0.0))
    d.step(s, scene(d_go=0.0), n=199)
    assert d.state.step == "close"
    d.step(s, scene(d_go=0.0), n=2)
    r = d.state.phases[-1]
    assert (d.state.task, r.success, r.reason, d.out.grip) == (IDLE, False, "grasp failed", 0.0)

    d = Driver()
    d.step(s, scene(), n=3)
    d.step(s, scene(), PlanResult(1, FAILED, reason="no collision-free grasp"))
    r = d.state.phases[-1]
    assert (d.state.task, r.reason) == (IDLE, "planning failed: no collision-free grasp")
    # PICK stays released, but the executive waits retry_delay_s = 1 s (failure at 0.04 s):
    # the indication counts from 1.04 s and PICK starts again at 1.06 s.
    tasks = [d.step(s, scene()).task for _ in range(103)]
    assert tasks.index(PICK) == 101  # tasks[0] is cycle 5: PICK from cycle 106


def test_give_sequence():
    d, a = giving()
    s = statuses(st("give", 5, 0.5, BOB))
    d.step(s, a, d.ready(), RUNNING)
    d.step(s, a, d.ready(), DONE)
    assert (d.state.step, d.out.grip) == ("wait_take", 1.0)
    taken = scene(held_by="bob/right", d_go=0.0)
    d.step(s, taken)
    assert (d.state.step, d.out.grip) == ("open", 0.0)
    d.step(s, taken, n=50)
    assert d.state.step == "retract"  # back from Bob's hand, not home (retreat_offset)
    goal = d.out.plan_request.goal
    assert (goal.kind, goal.human, goal.hand, goal.offset) == (
        GOAL_RETREAT, "bob", "right", (0.2, 0.0, 0.05)
    )  # fmt: skip
    d.finish_motion(s, scene(held_by="bob/right"))
    r = d.state.phases[-1]
    assert (r.task, r.human, r.success) == (GIVE, "bob", True)


def test_give_released_with_nobody_holding_fails_object_dropped():
    """The human took the object, then let go as the gripper opened: it fell, GIVE failed."""
    d, a = giving()
    s = statuses(st("give", 5, 0.5, BOB))
    d.step(s, a, d.ready(), RUNNING)
    d.step(s, a, d.ready(), DONE)
    d.step(s, scene(held_by="bob/right", d_go=0.0))
    assert d.state.step == "open"
    d.step(s, scene(held_by=None, d_go=0.3), n=50)
    d.finish_motion(s, scene(held_by=None, d_go=0.3))
    r = d.state.phases[-1]
    assert (r.task, r.success, r.reason) == (GIVE, False, "object dropped")


def test_receive_sequence_then_place():
    d = Driver()
    s = statuses(st("receive", 4, 0.4, CUP))
    offered = scene(held_by="bob/right", d_go=0.4, obj="cup", humans=(BOB_OFFERS,))
    d.step(s, offered, n=3)
    assert d.state.task == RECEIVE and d.out.grip == 0.0
    assert d.out.plan_request.goal.kind == GOAL_HANDOVER and d.out.plan_request.holding is None
    d.finish_motion(s, offered)
    assert d.state.step == "wait_object"
    d.step(s, scene(held_by="bob/right", d_go=0.08, obj="cup", humans=(BOB_OFFERS,)))
    assert d.state.step == "wait_object"
    between = scene(held_by="bob/right", d_go=0.03, obj="cup", humans=(BOB_OFFERS,))
    d.step(s, between)
    assert (d.state.step, d.out.grip) == ("close", 1.0)
    held = scene(holding="cup", held_by="robot", d_go=0.0, obj="cup")
    d.step(s, held)
    assert d.state.step == "retract" and d.out.plan_request.holding == "cup"
    d.finish_motion(s, held)
    assert d.state.phases[-1].success and d.state.task == IDLE
    # The human still offers (RECEIVE released) but the robot holds the cup: place it first.
    d.step(statuses(st("receive", 4, 0.4, CUP), st("place", 7, 0.7, PLACE_T)), held, n=3)
    assert d.state.task == PLACE and d.state.target == Target(object="cup", place="basket")
    assert d.out.plan_request.goal.kind == GOAL_PLACE


def test_receive_closes_at_the_grasp_the_reach_planned():
    # The reach's grasp sits 6 cm up the cup (grasp_offset_m): after the reach, d_go = 0.08 m
    # is within d_go_held = 0.03 of it, so the gripper closes; d_go = 0.10 m is not.
    d = Driver()
    s = statuses(st("receive", 4, 0.4, CUP))
    offered = scene(held_by="bob/right", d_go=0.4, obj="cup", humans=(BOB_OFFERS,))
    d.step(s, offered, n=3)
    ready = PlanResult(
        d.state.request.request_id, READY, trajectory=Traj(), info=(("grasp_offset_m", 0.06),)
    )
    d.step(s, offered, ready, RUNNING)
    d.step(s, offered, ready, RUNNING)
    d.step(s, offered, ready, DONE)
    assert d.state.step == "wait_object" and d.state.grasp_offset_m == 0.06
    d.step(s, scene(held_by="bob/right", d_go=0.10, obj="cup", humans=(BOB_OFFERS,)))
    assert d.state.step == "wait_object"
    d.step(s, scene(held_by="bob/right", d_go=0.08, obj="cup", humans=(BOB_OFFERS,)))
    assert (d.state.step, d.out.grip) == ("close", 1.0)


def test_a_spent_hand_needs_a_fresh_offer():
    # Bob handed the cup over and keeps his (now empty) hand out: GIVE is released toward it
    # (level 4) and PLACE too (level 8, gap 4 > K = 3 would even switch), yet the robot places
    # the cup. Only after Bob withdrew the hand and offers it again does GIVE count.
    d = Driver()
    s = statuses(st("receive", 4, 0.4, CUP))
    d.step(s, scene(held_by="bob/right", d_go=0.4, obj="cup", humans=(BOB_OFFERS,)), n=3)
    d.finish_motion(s, scene(held_by="bob/right", d_go=0.4, obj="cup", humans=(BOB_OFFERS,)))
    d.step(s, scene(held_by="bob/right", d_go=0.03, obj="cup", humans=(BOB_OFFERS,)))
    held = scene(holding="cup", held_by="robot", d_go=0.0, obj="cup", humans=(BOB_OFFERS,))
    d.step(s, held)
    d.finish_motion(s, held)
    assert d.state.phases[-1].success and d.state.spent_hand == ("bob", "right")
    give_back = statuses(st("give", 4, 0.4, CUP), st("place", 8, 0.8, PLACE_T))
    assert EX.indication(give_back, held, d.state.spent_hand).task == PLACE
    assert EX.indication(give_back, held).task == GIVE  # without the rule
    d.step(give_back, held, n=3)
    assert d.state.task == PLACE
    # A one-cycle flicker of the offering flag (tracker noise) does not refresh the hand;
    # 0.5 s (fresh_offer_s) withdrawn does.
    withdrawn = HumanAssessment("bob", tracked=True, hands=(HandAssessment("right"),))
    away = scene(holding="cup", held_by="robot", obj="cup", humans=(withdrawn,))
    d.step(give_back, away)
    d.step(give_back, held)
    assert d.state.spent_hand == ("bob", "right")
    d.step(give_back, away, n=49)
    assert d.state.spent_hand == ("bob", "right")
    d.step(give_back, away)
    assert d.state.spent_hand is None
    assert EX.indication(give_back, held, d.state.spent_hand).task == GIVE


def test_place_sequence_checks_placed():
    d = placing(8)
    s = statuses(st("place", 8, 0.8, PLACE_T))
    a = scene(holding="tape_box", held_by="robot")
    d.finish_motion(s, a)
    assert (d.state.step, d.out.grip) == ("open", 0.0)
    d.step(s, scene(placed=True), n=50)
    assert d.state.step == "retreat"
    d.finish_motion(s, scene(placed=True))
    assert d.state.phases[-1].success

    d = placing(8)
    d.finish_motion(s, a)
    d.step(s, scene(), n=50)
    d.finish_motion(s, scene())
    assert d.state.phases[-1].reason == "object not in the place target"


def test_handover_wait_fails_when_human_withdraws():
    d, a = giving()
    s = statuses(st("give", 5, 0.5, BOB))
    d.step(s, a, d.ready(), RUNNING)
    d.step(s, a, d.ready(), DONE)
    d.step(s, a, n=100)
    assert d.state.step == "wait_take"  # still offering: keeps waiting
    withdrawn = HumanAssessment("bob", tracked=True, hands=(HandAssessment("right"),))
    a = scene(holding="tape_box", held_by="robot", d_go=0.0, humans=(withdrawn,))
    n_phases = len(d.state.phases)
    d.step(s, a)
    # not ended at the hand: retract home with the object still gripped, then fail
    assert (d.state.task, d.state.step, d.out.grip) == (GIVE, "retract", 1.0)
    req = d.out.plan_request
    assert (req.step, req.goal.kind, req.goal.q, req.holding) == (
        "retract",
        GOAL_CONFIG,
        HOME,
        "tape_box",
    )
    assert len(d.state.phases) == n_phases
    d.finish_motion(s, a)
    r = d.state.phases[-1]
    assert (d.state.task, r.task, r.reason, d.out.grip) == (IDLE, GIVE, "human withdrew", 1.0)
    assert not r.success and d.state.failure == ""


def test_receive_wait_timeout_retracts_empty_then_fails():
    d = Driver()
    s = statuses(st("receive", 4, 0.4, CUP))
    a = scene(obj="cup", d_go=0.2, humans=(BOB_OFFERS,))
    d.step(s, a, n=3)
    assert (d.state.task, d.state.step) == (RECEIVE, "reach")
    d.finish_motion(s, a)
    assert (d.state.step, d.out.grip) == ("wait_object", 0.0)
    d.step(s, a, n=999)  # 10 s handover timeout: 1000 cycles after entering the wait
    assert d.state.step == "wait_object"
    d.step(s, a)
    assert (d.state.step, d.out.plan_request.holding, d.out.grip) == ("retract", None, 0.0)
    d.finish_motion(s, a)
    r = d.state.phases[-1]
    assert (d.state.task, r.task, r.success) == (IDLE, RECEIVE, False)
    assert r.reason == "object not between the fingers"


def test_rules():
    give = st("give", 5, 0.5, BOB)
    pick = st("pick", 6, 0.6, BOX)
    ind = EX.indication(statuses(give, pick), scene())
    assert (ind.task, ind.behavior, ind.target) == (PICK, "give", BOX)
    ind = EX.indication(statuses(give, pick), scene(holding="tape_box"))
    assert (ind.task, ind.behavior) == (GIVE, "give")
    ind = EX.indication(statuses(st("receive", 4, 0.4, CUP)), scene(holding="tape_box"))
    assert (ind.task, ind.behavior, ind.target) == (PLACE, "receive", PLACE_T)
    assert EX.indication(statuses(give), scene()) is None  # nothing to give, nothing to pick


class ShortTraj:
    duration = 0.1


class ScriptedWorld:
    """Behaviours + executive on a scripted world: plans are READY one cycle after a request
    and last 0.1 s; the gripper holds the object when closed at it; the human takes what the
    robot holds out in the `wait_take` step and stops offering."""

    def __init__(self):
        self.behaviors = [make_behavior(n, AttentionParams()) for n in BEHAVIORS]
        self.statuses = {b.name: b.initial_status() for b in self.behaviors}
        self.state, self.held_by = ExecutiveState(), None
        self.plan, self.ready_cycle, self.tasks = None, None, []

    def assessment(self):
        took = self.held_by == "bob/right"  # then the hand stops offering
        hand = HandAssessment(
            "right",
            c_dist_rt=0.5,
            c_reach_ht=0.3,
            offering=not took,
            holding="tape_box" if took else None,
        )
        bob = HumanAssessment(
            "bob", tracked=True, c_dist_rp=1.6, c_dist_hr=1.0, c_visib_hr=0.2, hands=(hand,)
        )
        d_go = 0.0 if self.held_by == "robot" else 0.35
        box = ObjectAssessment("tape_box", d_go=d_go, c_reach_ro=0.2, held_by=self.held_by)
        holding = "tape_box" if self.held_by == "robot" else None
        return Assessment(humans=(bob,), objects=(box,), holding=holding, d_gt=0.5)

    def run(self, cycles):
        for k in range(1, cycles + 1):
            a = self.assessment()
            for b in self.behaviors:
                self.statuses[b.name] = behavior_step(
                    b, AttentionalClock(), self.statuses[b.name], a
                )
            progress = IDLE_PROGRESS
            if self.plan is not None:
                tau = min(0.1, (k - self.ready_cycle) * 0.01)
                progress = (tau, 0.1, 1.0, 1.0 if tau >= 0.1 else 0.0)
            self.state, out = EX.step(self.state, self.statuses, a, self.plan, progress, k * 0.01)
            if not self.tasks or self.tasks[-1] != self.state.task:
                self.tasks.append(self.state.task)
            request = out.plan_request
            if request is not None and (
                self.plan is None or self.plan.request_id != request.request_id
            ):
                self.plan = PlanResult(request.request_id, READY, trajectory=ShortTraj())
                self.ready_cycle = k
            if self.state.step == "close" and out.grip == 1.0:
                self.held_by = "robot"
            if self.state.step == "wait_take":
                self.held_by = "bob/right"


def test_pick_then_give_closed_loop():
    world = ScriptedWorld()
    world.run(300)
    assert world.tasks == [IDLE, PICK, IDLE, GIVE, IDLE]
    records = [(r.task, r.success, r.reason) for r in world.state.phases]
    assert records == [(PICK, True, "done"), (GIVE, True, "done")]
    # PICK released at cycle 1 with period 5 (eq. 14 at d_go 0.35): activated at cycles 1, 6
    # and 11, the third activation starts the task
    assert world.state.phases[0].start_s == 0.11


def _place_then_human(d_gt, cycles=80):
    """Real behaviours: the robot carries the box (d_gt fixed, plan never ready) and bob
    arrives at cycle 50 holding out a free hand 0.6 m from the tool. Returns task per cycle."""
    behaviors = [make_behavior(n, AttentionParams()) for n in BEHAVIORS]
    statuses = {b.name: b.initial_status() for b in behaviors}
    state, tasks = ExecutiveState(), []
    hand = HandAssessment("right", c_dist_rt=0.6, c_reach_ht=0.3, offering=True)
    bob = HumanAssessment(
        "bob", tracked=True, c_dist_rp=1.6, c_dist_hr=1.0, c_visib_hr=0.2, hands=(hand,)
    )
    box = ObjectAssessment("tape_box", d_go=0.0, c_reach_ro=0.2, held_by="robot")
    for k in range(1, cycles + 1):
        humans = (bob,) if k >= 50 else ()
        a = Assessment(humans=humans, objects=(box,), holding="tape_box", d_gt=d_gt)
        for b in behaviors:
            statuses[b.name] = behavior_step(b, AttentionalClock(), statuses[b.name], a)
        state, _ = EX.step(state, statuses, a, None, IDLE_PROGRESS, k * 0.01)
        tasks.append(state.task)
    return tasks, statuses


def test_place_to_give_with_real_behaviour_levels():
    # PLACE at d_gt = 0.7: level 10, activated at cycles 1, 11, 21 -> starts at 21. GIVE
    # (activations at 1, 11, ..., 51): hand at 0.6 m, f1 = 9 * 0.6 / 1.5 + 1 = 4.6,
    # 0.8 * 4.6 + 0.2 * 10 = 5.68 -> 5. Gap 5 > 3 from cycle 51, GIVE activated at 51, 56, 61
    # -> switch at 61.
    tasks, statuses = _place_then_human(0.7)
    assert statuses["give"].level == 5
    assert tasks.index(PLACE) == 20 and tasks.index(GIVE) == 60
    # At d_gt = 0.5 PLACE's level is 7 (9 * 0.5 / 0.7 + 1 = 7.43): gap 2, PLACE is kept.
    tasks, _ = _place_then_human(0.5)
    assert GIVE not in tasks and tasks[-1] == PLACE


def test_a_blocked_place_is_given_up_and_the_fallback_runs():
    """A person blocks the basket: AVOID holds the arm (alpha 0) with the plan READY and tau
    stuck at 1.0. After stall_timeout_s = 20 s the PLACE ends failed "given up: blocked by
    bob", the FALLBACK (home, carrying the box) starts at once; no PLACE for 10 s after."""
    from attn_drake.tasks import FALLBACK

    d = placing()
    blocked = statuses(st("place", 8, 0.8, PLACE_T), st("avoid", 1, 0.0, Target(human="bob")))
    a = scene(holding="tape_box", held_by="robot")
    d.step(blocked, a, d.ready(), RUNNING)  # READY seen at t = 0.04
    start = d.cycle
    d.step(blocked, a, d.ready(), RUNNING, n=1990)  # tau 1.0 throughout: no progress
    assert d.state.task == PLACE  # 19.9 s without progress
    d.step(blocked, a, d.ready(), RUNNING, n=11)
    record = d.state.phases[-1]
    assert (record.task, record.success) == (PLACE, False)
    assert record.reason == "given up: blocked by bob"
    assert record.end_s == pytest.approx((start + 2000) * 0.01, abs=0.011)
    assert d.state.task == FALLBACK and d.state.step == "home"
    req = d.out.plan_request
    assert req.goal.kind == GOAL_CONFIG and req.goal.q == HOME and req.holding == "tape_box"
    d.finish_motion(blocked, a)
    assert d.state.task == IDLE and d.state.phases[-1].task == FALLBACK
    assert d.state.phases[-1].success
    d.step(statuses(st("place", 8, 0.8, PLACE_T)), a, n=900)  # within give_up_retry_s
    assert d.state.task == IDLE
    d.step(statuses(st("place", 8, 0.8, PLACE_T)), a, n=200)
    assert d.state.task == PLACE  # tries again


def test_progress_resets_the_stall_clock():
    d = placing()
    s = statuses(st("place", 8, 0.8, PLACE_T))
    a = scene(holding="tape_box", held_by="robot")
    for k in range(3000):  # 30 s of a slow motion: tau advances every cycle
        d.step(s, a, d.ready(), (k * 1e-3, 5.0, 0.1, 0.0))
    assert d.state.task == PLACE and not d.state.phases


def test_plans_failing_in_a_row_are_given_up():
    """Plans fail three times in a row (each retried after retry_delay_s): the third ends
    "given up: no path ..." and the fallback runs."""
    from attn_drake.tasks import FALLBACK

    d = Driver()
    s = statuses(st("pick", 5, 0.5, BOX))
    for _ in range(3):
        while d.state.task != PICK:
            d.step(s, scene())
        d.step(s, scene(), PlanResult(d.state.request.request_id, FAILED, reason="no IK"))
    reasons = [p.reason for p in d.state.phases]
    assert reasons[:2] == ["planning failed: no IK"] * 2
    assert reasons[2] == "given up: no path (3 plans failed in a row: no IK)"
    assert d.state.task == FALLBACK


def test_a_move_away_after_the_goal_that_cannot_be_planned_ends_the_task_successful():
    """PICK holds the box (grasp closed) and its lift fails to plan ("no IK for goal": a hand
    over the box, campaign seed 5 episode 23): the goal is met, so PICK ends successful,
    "done (the lift not planned: no IK for goal)", with no retry wait and no plan failure
    counted. The same failure of the approach, before the grasp, is a planning failure."""
    d = Driver()
    s = statuses(st("pick", 5, 0.5, BOX))
    while d.state.task != PICK:
        d.step(s, scene())
    d.finish_motion(s, scene())
    held = scene(holding="tape_box", held_by="robot")
    for _ in range(500):
        if d.state.step == "lift":
            break
        d.step(s, held)
    assert d.state.task == PICK and d.state.step == "lift"
    t = round(d.cycle * 0.01, 6)
    d.step(s, held, PlanResult(d.state.request.request_id, FAILED, reason="no IK for goal"))
    record = d.state.phases[-1]
    assert (record.task, record.success) == (PICK, True)
    assert record.reason == "done (the lift not planned: no IK for goal)"
    assert d.state.plan_failures == 0 and d.state.idle_until_s <= t + 0.02

    d = Driver()
    while d.state.task != PICK:
        d.step(s, scene())
    d.step(s, scene(), PlanResult(d.state.request.request_id, FAILED, reason="no IK for goal"))
    record = d.state.phases[-1]
    assert (record.success, record.reason) == (False, "planning failed: no IK for goal")


def test_phase_log_lists_the_running_task_as_unfinished():
    from attn_drake.executive import phase_log

    d = placing()
    log = phase_log(d.state, 5.0)
    assert len(log) == 1 and (log[0].task, log[0].success, log[0].end_s) == (PLACE, False, 5.0)
    assert log[0].reason == "unfinished (approach)"
    assert phase_log(ExecutiveState(), 5.0) == ()


def test_a_stall_under_the_separation_monitor_names_it():
    """alpha 0.8 from the executive, but the time scaling's alpha_s held at 0 (the monitor's
    limit) for 20 s: "given up: held by the separation monitor"."""
    d = placing()
    s = statuses(st("place", 8, 0.8, PLACE_T))
    a = scene(holding="tape_box", held_by="robot")
    held = (1.0, 2.0, 0.0, 0.0)  # tau 1.0, alpha_s 0
    d.step(s, a, d.ready(), held, n=2005)
    assert d.state.phases[-1].reason == "given up: held by the separation monitor"


def test_a_stall_is_named_by_what_held_the_arm_most_of_the_time():
    """A noisy limit: the monitor holds alpha_s at 0 on 3 cycles of 4 and lets it to 0.05 on
    the fourth (tau advancing 0.0001 s a cycle: 0.2 s in 20 s, under progress_tau_s), and
    the give-up's cycle is a free one: still "held by the separation monitor" (75 % of the
    cycles; the cause at the last cycle alone said "no progress"); held on 1 cycle of 4:
    "no progress". An AVOID stop by bob on 60 % of the cycles, the monitor on the rest:
    "blocked by bob", "(lost)" or "(unseen)" added when the poster knows bob only by the
    fail-safe distances of a lost track or of the unseen space."""
    s = statuses(st("place", 8, 0.8, PLACE_T))
    a = scene(holding="tape_box", held_by="robot")

    def stall(free):
        d, tau = placing(), 1.0
        for k in range(1, 2100):
            tau += 0.0001
            d.step(s, a, d.ready(), (tau, 2.0, 0.05 if free(k) else 0.0, 0.0))
            if d.state.task != PLACE:
                return k, d.state.phases[-1].reason

    last, reason = stall(lambda k: False)
    assert reason == "given up: held by the separation monitor"
    # the limit lets through every 4th cycle, the give-up's cycle among them
    k, reason = stall(lambda k: k % 4 == last % 4)
    assert k == last and reason == "given up: held by the separation monitor"
    k, reason = stall(lambda k: k % 4 != last % 4)  # held on 1 cycle of 4 only
    assert k == last and reason == "given up: no progress"


def test_a_crawl_under_the_separation_monitor_names_it():
    """alpha 0.4 from the executive, the time scaling's alpha_s 0.01 (each noisy stop of the
    monitor followed by the comfort ramp, campaign episode 126): tau advances 0.2 s in 20 s,
    under progress_tau_s, and alpha_s is under the 0.05 that progresses (2 x 0.5 / 20):
    "held by the separation monitor". The same alpha_s with the executive itself asking
    0.03 (AVOID slowing the arm), or alpha_s 0.05 under 0.4: "no progress"."""
    a = scene(holding="tape_box", held_by="robot")

    def stall(alpha, alpha_s):
        d, tau, s = placing(), 1.0, statuses(st("place", 8, alpha, PLACE_T))
        for _ in range(2100):
            tau += 0.0001
            d.step(s, a, d.ready(), (tau, 2.0, alpha_s, 0.0))
            if d.state.task != PLACE:
                return d.state.phases[-1].reason

    assert stall(0.4, 0.01) == "given up: held by the separation monitor"
    assert stall(0.03, 0.01) == "given up: no progress"
    assert stall(0.4, 0.05) == "given up: no progress"

    # bob tracked, known only by a lost track's distances, or by the unseen space's
    entries = {
        "bob": HumanAssessment("bob", tracked=True),
        "bob (lost)": HumanAssessment("bob", tracked=False, c_dist_rp=0.5, lost_s=2.0),
        "bob (unseen)": HumanAssessment("bob", tracked=False, c_dist_rp=0.0),
    }
    for who, bob in entries.items():
        a = scene(holding="tape_box", held_by="robot", humans=(bob,))
        d = placing()
        avoid = st("avoid", 1, 0.0, Target(human="bob"))
        for k in range(2010):
            if d.state.task != PLACE:
                break
            stats = statuses(st("place", 8, 0.8, PLACE_T), *([avoid] if k % 5 < 3 else []))
            d.step(stats, a, d.ready(), (1.0, 2.0, 0.0, 0.0))
        assert d.state.phases[-1].reason == f"given up: blocked by {who}"


def test_a_stalled_move_away_after_the_goal_ends_the_task_successful():
    """PLACE has let the box go into the basket (placed), then its retreat is held by the
    separation monitor (alpha 0.8, alpha_s 0, tau stuck) for stall_timeout_s = 20 s: the box
    is placed whether or not the arm got away, so PLACE ends successful, "done (the retreat
    given up: held by the separation monitor)", and the FALLBACK takes the arm home. The same
    stall in the approach (the box still held, nothing placed) is a failure."""
    from attn_drake.tasks import FALLBACK

    d = placing()
    s = statuses(st("place", 8, 0.8, PLACE_T))
    held_box = scene(holding="tape_box", held_by="robot")
    d.finish_motion(s, held_box)
    placed = scene(held_by=None, placed=True)
    for _ in range(500):
        if d.state.step == "retreat":
            break
        d.step(s, placed)
    assert d.state.task == PLACE and d.state.step == "retreat"
    held = (1.0, 2.0, 0.0, 0.0)  # tau 1.0, alpha_s 0
    d.step(s, placed, d.ready(), held, n=2005)
    record = d.state.phases[-1]
    assert (record.task, record.success) == (PLACE, True)
    assert record.reason == "done (the retreat given up: held by the separation monitor)"
    assert d.state.task == FALLBACK and d.out.plan_request.holding is None

    d = placing()
    d.step(s, held_box, d.ready(), held, n=2005)
    record = d.state.phases[-1]
    assert (record.success, record.reason) == (False, "given up: held by the separation monitor")
