"""The one offer model: when a perceived hand is offered to the robot (pure, no pydrake).

Every reader of "offering" uses this module: the spatial reasoning (the assessment's
`HandAssessment.offering`), hence GIVE, RECEIVE, AVOID and the executive, and the recorded-
motion driver's held-out test. No private thresholds elsewhere (DESIGN.md, safety model).

A hand *offers* when
- it is **held out**: more than `reach` in front of its shoulder along the person's facing
  (horizontal), at waist height or above (`min_rise` of the pelvis-to-head height above the
  pelvis: a hand just above the pelvis reaches over the table or the basket, it does not
  offer) (`hold_out` / `held_out`, the one geometric test, measured one way; a started
  offer lasts down to `reach - release_margin` out and `min_rise - rise_margin` up);
- its person **faces the robot**: the robot base within `face_deg` of the facing (horizontal);
- and, to *start* an offer, the hand is **nearly still** (speed ≤ `still_speed`; unknown speed
  is not still) and the person **looks at the robot** (the gaze within `look_deg` of some point
  of the arm). A started offer lasts while the hand stays held out and the person faces the
  robot (`offers`): a look-away during a handover is eq. (18)'s business (the arm backs off),
  not a withdrawn offer, and a hand that moves a little to meet the gripper still offers.

What the hand offers is read from what it holds (the Holder's record, perceived as held
objects): an empty offering hand is an open hand (GIVE), a hand holding an object offers it
(RECEIVE). Intents written in scripts are never read here: intent is perceived from posture.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass
class OfferParams:
    """Thresholds of the offer model (ours; the paper is silent)."""

    reach: float = 0.30  # m, hand ahead of its shoulder along the facing
    still_speed: float = 0.15  # m/s, a new offer needs the hand this still
    face_deg: float = 60.0  # the robot base within this of the facing
    look_deg: float = 60.0  # the gaze within this of a point of the arm, to start an offer
    release_margin: float = 0.10  # m, a started offer lasts until the hand is reach - this out
    min_rise: float = 0.15  # the hand above the pelvis by this fraction of pelvis-to-head
    rise_margin: float = 0.15  # a started offer lasts down to min_rise - this (the pelvis)

    def validate(self) -> None:
        for name in ("reach", "still_speed", "release_margin", "min_rise", "rise_margin"):
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"OfferParams.{name} must be >= 0, got {getattr(self, name)}")
        for name in ("face_deg", "look_deg"):
            if not 0.0 < getattr(self, name) <= 180.0:
                raise ValueError(
                    f"OfferParams.{name} must lie in (0, 180] degrees, got {getattr(self, name)}"
                )


def hold_out(hand, shoulder, pelvis_z: float, head_z: float, yaw: float) -> tuple:
    """(forward, rise) of a hand: how far (m) it lies ahead of the shoulder along the facing
    `yaw` (horizontal), and its height above the pelvis as a fraction of the pelvis-to-head
    height (waist height ≈ 0.15: where people hold an object out to hand it over)."""
    forward = math.cos(yaw) * (hand[0] - shoulder[0]) + math.sin(yaw) * (hand[1] - shoulder[1])
    span = head_z - pelvis_z
    rise = (hand[2] - pelvis_z) / span if span > 0.0 else -math.inf
    return forward, rise


def held_out(hand, shoulder, pelvis_z: float, head_z: float, yaw: float, params) -> bool:
    """The hand lies more than `params.reach` ahead of the shoulder, at least
    `params.min_rise` up (`hold_out`): the test that starts an offer; `params`: `OfferParams`."""
    forward, rise = hold_out(hand, shoulder, pelvis_z, head_z, yaw)
    return forward > params.reach and rise > params.min_rise


def faces(pelvis, yaw: float, robot_xy, face_deg: float) -> bool:
    """The robot base `robot_xy` lies within `face_deg` of the facing `yaw` (horizontal)."""
    dx, dy = robot_xy[0] - pelvis[0], robot_xy[1] - pelvis[1]
    n = math.hypot(dx, dy)
    if n == 0.0:
        return True
    cos = (math.cos(yaw) * dx + math.sin(yaw) * dy) / n
    return cos >= math.cos(math.radians(face_deg)) - 1e-12


def looks(eye, gaze, points, look_deg: float) -> bool:
    """Some point of `points` (the arm) lies within `look_deg` of the gaze from `eye`."""
    ng = math.sqrt(gaze[0] ** 2 + gaze[1] ** 2 + gaze[2] ** 2)
    if not ng > 0.0 or not math.isfinite(ng):
        return False
    limit = math.cos(math.radians(look_deg)) - 1e-12
    for p in points:
        d = (p[0] - eye[0], p[1] - eye[1], p[2] - eye[2])
        nd = math.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)
        if nd > 0.0 and (d[0] * gaze[0] + d[1] * gaze[1] + d[2] * gaze[2]) / (nd * ng) >= limit:
            return True
    return False


def offers(
    forward: float,
    rise: float,
    is_facing: bool,
    is_looking: bool,
    speed: float | None,
    was_offering: bool,
    params: OfferParams,
) -> bool:
    """Whether the hand offers this cycle (module docstring); `forward`, `rise` from
    `hold_out`. To start: more than `reach` out and `min_rise` up, facing, still and looking
    at the robot; a started offer lasts while more than `reach - release_margin` out and
    `min_rise - rise_margin` up and facing (a Schmitt trigger, so tracker noise near the
    thresholds does not flicker it)."""
    if not is_facing:
        return False
    if was_offering:
        return (
            forward > params.reach - params.release_margin
            and rise > params.min_rise - params.rise_margin
        )
    if not (forward > params.reach and rise > params.min_rise):
        return False
    return is_looking and speed is not None and speed <= params.still_speed
