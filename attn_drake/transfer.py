"""Object transfer point for GIVE / RECEIVE (Mainprice et al. 2011), Drake-free.

The transfer point is the point within the robot's reach that minimises the human's combined
cost for the target hand: w_r c_reach + w_v c_visib + w_d c_dist + w_h c_hand. Candidates are
a regular grid over the box spanned by the robot's shoulder and the human's shoulder (widened
by `margin`), kept when inside the robot's tool reach, above the table and out of the human's
body.

Decisions (the paper only names the costmaps):
- c_reach (eq. 7) is passed in (the planner binds the human reachability grid); it saturates
  at 1 where the human cannot reach, so it alone cannot rank points the human cannot reach.
- c_hand is the comfort proxy `hand_reach_cost`: the squared distance from the hand's current
  position over the arm length, plus the distance beyond the arm's reach from the shoulder
  over the arm length. It is unbounded on purpose: the transfer point follows the hand the
  human holds out, also when that hand is beyond the robot's reach.
- c_dist and c_visib are the paper's eqs. (1)-(3), passed in as callables so that this module
  stays free of the costmap implementation (the planner binds `attn_drake.costmaps`).
- `ranked_transfer_points` returns all candidates best first: the planner takes the first one
  for which a collision-free IK exists.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from attn_drake import lwr
from attn_drake.human import HumanState, segment_lengths

PointCost = Callable[[np.ndarray], np.ndarray]  # (N, 3) world points -> (N,) costs

ROBOT_SHOULDER_W = np.array([0.0, 0.0, 0.75 + lwr.JOINT_ORIGINS[1][2]])


@dataclass
class TransferConfig:
    """Weights (reach, visibility, distance), candidate grid and feasibility bounds."""

    weights: list[float] = field(default_factory=lambda: [1.0, 0.5, 0.5])  # reach, visib, dist
    hand_weight: float = 1.0
    grid_step: float = 0.05  # metres
    margin: float = 0.25  # widening of the shoulder-to-shoulder box, metres
    robot_reach: float = 0.80  # tool distance from the robot shoulder (J2), metres
    min_z: float = 0.90  # above the table top (0.75) with the object in hand, metres
    max_z: float = 1.50
    min_body_distance: float = 0.30  # horizontal distance from the human's pelvis, metres

    def validate(self) -> None:
        if len(self.weights) != 3 or min(self.weights) < 0.0 or self.hand_weight < 0.0:
            raise ValueError(f"TransferConfig.weights must be 3 non-negative, got {self.weights}")
        for name in ("grid_step", "robot_reach", "min_body_distance"):
            value = getattr(self, name)
            if not value > 0.0:
                raise ValueError(f"TransferConfig.{name} must be positive, got {value}")
        if not self.max_z > self.min_z:
            raise ValueError(f"TransferConfig.max_z must exceed min_z, got {self.max_z}")


def hand_reach_cost(points: np.ndarray, shoulder: np.ndarray, hand: np.ndarray, arm: float):
    """Comfort proxy: (|p - hand| / arm)^2 + max(0, |p - shoulder| - arm) / arm."""
    points = np.atleast_2d(points)
    near_hand = (np.linalg.norm(points - hand, axis=1) / arm) ** 2
    beyond = np.maximum(np.linalg.norm(points - shoulder, axis=1) - arm, 0.0) / arm
    return near_hand + beyond


def candidate_points(human: HumanState, side: str, config: TransferConfig, shoulder_r=None):
    """Grid points (N, 3) between the robot's and the human's shoulders that the robot reaches."""
    shoulder_r = ROBOT_SHOULDER_W if shoulder_r is None else np.asarray(shoulder_r)
    shoulder_h = np.asarray(human.shoulders[side], dtype=float)
    lo = np.minimum(shoulder_r, shoulder_h) - config.margin
    hi = np.maximum(shoulder_r, shoulder_h) + config.margin
    lo[2], hi[2] = config.min_z, config.max_z
    axes = [np.arange(lo[i], hi[i] + 1e-9, config.grid_step) for i in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    reach = np.linalg.norm(grid - shoulder_r, axis=1) <= config.robot_reach
    body = np.linalg.norm(grid[:, :2] - np.asarray(human.pelvis)[:2], axis=1)
    return grid[reach & (body >= config.min_body_distance)]


def ranked_transfer_points(
    human: HumanState,
    side: str,
    distance: PointCost,
    visibility: PointCost,
    config: TransferConfig,
    reach: PointCost | None = None,
    shoulder_r=None,
) -> tuple[np.ndarray, np.ndarray]:
    """Candidate points (N, 3) and their costs (N,), cheapest first (empty if none is feasible)."""
    points = candidate_points(human, side, config, shoulder_r)
    if len(points) == 0:
        return points, np.zeros(0)
    lengths = segment_lengths(human.height)
    arm = lengths["upper_arm"] + lengths["forearm"] + 0.5 * lengths["hand"]
    hand = np.asarray(human.hands[side], dtype=float)
    shoulder = np.asarray(human.shoulders[side], dtype=float)
    w_r, w_v, w_d = config.weights
    cost = w_v * visibility(points) + w_d * distance(points)
    cost = cost + config.hand_weight * hand_reach_cost(points, shoulder, hand, arm)
    if reach is not None:
        cost = cost + w_r * reach(points)
    order = np.argsort(cost, kind="stable")
    return points[order], cost[order]
