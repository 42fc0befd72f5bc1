"""The situation assessment: the "poster" the spatial reasoning publishes every 10 ms cycle.

It holds every sensory input sigma of every behaviour (paper Section 2.2.2) for every human,
hand and object. A value that is not known (human untracked, NaN, out of the workspace) is
`None`, never a number: behaviours treat an unknown input as "releaser off". A human the
tracker lost keeps fail-safe distances (`tracked` False, `lost_s` set): only AVOID reads them.

Units: metres, seconds, costs in [0, 1]. Names follow the paper: c_dist_rp = c_dist(r, p)
(human pelvis to robot base), c_dist_hr = c_dist(h, r) (minimal robot-human body distance),
c_visib_hr = c_visib(h, r) (visibility of the robot tool in the human's view), c_dist_rt =
c_dist(r, t) (robot tool to a hand), c_reach_ht = c_reach(h, t) (the human's reachability
cost of the tool, for that hand), d_go (tool to object), c_reach_ro = c_reach(r, o),
d_gt and c_reach_rt for the place target.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from attn_drake.immutable import Immutable

FAR, INTERACTION, PROXIMITY, OUTSIDE = "far", "interaction", "proximity", "outside"

# Space bounds of the paper's Section 3.1.1, metres from the robot base (pelvis distance).
SPACE_BOUNDS = {PROXIMITY: (0.1, 1.0), INTERACTION: (1.0, 3.0), FAR: (3.0, 5.0)}


def space_of(c_dist_rp: float | None) -> str | None:
    """Which space a human stands in: proximity [0.1, 1], interaction (1, 3], far (3, 5]."""
    if c_dist_rp is None:
        return None
    if c_dist_rp > 5.0:
        return OUTSIDE
    if c_dist_rp > 3.0:
        return FAR
    if c_dist_rp > 1.0:
        return INTERACTION
    return PROXIMITY


@dataclass(frozen=True)
class HandAssessment(Immutable):
    """One hand of one human."""

    name: str  # "left" or "right"
    position: tuple[float, float, float] | None = None  # world frame
    c_dist_rt: float | None = None
    c_reach_ht: float | None = None
    speed: float | None = None  # m/s, world frame
    holding: str | None = None  # name of the object this hand holds
    offering: bool = False  # offered to the robot (`attn_drake.offer`), empty or holding
    spent: bool = False  # its object changed hands while offering; not withdrawn since
    approach_speed: float | None = None  # m/s toward the tool (positive: approaching)


@dataclass(frozen=True)
class HumanAssessment(Immutable):
    """One human as the robot perceives them."""

    name: str
    tracked: bool = False
    c_dist_rp: float | None = None
    c_dist_hr: float | None = None
    c_visib_hr: float | None = None
    space: str | None = None
    hands: tuple[HandAssessment, ...] = ()
    # of the target human of the executing handover (None: not its target; module
    # `attn_drake.costmaps.assess`): c_dist_hr without the exempt pair (that hand's envelope
    # and the arm's wrist and gripper), the envelope's distance to the whole arm and its speed
    # toward it (m/s, positive: approaching; None without the hand's velocity)
    c_dist_hr_exempt: float | None = None
    c_dist_hand_arm: float | None = None
    hand_arm_approach: float | None = None
    lost_s: float | None = None  # untracked: time since last seen (fail-safe distances)
    good_cycles: int = 0  # consecutive good perception cycles (trusted once enough)
    seen: tuple[float, float, float] | None = None  # last good sighting: (t, c_dist_rp, c_dist_hr)
    # the perceived body's capsules (`attn_drake.geometry.human_terms`), for the separation
    # monitor's retreat test (`attn_drake.ssm.retreat_clear`); None untracked. Arrays: not
    # compared (a function of the fields that are)
    body_terms: object | None = field(default=None, compare=False)

    def hand(self, name: str) -> HandAssessment | None:
        return next((h for h in self.hands if h.name == name), None)


@dataclass(frozen=True)
class ObjectAssessment(Immutable):
    """One graspable object."""

    name: str
    position: tuple[float, float, float] | None = None
    velocity: tuple[float, float, float] | None = None
    d_go: float | None = None
    c_reach_ro: float | None = None
    held_by: str | None = None  # "robot", "<human>/<hand>" or None
    placed: bool = False  # lies in the place target (basket)


@dataclass(frozen=True)
class Assessment(Immutable):
    """Everything the behaviours may sense at one cycle."""

    time: float = 0.0
    humans: tuple[HumanAssessment, ...] = ()
    objects: tuple[ObjectAssessment, ...] = ()
    gripper_closed: bool = False
    holding: str | None = None  # object held by the robot
    d_gt: float | None = None  # tool to place target
    c_reach_rt: float | None = None  # robot reachability of the place target
    tool_position: tuple[float, float, float] | None = None
    handover: tuple[str, str] | None = None  # (human, hand) of the executing handover task

    def human(self, name: str) -> HumanAssessment | None:
        return next((h for h in self.humans if h.name == name), None)

    def object(self, name: str) -> ObjectAssessment | None:
        return next((o for o in self.objects if o.name == name), None)
