"""The eq.-(19) cost of the human-aware planner: its points of interest and costmaps.

Pure functions of `HumanState`s and arrays, used by `attn_drake.systems.planning` to build a
`ConfigCost` and by the transfer-point search. Distance and visibility are equally weighted
(Section 3.2.1); several humans' costs add; the target hand's reachability (eq. 7) is added
for GIVE / RECEIVE only.
"""

from __future__ import annotations

import math

import numpy as np

from attn_drake import lwr
from attn_drake.costmaps.exact import distance_cost, visibility_cost
from attn_drake.human import HumanState
from attn_drake.planning.cost import ConfigCost


def points_of_interest(qs: np.ndarray, p_WB: np.ndarray, p_tool_held: np.ndarray | None):
    """Elbow (J4), wrist (J6), tool (and the held object's centre, `p_tool_held` in the tool
    frame) positions (N, P, 3) in the world, for the robot base at `p_WB`."""
    points, R = lwr.fk(np.atleast_2d(qs))
    p = points[:, [lwr.ELBOW, lwr.WRIST, lwr.TOOL]] + p_WB
    if p_tool_held is None:
        return p
    held = p[:, 2] + R @ p_tool_held
    return np.concatenate([p, held[:, None]], axis=1)


def in_interaction_area(h: HumanState, shoulder: np.ndarray, distance: float) -> bool:
    """Whether `h` is tracked and c_dist(r, p) from the robot's `shoulder` is ≤ `distance`."""
    return h.tracked and distance_cost(shoulder, h.head, h.feet) <= distance


def distance_map(h: HumanState, distance_range: float, power: float):
    """The distance costmap as a cost: 1 at the body, 0 from `distance_range` (m) on."""
    head, feet = h.head, h.feet

    def cost(p: np.ndarray) -> np.ndarray:
        return np.maximum(0.0, 1.0 - distance_cost(p, head, feet) / distance_range) ** power

    return cost


def visibility_map(h: HumanState):
    """The visibility costmap (eq. 3 rescaled to [0, 1]) of `h`'s eye and gaze."""
    return lambda p, e=h.eye, g=h.gaze: visibility_cost(p, e, g)


def hand_reach_map(grids, h: HumanState, side: str):
    """c_reach of `h`'s `side` hand for world points: `grids` (`costmaps.maps.Costmaps`) hold
    it in the pelvis frame, x facing, so points are turned by −yaw about the pelvis."""
    c, s = math.cos(h.yaw), math.sin(h.yaw)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    pelvis = np.asarray(h.pelvis, dtype=float)

    def reach(p: np.ndarray) -> np.ndarray:
        return grids.human_reach_cost((np.atleast_2d(p) - pelvis) @ R, side, h.height)

    return reach


def eq19_cost(
    humans,
    target_hand: tuple[HumanState, str] | None,
    points,
    shoulder: np.ndarray,
    config,
    grids,
) -> ConfigCost | None:
    """Eq. (19) over the `humans` in the interaction area (None if there is none): distance
    and visibility of each with `config.weights`, plus the `target_hand`'s reachability with
    `config.reach_weight`; `points(qs)` places the points of interest. `config` is a
    `PlannerConfig` (interaction_distance, distance_range, distance_power, weights,
    reach_weight); `grids()` gives the reach grids, called only for the reach term."""
    maps, weights = [], []
    for h in humans:
        if not in_interaction_area(h, shoulder, config.interaction_distance):
            continue
        maps.append(distance_map(h, config.distance_range, config.distance_power))
        maps.append(visibility_map(h))
        weights += list(config.weights)
    if target_hand is not None and config.reach_weight > 0.0 and maps:
        maps.append(hand_reach_map(grids(), *target_hand))
        weights.append(config.reach_weight)
    return ConfigCost(points, maps, weights) if maps else None
