"""The situation assessment (the paper's SPARK poster) as a pure function of the scene.

Readings and decisions:
- c_dist_rp: horizontal (x, y) distance from the robot base to the human pelvis; the spaces of
  Section 3.1.1 are floor regions, so the pelvis height must not shift them.
- c_dist_hr: capsule distance (attn_drake.geometry) between the robot links + gripper and the
  human body, clamped at 0 on contact.
- c_visib_hr: eq. (3) rescaled, of the robot tool point from the human's eye along the gaze.
- c_reach_ht, OUR READING: the human's reachability cost of that hand's current position (how
  comfortable the hand is where it is), looked up in the human reachability grid of that arm.
- offering: the hand is held out, more than `offer_reach` in front of the shoulder along the
  facing direction and above the pelvis (geometry only; intents are not perceivable).
- Velocities of objects: finite differences against the previous assessment (zero at first).
- Unknown values are None: an untracked human gives a HumanAssessment with tracked=False and
  no hands; a non-finite or out-of-workspace pelvis does the same; a non-finite or
  out-of-workspace hand, eye or gaze makes only the fields that need it None.
- The tool point comes from `attn_drake.lwr.fk` of the measured joints and the base pose (the
  model's tool frame is built from the same numbers).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from attn_drake import lwr
from attn_drake.assessment import (
    Assessment,
    HandAssessment,
    HumanAssessment,
    ObjectAssessment,
    space_of,
)
from attn_drake.costmaps.exact import visibility_cost
from attn_drake.costmaps.maps import Costmaps
from attn_drake.geometry import capsule_distance, human_capsules, robot_capsules
from attn_drake.human import SIDES, HumanState

ROBOT = "robot"


@dataclass
class PlaceTarget:
    """The basket: centre of its floor (world), inner footprint half sizes, rim height."""

    center: list[float] = field(default_factory=lambda: [0.55, -0.40, 0.75])
    half_size: list[float] = field(default_factory=lambda: [0.14, 0.115])
    rim_height: float = 0.12
    clearance: float = 0.10  # the place point is this far above the rim

    def validate(self) -> None:
        if len(self.center) != 3 or not np.all(np.isfinite(self.center)):
            raise ValueError(f"PlaceTarget.center needs 3 finite numbers, got {self.center}")
        if len(self.half_size) != 2 or not all(h > 0 for h in self.half_size):
            raise ValueError(f"PlaceTarget.half_size needs 2 positive numbers: {self.half_size}")
        for name in ("rim_height", "clearance"):
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"PlaceTarget.{name} must be >= 0, got {getattr(self, name)}")

    def point(self) -> np.ndarray:
        """The place point: the basket centre, `clearance` above its rim."""
        return np.asarray(self.center, float) + [0.0, 0.0, self.rim_height + self.clearance]

    def contains(self, p: np.ndarray) -> bool:
        """Inside the footprint and below the rim."""
        d = np.asarray(p, float) - self.center
        return bool(
            abs(d[0]) <= self.half_size[0]
            and abs(d[1]) <= self.half_size[1]
            and -0.02 <= d[2] <= self.rim_height
        )


@dataclass
class SpatialReasoningParams:
    """Update period, the offering test and the workspace outside which values are unknown."""

    period: float = 0.01
    offer_reach: float = 0.30  # metres in front of the shoulder
    workspace_radius: float = 8.0  # metres, horizontal, from the robot base
    workspace_z: list[float] = field(default_factory=lambda: [-0.5, 3.0])

    def validate(self) -> None:
        if not self.period > 0:
            raise ValueError(f"SpatialReasoningParams.period must be > 0, got {self.period}")
        if not self.offer_reach >= 0:
            raise ValueError(f"SpatialReasoningParams.offer_reach must be >= 0: {self.offer_reach}")
        if not self.workspace_radius > 0:
            raise ValueError(
                f"SpatialReasoningParams.workspace_radius must be > 0: {self.workspace_radius}"
            )
        z = self.workspace_z
        if len(z) != 2 or not z[0] < z[1]:
            raise ValueError(f"SpatialReasoningParams.workspace_z must be [lo, hi]: {z}")


@dataclass(frozen=True)
class Scene:
    """Everything `assess` needs that does not change: maps, frames, names, parameters."""

    costmaps: Costmaps
    R_WB: np.ndarray
    p_WB: np.ndarray
    target: PlaceTarget
    params: SpatialReasoningParams


def _tuple(p: np.ndarray) -> tuple[float, float, float]:
    return (float(p[0]), float(p[1]), float(p[2]))


def _known(scene: Scene, p) -> np.ndarray | None:
    """p as an array if finite and inside the workspace, else None."""
    if p is None:
        return None
    p = np.asarray(p, dtype=float)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        return None
    d = p - scene.p_WB
    z = scene.params.workspace_z
    if d[0] * d[0] + d[1] * d[1] > scene.params.workspace_radius**2 or not z[0] <= p[2] <= z[1]:
        return None
    return p


def assess_human(
    scene: Scene, h: HumanState, tool: np.ndarray, robot, held_by: dict
) -> HumanAssessment:
    """One human's entry of the poster (robot = the robot's capsules)."""
    pelvis = _known(scene, h.pelvis) if h.tracked else None
    if pelvis is None or not np.isfinite(h.yaw):
        return HumanAssessment(name=h.name, tracked=False)
    d = pelvis[:2] - scene.p_WB[:2]
    c_dist_rp = float(np.hypot(d[0], d[1]))
    body = human_capsules(h)
    c_dist_hr = max(0.0, capsule_distance(robot, body)) if len(body.r) else None
    eye, gaze = _known(scene, h.eye), np.asarray(h.gaze, dtype=float)
    ok_gaze = gaze.shape == (3,) and np.all(np.isfinite(gaze)) and np.linalg.norm(gaze) > 0
    c_visib = float(visibility_cost(tool, eye, gaze)) if eye is not None and ok_gaze else None
    c, s = np.cos(h.yaw), np.sin(h.yaw)
    facing = np.array([c, s, 0.0])
    R_WA = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    holding = {v: k for k, v in held_by.items() if v is not None}
    hands = []
    for side in SIDES:
        p = _known(scene, h.hands.get(side))
        if p is None:
            hands.append(HandAssessment(name=side))
            continue
        v = h.hand_velocities.get(side)
        v = np.asarray(v, dtype=float) if v is not None else None
        speed = float(np.linalg.norm(v)) if v is not None and np.all(np.isfinite(v)) else None
        shoulder = _known(scene, h.shoulders.get(side))
        offering = bool(
            shoulder is not None
            and (p - shoulder) @ facing > scene.params.offer_reach
            and p[2] > pelvis[2]
        )
        reach = scene.costmaps.human_reach_cost((p - pelvis) @ R_WA, side, h.height)
        hands.append(
            HandAssessment(
                name=side,
                position=_tuple(p),
                c_dist_rt=float(np.linalg.norm(tool - p)),
                c_reach_ht=float(reach[0]),
                speed=speed,
                holding=holding.get(f"{h.name}/{side}"),
                offering=offering,
            )
        )
    return HumanAssessment(
        name=h.name,
        tracked=True,
        c_dist_rp=c_dist_rp,
        c_dist_hr=c_dist_hr,
        c_visib_hr=c_visib,
        space=space_of(c_dist_rp),
        hands=tuple(hands),
    )


def assess(
    scene: Scene,
    time: float,
    q: np.ndarray,
    humans: list[HumanState],
    objects: dict[str, np.ndarray],
    held_by: dict,
    grip: float | None = None,
    previous: Assessment | None = None,
) -> Assessment:
    """The poster at `time` for arm joints q (7), perceived humans, object positions (world).

    `grip` is the gripper command (1 close, 0 open); None: the gripper is taken as closed iff
    the robot holds an object.
    """
    points, _ = lwr.fk(np.asarray(q, dtype=float)[: lwr.NUM_JOINTS])
    tool = scene.R_WB @ points[lwr.TOOL] + scene.p_WB
    robot = robot_capsules(q[: lwr.NUM_JOINTS], scene.R_WB, scene.p_WB)
    names = list(objects)
    target = scene.target.point()
    pts = np.array([objects[n] for n in names] + [target], dtype=float)
    reach = scene.costmaps.robot_reach.lookup((pts - scene.p_WB) @ scene.R_WB)
    dt = time - previous.time if previous is not None else 0.0
    objs = []
    for i, name in enumerate(names):
        p = pts[i]
        before = previous.object(name) if previous is not None and dt > 0 else None
        if before is not None and before.position is not None:
            vel = _tuple((p - before.position) / dt)
        else:
            vel = (0.0, 0.0, 0.0)
        objs.append(
            ObjectAssessment(
                name=name,
                position=_tuple(p),
                velocity=vel,
                d_go=float(np.linalg.norm(tool - p)),
                c_reach_ro=float(reach[i]),
                held_by=held_by.get(name),
                placed=scene.target.contains(p),
            )
        )
    holding = next((n for n in names if held_by.get(n) == ROBOT), None)
    return Assessment(
        time=float(time),
        humans=tuple(assess_human(scene, h, tool, robot, held_by) for h in humans),
        objects=tuple(objs),
        gripper_closed=holding is not None if grip is None else bool(grip > 0.5),
        holding=holding,
        d_gt=float(np.linalg.norm(tool - target)),
        c_reach_rt=float(reach[-1]),
        tool_position=_tuple(tool),
    )
