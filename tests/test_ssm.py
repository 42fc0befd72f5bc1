"""ISO/TS 15066 speed-and-separation monitoring: hand-worked S_p, the monitor system, the
protective stop in the time scaling, and the `safety.ssm` switch."""

import math

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform

from attn_drake.assessment import Assessment, HandAssessment, HumanAssessment
from attn_drake.behaviors import BehaviorStatus
from attn_drake.geometry import lwr_chain_points, pair_terms
from attn_drake.params import AttentionParams
from attn_drake.planning.trajectory import JointTrajectory
from attn_drake.ssm import (
    SafetyConfig,
    averaged,
    averaging_window,
    max_alpha,
    monitor,
    point_speeds,
    protective_separation,
    retreat_clear,
    settle_time,
    stop_rate,
    stop_terms,
)
from attn_drake.systems.ssm import SeparationMonitor
from attn_drake.time_scaling import TimeScalingConfig, advance, advance_protected, smooth_alpha

P = AttentionParams()


def unsettled(**changes) -> SafetyConfig:
    """The monitor for an arm that stops with its path (no settle): the hand-worked numbers
    of the retreat, averaging and hand-speed tests leave the settle out (its own tests)."""
    return SafetyConfig(settle_ratio=0.0, **changes)


def test_max_alpha_solves_s_p_equal_to_the_separation():
    # d = 0.2 m (< 0.5: v_h = 2.0), v1 = 0.5 m/s, stop rate 10 /s, T_r = 0.03 s, Z = 0.01 m:
    # 0.025 a^2 + 0.215 a - 0.13 = 0 -> a = (-0.215 + sqrt(0.059225)) / 0.05 = 0.5672
    a = max_alpha(0.2, 0.5, 10.0, 2.0, 0.03, 0.01)
    assert a == pytest.approx(0.56725, abs=1e-4)
    t_s = a / 10.0
    s_p = protective_separation(2.0, 0.03, t_s, a * 0.5, a * 0.5 * t_s / 2, 0.0, 0.0, 0.01)
    assert s_p == pytest.approx(0.2)
    # far: no clamp; a robot at rest too close (v_h T_r + Z = 0.07 > 0.05): stop
    assert max_alpha(1.0, 0.5, 10.0, 1.6, 0.03, 0.01) == 1.0
    assert max_alpha(0.05, 0.5, 10.0, 2.0, 0.03, 0.01) == 0.0


def test_max_alpha_holds_the_arms_settle():
    """As above with the arm's speed halving per 10 ms cycle after its path stops: a = 0.24258,
    v_r = 0.12129 m/s, T_settle = 0.01 log2(0.12129 / 0.01) = 0.036004 s, T_s = 0.024258 +
    0.036004 = 0.060262 s; S_p = 2.0 x (0.03 + 0.060262) + 0.12129 x 0.03 + 0.12129 x
    (0.012129 + 0.036004) + 0.01 = 0.180524 + 0.003639 + 0.005838 + 0.01 = 0.2. Below
    0.01 m/s no settle: at d = 0.074 the quadratic's root stands, (-0.215 + sqrt(0.215^2 + 4 x
    0.025 x 0.004)) / 0.05 = 0.01856 (v_r 0.00928 m/s)."""
    a = max_alpha(0.2, 0.5, 10.0, 2.0, 0.03, 0.01, 0.5)
    assert a == pytest.approx(0.24258, abs=1e-5)
    assert settle_time(a * 0.5, 0.5) == pytest.approx(0.036004, abs=1e-6)
    t_s, s_s = stop_terms(a, a * 0.5, 10.0, 0.5)
    assert t_s == pytest.approx(0.060262, abs=1e-6)
    assert protective_separation(2.0, 0.03, t_s, a * 0.5, s_s, 0.0, 0.0, 0.01) == pytest.approx(0.2)
    slow = max_alpha(0.074, 0.5, 10.0, 2.0, 0.03, 0.01, 0.5)
    assert slow == pytest.approx(0.01856, abs=1e-5)
    assert slow * 0.5 < 0.01 and settle_time(slow * 0.5, 0.5) == 0.0
    assert settle_time(0.25, 0.0) == 0.0
    with pytest.raises(ValueError, match="settle_ratio"):
        SafetyConfig(settle_ratio=1.0).validate()


def test_stop_rate_from_the_joint_limits():
    # q' = (0.5, -0.25, 0...) with a = 5 rad/s^2: min(5 / 0.5, 5 / 0.25) = 10 /s
    assert stop_rate([0.5, -0.25, 0, 0, 0, 0, 0], [5.0] * 7) == pytest.approx(10.0)
    assert math.isinf(stop_rate([0.0] * 7, [5.0] * 7))


def walker(d_hr, name="bob"):
    return HumanAssessment(name=name, tracked=True, c_dist_rp=1.0, c_dist_hr=d_hr, c_visib_hr=0.1)


def test_monitor_clamps_for_a_person_walking_at_the_arm():
    """A person walking at the arm: as the separation shrinks the allowed alpha falls (1.6 m/s
    beyond 0.5 m, 2.0 within), down to a stop once v_h T_r + Z exceeds it; at 0.2 m the
    allowed alpha holds the arm's settle (0.24258, `test_max_alpha_holds_the_arms_settle`)."""
    c = SafetyConfig()
    limits = []
    for d in (1.0, 0.5, 0.3, 0.2, 0.1, 0.06):
        s = monitor(Assessment(humans=(walker(d),)), 0.5, np.zeros(3), 10.0, c, P.avoid,
                    {"bob": 0.03}, {"bob": 0.0})  # fmt: skip
        limits.append(s.limit)
        assert s.human == "bob" and s.separation == d
    assert limits[0] == 1.0 and limits[3] == pytest.approx(0.24258, abs=1e-5)  # settle
    assert all(x >= y for x, y in zip(limits, limits[1:])) and limits[-1] == 0.0
    # a lost human (fail-safe distances) counts too
    # (default T_r 0.02 s: v_h T_r + Z = 0.05 > 0.04)
    lost = HumanAssessment(name="bob", tracked=False, c_dist_rp=1.0, c_dist_hr=0.04)
    s = monitor(Assessment(humans=(lost,)), 0.5, np.zeros(3), 10.0, c, P.avoid, {}, {})
    assert s.limit == 0.0


def test_monitor_caps_the_tool_speed_toward_the_exempt_hand():
    # handover with bob's right hand 0.1 m ahead of the tool (x); tool at 0.4 m/s along x
    # at alpha 1: the cap 0.1 m/s gives alpha <= 0.25; the exempt distance 0.4 m is free
    hand = HandAssessment("right", position=(0.1, 0.0, 1.0), c_dist_rt=0.1, approach_speed=0.0)
    bob = HumanAssessment(name="bob", tracked=True, c_dist_rp=1.0, c_dist_hr=0.0,
                          c_dist_hr_exempt=0.4, c_visib_hr=0.1, hands=(hand,))  # fmt: skip
    a = Assessment(humans=(bob,), handover=("bob", "right"), tool_position=(0.0, 0.0, 1.0))
    s = monitor(a, 0.4, np.array([0.4, 0.0, 0.0]), 10.0, SafetyConfig(), P.avoid, {}, {})
    assert s.limit == pytest.approx(0.25) and s.separation == 0.4
    # without the handover the hand is part of the body: 0 m, stop
    s = monitor(Assessment(humans=(bob,), tool_position=(0, 0, 1)), 0.4, np.zeros(3), 10.0,
                SafetyConfig(), P.avoid, {}, {})  # fmt: skip
    assert s.limit == 0.0


def test_protective_stop_is_faster_than_the_comfort_stop():
    # stop rate 10 /s: |alpha_s| 1 -> 0 in 10 cycles of 10 ms; the comfort tracker (r = 1,
    # a = 2) needs 1.5 s
    config = TimeScalingConfig()
    alpha_s, comfort, rate, steps = 1.0, 1.0, 0.0, 0
    while alpha_s > 0.0:
        _, alpha_s, comfort, rate = advance_protected(
            0.0, alpha_s, comfort, rate, 1.0, [1.0] * 9 + [0.0], 10.0, 0.01, 5.0, config
        )
        steps += 1
    assert steps == 10
    alpha_s, rate, steps = 1.0, 0.0, 0
    while alpha_s > 0.0:
        alpha_s, rate = smooth_alpha(alpha_s, rate, 0.0, 0.01, config)
        steps += 1
    assert steps >= 140
    # backwards too; within the limit the tracker alone
    step = advance_protected(0.0, -0.8, -0.8, 0.0, -1.0, [0.5], 10.0, 0.01, 5.0, config)
    assert step[1] == pytest.approx(-0.7)
    step = advance_protected(1.0, 0.3, 0.3, 0.2, 0.3, [0.5], 10.0, 0.01, 5.0, config)
    assert (step[0], step[1], step[3]) == advance(1.0, 0.3, 0.2, 0.3, 0.01, 5.0, config)
    assert step[2] == step[1]


def _monitor_system():
    system = SeparationMonitor(SafetyConfig(), P, RigidTransform([0, 0, 0.75]), {}, {})
    context = system.CreateDefaultContext()
    system.GetInputPort("arm_state").FixValue(context, np.zeros(14))
    q_prime = np.array([0.0, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0])  # J2 swings the upright arm
    system.GetInputPort("path_velocity").FixValue(context, q_prime)
    return system, context


def test_monitor_system_outputs_the_limit_and_numbers():
    system, context = _monitor_system()
    port = system.GetInputPort("assessment")
    port.FixValue(context, AbstractValue.Make(Assessment(humans=(walker(2.0),))))
    numbers = system.GetOutputPort("ssm_numbers").Eval(context)
    # J2 at 0.4 rad/s, tool 1.178 - 0.31 + 0.10 = 0.968 m from J2: v1 = 0.387 m/s
    assert numbers[3] == pytest.approx(0.4 * (1.178 - 0.31 + 0.10), rel=1e-3)
    assert numbers[2] == 1.0 and system.GetOutputPort("alpha_limit").Eval(context)[0] == 1.0
    port.FixValue(context, AbstractValue.Make(Assessment(humans=(walker(0.05),))))
    assert system.GetOutputPort("alpha_limit").Eval(context)[0] == 0.0
    # AVOID's protective stop is passed on as a limit 0; its look-away stop is not
    port.FixValue(context, AbstractValue.Make(Assessment(humans=(walker(2.0),))))
    stop = BehaviorStatus("avoid", released=True, alpha=0.0, sigma=(1.0, 0.1, 0.1, 0.0))
    system.GetInputPort("avoid_status").FixValue(context, AbstractValue.Make(stop))
    assert system.GetOutputPort("alpha_limit").Eval(context)[0] == 0.0
    blind = BehaviorStatus("avoid", released=True, alpha=0.0, sigma=(1.0, 0.8, 0.9, 0.0))
    system.GetInputPort("avoid_status").FixValue(context, AbstractValue.Make(blind))
    assert system.GetOutputPort("alpha_limit").Eval(context)[0] == 1.0


def test_point_speeds_with_the_chain_given_and_the_travel_norm_are_the_same_numbers():
    """The chain at q handed to `point_speeds` (the monitor computes it once per cycle)
    changes nothing; `_norm` is `np.linalg.norm` of a 1-D array to the bit; a non-finite
    chain has no capsule terms."""
    from attn_drake.geometry import stacked_robot_terms
    from attn_drake.ssm import _norm

    R, p = np.eye(3), np.array([0.0, 0.0, 0.75])
    q, dq = np.full(7, 0.2), np.linspace(0.1, 0.7, 7)
    plain = point_speeds(q, dq, R, p)
    given = point_speeds(q, dq, R, p, chain=lwr_chain_points(q, R, p))
    assert plain[0] == given[0] and np.array_equal(plain[1], given[1])
    rng = np.random.default_rng(3)
    for v in rng.normal(0.0, [1e-9, 1.0, 1e3], (500, 3)):
        assert _norm(v) == float(np.linalg.norm(v))
    nan = [(math.nan, 0.0, 0.0)] * 10
    assert stacked_robot_terms(lwr_chain_points(q, R, p), nan) is None


def test_safety_ssm_switch_builds_with_and_without_the_monitor():
    from attn_drake.diagrams.build import build_diagram
    from attn_drake.sims.scenario import load_scenario

    _, scenario = load_scenario("too_close")
    assert build_diagram(scenario).HasSubsystemNamed("separation_monitor")
    _, scenario = load_scenario("too_close", ["safety.ssm=false"])
    assert not build_diagram(scenario).HasSubsystemNamed("separation_monitor")
    with pytest.raises(ValueError, match="stop_accel"):
        SafetyConfig(stop_accel=[1.0]).validate()


def test_handover_mode_caps_speed_instead_of_s_p_for_the_target_person_only():
    """bob's handover in its final approach (hand 0.3 m from the tool, exempt distance
    0.1 m, inside S_p): no S_p for him, every arm point capped at 0.25 m/s: with v1 = 0.5
    alpha <= 0.5. alice, 0.1 m from the arm too, keeps the full S_p: a stop."""
    hand = HandAssessment("right", position=(0.3, 0.0, 1.0), c_dist_rt=0.3, approach_speed=0.0)
    bob = HumanAssessment(name="bob", tracked=True, c_dist_rp=1.0, c_dist_hr=0.0,
                          c_dist_hr_exempt=0.1, c_visib_hr=0.1, hands=(hand,))  # fmt: skip
    a = Assessment(humans=(bob,), handover=("bob", "right"), tool_position=(0.0, 0.0, 1.0))
    reaction = {"bob": 0.1, "alice": 0.1}
    s = monitor(a, 0.5, np.zeros(3), 10.0, SafetyConfig(), P.avoid, reaction, {})
    assert s.limit == pytest.approx(0.5) and math.isnan(s.s_p)
    alice = walker(0.1, name="alice")
    a = Assessment(humans=(bob, alice), handover=("bob", "right"), tool_position=(0, 0, 1))
    s = monitor(a, 0.5, np.zeros(3), 10.0, SafetyConfig(), P.avoid, reaction, {})
    assert s.limit == 0.0 and s.human == "alice"
    # bob's hand 0.6 m from the tool (beyond handover_radius 0.5: not the final approach)
    # while his exempt distance equals his whole-body one (the hand is not his nearest part):
    # no hand-over mode, S_p holds: 0.1 m is inside it, a stop
    far = HandAssessment("right", position=(0.6, 0.0, 1.0), c_dist_rt=0.6, approach_speed=0.0)
    bob = HumanAssessment(name="bob", tracked=True, c_dist_rp=1.0, c_dist_hr=0.1,
                          c_dist_hr_exempt=0.1, c_visib_hr=0.1, hands=(far,))  # fmt: skip
    a = Assessment(humans=(bob,), handover=("bob", "right"), tool_position=(0.0, 0.0, 1.0))
    s = monitor(a, 0.5, np.zeros(3), 10.0, SafetyConfig(), P.avoid, reaction, {})
    assert s.limit == 0.0 and s.s_p > 0.1


def _retreat(clear):
    return lambda h, clear_of, slack: clear


def test_outside_the_rest_s_p_only_a_clear_retreat_moves_capped():
    """bob at 0.06 m, T_r 0.02 s: just outside the S_p of an arm at rest, 2.0 x 0.02 + 0.01
    = 0.05; v1 = 0.5 m/s, stop rate 10 /s: the clamp allows 0.04736 (0.05 + 0.21 a + 0.025 a^2
    = 0.06). A path that retreats moves at 0.25 / 0.5 = 0.5, logged with the S_p of that speed,
    2.0 x (0.02 + 0.05) + 0.25 x 0.02 + 0.25 x 0.05 / 2 + 0.01 = 0.16125 (above the
    separation); one that does not, an unknown one, or bob lost: the clamp, or a stop."""
    c, a = unsettled(), Assessment(humans=(walker(0.06),))
    s = monitor(a, 0.5, np.zeros(3), 10.0, c, P.avoid, {}, {}, _retreat(True))
    assert s.limit == pytest.approx(0.5) and s.s_p == pytest.approx(0.16125)
    assert s.separation == 0.06
    for clear in (False, None):
        s = monitor(a, 0.5, np.zeros(3), 10.0, c, P.avoid, {}, {}, _retreat(clear))
        assert s.limit == pytest.approx(0.04736, abs=1e-5) and s.s_p == pytest.approx(0.06)
    no_test = monitor(a, 0.5, np.zeros(3), 10.0, c, P.avoid, {}, {})
    assert no_test.limit == pytest.approx(0.04736, abs=1e-5)
    # at the start of a path (v1 = 0) alpha is not capped: the time scaling ramps it up
    assert monitor(a, 0.0, np.zeros(3), 10.0, c, P.avoid, {}, {}, _retreat(True)).limit == 1.0
    lost = HumanAssessment(name="bob", tracked=False, c_dist_rp=1.0, c_dist_hr=0.04)
    s = monitor(Assessment(humans=(lost,)), 0.5, np.zeros(3), 10.0, c, P.avoid, {}, {},
                _retreat(True))  # fmt: skip
    assert s.limit == 0.0
    off = unsettled(retreat_speed=0.0)
    s = monitor(a, 0.5, np.zeros(3), 10.0, off, P.avoid, {}, {}, _retreat(True))
    assert s.limit == pytest.approx(0.04736, abs=1e-5)


def test_inside_the_rest_s_p_even_a_clear_retreat_stops():
    """bob at 0.04 m, inside the at-rest S_p 0.05 (T_r 0.02 s): a hand lunging at 2.0 m/s
    from him now covers 0.04 m in 0.02 s, before the monitor sees it, so the arm stops on a
    clear retreat too (campaign seed 5 episode 525: 0.30 m from a person tracked 300 ms late,
    at-rest S_p 0.69 m; she swept her forearm into the retreating arm). The at-rest S_p is
    the clamp's, of the averaged separation (window 2: T_r 0.025 s, so 0.06 m): a mean of
    0.045 m stops the arm although this cycle's body is at 0.06 m; a mean of 0.065 m lets the
    retreat move it although this cycle's body is at 0.04 m."""
    c = unsettled()
    s = monitor(Assessment(humans=(walker(0.04),)), 0.5, np.zeros(3), 10.0, c, P.avoid, {}, {},
                _retreat(True))  # fmt: skip
    assert s.limit == 0.0 and s.s_p == pytest.approx(0.05)
    for now, past, limit in ((0.06, 0.03, 0.0), (0.04, 0.09, 0.5)):
        s = monitor(Assessment(humans=(walker(now),)), 0.5, np.zeros(3), 10.0, c, P.avoid,
                    {}, {}, _retreat(True), {"bob": [past]}, {"bob": 2}, 0.01,
                    {"bob": 1})  # fmt: skip
        assert s.limit == limit and s.separation == pytest.approx((now + past) / 2)
    # 300 ms late, T_r 0.32 s: the at-rest S_p is 2.0 x 0.32 + 0.01 = 0.65 m below 0.5 m (a
    # stop at 0.30 and 0.45 m) and 1.6 x 0.32 + 0.01 = 0.522 m beyond (ISO 13855's speeds): at
    # 0.55 m the clamp allows 0.08691 (0.522 + 0.32 a + 0.025 a^2 = 0.55), a clear retreat 0.5
    late = {"bob": 0.32}
    for d, clear, limit in ((0.30, True, 0.0), (0.45, True, 0.0), (0.55, False, 0.08691),
                            (0.55, True, 0.5)):  # fmt: skip
        s = monitor(Assessment(humans=(walker(d),)), 0.5, np.zeros(3), 10.0, c, P.avoid, late,
                    {}, _retreat(clear))  # fmt: skip
        assert s.limit == pytest.approx(limit, abs=1e-5)


def test_no_retreat_while_a_hand_of_the_person_moves_faster_than_the_retreat_speed():
    """bob at 0.06 m, just outside the rest S_p 0.05 (as above), his path clear to retreat:
    with his hands at 0.25 m/s (the default `retreat_hand_speed`, as fast as any retreating
    arm point) the arm moves at the cap 0.5; one hand at 0.3 m/s, or one perceived without a
    speed, and it keeps the clamp's 0.04736: a hand lunging at the arm outruns the retreat
    (campaign episode 425)."""
    c = unsettled()

    def bob(speed):
        hands = (HandAssessment("left", position=(0.5, 0.2, 1.0), speed=0.1),
                 HandAssessment("right", position=(0.5, -0.2, 1.0), speed=speed))  # fmt: skip
        return Assessment(humans=(HumanAssessment(name="bob", tracked=True, c_dist_rp=1.0,
                                                  c_dist_hr=0.06, hands=hands),))  # fmt: skip

    assert (
        monitor(bob(0.25), 0.5, np.zeros(3), 10.0, c, P.avoid, {}, {}, _retreat(True)).limit == 0.5
    )
    for speed in (0.3, None):
        s = monitor(bob(speed), 0.5, np.zeros(3), 10.0, c, P.avoid, {}, {}, _retreat(True))
        assert s.limit == pytest.approx(0.04736, abs=1e-5) and s.s_p == pytest.approx(0.06)
    slow = unsettled(retreat_hand_speed=0.35)
    assert (
        monitor(bob(0.3), 0.5, np.zeros(3), 10.0, slow, P.avoid, {}, {}, _retreat(True)).limit
        == 0.5
    )
    with pytest.raises(ValueError, match="retreat_hand_speed"):
        SafetyConfig(retreat_hand_speed=-0.1).validate()


def test_a_hand_faster_than_iso_s_speed_raises_the_human_speed():
    """bob at 0.30 m, T_r 0.02 s, v1 0.5 m/s, stop rate 10 /s. With ISO's 2.0 m/s the clamp
    allows 1 (0.025 a^2 + 0.21 a - 0.25 = 0 at a = 1.057); a hand of his perceived at
    3.0 m/s makes v_h 3.0: 0.025 a^2 + 0.31 a - 0.23 = 0, a = 0.70217 (a hand reaching at
    3.2 m/s, campaign seed 5 episode 116 with an ideal tracker); at 1.5 m/s, or without a
    perceived speed, ISO's value stands."""

    def bob(speed):
        hand = HandAssessment("left", position=(0.5, 0.2, 1.0), speed=speed)
        return Assessment(humans=(HumanAssessment(name="bob", tracked=True, c_dist_rp=1.0,
                                                  c_dist_hr=0.30, hands=(hand,)),))  # fmt: skip

    c = unsettled()
    assert monitor(bob(None), 0.5, np.zeros(3), 10.0, c, P.avoid, {}, {}).limit == 1.0
    assert monitor(bob(1.5), 0.5, np.zeros(3), 10.0, c, P.avoid, {}, {}).limit == 1.0
    s = monitor(bob(3.0), 0.5, np.zeros(3), 10.0, c, P.avoid, {}, {})
    assert s.limit == pytest.approx(0.70217, abs=1e-5)
    # its S_p: 3.0 x (0.02 + 0.070217) + 0.351 x 0.02 + 0.351 x 0.070217 / 2 + 0.01 = 0.30
    assert s.s_p == pytest.approx(0.30, abs=1e-6)


def test_the_averaging_window_minimises_the_margin_of_the_mean():
    """z_d / sqrt(N) + v_h (N - 1) dt / 2 at 2.0 m/s and 10 ms. Z_d 0.144 m (sigma 4.8 cm):
    N = 1..5 cost 0.144, 0.1118, 0.1031, 0.1020, 0.1044 -> 4. Z_d 0.06: 0.06, 0.0524,
    0.0546 -> 2. Z_d 0.03: 0.03 against 0.0312 -> 1 (no averaging)."""
    assert averaging_window(0.144, 2.0, 0.01) == 4
    assert averaging_window(0.06, 2.0, 0.01) == 2
    assert averaging_window(0.03, 2.0, 0.01) == 1
    assert averaging_window(0.0, 2.0, 0.01) == 1
    assert averaging_window(10.0, 2.0, 0.01) == 8  # never longer than AVERAGE_LONGEST


def test_the_averaged_separation_has_the_mean_s_noise_and_lag():
    """Now 0.30 m after 0.40, 0.36, 0.32, 0.34 (oldest first), window 4: the mean of the last
    four, 0.33 m; Z_d 0.144 / 2 = 0.072 m; T_r 0.03 + 1.5 cycles = 0.045 s. With one earlier
    separation only: their mean, Z_d / sqrt 2, half a cycle more."""
    d, z, t_r = averaged(0.30, [0.40, 0.36, 0.32, 0.34], 4, 0.144, 0.03, 0.01)
    assert (d, z, t_r) == pytest.approx((0.33, 0.072, 0.045))
    d, z, t_r = averaged(0.30, [0.34], 4, 0.144, 0.03, 0.01)
    assert (d, z, t_r) == pytest.approx((0.32, 0.144 / math.sqrt(2), 0.035))
    assert averaged(0.30, [0.34], 1, 0.144, 0.03, 0.01) == (0.30, 0.144, 0.03)


def test_the_monitor_clamps_on_the_averaged_separation():
    """bob tracked with 4.8 cm noise (Z_d 0.144, window 4), T_r 0.03 s, v1 0.5 m/s, stop rate
    10 /s, now at 0.30 m after 0.36, 0.32, 0.34: d 0.33, T_r 0.045, Z 0.072 + 0.01, so
    0.025 a^2 + 0.2225 a - 0.158 = 0 -> a = 0.6610. Without the mean (window 1): d 0.30, Z
    0.154, 0.025 a^2 + 0.215 a - 0.086 = 0 -> a = 0.3829."""
    a = Assessment(humans=(walker(0.30),))
    args = (a, 0.5, np.zeros(3), 10.0, unsettled(), P.avoid, {"bob": 0.03}, {"bob": 0.144})
    s = monitor(*args, None, {"bob": [0.36, 0.32, 0.34]}, {"bob": 4}, 0.01)
    assert s.limit == pytest.approx(0.66102, abs=1e-4) and s.separation == pytest.approx(0.33)
    assert monitor(*args).limit == pytest.approx(0.38295, abs=1e-4)


def test_the_retreat_test_judges_the_body_perceived_this_cycle():
    """bob at 0.26 m now after 0.27, 0.26, 0.27 (window 4, Z_d 0.144, T_r 0.05 s): the mean
    0.265 m is inside the S_p of half the retreat's cap, 0.212 + 0.2325 a + 0.025 a^2 at
    a = 0.25: 0.2717 (at-rest 2.0 x 0.065 + 0.072 + 0.01 = 0.212), so the retreat is asked
    (v1 0.5, stop rate 10 /s: cap 0.5, T_s 0.05 s). It judges the body perceived this cycle,
    with that body's own error: outside its at-rest S_p, 2.0 x 0.05 + 0.154 = 0.254 m;
    clear_of = 2.0 x 0.1 + 0.25 x 0.05 + 0.25 x 0.05 / 2 + 0.154 = 0.37275 m and slack
    0.05 + 0.154 / 0.26 = 0.64231 (with the mean's: 0.3345 and 0.35943, campaign episode
    33). Whether it is asked is the mean's: at 0.25 m now (inside its own 0.254) with the
    mean 0.2625 m it is; after 0.19, 0.19, 0.19 (mean 0.2075, inside 0.212) it is not."""
    asked = []

    def retreat(h, clear_of, slack):
        asked.append((clear_of, slack))
        return True

    def cycle(now, past=(0.27, 0.26, 0.27)):
        return monitor(Assessment(humans=(walker(now),)), 0.5, np.zeros(3), 10.0,
                       unsettled(), P.avoid, {"bob": 0.05}, {"bob": 0.144}, retreat,
                       {"bob": list(past)}, {"bob": 4}, 0.01, {"bob": 3})  # fmt: skip

    s = cycle(0.26)
    assert s.limit == 0.5 and s.separation == pytest.approx(0.265)
    assert asked == [pytest.approx((0.37275, 0.642308))]
    assert cycle(0.25).limit == 0.5 and len(asked) == 2
    s = cycle(0.26, (0.19, 0.19, 0.19))
    assert s.limit == 0.0 and len(asked) == 2


def _cycles(system):
    """(context, step): step() runs the system's update of the context's cycle, as the
    simulator does, and moves to the next cycle (10 ms)."""
    from pydrake.systems.analysis import Simulator

    simulator = Simulator(system)
    context = simulator.get_mutable_context()

    def step():
        simulator.AdvanceTo(round(context.get_time() / 0.01 + 1) * 0.01)

    return context, step


def test_the_monitor_system_averages_the_separations_of_consecutive_cycles():
    """The system keeps each person's separations: fed bob at 0.36, 0.32, 0.34 m on three
    cycles, then 0.30 m, it logs 0.33 m (window 4, as above); a cycle he is not in the
    poster, lost (his fail-safe distance, used as it is) or in hand-over mode (his exempt
    distance) starts his mean again."""
    system = SeparationMonitor(
        SafetyConfig(), P, RigidTransform([0, 0, 0.75]), {"bob": 0.03}, {"bob": 0.144}, 0.01
    )
    context, step = _cycles(system)
    system.GetInputPort("arm_state").FixValue(context, np.zeros(14))
    system.GetInputPort("path_velocity").FixValue(context, np.zeros(7))
    port, out = system.GetInputPort("assessment"), system.GetOutputPort("ssm_numbers")

    def cycle(humans, **fields):
        port.FixValue(context, AbstractValue.Make(Assessment(humans=humans, **fields)))
        before = out.Eval(context)[1]
        step()
        return before

    for d in (0.36, 0.32, 0.34):
        cycle((walker(d),))
    assert cycle((walker(0.30),)) == pytest.approx(0.33)
    assert math.isnan(cycle(()))  # nobody in the poster
    assert cycle((walker(0.40),)) == pytest.approx(0.40)
    assert cycle((walker(0.30),)) == pytest.approx(0.35)
    # lost: his fail-safe distance as it is, and it starts his mean again
    lost = HumanAssessment(name="bob", tracked=False, c_dist_rp=1.0, c_dist_hr=0.20)
    assert cycle((lost,)) == pytest.approx(0.20)
    assert cycle((walker(0.30),)) == pytest.approx(0.30)
    # in hand-over mode (his hand 5 cm from the tool in a GIVE's final approach) the monitor
    # logs his exempt distance, 0.3 m, and it does not enter the mean after it
    hand = HandAssessment("right", position=(0.0, 0.0, 1.0), c_dist_rt=0.05, approach_speed=0.0)
    giving = HumanAssessment(name="bob", tracked=True, c_dist_rp=1.0, c_dist_hr=0.05,
                             c_dist_hr_exempt=0.3, c_visib_hr=0.1, hands=(hand,))  # fmt: skip
    assert cycle((giving,), handover=("bob", "right"), tool_position=(0.0, 0.0, 1.0)) == (
        pytest.approx(0.3)
    )
    assert cycle((walker(0.05),)) == pytest.approx(0.05)


def test_in_the_diagram_the_mean_counts_each_perception_once():
    """Wired as in the station, the spatial reasoning's assessment a state its unrestricted
    update advances: the limit the time scaling reads (in its own update, on the same
    context) averages the last 4 distinct perceptions. Fed 0.36, 0.32, 0.34, 0.30, 0.38 m on
    consecutive cycles, it reads 0.33 then (0.32 + 0.34 + 0.30 + 0.38) / 4 = 0.335 m; a
    history stored after the new assessment (the eleventh session's) read 0.315, 0.35."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder, LeafSystem

    distances = (0.36, 0.32, 0.34, 0.30, 0.38)

    class Poster(LeafSystem):
        def __init__(self):
            super().__init__()
            k = self.DeclareDiscreteState(1)
            self.DeclarePeriodicUnrestrictedUpdateEvent(0.01, 0.0, self._advance)
            self.DeclareAbstractOutputPort(
                "assessment",
                lambda: AbstractValue.Make(Assessment()),
                lambda c, out: out.set_value(
                    Assessment(humans=(walker(distances[int(c.get_discrete_state(k)[0])]),))
                ),
                prerequisites_of_calc={self.xd_ticket()},
            )

        def _advance(self, context, state):
            x = context.get_discrete_state().get_value()[0]
            state.get_mutable_discrete_state(0).SetFromVector([min(x + 1, 4)])

    class Reader(LeafSystem):  # reads the numbers in its update, as the time scaling does
        def __init__(self):
            super().__init__()
            self.DeclareVectorInputPort("numbers", 5)
            self.seen = []
            self.DeclarePeriodicUnrestrictedUpdateEvent(0.01, 0.0, self._read)

        def _read(self, context, state):
            self.seen.append(float(self.get_input_port().Eval(context)[1]))

    builder = DiagramBuilder()
    poster, reader = builder.AddSystem(Poster()), builder.AddSystem(Reader())
    system = builder.AddSystem(
        SeparationMonitor(
            SafetyConfig(), P, RigidTransform([0, 0, 0.75]), {"bob": 0.03}, {"bob": 0.144}
        )
    )
    builder.Connect(poster.get_output_port(), system.GetInputPort("assessment"))
    builder.Connect(system.GetOutputPort("ssm_numbers"), reader.get_input_port())
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    system.GetInputPort("arm_state").FixValue(
        system.GetMyMutableContextFromRoot(context), np.zeros(14)
    )
    system.GetInputPort("path_velocity").FixValue(
        system.GetMyMutableContextFromRoot(context), np.zeros(7)
    )
    Simulator(diagram, context).AdvanceTo(0.045)  # the updates at 0, ..., 0.04
    assert reader.seen[3:] == pytest.approx([0.33, 0.335])


def test_just_outside_the_rest_s_p_a_retreat_is_not_held_to_the_boundary_clamp():
    """bob at 0.051 m, just beyond the rest S_p 0.05: the clamp allows about 0.005 (S_p(a) =
    0.05 + 0.21 a + 0.025 a^2 = 0.051); a clear retreat still moves at 0.5, so noise that
    carries the separation across 0.05 does not toggle the arm between 0.5 and 0.005. Far
    enough that the clamp allows more than half the cap (0.2 m: 0.567), it is not asked."""
    c, a = unsettled(), Assessment(humans=(walker(0.051),))
    s = monitor(a, 0.5, np.zeros(3), 10.0, c, P.avoid, {}, {}, _retreat(False))
    assert s.limit == pytest.approx(0.001 / 0.21, rel=0.01)
    assert monitor(a, 0.5, np.zeros(3), 10.0, c, P.avoid, {}, {}, _retreat(True)).limit == 0.5
    s = monitor(Assessment(humans=(walker(0.2),)), 0.5, np.zeros(3), 10.0, c, P.avoid,
                {"bob": 0.03}, {"bob": 0.0}, _retreat(None))  # fmt: skip
    assert s.limit == pytest.approx(0.56725, abs=1e-4)
    # nor above half the cap: at 0.11525 m the clamp allows 0.3 (0.05 + 0.21 x 0.3 + 0.025 x
    # 0.09), over 0.5 x 0.5, and a clear retreat keeps it
    a = Assessment(humans=(walker(0.11525),))
    s = monitor(a, 0.5, np.zeros(3), 10.0, c, P.avoid, {}, {}, _retreat(True))
    assert s.limit == pytest.approx(0.3, abs=1e-6)


def test_the_retreat_clear_of_distance_is_the_s_p_of_a_point_at_retreat_speed():
    """bob at 0.06 m, T_r 0.02 s, v1 0.5, stop rate 10 /s: alpha 0.5, its path stopped in
    0.05 s and the arm settled 0.01 log2(0.25 / 0.01) = 0.046439 s later, T_s 0.096439 s; a
    point approaching at 0.25 m/s needs 2.0 x 0.116439 + 0.25 x 0.02 + 0.25 x (0.025 +
    0.046439) + 0.01 = 0.232877 + 0.005 + 0.017860 + 0.01 = 0.265737 m (0.16125 without the
    settle)."""
    asked = []
    monitor(Assessment(humans=(walker(0.06),)), 0.5, np.zeros(3), 10.0, SafetyConfig(),
            P.avoid, {}, {}, lambda h, *args: asked.append(args))  # fmt: skip
    # slack: 0.05 + (C + Z_d + Z_r) / d = 0.05 + 0.01 / 0.06
    assert asked == [(pytest.approx(0.265737, abs=1e-6), pytest.approx(0.05 + 0.01 / 0.06))]
    monitor(Assessment(humans=(walker(0.06),)), 0.5, np.zeros(3), 10.0, unsettled(),
            P.avoid, {}, {}, lambda h, *args: asked.append(args))  # fmt: skip
    assert asked[1] == (pytest.approx(0.16125), pytest.approx(0.05 + 0.01 / 0.06))


def test_retreat_clear_of_the_arm_leaning_away_from_a_person_behind_it():
    """A sphere of radius 0.1 m at (-0.5, 0, 1.2) behind the upright arm (base at the origin,
    z up; J2's axis at z = 0.31 m). J2 at -0.5 rad leans the arm toward +x, away from it: the
    top capsules move away, the base-J2 capsule does not move: clear; so is J1 turning the
    arm about its own axis (nothing moves) and J4 folding the forearm forward.
    Leaning toward it (+J2) is not, unless every capsule ends beyond clear_of."""
    body = pair_terms([[-0.5, 0.0, 1.2]], [[-0.5, 0.0, 1.2]], [0.1], 1)
    chain = lwr_chain_points(np.zeros(7))

    def clear(dq, clear_of=1.0):
        ahead = [lwr_chain_points(np.asarray(dq) * k) for k in (0.1, 0.3, 1.0)]
        return retreat_clear(chain, ahead, body, clear_of)

    assert clear([0, -0.5, 0, 0, 0, 0, 0]) is True
    assert clear([0.5, 0, 0, 0, 0, 0, 0]) is True
    assert clear([0, 0, 0, 0.5, 0, 0, 0]) is True
    assert clear([0, 0.5, 0, 0, 0, 0, 0]) is False
    # leaning 0.1 rad toward it the top comes 0.89 x sin(0.1) = 0.09 m nearer, from
    # 0.5 - 0.1 - 0.06 (link radius) = 0.34 m to about 0.25 m: beyond clear_of 0.2 it may
    assert clear([0, 0.1, 0, 0, 0, 0, 0], clear_of=0.2) is True
    assert clear([0, 0.1, 0, 0, 0, 0, 0], clear_of=0.3) is False
    # J1 at 90 deg, then J2 leans the arm sideways (+y), past the sphere: its distance only
    # grows at second order (0.028 m of travel gains under 1 mm), which slack 0 takes for a
    # retreat and the perceived body's direction error (slack 0.05 and up) does not
    side = np.array([np.pi / 2, 0, 0, 0, 0, 0, 0])
    past = [lwr_chain_points(side + np.array([0, -0.3, 0, 0, 0, 0, 0]) * k) for k in (0.1, 1.0)]
    assert retreat_clear(lwr_chain_points(side), past, body, 1.0, 0.0) is True
    assert retreat_clear(lwr_chain_points(side), past, body, 1.0, 0.05) is False
    assert retreat_clear(chain, [chain], None, 1.0) is None


def test_a_retreat_moves_the_arm_once_it_has_passed_on_the_whole_window():
    """bob at 0.26 m now after 0.27, 0.26, 0.27 (window 4, as above): the clamp allows
    0.22263 (0.212 + 0.2325 a + 0.025 a^2 = 0.265), under half the cap 0.5, so the retreat is
    asked; it passed this cycle, but the arm moves at the cap only once it has passed on each
    of the window's 4 cycles (3 before this one): one noisy body passing for one cycle raised
    the limit while the arm approached the true body (campaign seed 5 episode 417)."""

    def cycle(passes):
        return monitor(Assessment(humans=(walker(0.26),)), 0.5, np.zeros(3), 10.0,
                       unsettled(), P.avoid, {"bob": 0.05}, {"bob": 0.144}, _retreat(True),
                       {"bob": [0.27, 0.26, 0.27]}, {"bob": 4}, 0.01, passes)  # fmt: skip

    for passes in (None, {}, {"bob": 0}, {"bob": 2}):
        s = cycle(passes)
        assert s.limit == pytest.approx(0.22263, abs=1e-5) and s.retreats == ("bob",)
    assert cycle({"bob": 3}).limit == 0.5 and cycle({"bob": 7}).limit == 0.5
    # a failed test is not a pass, whatever came before
    s = monitor(Assessment(humans=(walker(0.26),)), 0.5, np.zeros(3), 10.0, unsettled(),
                P.avoid, {"bob": 0.05}, {"bob": 0.144}, _retreat(False),
                {"bob": [0.27, 0.26, 0.27]}, {"bob": 4}, 0.01, {"bob": 3})  # fmt: skip
    assert s.limit == pytest.approx(0.22263, abs=1e-5) and s.retreats == ()


def test_the_monitor_system_counts_the_retreats_passes_cycle_by_cycle():
    """The system keeps each person's retreat results: bob (Z_d 0.144, window 4) behind the
    arm, a sphere of radius 0.1 m at (-0.25, 0, 1.0), 0.22 m perceived, the path leaning J2
    away from him (at tau 0.5 of 1 s): the limit stays the clamp's for 3 cycles and is the
    cap (0.25 m/s / v1) from the 4th; run backwards (toward him) for one cycle, the test fails,
    and the count starts again."""
    system = SeparationMonitor(
        unsettled(), P, RigidTransform(), {"bob": 0.03}, {"bob": 0.144}, 0.01
    )
    context, step = _cycles(system)
    c = np.zeros((4, 1, 7))
    c[2, 0, 1], c[3, 0, 1] = -0.5, 0.0  # q(t) = (0, -0.5 t, 0, ...), t in [0, 1]
    system.GetInputPort("trajectory").FixValue(
        context, AbstractValue.Make(JointTrajectory(np.array([0.0, 1.0]), c))
    )
    q = np.zeros(14)
    q[1] = -0.25  # at tau 0.5
    system.GetInputPort("arm_state").FixValue(context, q)
    system.GetInputPort("path_velocity").FixValue(context, [0, -0.5, 0, 0, 0, 0, 0])
    body = pair_terms([[-0.25, 0.0, 1.0]], [[-0.25, 0.0, 1.0]], [0.1], 1)
    bob = HumanAssessment(name="bob", tracked=True, c_dist_rp=1.0, c_dist_hr=0.22,
                          c_visib_hr=0.1, body_terms=body)  # fmt: skip
    system.GetInputPort("assessment").FixValue(
        context, AbstractValue.Make(Assessment(humans=(bob,)))
    )
    out = system.GetOutputPort("ssm_numbers")

    def cycle(alpha_s):
        system.GetInputPort("progress").FixValue(context, [0.5, 1.0, alpha_s, 0.0])
        before = out.Eval(context).copy()
        step()
        return before[2], before[3]

    limits = [cycle(0.1) for _ in range(5)]
    v1 = limits[0][1]
    cap = 0.25 / v1
    assert all(0.0 < x < 0.5 * cap for x, _ in limits[:3])  # the clamp's, asked
    assert [x for x, _ in limits[3:]] == pytest.approx([cap, cap])
    clamp = cycle(-0.1)[0]  # toward him: no retreat, the clamp on the full window
    assert 0.0 < clamp < 0.5 * cap
    limits = [cycle(0.1)[0] for _ in range(4)]
    assert limits == pytest.approx([clamp] * 3 + [cap])
