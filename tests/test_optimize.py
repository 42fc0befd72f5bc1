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
