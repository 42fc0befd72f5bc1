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
- The tool point comes from the LWR kinematics (`attn_drake.geometry.lwr_chain`) of the
  measured joints and the base pose (the model's tool frame is built from the same numbers).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from attn_drake.assessment import (
    Assessment,
    HandAssessment,
    HumanAssessment,
    ObjectAssessment,
    space_of,
)
from attn_drake.costmaps.maps import Costmaps
from attn_drake.geometry import capsule_distance, human_capsules, lwr_chain, robot_capsules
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

    def contains(self, p) -> bool:
        """Inside the footprint and below the rim (2 cm tolerance under the floor)."""
        c = self.center
        return bool(
            abs(p[0] - c[0]) <= self.half_size[0]
            and abs(p[1] - c[1]) <= self.half_size[1]
            and -0.02 <= p[2] - c[2] <= self.rim_height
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

    @property
    def workspace(self) -> tuple[float, float, float, float, float]:
        """Base x, y, squared horizontal radius, z range: plain floats for the per-cycle tests."""
        return self._workspace

    def __post_init__(self) -> None:
        p = self.params
        ws = (float(self.p_WB[0]), float(self.p_WB[1]), float(p.workspace_radius) ** 2)
        object.__setattr__(self, "_workspace", ws + tuple(float(z) for z in p.workspace_z))


def _tuple(p) -> tuple[float, float, float]:
    return (float(p[0]), float(p[1]), float(p[2]))


def _known(scene: Scene, p) -> tuple[float, float, float] | None:
    """p as a tuple if finite and inside the workspace, else None."""
    if p is None:
        return None
    p = p.tolist() if isinstance(p, np.ndarray) else p
    if len(p) != 3:
        return None
    x, y, z = float(p[0]), float(p[1]), float(p[2])
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
        return None
    bx, by, r2, lo, hi = scene.workspace
    if (x - bx) * (x - bx) + (y - by) * (y - by) > r2 or not lo <= z <= hi:
        return None
    return (x, y, z)


def _visibility(tool, eye, gaze) -> float | None:
    """Eq. (3) rescaled (as `exact.visibility_cost`), in plain floats; None if unknown."""
    if eye is None or gaze is None or len(gaze) != 3:
        return None
    g = [float(v) for v in gaze]
    ng = math.sqrt(g[0] ** 2 + g[1] ** 2 + g[2] ** 2)
    if not (math.isfinite(ng) and ng > 0.0):
        return None
    d = [tool[k] - eye[k] for k in range(3)]
    nd = math.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)
    if nd == 0.0:
        return 0.0
    cos = (d[0] * g[0] + d[1] * g[1] + d[2] * g[2]) / (nd * ng)
    return math.acos(max(-1.0, min(1.0, cos))) / math.pi


def assess_human(scene: Scene, h: HumanState, tool: tuple, robot, holders: dict) -> HumanAssessment:
    """One human's entry of the poster (robot: the robot's capsules; holders: holder -> object)."""
    pelvis = _known(scene, h.pelvis) if h.tracked else None
    if pelvis is None or not math.isfinite(h.yaw):
        return HumanAssessment(name=h.name, tracked=False)
    c_dist_rp = math.hypot(pelvis[0] - scene.workspace[0], pelvis[1] - scene.workspace[1])
    body = human_capsules(h)
    c_dist_hr = max(0.0, capsule_distance(robot, body)) if len(body.r) else None
    c_visib = _visibility(tool, _known(scene, h.eye), h.gaze)
    c, s = math.cos(h.yaw), math.sin(h.yaw)
    known = [(side, _known(scene, h.hands.get(side))) for side in SIDES]
    # Hands in the pelvis frame (x facing), left ones mirrored onto the right-arm grid.
    local = [
        (c * (p[0] - pelvis[0]) + s * (p[1] - pelvis[1]),
         (-s * (p[0] - pelvis[0]) + c * (p[1] - pelvis[1])) * (-1.0 if side == "left" else 1.0),
         p[2] - pelvis[2])
        for side, p in known if p is not None
    ]  # fmt: skip
    grid = scene.costmaps.human_reach_cost(np.array(local), "right", h.height) if local else []
    reach = iter(grid)
    hands = []
    for side, p in known:
        if p is None:
            hands.append(HandAssessment(name=side))
            continue
        v = h.hand_velocities.get(side)
        speed = math.sqrt(sum(float(x) ** 2 for x in v)) if v is not None else None
        shoulder = _known(scene, h.shoulders.get(side))
        offering = (
            shoulder is not None
            and c * (p[0] - shoulder[0]) + s * (p[1] - shoulder[1]) > scene.params.offer_reach
            and p[2] > pelvis[2]
        )
        hands.append(
            HandAssessment(
                name=side,
                position=p,
                c_dist_rt=math.dist(tool, p),
                c_reach_ht=float(next(reach)),
                speed=speed if speed is not None and math.isfinite(speed) else None,
                holding=holders.get(f"{h.name}/{side}"),
                offering=bool(offering),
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
    chain = lwr_chain(q) @ scene.R_WB.T + scene.p_WB
    robot = robot_capsules(chain)
    tool = _tuple(chain[-1])
    names = list(objects)
    target = scene.target.point()
    pts = np.array([objects[n] for n in names] + [target], dtype=float)
    reach = scene.costmaps.robot_reach.lookup((pts - scene.p_WB) @ scene.R_WB).tolist()
    dt = time - previous.time if previous is not None else 0.0
    positions = pts.tolist()
    objs = []
    for i, name in enumerate(names):
        p = tuple(positions[i])
        before = previous.object(name) if previous is not None and dt > 0 else None
        if before is not None and before.position is not None:
            vel = tuple((p[k] - before.position[k]) / dt for k in range(3))
        else:
            vel = (0.0, 0.0, 0.0)
        objs.append(
            ObjectAssessment(
                name=name,
                position=p,
                velocity=vel,
                d_go=math.dist(tool, p),
                c_reach_ro=reach[i],
                held_by=held_by.get(name),
                placed=scene.target.contains(p),
            )
        )
    holding = next((n for n in names if held_by.get(n) == ROBOT), None)
    holders = {v: k for k, v in held_by.items() if v is not None}
    return Assessment(
        time=float(time),
        humans=tuple(assess_human(scene, h, tool, robot, holders) for h in humans),
        objects=tuple(objs),
        gripper_closed=holding is not None if grip is None else bool(grip > 0.5),
        holding=holding,
        d_gt=math.dist(tool, positions[-1]),
        c_reach_rt=reach[-1],
        tool_position=tool,
    )
