"""Eq. (20) time scaling: on time at α = 1, twice as long at 0.5, stops, runs back, bounded jerk."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from attn_drake import lwr
from attn_drake.planning.timing import time_parametrize
from attn_drake.planning.trajectory import JointTrajectory
from attn_drake.time_scaling import (
    ScalingState,
    TimeScalingConfig,
    advance,
    advance_protected,
    executable,
    jerk_bound,
    jerk_stretch,
    step,
    stop_advance,
)

DT = 0.01
CFG = TimeScalingConfig()
FREE = TimeScalingConfig(jerk_limit=None)  # plans run unchanged
PATH = np.array([np.zeros(7), np.full(7, 0.5), [1.0, 0.0, 0.3, 0.2, 0.1, 0.0, 0.0]])
TRAJ = time_parametrize(PATH, lwr.PLAN_VELOCITY, lwr.PLAN_ACCELERATION)


def run(alphas, state=None, duration=TRAJ.duration, config=CFG):
    state = state or ScalingState()
    out = []
    for a in alphas:
        state = step(state, a, DT, duration, config)
        out.append(state)
    return out


def test_alpha_one_tracks_on_time():
    n = int(TRAJ.duration / DT)
    states = run(np.ones(n + 50))
    taus = np.array([s.tau for s in states])
    np.testing.assert_allclose(taus[:n], DT * np.arange(1, n + 1), atol=1e-9)
    assert taus[-1] == TRAJ.duration  # clamped at the end
    assert all(s.alpha_s == 1.0 for s in states)


def test_half_speed_takes_twice_as_long_on_the_same_path():
    n = int(TRAJ.duration / DT)
    states = run(np.full(2 * n, 0.5), ScalingState(alpha_s=0.5))
    taus = np.array([s.tau for s in states])
    np.testing.assert_allclose(taus, 0.5 * DT * np.arange(1, 2 * n + 1), atol=1e-9)
    # Time 2t at α = 0.5 is where α = 1 was at t: the same configurations, half the velocity.
    k = n // 2
    np.testing.assert_allclose(TRAJ.value(taus[2 * k - 1]), TRAJ.value(k * DT), atol=1e-9)


def test_half_speed_from_full_speed_converges():
    states = run(np.full(100, 0.5))
    assert states[-1].alpha_s == 0.5 and states[-1].alpha_rate == 0.0


def test_stop_distance():
    # Defaults r = 1, a = 2: r² ≤ a, stop time 1/1 + 1/2 = 1.5 s, τ advances 0.75 s.
    assert stop_advance(CFG) == pytest.approx(0.75)
    states = run([1.0] * 50 + [0.0] * 200)
    tau_cmd, tau_end = states[49].tau, states[-1].tau
    assert states[-1].alpha_s == 0.0
    assert abs((tau_end - tau_cmd) - stop_advance(CFG)) <= DT + 1e-9
    # On the path the arm stops within |q'| ≤ V times that advance per joint.
    moved = np.abs(TRAJ.value(tau_end) - TRAJ.value(tau_cmd))
    assert np.all(moved <= TRAJ.peak(1) * (stop_advance(CFG) + DT) + 1e-12)
    # Triangle profile (r² > a): stop time 2/√a, advance 1/√a.
    assert stop_advance(TimeScalingConfig(max_rate=10.0, max_accel=4.0)) == pytest.approx(0.5)


def test_alpha_minus_one_runs_backwards_to_the_start():
    # α_s from 1 to −1 takes 2/r + r/a = 2.5 s with τ back where it turned, then 1 s to 0.
    states = run([1.0] * 100 + [-1.0] * 400)
    taus = np.array([s.tau for s in states])
    # It turns around smoothly: τ goes on for at most the stop advance, then only decreases.
    turn = int(np.argmax(taus))
    assert taus[turn] - taus[99] <= stop_advance(CFG) + DT
    assert np.all(np.diff(taus[turn:]) <= 0.0)
    assert taus[-1] == 0.0
    np.testing.assert_allclose(TRAJ.value(taus[-1]), PATH[0], atol=1e-9)


def test_smoothing_limits_hold():
    alphas = [1.0] * 40 + [0.0] * 60 + [-1.0] * 80 + [1.0] * 60 + [0.3] * 60
    states = run(alphas)
    a_s = np.array([1.0] + [s.alpha_s for s in states])
    rate = np.diff(a_s) / DT
    assert np.all(np.abs(a_s) <= 1.0)
    assert np.all(np.abs(rate) <= CFG.max_rate + 1e-9)
    assert np.all(np.abs(np.diff(rate) / DT) <= CFG.max_accel + 1e-9)


def test_jerk_within_the_stated_bound():
    v, a, j = TRAJ.peak(1), TRAJ.peak(2), TRAJ.peak(3)
    bound = jerk_bound(v, a, j, CFG)
    np.testing.assert_allclose(bound, j + 3 * a * 1.0 + v * 2.0)
    alphas = [1.0] * 80 + [0.0] * 60 + [-1.0] * 70 + [1.0] * 60 + [0.3] * 200
    taus = np.array([0.0] + [s.tau for s in run(alphas)])
    q = TRAJ.sample(taus)
    jerk = np.abs(np.diff(q, n=3, axis=0)) / DT**3
    # Finite differences of a sampled signal, so allow one step's worth of slack (5 %).
    assert np.all(jerk.max(axis=0) <= 1.05 * bound)
    assert np.max(jerk.max(axis=0) / bound) > 0.3  # the test exercises the bound


def test_config_validation():
    with pytest.raises(ValueError, match="max_rate"):
        TimeScalingConfig(max_rate=0.0).validate()
    with pytest.raises(ValueError, match="jerk_limit"):
        TimeScalingConfig(jerk_limit=[2.85] * 6 + [0.0]).validate()
    with pytest.raises(ValueError, match="jerk_limit"):
        jerk_stretch(TRAJ, TimeScalingConfig(jerk_limit=[1.0]))
    from attn_drake.systems.time_scaling import TimeScaling

    with pytest.raises(ValueError, match="jerk_limit"):
        TimeScaling(config=TimeScalingConfig(jerk_limit=[1.0]))


def test_jerk_stretch_hand_checked():
    # q = t³/6 on [0, 1]: peaks |q'''| 1, |q''| 1, |q'| 1/2. With r = 1/3, a = 2 the bound of
    # TR(t/k) is x³ + x² + x with x = 1/k: a limit of 0.875 needs x = 1/2 (k = 2), 3 needs none.
    c = np.zeros((4, 1, 1))
    c[0, 0, 0] = 1.0 / 6.0
    cubic = JointTrajectory(np.array([0.0, 1.0]), c)
    cfg = TimeScalingConfig(max_rate=1.0 / 3.0, max_accel=2.0, jerk_limit=[0.875])
    assert jerk_stretch(cubic, cfg) == pytest.approx(2.0)
    assert executable(cubic, cfg).duration == pytest.approx(2.0)
    cfg.jerk_limit = [3.0]
    assert jerk_stretch(cubic, cfg) == 1.0 and executable(cubic, cfg) is cubic
    assert jerk_stretch(cubic, FREE) == 1.0


def _fd_jerk(traj, alphas, config=CFG):
    # Windows reaching τ = duration are left out: planned trajectories end with q'' ≠ 0 (toppra),
    # an acceleration step at the end that the time scaling neither causes nor can remove.
    taus = np.array([0.0] + [s.tau for s in run(alphas, duration=traj.duration, config=config)])
    jerk = np.abs(np.diff(traj.sample(taus), n=3, axis=0)) / DT**3
    interior = np.convolve(taus < traj.duration, np.ones(4), "valid") == 4
    assert interior.mean() > 0.5
    return jerk[interior].max(axis=0)


PLANNED = [
    time_parametrize(p, lwr.PLAN_VELOCITY, lwr.PLAN_ACCELERATION, j_max=lwr.PLAN_JERK)
    for p in (PATH, np.array([np.zeros(7), [0.6, -0.4, 0.5, -0.6, 0.8, 0.3, -0.5]]), PATH[::-1])
]


@pytest.mark.parametrize("plan", PLANNED)
def test_time_scaled_jerk_stays_within_the_lwr_bound(plan):
    # Plans timed with j_max = PLAN_JERK; α switched hard and often. With the former defaults
    # (r = 2, a = 8) the α terms pushed the jerk above PLAN_JERK, and as planned even the new
    # ones have no guarantee; run as `executable`, the jerk stays within PLAN_JERK.
    alphas = ([1.0] * 25 + [0.0] * 40 + [-1.0] * 30 + [1.0] * 50 + [0.3] * 30) * 4
    former = TimeScalingConfig(max_rate=2.0, max_accel=8.0)
    assert np.any(_fd_jerk(plan, alphas, former) > lwr.PLAN_JERK)
    peaks = [plan.segment_peaks(order) for order in (1, 2, 3)]
    assert np.any(jerk_bound(*peaks, CFG) > lwr.PLAN_JERK)
    k = jerk_stretch(plan, CFG)
    assert 1.0 < k < 1.5  # the price: every motion ≤ 50 % longer (docstring table)
    run_traj = executable(plan, CFG)
    assert run_traj.duration == pytest.approx(k * plan.duration)
    assert np.all(_fd_jerk(run_traj, alphas) <= lwr.PLAN_JERK)
    peaks = [run_traj.segment_peaks(order) for order in (1, 2, 3)]
    assert np.all(jerk_bound(*peaks, CFG) <= lwr.PLAN_JERK * (1 + 1e-9))


# --- TimeScaling LeafSystem --------------------------------------------------------------------


def _system_sim(initial_q=None, alpha=1.0, plan=None, config=FREE, initial_alpha_s=1.0):
    """The system alone; `initial_alpha_s` 1 (not the diagram's 0) so a plan runs on time."""
    from pydrake.systems.analysis import Simulator

    from attn_drake.systems.time_scaling import TimeScaling

    system = TimeScaling(initial_q=initial_q, config=config, initial_alpha_s=initial_alpha_s)
    sim = Simulator(system)
    ctx = sim.get_mutable_context()
    system.GetInputPort("alpha").FixValue(ctx, [alpha])
    system.GetInputPort("arm_state").FixValue(ctx, np.concatenate([np.full(7, 0.2), np.zeros(7)]))
    if plan is not None:
        system.GetInputPort("plan").FixValue(ctx, plan)
    return system, sim, ctx


def _outputs(system, ctx):
    return (
        system.GetOutputPort("desired_state").Eval(ctx),
        system.GetOutputPort("progress").Eval(ctx),
    )


def test_system_holds_initial_q_without_a_plan():
    q0 = np.linspace(-0.3, 0.3, 7)
    system, sim, ctx = _system_sim(initial_q=q0)
    desired, progress = _outputs(system, ctx)
    np.testing.assert_allclose(desired, np.concatenate([q0, np.zeros(7)]))
    np.testing.assert_allclose(progress, [0.0, 0.0, 1.0, 1.0])
    sim.AdvanceTo(0.2)
    np.testing.assert_allclose(_outputs(system, ctx)[0][:7], q0)


def test_system_holds_the_measured_arm_without_initial_q():
    system, sim, ctx = _system_sim()
    sim.AdvanceTo(0.05)
    np.testing.assert_allclose(_outputs(system, ctx)[0][:7], 0.2)


def test_system_runs_a_ready_plan_on_time_and_restarts_on_a_new_id():
    from attn_drake.tasks import FAILED, READY, PlanResult

    plan = PlanResult(request_id=1, status=READY, trajectory=TRAJ)
    system, sim, ctx = _system_sim(initial_q=np.zeros(7), plan=plan)
    sim.AdvanceTo(1.0)
    desired, progress = _outputs(system, ctx)
    tau = progress[0]
    assert abs(tau - 1.0) <= DT + 1e-9 and progress[1] == TRAJ.duration and progress[3] == 0.0
    np.testing.assert_allclose(desired[:7], TRAJ.value(tau))
    np.testing.assert_allclose(desired[7:], TRAJ.derivative(tau, 1))  # α_s = 1
    sim.AdvanceTo(TRAJ.duration + 0.5)
    desired, progress = _outputs(system, ctx)
    assert progress[3] == 1.0 and progress[0] == TRAJ.duration
    np.testing.assert_allclose(desired[:7], PATH[-1], atol=1e-9)
    # The same READY result again does not restart; a failure keeps holding the end.
    system.GetInputPort("plan").FixValue(ctx, PlanResult(request_id=2, status=FAILED))
    sim.AdvanceTo(TRAJ.duration + 0.6)
    np.testing.assert_allclose(_outputs(system, ctx)[0][:7], PATH[-1], atol=1e-9)
    back = time_parametrize(PATH[::-1], lwr.PLAN_VELOCITY, lwr.PLAN_ACCELERATION)
    new_plan = PlanResult(request_id=3, status=READY, trajectory=back)
    system.GetInputPort("plan").FixValue(ctx, new_plan)
    sim.AdvanceTo(TRAJ.duration + 0.7)
    progress = _outputs(system, ctx)[1]
    assert progress[0] <= 0.1 + DT and progress[1] == back.duration


def test_system_alpha_zero_stops_and_scales_velocity():
    from attn_drake.tasks import READY, PlanResult

    plan = PlanResult(request_id=1, status=READY, trajectory=TRAJ)
    system, sim, ctx = _system_sim(initial_q=np.zeros(7), plan=plan)
    sim.AdvanceTo(0.5)
    system.GetInputPort("alpha").FixValue(ctx, [0.0])
    tau_cmd = _outputs(system, ctx)[1][0]
    sim.AdvanceTo(2.0)
    desired, progress = _outputs(system, ctx)
    assert progress[2] == 0.0 and progress[3] == 0.0
    assert abs(progress[0] - tau_cmd - stop_advance(CFG)) <= 2 * DT
    np.testing.assert_allclose(desired[7:], 0.0)
    np.testing.assert_allclose(desired[:7], TRAJ.value(progress[0]))


def test_system_stores_a_protective_stop_and_ramps_up_after_it():
    """A limit 0 (the separation monitor's) brings α_s to 0 in the stored state, so the
    desired velocity is 0 while τ is held, and a lifted limit resumes at the comfort
    acceleration (CFG.max_accel 2 /s² from rest: α_s ≤ 0.5 after 0.5 s), not at the speed
    before the stop. (The stale α_s of the stop used to stay stored: the arm was asked to move
    at 0.2 at a held τ, and jumped back to it on the next cycle the limit allowed.)"""
    from pydrake.systems.analysis import Simulator

    from attn_drake.systems.time_scaling import TimeScaling
    from attn_drake.tasks import READY, PlanResult

    system = TimeScaling(
        initial_q=np.zeros(7), config=FREE, stop_accel=[5.0] * 7, initial_alpha_s=1.0
    )
    sim = Simulator(system)
    ctx = sim.get_mutable_context()
    system.GetInputPort("alpha").FixValue(ctx, [1.0])
    system.GetInputPort("arm_state").FixValue(ctx, np.zeros(14))
    system.GetInputPort("plan").FixValue(
        ctx, PlanResult(request_id=1, status=READY, trajectory=TRAJ)
    )
    system.GetInputPort("alpha_limit").FixValue(ctx, [1.0])
    sim.AdvanceTo(0.5)
    system.GetInputPort("alpha_limit").FixValue(ctx, [0.0])
    sim.AdvanceTo(1.0)  # ᾱ = 5 / max|q'| ≥ 2.5 /s: stopped well within 0.5 s
    desired, progress = _outputs(system, ctx)
    assert progress[2] == 0.0
    np.testing.assert_allclose(desired[7:], 0.0)
    np.testing.assert_allclose(desired[:7], TRAJ.value(progress[0]))
    tau_held = progress[0]
    sim.AdvanceTo(1.5)
    assert _outputs(system, ctx)[1][0] == tau_held
    system.GetInputPort("alpha_limit").FixValue(ctx, [1.0])
    sim.AdvanceTo(1.5 + 0.5)
    progress = _outputs(system, ctx)[1]
    assert 0.0 < progress[2] <= 0.5 + 1e-9
    assert progress[0] - tau_held <= 0.5 * 2.0 * 0.5**2 + 2 * DT  # ½ a t² at most


def test_config_loads_from_yaml():
    from pydrake.common.yaml import yaml_load_typed

    cfg = yaml_load_typed(schema=TimeScalingConfig, data="max_rate: 0.5")
    assert (cfg.max_rate, cfg.max_accel, cfg.jerk_limit) == (0.5, 2.0, lwr.PLAN_JERK.tolist())
    cfg = yaml_load_typed(schema=TimeScalingConfig, data="jerk_limit: null")
    assert cfg.jerk_limit is None


def test_system_starts_a_new_plan_while_stopped():
    # α = 0 long enough for α_s to reach 0: a plan arriving then still becomes the motion
    # (duration reported, desired = its start at rest) though τ and α_s do not change.
    from attn_drake.tasks import READY, PlanResult

    # With the default jerk limit the trajectory run is the plan slowed by jerk_stretch.
    system, sim, ctx = _system_sim(initial_q=np.full(7, 0.2), alpha=0.0, config=CFG)
    sim.AdvanceTo(2.0)
    assert _outputs(system, ctx)[1][2] == 0.0
    back = time_parametrize(PATH[::-1], lwr.PLAN_VELOCITY, lwr.PLAN_ACCELERATION)
    plan = PlanResult(request_id=5, status=READY, trajectory=back)
    system.GetInputPort("plan").FixValue(ctx, plan)
    sim.AdvanceTo(2.1)
    desired, progress = _outputs(system, ctx)
    k = jerk_stretch(back, CFG)
    assert k > 1.5  # this plan has no jerk bound (≈20 rad/s³)
    np.testing.assert_allclose(progress, [0.0, k * back.duration, 0.0, 0.0])
    np.testing.assert_allclose(desired, np.concatenate([PATH[-1], np.zeros(7)]), atol=1e-9)


def test_system_starts_at_rest_by_default():
    """In the diagram alpha_s starts at 0: a first plan ramps up under the comfort bounds
    (r = 1 /s, a = 2 /s^2: alpha_s = 1 after 1/r + r/a = 1.5 s), tau lags t."""
    from attn_drake.systems.time_scaling import TimeScaling
    from attn_drake.tasks import READY, PlanResult

    system = TimeScaling(initial_q=np.zeros(7), config=FREE)
    assert _outputs(system, system.CreateDefaultContext())[1][2] == 0.0
    plan = PlanResult(request_id=1, status=READY, trajectory=TRAJ)
    system, sim, ctx = _system_sim(initial_q=np.zeros(7), plan=plan, initial_alpha_s=0.0)
    sim.AdvanceTo(0.5)
    progress = _outputs(system, ctx)[1]
    assert 0.0 < progress[2] < 0.5 and progress[0] < 0.25


def _protected(alpha_s, comfort, rate, alpha, limits, stop_rate=10.0):
    """One `advance_protected` cycle at 10 ms on a 5 s path, τ left out."""
    return advance_protected(
        1.0, alpha_s, comfort, rate, alpha, limits, stop_rate, 0.01, 5.0, TimeScalingConfig()
    )[1:]


def test_without_a_binding_limit_the_protected_tracker_is_the_tracker_alone():
    """A ramp from rest toward alpha 1 under a limit of 1 (and of 0.6, above alpha_s for the
    first cycles): the same alpha_s and rate as `advance`, cycle by cycle, and alpha_c =
    alpha_s; also with the arm's stop rate below the comfort rate (0.5 /s)."""
    config = TimeScalingConfig()
    for ceiling, stop_rate in ((1.0, 10.0), (1.0, 0.5), (0.6, 10.0)):
        a, c, r = 0.0, 0.0, 0.0
        plain_a, plain_r = 0.0, 0.0
        for _ in range(30):
            a, c, r = _protected(a, c, r, 1.0, [ceiling] * 10, stop_rate)
            _, plain_a, plain_r = advance(1.0, plain_a, plain_r, ceiling, 0.01, 5.0, config)
            assert (a, r) == (plain_a, plain_r) and c == a


def test_a_dip_of_the_limit_is_resumed_at_the_arms_rate():
    """alpha_s = alpha_c = 0.25 under a limit of 0.25 that drops to 0 one cycle in four (the
    clamp's flicker near a noisy person), stop rate 10 /s: each dip takes 0.1 off alpha_s
    (0.15) and the next cycle restores 0.25, so the arm runs at 0.225 on average; the comfort
    tracker, held within the window's largest limit 0.25, stays there. (Restarting the comfort
    tracker from rest after each dip, rate 0 and a = 2 /s^2, gained 0.0002-0.0012 per cycle
    and lost 0.1 per dip: alpha_s fell to 0 within the first 10 dips.)"""
    a, c, r = 0.25, 0.25, 0.0
    pattern = [0.25, 0.25, 0.25, 0.0] * 10
    seen = []
    for k, limit in enumerate(pattern):
        window = ([0.25] * 9 + pattern[: k + 1])[-10:]
        assert window[-1] == limit
        a, c, r = _protected(a, c, r, 1.0, window)
        seen.append(a)
        assert c == 0.25
    assert seen == pytest.approx([0.25, 0.25, 0.25, 0.15] * 10)


def test_a_hold_longer_than_the_window_resumes_at_the_comfort_bounds():
    """A limit of 0 for 20 cycles from alpha_s = alpha_c = 0.25: alpha_s is 0 after 3 cycles
    (0.15, 0.05, 0); alpha_c stays 0.25 while the window still holds a 0.25 (9 cycles), then
    is clipped to 0 with its rate. When the limit lifts the comfort tracker starts from rest:
    rate a dt = 0.02 /s, alpha_s 0.0002, then 0.0006."""
    a, c, r = 0.25, 0.25, 0.0
    limits = [0.25] * 9
    for k in range(20):
        limits = [*limits, 0.0][-10:]
        a, c, r = _protected(a, c, r, 1.0, limits)
        if k < 3:
            assert a == pytest.approx([0.15, 0.05, 0.0][k])
        assert c == (0.25 if k < 9 else 0.0)
    assert (a, r) == (0.0, 0.0)
    for expected in (0.0002, 0.0006):
        limits = [*limits, 0.25][-10:]
        a, c, r = _protected(a, c, r, 1.0, limits)
        assert a == pytest.approx(expected) and c == a


def test_no_rise_after_a_dip_while_the_comfort_tracker_slows_down():
    """The executive stops the arm (alpha 0) while the comfort tracker runs at 0.25, rate
    -0.5 /s; a one-cycle dip takes alpha_s to 0.15. Afterwards alpha_s does not rise back to
    alpha_c (which is braking toward 0): it holds 0.15 until alpha_c falls below it, then is
    alpha_c again, down to 0."""
    a, c, r = 0.25, 0.25, -0.5
    a, c, r = _protected(a, c, r, 0.0, [1.0] * 9 + [0.0])
    assert a == pytest.approx(0.15) and c > 0.2
    trace = []
    for _ in range(200):
        a, c, r = _protected(a, c, r, 0.0, [1.0] * 10)
        trace.append((a, c))
    assert all(x <= 0.15 + 1e-12 for x, _ in trace)
    assert all(x == pytest.approx(0.15) for x, y in trace if y > 0.15)
    assert all(x == y for x, y in trace if y < 0.15) and trace[-1] == (0.0, 0.0)


@given(
    st.lists(
        st.tuples(
            st.floats(0.0, 1.0),  # the monitor's limit
            st.floats(-1.0, 1.0),  # the executive's alpha
            st.sampled_from([0.5, 3.0, 10.0, math.inf]),  # the stop rate (1/s)
        ),
        min_size=1,
        max_size=80,
    )
)
def test_the_protected_tracker_never_exceeds_the_limit_but_by_a_protective_stop(cycles):
    """Any sequence of limits, commands and stop rates, from rest: |alpha_s| stays within
    this cycle's limit unless it falls toward it at the stop rate (above it only while
    braking, never rising there); alpha_s moves at most by the larger of the stop rate's and
    the comfort rate's step; the comfort state stays within the window's largest limit."""
    config = TimeScalingConfig()
    a, c, r, limits = 0.0, 0.0, 0.0, [0.0] * 9
    for limit, alpha, stop in cycles:
        limits = [*limits, limit][-10:]
        before = a
        _, a, c, r = advance_protected(0.0, a, c, r, alpha, limits, stop, DT, 5.0, config)
        if abs(a) > limit + 1e-12:
            assert abs(a) == pytest.approx(abs(before) - stop * DT) and abs(a) < abs(before)
        step = max(stop * DT, config.max_rate * DT)
        assert abs(a - before) <= step + 1e-9
        assert abs(c) <= max(limits) + 1e-12
