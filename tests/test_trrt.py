"""T-RRT on toy configuration spaces with box obstacles and analytic costs."""

import numpy as np
import pytest

from attn_drake.planning.smoothing import path_cost
from attn_drake.planning.trrt import (
    PlanOutcome,
    TransitionTest,
    TRRTConfig,
    plan_trrt,
    straight_edge_checker,
)

LO2, HI2 = np.array([-1.0, -1.0]), np.array([1.0, 1.0])
START2, GOAL2 = np.array([-0.5, 0.5]), np.array([0.5, 0.5])


def wall_free(q):
    """A wall x ∈ (−0.1, 0.1) from y = −0.8 up: the only passage is below y = −0.8."""
    return not (abs(q[0]) < 0.1 and q[1] > -0.8)


def bump(q):
    """Unit Gaussian bump on the straight route's midpoint, exp(−|q − (0, 0.5)|² / 0.05)."""
    return np.exp(-np.sum((np.atleast_2d(q) - [0.0, 0.5]) ** 2, axis=1) / 0.05)


def free_everywhere(q):
    return True


def _check_path(out: PlanOutcome, start, goal, is_free, resolution=0.005):
    """Ends exact, every edge free at `resolution` (the planner's edge check may cut an
    obstacle's corner by less than its own resolution)."""
    assert out.success and out.reason == "ok"
    np.testing.assert_array_equal(out.path[0], start)
    np.testing.assert_array_equal(out.path[-1], goal)
    fine = straight_edge_checker(is_free, resolution)
    assert all(fine(a, b) for a, b in zip(out.path[:-1], out.path[1:]))


@pytest.mark.parametrize("bidirectional", [True, False])
@pytest.mark.parametrize("with_cost", [False, True])
def test_goes_around_the_wall(bidirectional, with_cost):
    # A cost that only rises toward the top keeps the passage at the bottom cheap.
    cost = (lambda q: np.clip(np.atleast_2d(q)[:, 1] + 1.0, 0.0, None)) if with_cost else None
    cfg = TRRTConfig(bidirectional=bidirectional, step=0.1, edge_resolution=0.01, time_limit_s=30)
    out = plan_trrt(START2, GOAL2, LO2, HI2, wall_free, cost, cfg)
    _check_path(out, START2, GOAL2, wall_free, resolution=0.01)
    assert np.min(out.path[:, 1]) < -0.8  # it went under the wall


def _boxes_7d():
    """A slab |q0| < 0.25 blocks everything but the window q1 > 1, q2 < −0.5."""

    def free(q):
        return not (abs(q[0]) < 0.25 and not (q[1] > 1.0 and q[2] < -0.5))

    return free


def test_seven_dof_slab_with_window():
    free = _boxes_7d()
    lo, hi = np.full(7, -2.0), np.full(7, 2.0)
    start, goal = np.array([-1.0, 0, 0, 0, 0, 0, 0]), np.array([1.0, 0, 0, 0, 0, 0, 0])
    for cost in (None, lambda q: np.sum(np.atleast_2d(q) ** 2, axis=1)):
        cfg = TRRTConfig(time_limit_s=30, seed=3, edge_resolution=0.01)
        out = plan_trrt(start, goal, lo, hi, free, cost, cfg)
        _check_path(out, start, goal, free, resolution=0.01)


def test_lower_cost_than_the_straight_route():
    # Straight route through the bump centre: ∫ exp(−x²/0.05) dx over [−0.5, 0.5] ≈ √(0.05π)
    # = 0.396; RRT-Connect (no cost) returns exactly that straight edge in free space.
    straight = np.array([START2, GOAL2])
    assert path_cost(straight, bump, 0.01) == pytest.approx(np.sqrt(0.05 * np.pi), rel=0.01)
    rrt = plan_trrt(START2, GOAL2, LO2, HI2, free_everywhere, None, TRRTConfig())
    assert len(rrt.path) == 2
    costs = []
    for seed in range(5):
        out = plan_trrt(START2, GOAL2, LO2, HI2, free_everywhere, bump, TRRTConfig(seed=seed))
        assert out.success
        costs.append(path_cost(out.path, bump, 0.01))
    assert np.median(costs) < 0.5 * path_cost(rrt.path, bump, 0.01)


def test_transition_test_by_hand():
    t = TransitionTest(temperature=0.1, factor=2.0, max_failures=3)
    # Downhill and flat always pass and leave T alone.
    assert t(1.0, 0.5, cost_range=1.0, u=0.999) and t(1.0, 1.0, 1.0, 0.999)
    assert t.temperature == 0.1
    # Climb 0.05 in a range 1: p = exp(−0.05 / 0.1) = 0.607; u = 0.5 passes, T / 2^0.5.
    assert t(0.0, 0.05, 1.0, u=0.5)
    assert t.temperature == pytest.approx(0.1 / np.sqrt(2.0))
    # u = 0.99 > 0.607 fails; the 4th failure (> max_failures) doubles T, the count restarts.
    temp = t.temperature
    for _ in range(3):
        assert not t(0.0, 0.05, 1.0, u=0.99)
        assert t.temperature == temp
    assert not t(0.0, 0.05, 1.0, u=0.99)
    assert t.temperature == pytest.approx(2.0 * temp) and t.failures == 0


def test_temperature_history_rises_and_falls():
    # Climbing out of a bowl toward a costly goal: climbs are accepted (T falls) and refused
    # (after 21 refusals in a row T doubles). Success is not needed here.
    def bowl(q):
        return np.sum(np.atleast_2d(q) ** 2, axis=1)

    cfg = TRRTConfig(seed=1, bidirectional=False, max_iterations=3000, time_limit_s=30)
    out = plan_trrt(np.zeros(2), np.array([0.9, 0.9]), LO2, HI2, free_everywhere, bowl, cfg)
    h = np.array(out.temperature_history)
    assert h.size > 0 and h[0] <= TRRTConfig().init_temperature
    steps = np.diff(h)
    assert np.any(steps > 0) and np.any(steps < 0)
    np.testing.assert_allclose(steps[steps > 0] / h[:-1][steps > 0], 1.0)  # ×2 on failures


def test_goal_inside_an_obstacle_fails_at_once():
    goal = np.array([0.0, 0.5])
    for cost in (None, bump):
        out = plan_trrt(START2, goal, LO2, HI2, wall_free, cost, TRRTConfig())
        assert not out.success and out.path is None
        assert out.reason == "goal in collision" and out.iterations == 0


def test_enclosed_goal_fails_on_the_iteration_limit():
    def free(q):  # the goal sits in a free pocket walled in by a square ring
        return not (0.2 < np.max(np.abs(q - GOAL2)) < 0.35)

    cfg = TRRTConfig(max_iterations=1500, time_limit_s=30)
    out = plan_trrt(START2, GOAL2, LO2, HI2, free, None, cfg)
    assert not out.success and out.reason == "iteration limit" and out.iterations == 1500


def test_outside_limits_rejected():
    out = plan_trrt(np.array([-1.5, 0.0]), GOAL2, LO2, HI2, wall_free, None, TRRTConfig())
    assert not out.success and out.reason == "start outside the joint limits"


def test_deterministic_for_a_seed():
    def run(seed):
        return plan_trrt(START2, GOAL2, LO2, HI2, wall_free, None, TRRTConfig(seed=seed)).path

    np.testing.assert_array_equal(run(4), run(4))
    assert not np.array_equal(run(4), run(5))


@pytest.mark.parametrize(
    "field, value",
    [("step", 0.0), ("goal_bias", 1.5), ("temperature_factor", 1.0), ("max_failures", -1)],
)
def test_config_validation_names_the_field(field, value):
    cfg = TRRTConfig(**{field: value})
    with pytest.raises(ValueError, match=field):
        cfg.validate()


def test_config_loads_from_yaml():
    from pydrake.common.yaml import yaml_load_typed

    cfg = yaml_load_typed(schema=TRRTConfig, data="step: 0.3\nmax_cost: 2.0\nbidirectional: false")
    assert (cfg.step, cfg.max_cost, cfg.bidirectional, cfg.goal_bias) == (0.3, 2.0, False, 0.1)


def test_the_time_limit_is_cpu_time_not_wall_time(monkeypatch):
    # A machine so loaded that 10 s of wall time pass between two reads of the clock: with a
    # wall-time limit of 2 s the search would stop after its first iteration ("time limit");
    # on CPU time (which advances only while this process runs) it finds the way round.
    import attn_drake.planning.trrt as trrt

    wall = iter(range(0, 10**9, 10))
    monkeypatch.setattr(trrt.time, "perf_counter", lambda: float(next(wall)))
    lo, hi = np.array([-1.0, -1.0]), np.array([1.0, 1.0])

    def free(q):  # a wall x in [-0.1, 0.1] with a gap at y > 0.6
        return not (abs(q[0]) < 0.1 and q[1] < 0.6)

    config = TRRTConfig(time_limit_s=2.0, seed=1, step=0.1, edge_resolution=0.02)
    out = plan_trrt(np.array([-0.5, 0.0]), np.array([0.5, 0.0]), lo, hi, free, None, config)
    assert out.success, out.reason
    assert out.time_s >= 10.0  # many 10 s wall-clock "ticks" passed
