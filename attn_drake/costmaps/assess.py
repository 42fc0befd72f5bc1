"""The situation assessment (the paper's SPARK poster) as a pure function of the scene.

Readings and decisions:
- c_dist_rp: horizontal (x, y) distance from the robot base to the human pelvis; the spaces of
  Section 3.1.1 are floor regions, so the pelvis height must not shift them.
- c_dist_hr: capsule distance (attn_drake.geometry) between the robot links + gripper and the
  human body, clamped at 0 on contact.
- c_visib_hr: eq. (3) rescaled, of the robot tool point from the human's eye along the gaze.
- c_reach_ht, OUR READING: the human's reachability cost of that hand's current position (how
  comfortable the hand is where it is), looked up in the human reachability grid of that arm.
- offering: `attn_drake.offer` (held out, facing and, to start, still and looking at the arm;
  geometry only, intents are not perceivable), with the previous cycle's value for the
  hysteresis of a started offer. A hand whose object changed hands while it offered (it gave
  the robot the object or took it) is `spent`: it does not offer again until withdrawn
  (held out no more than `reach - release_margin`); without that, the empty hand still held
  out after a RECEIVE was an offer to take the object back (GIVE), the hand holding what a
  GIVE just brought an offer to give it back (RECEIVE).
- The handover exemption's input (DESIGN.md, safety model): for the target human of the
  handover task now executing (`handover` = (human, hand), the executive's, one cycle late),
  the exempt pair is that hand's envelope (the hand sphere and the last `handover_envelope`
  of the forearm, where the fingers and the held object meet the gripper) and the arm's
  wrist and gripper. `c_dist_hr_exempt` is the body distance without that pair: the rest of
  the body (`without_hand`) to the whole arm, and the envelope to the arm before the wrist
  (base to J6). `c_dist_hand_arm` is the envelope's distance to the whole arm and
  `hand_arm_approach` its speed toward it (the hand's velocity applied to the envelope, the
  distance's derivative over `APPROACH_DT`), for AVOID's yield at any link; AVOID decides
  when the exemption applies. A hand's `approach_speed` is its speed toward the tool
  (positive: approaching).
- Fail-safe perception (`_fail_safe`): unknown means dangerous. A human once seen and then
  lost (dropout, NaN/inf, out of view) stays in the poster untracked (`tracked` False, no
  hands, visibility unknown), at the last seen pelvis and body distances shrunk by
  `lost_speed` x the time since last seen; after a loss the human counts as tracked again
  only after `reacquire_cycles` consecutive good cycles. A human last seen beyond
  `forget_distance` (pelvis), or whose track left through the far edge of the sensor's range
  (`HumanState.exited`: they walked away, out of its range), is forgotten, as one never seen
  is not in the poster's distances; one who leaves the view near the robot (through its side,
  e.g. walking round behind the arm) stays lost at shrinking distances.
- The unseen space (ours; ISO/TS 15066 asks the sensing to cover the whole approach, and
  occlusion-aware monitors treat what they cannot see as occupied): a human whose tracker has
  a limited view (`Scene.views`) and who is not known to be anywhere (never seen yet, or
  forgotten as above) may be anywhere that sensor does not see. The poster keeps them
  untracked at the distances of that space: c_dist_hr the arm's (`geometry.
  arm_unseen_distance`), c_dist_rp the robot base's vertical line's. So the arm keeps the
  protective separation from where an unseen person may step out, and a sensor that does not
  see behind the robot holds an arm reachable from behind.
- Velocities of objects: finite differences against the previous assessment (zero at first).
- Unknown values are None: an untracked human gives a HumanAssessment with tracked=False and
  no hands; a non-finite or out-of-workspace pelvis does the same; a non-finite or
  out-of-workspace hand, eye or gaze makes only the fields that need it None.
- The tool point comes from the LWR kinematics (`attn_drake.geometry.lwr_chain_points`) of
  the measured joints and the base pose (the model's tool frame is built from the same numbers).

Speed (every 10 ms; sims/bench/spatial_reasoning.py): 3-vectors in plain floats, the arm
chain once per cycle, c_dist(h, r) in one all-pairs numpy evaluation (`geometry.PairTerms`),
grid lookups of single points in float math, the place target's reach once per `Scene`. A
human whose posture equals the last cycle's (a still human's driver sends a new, equal state)
reuses its human-only part, and its whole `HumanAssessment` when the arm and holders are also
unchanged; a still object reuses its reach and placement (and its whole `ObjectAssessment`).
tests/test_spatial_reasoning.py checks all of it against an independent reference.
"""

from __future__ import annotations

import math
from dataclasses import MISSING, dataclass, field, fields, replace
from typing import NamedTuple

import numpy as np

from attn_drake.assessment import (
    Assessment,
    HandAssessment,
    HumanAssessment,
    ObjectAssessment,
    space_of,
)
from attn_drake.costmaps.maps import Costmaps
from attn_drake.geometry import (
    ARM_BEFORE_WRIST,
    HUMAN_RADIUS_FRACTIONS,
    PairTerms,
    arm_unseen_distance,
    human_terms,
    lwr_chain_points,
    pair_terms,
    robot_terms,
    terms_distance,
    terms_matrix,
)
from attn_drake.holding import ROBOT
from attn_drake.human import SIDES, HumanState
from attn_drake.offer import OfferParams, faces, hold_out, looks, offers
from attn_drake.sensor_view import unseen_distance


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
    """Update period, the offer model, the workspace outside which values are unknown, and
    the fail-safe handling of lost humans (module docstring)."""

    period: float = 0.01
    offer: OfferParams = field(default_factory=OfferParams)
    workspace_radius: float = 8.0  # metres, horizontal, from the robot base
    workspace_z: list[float] = field(default_factory=lambda: [-0.5, 3.0])
    lost_speed: float = 2.0  # m/s, a lost human may have come this fast (ISO 13855, arm)
    reacquire_cycles: int = 10  # good cycles after a loss before a human counts as tracked
    forget_distance: float = 5.0  # m, pelvis: a human lost beyond this is forgotten
    handover_envelope: float = 0.10  # m of forearm before the wrist exempt with the hand

    def validate(self) -> None:
        if not self.period > 0:
            raise ValueError(f"SpatialReasoningParams.period must be > 0, got {self.period}")
        self.offer.validate()
        for name in ("lost_speed", "forget_distance", "handover_envelope"):
            if not getattr(self, name) >= 0:
                raise ValueError(
                    f"SpatialReasoningParams.{name} must be >= 0, got {getattr(self, name)}"
                )
        if not self.reacquire_cycles >= 1:
            raise ValueError(
                f"SpatialReasoningParams.reacquire_cycles must be >= 1: {self.reacquire_cycles}"
            )
        if not self.workspace_radius > 0:
            raise ValueError(
                f"SpatialReasoningParams.workspace_radius must be > 0: {self.workspace_radius}"
            )
        z = self.workspace_z
        if len(z) != 2 or not z[0] < z[1]:
            raise ValueError(f"SpatialReasoningParams.workspace_z must be [lo, hi]: {z}")


class DistanceMemo:
    """The arm x body distances of one diagram's cycle, each computed once.

    `arm_terms` is memoised on the last chain (all readers of one cycle's arm state ask for
    the same chain), `body_distance` per human name on (state object, chain): the contact
    probe (ground truth, at the publish of t) and the spatial reasoning (perceived, at the
    update of t) see the same arm, and for a still human the same state object (an ideal
    tracker passes it through), so the second asks for a distance already computed. One per
    diagram (`build_diagram` gives it to both); it holds pure functions of its inputs, so no
    value depends on who asks first.
    """

    def __init__(self) -> None:
        self._chain: list | None = None
        self._arm: PairTerms | None = None
        self._distances: dict = {}  # human name -> (HumanState, chain, distance)

    def arm_terms(self, chain: list) -> PairTerms | None:
        """`robot_terms(chain)`."""
        if self._chain != chain:
            self._chain, self._arm = chain, robot_terms(chain)
        return self._arm

    def body_distance(self, chain: list, h: HumanState, terms: PairTerms) -> float:
        """The capsule distance between the robot at `chain` (`lwr_chain_points` in the
        world) and the body of `h` (`terms` = `human_terms(h)`); NaN for a non-finite arm."""
        memo = self._distances.get(h.name)
        if memo is not None and memo[0] is h and memo[1] == chain:
            return memo[2]
        arm = self.arm_terms(chain)
        distance = math.nan if arm is None else terms_distance(arm, terms)
        self._distances[h.name] = (h, chain, distance)
        return distance

    def remember(self, chain: list, h: HumanState, distance: float) -> None:
        """Store `body_distance(chain, h, human_terms(h))` computed elsewhere (the contact
        probe takes it from its own distance matrix: the same number)."""
        self._distances[h.name] = (h, chain, distance)


def _derived():
    """A `Scene` field computed in `__post_init__`: not an argument, not in `repr` or `==`."""
    return field(init=False, repr=False, compare=False)


@dataclass(frozen=True)
class Scene:
    """Everything `assess` needs that does not change: maps, frames, names, parameters.

    `distances`: the arm x body distances, shared with the diagram's contact probes; `views`:
    per human name, the limited `SensorView` of their tracker (the unseen space). The
    fields after them are not arguments (`init=False`) and take no part in `repr` or `==`: values
    derived once in `__post_init__` from the arguments, in plain floats because they are read
    every cycle (`workspace`, `_R_WB`, `_p_WB`, `_target`, `_target_reach`), and `_memo`, per
    human name the last human-only part of the assessment and the last `HumanAssessment` with
    the inputs they were computed from (`_same_posture`, robot chain, holders), and per
    ("unseen", name) the unseen space's distances with the chain they are of (an arm held
    still by an unseen person keeps its chain): a memo of pure functions, so results never
    depend on call order.
    """

    costmaps: Costmaps
    R_WB: np.ndarray
    p_WB: np.ndarray
    target: PlaceTarget
    params: SpatialReasoningParams
    distances: DistanceMemo = field(default_factory=DistanceMemo, compare=False)
    views: dict = field(default_factory=dict)  # human name: limited `SensorView` of its tracker
    # base x, y, squared horizontal radius, z range: the per-cycle workspace test
    workspace: tuple[float, float, float, float, float] = _derived()
    _R_WB: list[list[float]] = _derived()  # R_WB as nested lists (`robot_reach`)
    _p_WB: tuple[float, float, float] = _derived()
    _target: tuple[float, float, float] = _derived()  # the place target's point (d_gt)
    _target_reach: float = _derived()  # c_reach(r, target): the poster's c_reach_rt
    _memo: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        p = self.params
        ws = (float(self.p_WB[0]), float(self.p_WB[1]), float(p.workspace_radius) ** 2)
        # frozen: the derived fields are set once here, the documented way
        object.__setattr__(self, "workspace", ws + tuple(float(z) for z in p.workspace_z))
        object.__setattr__(self, "_R_WB", np.asarray(self.R_WB, dtype=float).tolist())
        object.__setattr__(self, "_p_WB", _tuple(self.p_WB))
        target = _tuple(self.target.point())
        object.__setattr__(self, "_target", target)
        object.__setattr__(self, "_target_reach", self.robot_reach(target))

    def robot_reach(self, p_W) -> float:
        """c_reach(r, p) of a world point: the robot grid at R_WB^T (p - p_WB), plain floats."""
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = self._R_WB
        x, y, z = p_W[0] - self._p_WB[0], p_W[1] - self._p_WB[1], p_W[2] - self._p_WB[2]
        return self.costmaps.robot_reach.lookup_point(
            (r00 * x + r10 * y + r20 * z, r01 * x + r11 * y + r21 * z, r02 * x + r12 * y + r22 * z)
        )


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


def _gaze(scene: Scene, h: HumanState) -> tuple[tuple, tuple, float] | None:
    """Eye, gaze and gaze norm for eq. (3), None if unknown."""
    eye, gaze = _known(scene, h.eye), h.gaze
    if eye is None or gaze is None or len(gaze) != 3:
        return None
    g = tuple(float(v) for v in gaze)
    ng = math.sqrt(g[0] ** 2 + g[1] ** 2 + g[2] ** 2)
    return (eye, g, ng) if math.isfinite(ng) and ng > 0.0 else None


def _visibility(tool, gaze) -> float | None:
    """Eq. (3) rescaled (as `exact.visibility_cost`), in plain floats; None if unknown."""
    if gaze is None:
        return None
    eye, g, ng = gaze
    d = (tool[0] - eye[0], tool[1] - eye[1], tool[2] - eye[2])
    nd = math.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)
    if nd == 0.0:
        return 0.0
    cos = (d[0] * g[0] + d[1] * g[1] + d[2] * g[2]) / (nd * ng)
    return math.acos(max(-1.0, min(1.0, cos))) / math.pi


class _Body(NamedTuple):
    """The human-only part of one tracked human's assessment (no robot, no holders)."""

    c_dist_rp: float
    terms: PairTerms | None  # body capsules, for c_dist(h, r)
    gaze: tuple | None  # `_gaze`
    hands: tuple  # per side: (side, None) or (side, position, c_reach_ht, velocity, hold_out)
    facing: bool  # the person faces the robot (`attn_drake.offer.faces`)


def _body(scene: Scene, h: HumanState, pelvis: tuple) -> _Body:
    c_dist_rp = math.hypot(pelvis[0] - scene.workspace[0], pelvis[1] - scene.workspace[1])
    c, s = math.cos(h.yaw), math.sin(h.yaw)
    offer = scene.params.offer
    head = _known(scene, h.head)
    hands = []
    for side in SIDES:
        p = _known(scene, h.hands.get(side))
        if p is None:
            hands.append((side, None))
            continue
        # The hand in the pelvis frame (x facing), a left one mirrored onto the right-arm grid.
        dx, dy = p[0] - pelvis[0], p[1] - pelvis[1]
        reach = scene.costmaps.human_reach_point(
            c * dx + s * dy, -s * dx + c * dy, p[2] - pelvis[2], side, h.height
        )
        v = h.hand_velocities.get(side)
        velocity = tuple(float(x) for x in _plain(v)) if v is not None else None
        if velocity is not None and not all(math.isfinite(x) for x in velocity):
            velocity = None
        shoulder = _known(scene, h.shoulders.get(side))
        out = (-math.inf, -math.inf)
        if shoulder is not None and head is not None:
            out = hold_out(p, shoulder, pelvis[2], head[2], h.yaw)
        hands.append((side, p, float(reach), velocity, out))
    facing = faces(pelvis, h.yaw, scene.workspace[:2], offer.face_deg)
    return _Body(c_dist_rp, human_terms(h), _gaze(scene, h), tuple(hands), facing)


_POINTS = ("pelvis", "hands", "head", "eye", "gaze", "feet", "shoulders", "elbows", "wrists")


def _same_posture(a: HumanState, b: HumanState) -> bool:
    """Whether every field the human-only part of the assessment reads is equal (a still
    human's driver makes a new, equal state every cycle; a NaN may compare unequal). Stops
    at the first difference, the pelvis or hands for a moving human."""
    if a is b:
        return True
    if a.tracked != b.tracked or a.yaw != b.yaw or a.height != b.height:
        return False
    for name in _FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        if x is y:
            continue
        if type(x) is dict:
            if type(y) is not dict or x.keys() != y.keys():
                return False
            pairs = [(p, y[side]) for side, p in x.items()]
        else:
            pairs = [(x, y)]
        for p, w in pairs:
            if p is w:
                continue
            if type(p) is not np.ndarray or type(w) is not np.ndarray:
                if p is None or w is None or list(p) != list(w):
                    return False
            elif p.tolist() != w.tolist():
                return False
    return True


_FIELDS = (*_POINTS, "hand_velocities")


def _plain(p):
    return p.tolist() if isinstance(p, np.ndarray) else p


def assess_human(
    scene: Scene,
    h: HumanState,
    chain: list,
    holders: dict,
    previous: HumanAssessment | None = None,
    handover: tuple[str, str] | None = None,
) -> HumanAssessment:
    """One human's entry of the poster as perceived this cycle (chain: `lwr_chain_points` in
    the world, the tool last; holders: holder -> object; previous: this human's entry of the
    last cycle, for the offer hysteresis; handover: (human, hand) of the executing handover).
    Untracked or non-finite: `HumanAssessment(tracked=False)` (see `_fail_safe`)."""
    if not h.tracked:  # every other field is meaningless: no work, no memo
        return HumanAssessment(name=h.name, tracked=False)
    memo = scene._memo.get(h.name)
    holding = tuple(holders.get(f"{h.name}/{side}") for side in SIDES)
    exempt = handover[1] if handover is not None and handover[0] == h.name else None
    was = _offering_sides(previous)
    key = (chain, holding, exempt, was)
    if memo is not None and _same_posture(memo[0], h):
        if memo[2] == key:
            return memo[3]
        body = memo[1]
    else:
        pelvis = _known(scene, h.pelvis)
        body = _body(scene, h, pelvis) if pelvis is not None and math.isfinite(h.yaw) else None
    if body is None or body.terms is None:  # no finite body: as lost
        value = HumanAssessment(name=h.name, tracked=False)
    else:
        value = _entry(scene, h, body, chain, holding, exempt, was)
    scene._memo[h.name] = (h, body, key, value)
    return value


APPROACH_DT = 0.01  # s: the envelope's speed toward the arm over this much of its motion


def hand_envelope_terms(h: HumanState, side: str, envelope: float, shift=None):
    """The second-set `PairTerms` of the `side` hand's envelope (the hand sphere and the last
    `envelope` metres of its forearm: what `without_hand` leaves out), moved by `shift` (m);
    None if neither is known or an end is not finite."""
    segs = []
    hand, wrist = h.hands.get(side), h.wrists.get(side)
    if hand is not None:
        segs.append((HUMAN_RADIUS_FRACTIONS["hand"] * h.height, hand, hand))
    cut = without_hand(h, side, envelope).wrists.get(side)
    if wrist is not None and h.elbows.get(side) is not None:
        segs.append((HUMAN_RADIUS_FRACTIONS["forearm"] * h.height, cut, wrist))
    if not segs:
        return None
    d = np.zeros(3) if shift is None else np.asarray(shift, float)
    r, a, b = zip(*segs)
    return pair_terms(np.add(a, d), np.add(b, d), r, 1)


def without_hand(h: HumanState, side: str, envelope: float) -> HumanState:
    """`h` without its `side` hand's envelope: the hand sphere and the last `envelope` metres
    of the forearm before the wrist (the fingers and wrist region a handover meets)."""
    hands = {s: x for s, x in h.hands.items() if s != side}
    wrists = dict(h.wrists)
    elbow, wrist = h.elbows.get(side), h.wrists.get(side)
    if elbow is not None and wrist is not None:
        e, w = np.asarray(elbow, float), np.asarray(wrist, float)
        length = float(np.linalg.norm(w - e))
        wrists[side] = e + (w - e) * (max(0.0, length - envelope) / length) if length > 0 else e
    return replace(h, hands=hands, wrists=wrists)


def _offering_sides(previous: HumanAssessment | None) -> tuple[tuple, ...]:
    """(side, offering, spent, holding) of each hand of the last cycle's entry."""
    if previous is None or not previous.tracked:
        return ()
    return tuple((hand.name, hand.offering, hand.spent, hand.holding) for hand in previous.hands)


def _entry(scene, h, body: _Body, chain, holding, exempt, was) -> HumanAssessment:
    tool = chain[-1]
    offer = scene.params.offer
    c_dist_hr = max(0.0, scene.distances.body_distance(chain, h, body.terms))
    looking = body.gaze is not None and looks(body.gaze[0], body.gaze[1], chain[1:], offer.look_deg)
    last = {side: rest for side, *rest in was}
    hands = []
    for hand, held, side in zip(body.hands, holding, SIDES):
        if len(hand) == 2:
            hands.append(HandAssessment(name=side))
            continue
        _, p, reach, velocity, out = hand
        d_rt = math.dist(tool, p)
        speed = approach = None
        if velocity is not None:
            vx, vy, vz = velocity
            speed = math.sqrt(vx * vx + vy * vy + vz * vz)
            if d_rt > 0.0:
                approach = (
                    vx * (tool[0] - p[0]) + vy * (tool[1] - p[1]) + vz * (tool[2] - p[2])
                ) / d_rt
        # a hand whose object just changed hands while offering (it gave or took it) is
        # spent: it offers again only once withdrawn (module docstring)
        was_offering, was_spent, held_before = last.get(side, (False, False, held))
        handed = was_offering and held_before != held
        spent = (was_spent or handed) and out[0] > offer.reach - offer.release_margin
        offering = not spent and offers(
            *out, body.facing, looking, speed, was_offering and not handed, offer
        )
        hands.append(
            _hand(
                name=side,
                position=p,
                c_dist_rt=d_rt,
                c_reach_ht=reach,
                speed=speed,
                holding=held,
                offering=offering,
                spent=spent,
                approach_speed=approach,
            )
        )
    exempt = _exempt_pair(scene, h, chain, exempt, body.hands) if exempt is not None else None
    return _human(
        name=h.name,
        tracked=True,
        c_dist_rp=body.c_dist_rp,
        c_dist_hr=c_dist_hr,
        c_dist_hr_exempt=exempt[0] if exempt else None,
        c_dist_hand_arm=exempt[1] if exempt else None,
        hand_arm_approach=exempt[2] if exempt else None,
        body_terms=body.terms,
        c_visib_hr=_visibility(tool, body.gaze),
        space=space_of(body.c_dist_rp),
        hands=tuple(hands),
    )


def _exempt_pair(scene, h: HumanState, chain, side: str, perceived) -> tuple | None:
    """(c_dist_hr_exempt, c_dist_hand_arm, hand_arm_approach) of `h`, the target of a
    handover with its `side` hand (module docstring); None where the arm or the body is not
    finite, the approach None without the hand's velocity."""
    arm = scene.distances.arm_terms(chain)
    rest = human_terms(without_hand(h, side, scene.params.handover_envelope))
    if arm is None or rest is None:
        return None
    distance = terms_distance(arm, rest)
    envelope = hand_envelope_terms(h, side, scene.params.handover_envelope)
    if envelope is None:
        return max(0.0, distance), None, None
    m = terms_matrix(arm, envelope)
    distance = min(distance, float(m[:ARM_BEFORE_WRIST].min()))
    to_arm, approach = float(m.min()), None
    velocity = next((x[3] for x in perceived if x[0] == side and len(x) > 2), None)
    if velocity is not None:
        shift = np.multiply(velocity, APPROACH_DT)
        moved = hand_envelope_terms(h, side, scene.params.handover_envelope, shift)
        if moved is not None:
            approach = (to_arm - terms_distance(arm, moved)) / APPROACH_DT
    return max(0.0, distance), max(0.0, to_arm), approach


def _fail_safe(
    fresh: HumanAssessment,
    previous: HumanAssessment | None,
    t: float,
    p: SpatialReasoningParams,
    exited: bool = False,
    unseen=None,
) -> HumanAssessment:
    """The poster's entry of a human from this cycle's perception `fresh` and the last
    cycle's entry (module docstring: a lost human stays, at distances shrunk since seen; one
    known nowhere is at `unseen()`, the unseen space's (c_dist_rp, c_dist_hr), if given)."""
    if fresh.tracked:
        seen = (t, fresh.c_dist_rp, fresh.c_dist_hr)
        if previous is None:  # seen from the start: trusted
            return _with(fresh, good_cycles=p.reacquire_cycles, seen=seen)
        good = min(previous.good_cycles + 1, p.reacquire_cycles)
        if good >= p.reacquire_cycles:
            return _with(fresh, good_cycles=good, seen=seen)
        return _lost(fresh.name, seen, t, good, p)
    far = previous is None or previous.seen is None or previous.seen[1] > p.forget_distance
    if not (far or exited):
        return _lost(fresh.name, previous.seen, t, 0, p)
    if unseen is None:
        return HumanAssessment(name=fresh.name, tracked=False)
    rp, hr = unseen()
    return _human(name=fresh.name, tracked=False, c_dist_rp=rp, c_dist_hr=hr, space=space_of(rp))


def unseen_distances(view, chain, p_WB) -> tuple[float, float]:
    """(c_dist_rp, c_dist_hr) of a person somewhere `view` does not see (module docstring):
    the robot base's vertical line (0-2.2 m, every 5 cm, half of it taken off) and the arm."""
    line = [(p_WB[0], p_WB[1], z) for z in np.arange(0.0, 2.2001, 0.05)]
    rp = max(0.0, float(np.min(unseen_distance(line, view))) - 0.025)
    return rp, arm_unseen_distance(chain, view)


def _unseen_of(scene: Scene, name: str, chain):
    """`_fail_safe`'s `unseen` for human `name`, memoised on the chain (`Scene._memo`): None
    for a tracker that sees everywhere."""
    view = scene.views.get(name)
    if view is None:
        return None

    def unseen() -> tuple[float, float]:
        key = ("unseen", name)
        memo = scene._memo.get(key)
        if memo is None or memo[0] != chain:
            memo = scene._memo[key] = (chain, unseen_distances(view, chain, scene._p_WB))
        return memo[1]

    return unseen


def _maker(cls):
    """A constructor of the frozen dataclass `cls` from keyword arguments that fills the
    instance's fields directly (the same value as `cls(**values)`, without the frozen
    `__init__`'s per-field `object.__setattr__`: several per cycle). Every field has a plain
    default but `name` (always given); no `__post_init__`."""
    defaults = {f.name: f.default for f in fields(cls)}
    assert not hasattr(cls, "__post_init__")
    assert all(f.default_factory is MISSING for f in fields(cls))

    def make(**values):
        new = object.__new__(cls)
        d = new.__dict__
        d.update(defaults)
        d.update(values)
        return new

    return make


_hand, _human = _maker(HandAssessment), _maker(HumanAssessment)
_object, _assessment = _maker(ObjectAssessment), _maker(Assessment)


def _with(value: HumanAssessment, **changes) -> HumanAssessment:
    """`dataclasses.replace(value, **changes)` without re-running the frozen dataclass's
    `__init__` (every cycle, per human; the class has no `__post_init__`)."""
    new = object.__new__(HumanAssessment)
    new.__dict__.update(value.__dict__)
    new.__dict__.update(changes)
    return new


def _lost(name: str, seen: tuple, t: float, good: int, p: SpatialReasoningParams):
    """An untrusted human: last seen distances shrunk by `lost_speed` since, nothing else."""
    t_seen, rp, hr = seen
    grown = p.lost_speed * max(0.0, t - t_seen)
    rp, hr = max(0.0, rp - grown), max(0.0, hr - grown)
    return HumanAssessment(
        name=name,
        tracked=False,
        c_dist_rp=rp,
        c_dist_hr=hr,
        space=space_of(rp),
        lost_s=t - t_seen,
        good_cycles=good,
        seen=seen,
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
    handover: tuple[str, str] | None = None,
) -> Assessment:
    """The poster at `time` for arm joints q (7), perceived humans, object positions (world).

    `grip` is the gripper command (1 close, 0 open); None: the gripper is taken as closed iff
    the robot holds an object. `previous`: the last cycle's poster (velocities, offer
    hysteresis, lost humans); `handover`: (human, hand) of the executing handover task.
    """
    chain = lwr_chain_points(q, scene.R_WB, scene.p_WB)
    tool = chain[-1]
    dt = time - previous.time if previous is not None else 0.0
    before = {o.name: o for o in previous.objects} if previous is not None and dt > 0 else {}
    objs = []
    for name, position in objects.items():
        p = _tuple(position.tolist() if isinstance(position, np.ndarray) else position)
        old, d_go, held = before.get(name), math.dist(tool, p), held_by.get(name)
        if old is not None and old.position == p:  # still: reuse what depends on p alone
            vel = (0.0, 0.0, 0.0)
            if old.velocity == vel and old.d_go == d_go and old.held_by == held:
                objs.append(old)
                continue
            reach, placed = old.c_reach_ro, old.placed
        else:
            reach, placed = scene.robot_reach(p), scene.target.contains(p)
            if old is not None and old.position is not None:
                q0 = old.position
                vel = ((p[0] - q0[0]) / dt, (p[1] - q0[1]) / dt, (p[2] - q0[2]) / dt)
            else:
                vel = (0.0, 0.0, 0.0)
        objs.append(
            _object(
                name=name,
                position=p,
                velocity=vel,
                d_go=d_go,
                c_reach_ro=reach,
                held_by=held,
                placed=placed,
            )
        )
    holding = next((n for n in objects if held_by.get(n) == ROBOT), None)
    holders = {v: k for k, v in held_by.items() if v is not None}
    last = {h.name: h for h in previous.humans} if previous is not None else {}
    return _assessment(
        time=float(time),
        humans=tuple(
            _fail_safe(
                assess_human(scene, h, chain, holders, last.get(h.name), handover),
                last.get(h.name),
                float(time),
                scene.params,
                exited=not h.tracked and h.exited,
                unseen=_unseen_of(scene, h.name, chain),
            )
            for h in humans
        ),
        handover=handover,
        objects=tuple(objs),
        gripper_closed=holding is not None if grip is None else bool(grip > 0.5),
        holding=holding,
        d_gt=math.dist(tool, scene._target),
        c_reach_rt=scene._target_reach,
        tool_position=tool,
    )
