"""Exact distance (eqs. 1-2) and visibility (eq. 3) costs, with hand-worked numbers."""

import numpy as np
import pytest

from attn_drake import lwr
from attn_drake.costmaps.exact import distance_cost, visibility_cost
from attn_drake.geometry import (
    ROBOT_LINK_RADIUS,
    Capsules,
    capsule_distance,
    human_capsules,
    lwr_chain,
    point_segment_distance,
    robot_capsules,
    segment_segment_distance,
)
from attn_drake.human import HumanState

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


def _brute_force(a0, a1, b0, b1, n=401):
    s = np.linspace(0.0, 1.0, n)[:, None]
    p, q = a0 + s * (a1 - a0), b0 + s * (b1 - b0)
    return np.min(np.linalg.norm(p[:, None] - q[None], axis=-1))


def test_segment_distances_hand_worked_and_brute_force():
    o, x, y, z = np.zeros(3), np.eye(3)[0], np.eye(3)[1], np.eye(3)[2]
    # Crossing skew lines 1 m apart; parallel overlapping; point to segment; end to end.
    assert segment_segment_distance(-x, x, z - y, z + y) == pytest.approx(1.0)
    assert segment_segment_distance(o, x, y, y + 2 * x) == pytest.approx(1.0)
    assert segment_segment_distance(o, x, 2 * x + y, 2 * x + y) == pytest.approx(2**0.5)
    assert segment_segment_distance(o, x, 3 * x, 4 * x) == pytest.approx(2.0)
    assert point_segment_distance(np.array([0.5, 2.0, 0.0]), o, x) == pytest.approx(2.0)
    rng = np.random.default_rng(3)
    segs = rng.normal(size=(200, 4, 3))
    segs[::4, 3] = segs[::4, 2]  # a quarter of the second segments are points
    d = segment_segment_distance(segs[:, 0], segs[:, 1], segs[:, 2], segs[:, 3])
    bf = np.array([_brute_force(*s) for s in segs])
    assert np.all(d <= bf + 1e-12) and np.all(bf - d < 0.01)


def test_capsule_distance_and_bodies():
    q = np.zeros(7)
    np.testing.assert_allclose(lwr_chain(q)[1:], lwr.fk(q)[0])
    q = np.random.default_rng(0).uniform(-2, 2, 7)
    np.testing.assert_allclose(lwr_chain(q)[1:], lwr.fk(q)[0])
    robot = robot_capsules(lwr_chain(np.zeros(7)) + [0.0, 0.0, 0.75])  # vertical column
    ball = Capsules(np.array([[0.5, 0.0, 1.0]]), np.array([[0.5, 0.0, 1.0]]), np.array([0.1]))
    assert capsule_distance(robot, ball) == pytest.approx(0.5 - 0.07 - 0.1)
    above = Capsules(np.array([[0.0, 0.0, 2.5]]), np.array([[0.0, 0.0, 3.0]]), np.array([0.0]))
    assert capsule_distance(robot, above) == pytest.approx(2.5 - (0.75 + 1.278) - 0.05)
    h = HumanState(
        name="h",
        pelvis=np.array([1.0, 0.0, 0.95]),
        head=np.array([1.0, 0.0, 1.64]),
        feet=np.array([1.0, 0.0, 0.0]),
        shoulders={"left": np.array([1.0, 0.2, 1.4]), "right": np.array([1.0, -0.2, 1.4])},
        elbows={"right": np.array([0.8, -0.2, 1.4])},
        wrists={"right": np.array([0.6, -0.2, np.nan])},
    )
    body = human_capsules(h)
    assert len(body.r) == 5  # head, 2 legs, trunk, right upper arm (the forearm has a NaN end)
    expected = np.hypot(0.8, 0.2) - 0.028 * 1.75 - ROBOT_LINK_RADIUS
    assert capsule_distance(robot, body) == pytest.approx(expected)


def test_robot_capsules_cover_every_link():
    """The 5 capsules contain every joint point for any q (collinear link pairs merged)."""
    rng = np.random.default_rng(5)
    for q in rng.uniform(-2.0, 2.0, (20, 7)):
        chain = lwr_chain(q)
        caps = robot_capsules(chain)
        d = segment_segment_distance(caps.a[:, None], caps.b[:, None], chain[None], chain[None])
        assert np.all(d.min(axis=0) < 1e-9)
