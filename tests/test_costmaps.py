"""Exact distance (eqs. 1-2) and visibility (eq. 3) costs, with hand-worked numbers."""

import numpy as np
import pytest

from attn_drake.costmaps.exact import distance_cost, visibility_cost

HEAD, FEET = np.array([0.0, 0.0, 1.7]), np.array([0.0, 0.0, 0.0])


@pytest.mark.parametrize(
    "p, expected",
    [
        ((0.0, 0.0, 2.5), 0.5),  # above the head: sphere, 0.8 - R
        ((1.0, 0.0, 0.5), 1.0),  # beside the segment: perpendicular distance
        ((0.0, 0.0, -0.5), 0.5),  # below the feet: distance to the feet point
        ((0.3, 0.0, -0.4), 0.5),  # below and aside: still to the feet (3-4-5)
        ((0.1, 0.0, 1.7), 0.0),  # inside the head sphere: clamped at 0
        ((0.6, 0.0, 1.7), 0.3),  # beside the head: sphere (0.6 - 0.3) beats the segment (0.6)
    ],
)
def test_distance_cost_hand_worked(p, expected):
    assert distance_cost(p, HEAD, FEET) == pytest.approx(expected, abs=1e-12)


def test_distance_cost_vectorised_and_radius():
    p = np.array([[0.0, 0.0, 2.5], [1.0, 0.0, 0.5]])
    np.testing.assert_allclose(distance_cost(p, HEAD, FEET, radius=0.0), [0.8, 1.0])


EYE = np.array([0.0, 0.0, 1.6])


@pytest.mark.parametrize(
    "p, expected",
    [
        ((2.0, 0.0, 1.6), 0.0),  # straight ahead
        ((-1.0, 0.0, 1.6), 1.0),  # behind
        ((0.0, 1.0, 1.6), 0.5),  # 90 degrees off
        ((1.0, 1.0, 1.6), 0.25),  # 45 degrees off
        ((1.0, 0.0, 1.6 + 3**0.5), 1.0 / 3.0),  # 60 degrees up
    ],
)
def test_visibility_cost_hand_worked(p, expected):
    assert visibility_cost(p, EYE, (2.0, 0.0, 0.0)) == pytest.approx(expected, abs=1e-12)


def test_visibility_cost_vectorised_and_at_eye():
    p = np.array([[2.0, 0.0, 1.6], [0.0, -3.0, 1.6], EYE])
    np.testing.assert_allclose(visibility_cost(p, EYE, (1.0, 0.0, 0.0)), [0.0, 0.5, 0.0])
