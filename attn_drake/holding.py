"""Who holds which object (pure rules) and the wrench that pins a held object (Drake-free).

The `Holder` system (systems/holder.py) applies these once per 10 ms cycle. Rules (decisions
where the brief and the paper leave room):

- The robot grasps at the cycle the grip command goes from open to closed, the object that is
  between the fingers: the tool point lies inside the object's bounding box (from its collision
  geometry, in the object frame) inflated by `grasp_margin` on every side. Of several such
  objects, the one whose box centre is nearest the tool point wins. It holds until grip opens.
  So a top grasp anywhere along the box's height succeeds, a tool beside the box does not.
- A hand with intent "take" that holds nothing grasps the nearest object within `hand_reach`
  of the hand point that no other hand holds (from the gripper or from the table).
- While the robot holds an object, a hand holding it keeps it only if its intent is "take";
  with "offer" (or "none") it lets go. So a handover succeeds only if the receiver holds
  before the giver lets go: opening the gripper before the taking hand arrives drops it.
- The robot's pin wins while both hold. `held_by` then names the hand, the party that will
  keep the object, so an executive can open the gripper when it sees the human hold it.
- Initial holds (config) capture the relative pose at the first update; a hand whose object
  starts farther than `hand_reach` away pulls it to the hand point instead.

Pin: a spatial PD wrench plus gravity feed-forward at the object's centre of mass towards the
holder frame times the pose captured when the hold began. Gains scale with the object's mass
and inertia, so every object gets the natural frequency `frequency` (critically damped by
default). The wrench acts during the plant step after the update, so both poses are predicted
one period ahead; the PD acceleration is capped (`max_acceleration`, ten times that in rad/s²
for rotation) so a snap to a distant target cannot launch the object.

Vectors are plain float sequences (3) and rotations row-major 9-tuples: the functions run every
cycle on 3-vectors, where Python floats beat numpy several times over.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

from attn_drake.human import INTENT_TAKE
from attn_drake.immutable import Immutable

ROBOT = "robot"
Vec = Sequence[float]


@dataclass
class HoldConfig:
    """An object held from the start: `holder` is "robot" or "<human>/<side>"."""

    object: str = "tape_box"
    holder: str = ROBOT


@dataclass
class HolderConfig:
    """Grasp geometry, pin dynamics and initial holds."""

    period: float = 0.01
    grasp_margin: float = 0.01  # bounding box inflation for the robot grasp, metres
    hand_reach: float = 0.08  # object centre to hand point, metres
    frequency: float = 5.0  # Hz, natural frequency of the pin
    damping_ratio: float = 1.0
    max_acceleration: float = 30.0  # m/s^2 cap on the PD part (rad/s^2 x 10 for rotation)
    initial: list[HoldConfig] = field(default_factory=list)

    def validate(self) -> None:
        for name in ("period", "grasp_margin", "hand_reach", "frequency", "max_acceleration"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"HolderConfig.{name} must be positive, got {getattr(self, name)}")
        if self.damping_ratio < 0.0:
            raise ValueError(f"HolderConfig.damping_ratio must be >= 0, got {self.damping_ratio}")
        if 2.0 * math.pi * self.frequency * self.period > 0.5:
            raise ValueError(
                f"HolderConfig.frequency {self.frequency} Hz is too stiff for the period "
                f"{self.period} s (2 pi f period must stay <= 0.5)"
            )
        objects = [h.object for h in self.initial]
        if len(set(objects)) != len(objects):
            raise ValueError(f"HolderConfig.initial holds an object twice: {objects}")


@dataclass(frozen=True)
class Bounds:
    """Axis-aligned box in an object's frame: centre and half sizes (metres)."""

    center: tuple[float, float, float]
    half: tuple[float, float, float]

    def contains(self, p: Vec, margin: float) -> bool:
        """Whether point `p` (object frame) lies in the box inflated by `margin`."""
        return all(abs(p[i] - self.center[i]) <= self.half[i] + margin for i in range(3))


def bounds_of_boxes(boxes: Sequence[tuple[Sequence[Vec], Vec, Vec]]) -> Bounds:
    """Bounds of oriented boxes (R rows, centre, half sizes), all in one frame."""
    lo, hi = [math.inf] * 3, [-math.inf] * 3
    for R, p, half in boxes:
        for i in range(3):
            extent = sum(abs(R[i][j]) * half[j] for j in range(3))
            lo[i], hi[i] = min(lo[i], p[i] - extent), max(hi[i], p[i] + extent)
    return Bounds(
        tuple((a + b) / 2.0 for a, b in zip(lo, hi)), tuple((b - a) / 2.0 for a, b in zip(lo, hi))
    )


@dataclass(frozen=True)
class Pin(Immutable):
    """Captured target of a hold in the holder frame H: object rotation R_HO, its centre of
    mass p_HC."""

    R_HO: tuple[float, ...]
    p_HC: tuple[float, float, float]


@dataclass(frozen=True)
class Hold(Immutable):
    """Holding of one object: robot grasp, hand grasp ("<human>/<side>"), captured pin (None
    until captured by the active holder)."""

    robot: bool = False
    hand: str | None = None
    pin: Pin | None = None

    @property
    def active(self) -> str | None:
        return ROBOT if self.robot else self.hand

    @property
    def held_by(self) -> str | None:
        return self.hand or (ROBOT if self.robot else None)


@dataclass(frozen=True)
class Holdings(Immutable):
    """The Holder's state: object -> `Hold`, and whether grip was closed at the last cycle."""

    holds: dict[str, Hold]
    grip_closed: bool = False


def _distance(a: Vec, b: Vec) -> float:
    return math.sqrt((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 + (a[2] - b[2]) ** 2)


def robot_grasp(tool_in_objects: dict[str, Vec], bounds: dict[str, Bounds], margin: float):
    """The object between the fingers: tool point (in each object's frame) inside its inflated
    bounds, nearest box centre first; None if there is none."""
    inside = [
        (_distance(p, bounds[o].center), o)
        for o, p in tool_in_objects.items()
        if bounds[o].contains(p, margin)
    ]
    return min(inside)[1] if inside else None


def update_holds(
    holds: dict[str, Hold],
    grasped: str | None,
    grip_closed: bool,
    hands: dict[str, tuple[Vec, str]],
    p_objects: dict[str, Vec] | None,
    hand_reach: float,
) -> dict[str, Hold]:
    """Apply the holding rules for one cycle; returns `holds` itself when nothing changes.

    `grasped`: the object the robot grasps this cycle (from `robot_grasp` at a closing),
    `hands`: "<human>/<side>" -> (point, intent); `p_objects` (object centres) may be None
    when no hand takes. Pins of holds whose active holder changed are reset to None.
    """
    new = holds
    for o, h in holds.items():
        robot = (h.robot or o == grasped) and grip_closed
        hand = h.hand
        if hand is not None and robot and hands.get(hand, (None, ""))[1] != INTENT_TAKE:
            hand = None
        if robot != h.robot or hand != h.hand:
            if new is holds:
                new = dict(holds)
            new[o] = Hold(robot, hand, h.pin if (ROBOT if robot else hand) == h.active else None)
    for key, (point, intent) in hands.items():
        if intent != INTENT_TAKE or any(h.hand == key for h in new.values()):
            continue
        free = [(_distance(p, point), o) for o, p in p_objects.items() if new[o].hand is None]
        if free and min(free)[0] <= hand_reach:
            o = min(free)[1]
            h = new[o]
            if new is holds:
                new = dict(holds)
            new[o] = replace(h, hand=key, pin=h.pin if h.robot else None)
    return new


def rotation_vector(R: Sequence[float]) -> tuple[float, float, float]:
    """Rotation vector (axis times angle) of a row-major rotation matrix, via its quaternion."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = R
    trace = r00 + r11 + r22
    if trace > max(r00, r11, r22):
        s = 2.0 * math.sqrt(1.0 + trace)
        w, x, y, z = s / 4.0, (r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s
    elif r00 >= r11 and r00 >= r22:
        s = 2.0 * math.sqrt(1.0 + r00 - r11 - r22)
        w, x, y, z = (r21 - r12) / s, s / 4.0, (r01 + r10) / s, (r02 + r20) / s
    elif r11 >= r22:
        s = 2.0 * math.sqrt(1.0 + r11 - r00 - r22)
        w, x, y, z = (r02 - r20) / s, (r01 + r10) / s, s / 4.0, (r12 + r21) / s
    else:
        s = 2.0 * math.sqrt(1.0 + r22 - r00 - r11)
        w, x, y, z = (r10 - r01) / s, (r02 + r20) / s, (r12 + r21) / s, s / 4.0
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    n = math.sqrt(x * x + y * y + z * z)
    k = 2.0 * math.atan2(n, w) / n if n > 1e-12 else 2.0
    return (k * x, k * y, k * z)


def matmul(A: Sequence[float], B: Sequence[float]) -> tuple[float, ...]:
    """Product of two row-major 3x3 matrices."""
    a0, a1, a2, a3, a4, a5, a6, a7, a8 = A
    b0, b1, b2, b3, b4, b5, b6, b7, b8 = B
    return (
        a0 * b0 + a1 * b3 + a2 * b6,
        a0 * b1 + a1 * b4 + a2 * b7,
        a0 * b2 + a1 * b5 + a2 * b8,
        a3 * b0 + a4 * b3 + a5 * b6,
        a3 * b1 + a4 * b4 + a5 * b7,
        a3 * b2 + a4 * b5 + a5 * b8,
        a6 * b0 + a7 * b3 + a8 * b6,
        a6 * b1 + a7 * b4 + a8 * b7,
        a6 * b2 + a7 * b5 + a8 * b8,
    )


def transpose(R: Sequence[float]) -> tuple[float, ...]:
    """Transpose of a row-major 3x3 matrix."""
    return (R[0], R[3], R[6], R[1], R[4], R[7], R[2], R[5], R[8])


def apply(R: Sequence[float], v: Vec) -> tuple[float, float, float]:
    """R v for a row-major 3x3 R."""
    return (
        R[0] * v[0] + R[1] * v[1] + R[2] * v[2],
        R[3] * v[0] + R[4] * v[1] + R[5] * v[2],
        R[6] * v[0] + R[7] * v[1] + R[8] * v[2],
    )


def apply_transposed(R: Sequence[float], v: Vec) -> tuple[float, float, float]:
    """Rᵀ v for a row-major 3x3 R."""
    return (
        R[0] * v[0] + R[3] * v[1] + R[6] * v[2],
        R[1] * v[0] + R[4] * v[1] + R[7] * v[2],
        R[2] * v[0] + R[5] * v[1] + R[8] * v[2],
    )


def _capped(a: Vec, cap: float) -> Vec:
    n = math.sqrt(a[0] ** 2 + a[1] ** 2 + a[2] ** 2)
    if n <= cap:
        return a
    k = cap / n
    return (a[0] * k, a[1] * k, a[2] * k)


def pin_wrench(
    R_WO: Sequence[float],
    p_WC: Vec,
    w_O: Vec,
    v_C: Vec,
    R_WT: Sequence[float],
    p_WT: Vec,
    w_T: Vec,
    v_T: Vec,
    mass: float,
    I_C: Vec,
    gravity: Vec,
    config: HolderConfig,
) -> tuple[float, ...]:
    """Wrench (torque, force; world, 6 floats) at the object's centre of mass C that pins it to
    the target T: rotations R_WO, R_WT, points p_WC, p_WT, angular velocities w, velocities v
    of C and of the target point; `I_C` (row-major 3x3) the rotational inertia about C in the
    object frame.
    """
    dt = config.period
    omega = 2.0 * math.pi * config.frequency
    kp, kd = omega * omega, 2.0 * config.damping_ratio * omega
    accel = [
        kp * ((p_WT[i] + v_T[i] * dt) - (p_WC[i] + v_C[i] * dt)) + kd * (v_T[i] - v_C[i])
        for i in (0, 1, 2)
    ]
    rot = rotation_vector(matmul(R_WT, transpose(R_WO)))
    alpha = [kp * (rot[i] - (w_O[i] - w_T[i]) * dt) + kd * (w_T[i] - w_O[i]) for i in (0, 1, 2)]
    accel = _capped(accel, config.max_acceleration)
    alpha = _capped(alpha, 10.0 * config.max_acceleration)
    torque = apply(R_WO, apply(I_C, apply_transposed(R_WO, alpha)))
    return (*torque, *[mass * (accel[i] - gravity[i]) for i in (0, 1, 2)])
