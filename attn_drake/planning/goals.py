"""Goal choices of the planner that need no kinematics: the handover's target hand, where in
the basket to place, which way a retreat goes.

`attn_drake.systems.planning.HumanAwarePlanner` turns them into arm configurations (IK).
"""

from __future__ import annotations

import numpy as np

from attn_drake.costmaps.assess import PlaceTarget
from attn_drake.human import HumanState
from attn_drake.tasks import GIVE, RECEIVE, PlanRequest

BASKET = PlaceTarget()  # inner half sizes and rim height of models/basket.sdf
BASKET_SPOTS = ((0.0, 0.0), (-0.07, -0.05), (0.07, -0.05), (-0.07, 0.05), (0.07, 0.05))
BASKET_SPOT_SPACING = 0.08  # metres between a spot and an object already in the basket


def target_hand(request: PlanRequest, humans: dict) -> tuple[HumanState, str] | None:
    """(human, side) a GIVE / RECEIVE request hands over with, if that hand is tracked."""
    goal = request.goal
    if request.task in (GIVE, RECEIVE) and goal.human in humans:
        h = humans[goal.human]
        if h.tracked and goal.hand in h.hands:
            return h, goal.hand
    return None


def free_basket_spot(centre: np.ndarray, lying: list[np.ndarray]) -> np.ndarray:
    """The first of the basket's spots (centre, then its four quarters) with none of the
    objects `lying` (their centres) in the basket within `BASKET_SPOT_SPACING` of it, so
    placed objects do not stack; the centre if every spot is taken."""
    centre = np.asarray(centre, dtype=float)
    lying = [p for p in lying if np.all(np.abs(p[:2] - centre[:2]) < BASKET.half_size)]
    for dx, dy in BASKET_SPOTS:
        spot = centre + [dx, dy, 0.0]
        if all(np.hypot(*(p[:2] - spot[:2])) >= BASKET_SPOT_SPACING for p in lying):
            return spot
    return centre


def retreat_offset(offset, start: np.ndarray, shoulder: np.ndarray) -> np.ndarray:
    """World offset of a retreat: `offset` = (back, left, up), back along the horizontal
    direction from `start` (the hand, or the tool) to the robot's `shoulder`."""
    back = shoulder - np.asarray(start, dtype=float)
    back[2] = 0.0
    back /= max(np.linalg.norm(back), 1e-9)
    left = np.array([-back[1], back[0], 0.0])
    b, lf, up = (float(x) for x in offset)
    return b * back + lf * left + np.array([0.0, 0.0, up])
