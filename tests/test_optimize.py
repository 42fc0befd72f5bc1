"""Gradient descent of via points (the planners' yardstick): lower, free, ends fixed."""

import numpy as np
import pytest

from attn_drake.planning.optimize import _gradient, descend, optimise_path, resample
from attn_drake.planning.smoothing import path_cost, path_length

LO, HI = np.array([-1.0, -1.0]), np.array([1.0, 1.0])


def bump(q):
    return np.exp(-np.sum((np.atleast_2d(q) - [0.0, 0.5]) ** 2, axis=1) / 0.05)


def wall_free(path):
    """No point of the densely sampled path inside the box |x| < 0.1, y > 0.2."""
    for a, b in zip(path[:-1], path[1:]):
        for u in np.linspace(0.0, 1.0, 50):
            q = a + u * (b - a)
            if abs(q[0]) < 0.1 and q[1] > 0.2:
                return False
    return True


def test_resample_spaces_points_evenly_by_arc_length():
    corner = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])  # length 2
    np.testing.assert_allclose(resample(corner, 3), [[0, 0], [0.5, 0], [1, 0], [1, 0.5], [1, 1]])


def test_batched_gradient_matches_finite_differences_of_the_whole_path():
    path = np.array([[-0.5, 0.5], [-0.2, 0.45], [0.1, 0.6], [0.5, 0.5]])
    g = _gradient(path, bump, 1e-4, 0.05)
    for i in (1, 2):
        for j in (0, 1):
            e = np.zeros_like(path)
            e[i, j] = 1e-4
            fd = (path_cost(path + e, bump) - path_cost(path - e, bump)) / 2e-4
            assert g[i, j] == pytest.approx(fd, rel=1e-6, abs=1e-9)
    np.testing.assert_array_equal(g[[0, -1]], 0.0)
    # Length: each interior via point is pulled along the sum of its two unit vectors.
    g = _gradient(np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]]), None, 1e-4, 0.05)
    s = 1 / np.sqrt(2)
    np.testing.assert_allclose(g[1], [s - s, s + s])


def test_descent_leaves_a_bump_and_never_raises_the_cost():
    # Just below the bump's centre (the straight line through it is a saddle: no gradient
    # across it). Across the centre ∫ bump ds = √(0.05π) = 0.396; off it, ≈ 0.
    near = np.array([[-0.5, 0.5], [0.0, 0.47], [0.5, 0.5]])
    before = path_cost(near, bump)
    assert before == pytest.approx(0.396, abs=0.01)
    out = optimise_path(near, bump, LO, HI, lambda p: True, via=4)
    assert path_cost(out, bump) < 0.1 * before
    np.testing.assert_array_equal(out[[0, -1]], near[[0, -1]])
    assert np.all(out >= LO) and np.all(out <= HI)


def test_descent_keeps_every_step_collision_free():
    # Length descent of a detour over the wall |x| < 0.1, y > 0.2: the path shortens toward
    # the wall's bottom corner but never crosses it.
    detour = np.array([[-0.5, 0.5], [-0.3, 0.0], [0.0, -0.2], [0.3, 0.0], [0.5, 0.5]])
    out = descend(detour, None, LO, HI, wall_free, iterations=200, time_limit_s=np.inf)
    assert wall_free(out)
    assert path_length(out) < path_length(detour) - 0.05
    assert path_length(out) > 2 * np.hypot(0.5, 0.3)  # A straight line through (0, 0.2)


def test_a_colliding_resampled_path_gives_none_and_bad_arguments_raise():
    through = np.array([[-0.5, 0.5], [-0.5, 0.0], [0.5, 0.0], [0.5, 0.5]])
    assert optimise_path(through[[0, 3]], None, LO, HI, wall_free) is None
    with pytest.raises(ValueError, match="via"):
        optimise_path(through, None, LO, HI, wall_free, via=0)
    with pytest.raises(ValueError, match="step"):
        descend(through, None, LO, HI, wall_free, step=0.0)


# --- the cost-optimising peer (systems/path_optimizer.py: a MathematicalProgram per step) ----


def below_wall_free(path):
    """No point of the densely sampled path inside the box |x| < 0.1, y < 0.2."""
    for a, b in zip(path[:-1], path[1:]):
        for u in np.linspace(0.0, 1.0, 50):
            q = a + u * (b - a)
            if abs(q[0]) < 0.1 and q[1] < 0.2:
                return False
    return True


def test_peer_leaves_the_bump_within_limits_and_free_never_costlier():
    from attn_drake.systems.path_optimizer import OptimizerConfig, optimize_path

    # The path crosses just below the bump's centre (0, 0.5): cost 0.396 (as above). The
    # upper limit y <= 0.55 forbids going over it, the wall |x| < 0.1, y < 0.2 going far
    # under it: a path that stays at y >= 0.2 where |x| < 0.1 is at least 0.3 from the
    # centre there, so its cost is at least about √(0.05π)·exp(-0.3²/0.05) = 0.396·e^-1.8
    # = 0.066 (the Gaussian's integral along the line y = 0.2); it can get near that, far
    # below a third of the start's cost.
    hi = np.array([1.0, 0.55])
    near = np.array([[-0.5, 0.5], [0.0, 0.47], [0.5, 0.5]])
    before = path_cost(near, bump)
    out = optimize_path(near, bump, LO, hi, below_wall_free, OptimizerConfig(iterations=60))
    assert out.start_cost == pytest.approx(before)
    assert out.accepted > 0
    assert below_wall_free(out.path)
    assert np.all(out.path >= LO) and np.all(out.path <= hi)
    np.testing.assert_array_equal(out.path[[0, -1]], near[[0, -1]])
    assert out.cost == pytest.approx(path_cost(out.path, bump))
    assert 0.060 <= out.cost < before / 3


def test_peer_returns_a_path_it_cannot_resample_free_unchanged():
    from attn_drake.systems.path_optimizer import OptimizerConfig, optimize_path

    # A checker that refuses every resampling (as one would whose every chord cuts into an
    # obstacle): no step is taken and the given path comes back with its own cost.
    path = np.array([[-0.5, 0.5], [0.0, 0.47], [0.5, 0.5]])
    out = optimize_path(path, bump, LO, HI, lambda p: False)
    assert out.path is path and out.accepted == 0
    assert out.cost == out.start_cost == pytest.approx(path_cost(path, bump))
    with pytest.raises(ValueError, match="trust"):
        optimize_path(path, bump, LO, HI, lambda p: True, OptimizerConfig(trust=0.0))
