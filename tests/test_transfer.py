"""Object transfer point: follows the offered hand, stays in the robot's reach."""

import numpy as np
import pytest

from attn_drake.human import HumanState
from attn_drake.transfer import (
    ROBOT_SHOULDER_W,
    TransferConfig,
    hand_reach_cost,
    ranked_transfer_points,
)


def _human(hand_y: float, hand_x: float = 1.1) -> HumanState:
    """A human across the table at x = 1.5 facing the robot (-x), right hand held out."""
    return HumanState(
        name="alice",
        pelvis=np.array([1.5, 0.0, 0.95]),
        yaw=np.pi,
        head=np.array([1.5, 0.0, 1.75]),
        eye=np.array([1.45, 0.0, 1.65]),
        gaze=np.array([-1.0, 0.0, 0.0]),
        feet=np.array([1.5, 0.0, 0.0]),
        shoulders={"right": np.array([1.5, 0.2, 1.45]), "left": np.array([1.5, -0.2, 1.45])},
        hands={"right": np.array([hand_x, hand_y, 1.1]), "left": np.array([1.5, -0.25, 0.8])},
    )


def _distance(p):  # 1 at the human's vertical axis, 0 beyond 1 m
    return np.clip(1.0 - np.linalg.norm(p[:, :2] - [1.5, 0.0], axis=1), 0.0, 1.0)


def _visibility(p):  # angle from the gaze over pi
    d = p - [1.45, 0.0, 1.65]
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return np.arccos(np.clip(d @ [-1.0, 0.0, 0.0], -1.0, 1.0)) / np.pi


def test_hand_reach_cost_by_hand():
    shoulder, hand = np.zeros(3), np.array([0.3, 0.0, 0.0])
    p = np.array([[0.3, 0.0, 0.0], [0.0, 0.0, 0.0], [0.9, 0.0, 0.0]])
    # at the hand 0; at the shoulder (0.3/0.6)^2 = 0.25; at 0.9: (0.6/0.6)^2 + 0.3/0.6 = 1.5
    np.testing.assert_allclose(hand_reach_cost(p, shoulder, hand, 0.6), [0.0, 0.25, 1.5])


def test_transfer_point_within_reach_and_follows_hand():
    config = TransferConfig()
    best = []
    for hand_y in (0.0, 0.25):
        points, costs = ranked_transfer_points(
            _human(hand_y), "right", _distance, _visibility, config
        )
        assert len(points) > 0 and np.all(np.diff(costs) >= 0.0)
        assert np.all(np.linalg.norm(points - ROBOT_SHOULDER_W, axis=1) <= config.robot_reach)
        assert np.all(points[:, 2] >= config.min_z)
        best.append(points[0])
    # the hand moved 0.25 m along +y: the transfer point moves the same way, by up to 0.25 m
    shift = best[1] - best[0]
    assert 0.05 <= shift[1] <= 0.25 + config.grid_step
    # and it lies between the robot and the human
    assert ROBOT_SHOULDER_W[0] < best[0][0] < 1.5


def test_transfer_config_validate_names_field():
    with pytest.raises(ValueError, match="grid_step"):
        TransferConfig(grid_step=0.0).validate()


def test_saturated_reach_still_follows_the_hand():
    # a human too far for eq. (7) (c_reach = 1 everywhere): the hand term still ranks points
    def saturated(p):
        return np.ones(len(p))

    best = [
        ranked_transfer_points(
            _human(y), "right", _distance, _visibility, TransferConfig(), reach=saturated
        )[0][0]
        for y in (0.0, 0.25)
    ]
    assert best[1][1] - best[0][1] >= 0.05
