"""The kinematic human: posture value type (and, below, the model that computes it).

World frame, z up, metres. `HumanState` is what a human driver outputs each cycle and what
the tracker, the spatial reasoning, the planner and the holder read.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from attn_drake.immutable import Immutable

SIDES = ("left", "right")
# Hand intents: what the hand is doing with respect to objects.
INTENT_NONE, INTENT_OFFER, INTENT_TAKE = "none", "offer", "take"


@dataclass(frozen=True)
class HumanState(Immutable):
    """One human's posture at one instant.

    `gaze` is a unit vector from `eye`. `feet` is the floor point under the pelvis (the p2 of
    the paper's eq. 1, `head` its p1). Per-side dicts are keyed by `SIDES`. Who holds
    which object is the Holder's business, not the driver's. `tracked` False means the sensor
    lost the human: every other field is then meaningless and must not be used, except
    `exited`: the track left through the far edge of the sensor's range (last seen within
    `attn_drake.sensor_view.EXIT_MARGIN` of it), so the human is as unknown as one never seen.
    """

    name: str
    tracked: bool = True
    pelvis: np.ndarray = field(default_factory=lambda: np.zeros(3))
    yaw: float = 0.0  # facing direction, radians about z (0 faces +x)
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))  # pelvis, m/s
    head: np.ndarray = field(default_factory=lambda: np.zeros(3))
    eye: np.ndarray = field(default_factory=lambda: np.zeros(3))
    gaze: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0]))
    feet: np.ndarray = field(default_factory=lambda: np.zeros(3))
    shoulders: dict = field(default_factory=dict)
    elbows: dict = field(default_factory=dict)
    wrists: dict = field(default_factory=dict)
    hands: dict = field(default_factory=dict)
    hand_velocities: dict = field(default_factory=dict)
    intents: dict = field(default_factory=dict)  # side -> INTENT_*
    height: float = 1.75
    exited: bool = False  # untracked: left through the far edge of the sensor's range


# Winter's anthropometric fractions: segment lengths of the height H, masses of the body mass.
LENGTH_FRACTIONS = {
    "upper_arm": 0.186,
    "forearm": 0.146,
    "hand": 0.108,
    "trunk": 0.520,
    "head": 0.130,
}
MASS_FRACTIONS = {"upper_arm": 0.028, "forearm": 0.016, "hand": 0.006}
# Joint ranges of the arm model, degrees (shoulder flexion, abduction, rotation; elbow flexion).
ARM_RANGES_DEG = {
    "shoulder_flexion": (-100.0, 90.0),
    "shoulder_abduction": (-30.0, 30.0),
    "shoulder_rotation": (-90.0, 120.0),
    "elbow_flexion": (0.0, 140.0),
}


def segment_lengths(height: float) -> dict[str, float]:
    """Segment lengths (metres) of a human of the given height, from Winter's fractions."""
    if not height > 0.0:
        raise ValueError(f"human height must be positive, got {height}")
    return {name: fraction * height for name, fraction in LENGTH_FRACTIONS.items()}


def segment_masses(body_mass: float) -> dict[str, float]:
    """Segment masses (kg) from the body mass, from Winter's fractions."""
    if not body_mass > 0.0:
        raise ValueError(f"human body mass must be positive, got {body_mass}")
    return {name: fraction * body_mass for name, fraction in MASS_FRACTIONS.items()}


# Standing heights as fractions of H (Winter's body-segment diagram): pelvis (between the hip
# joint 0.530 and the iliac crest), shoulder joint, chin (neck pivot of the head), head centre.
# The shoulder half-width is half of Winter's shoulder width 0.259 H.
PELVIS_HEIGHT, SHOULDER_HEIGHT, NECK_HEIGHT, HEAD_HEIGHT = 0.543, 0.818, 0.870, 0.935
SHOULDER_HALF_WIDTH = 0.1295
# Eyes sit this far (fraction of H) in front of the head centre.
EYE_FORWARD = 0.04
# Head rotation relative to the trunk, degrees: yaw (neck plus upper-trunk twist), pitch (+ down).
HEAD_YAW_LIMIT_DEG = 120.0
HEAD_PITCH_RANGE_DEG = (-60.0, 70.0)
# Arm at rest (target None): hanging, slightly abducted clear of the trunk, elbow a little bent.
REST_ARM_DEG = {"flexion": 0.0, "abduction": 8.0, "rotation": 0.0, "elbow": 15.0}
_SWIVEL_SAMPLES = 72


@dataclass(frozen=True)
class ArmPose:
    """One arm: joint points (world) and its angles (radians, the `ARM_RANGES_DEG` ones)."""

    shoulder: np.ndarray
    elbow: np.ndarray
    wrist: np.ndarray
    hand: np.ndarray
    flexion: float
    abduction: float
    rotation: float
    elbow_flexion: float


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.sqrt(np.sum(v * v, axis=-1, keepdims=True))


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """np.cross for (..., 3) arrays without its axis bookkeeping (5x faster on small arrays)."""
    a, b = np.broadcast_arrays(a, b)
    return np.stack(
        [
            a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
            a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
            a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
        ],
        axis=-1,
    )


def _unit3(x: float, y: float, z: float) -> tuple[float, float, float]:
    n = math.sqrt(x * x + y * y + z * z)
    return x / n, y / n, z / n


def _clip1(x: float) -> float:
    return -1.0 if x < -1.0 else (1.0 if x > 1.0 else x)


class HumanModel:
    """Kinematic human computing a full `HumanState` from a compact posture.

    Compact posture: pelvis position and trunk yaw, head yaw/pitch relative to the trunk (the
    gaze axis), one hand target per side (None: arm at rest). Decisions:

    - The trunk stays upright; all heights are Winter's standing fractions of H measured up
      from the pelvis, so a lower pelvis lowers the whole upper body.
    - The arm is a 2-link chain: upper arm, and forearm plus half the hand as one rigid link
      (no wrist bend); the hand point is the middle of the hand. Reach = 0.386 H.
    - Shoulder angles of the upper-arm direction e1 in the trunk frame (forward f, up u,
      outward o): flexion = atan2(e1·f, −e1·u), abduction = asin(e1·o). Rotation is the angle
      of the forearm's bending plane about e1 from the neutral one (forearm bending forward
      when hanging), positive inward. Elbow flexion 0 = straight.
    - A target out of reach is clamped to the reachable shell (elbow ≤ 140°, straight arm).
      The elbow swivel is the one putting the elbow below the shoulder–hand line and outward
      (direction −u + o/2); if that breaks `ARM_RANGES_DEG`, the least-violating swivel of 72
      is taken, and the remaining violation is clamped joint by joint (the hand then misses
      the target).

    Speed (the driver calls this every 10 ms): the preferred swivel is solved in scalar float
    math and the 72-swivel search runs only when it breaks a range; the last arm per side is
    memoised, keyed by (shoulder, target), since a still human asks the same arm every cycle.
    The memo holds a pure function's value, not state: results never depend on call order.
    """

    def __init__(self, height: float = 1.75, body_mass: float = 75.0):
        self.lengths = segment_lengths(height)
        self.masses = segment_masses(body_mass)
        self.height, self.body_mass = height, body_mass
        self.upper_arm = self.lengths["upper_arm"]
        # Forearm link reaches the middle of the hand.
        self.forearm = self.lengths["forearm"] + 0.5 * self.lengths["hand"]
        self._ranges = {k: np.radians(v) for k, v in ARM_RANGES_DEG.items()}
        self._lo = np.array([r[0] for r in self._ranges.values()])
        self._hi = np.array([r[1] for r in self._ranges.values()])
        self._bounds = tuple(zip(self._lo.tolist(), self._hi.tolist()))
        l1, l2 = self.upper_arm, self.forearm
        theta_max = self._ranges["elbow_flexion"][1]
        self._wrist_fraction = self.lengths["forearm"] / l2
        self._d_min = math.sqrt(l1**2 + l2**2 - 2 * l1 * l2 * math.cos(math.pi - theta_max))
        self._shoulder_up = (SHOULDER_HEIGHT - PELVIS_HEIGHT) * height
        self._shoulder_out = SHOULDER_HALF_WIDTH * height
        self._head_up = (HEAD_HEIGHT - PELVIS_HEIGHT) * height
        self._eye_forward = EYE_FORWARD * height
        self._head_yaw_limit = math.radians(HEAD_YAW_LIMIT_DEG)
        self._head_pitch_range = tuple(math.radians(v) for v in HEAD_PITCH_RANGE_DEG)
        rest = np.radians([REST_ARM_DEG[k] for k in ("flexion", "abduction", "rotation", "elbow")])
        # Rest arms at yaw 0, shoulder at the origin: rotated and shifted per posture.
        self._rest = {side: self._forward(np.zeros(3), 0.0, side, *rest) for side in SIDES}
        self._rest_points = {
            side: tuple(tuple(p.tolist()) for p in (r.elbow, r.wrist, r.hand))
            for side, r in self._rest.items()
        }
        self._memo: dict = {}

    @property
    def reach(self) -> float:
        """Shoulder-to-hand distance of the straight arm."""
        return self.upper_arm + self.forearm

    @property
    def standing_pelvis_height(self) -> float:
        return PELVIS_HEIGHT * self.height

    def trunk_axes(self, yaw: float, side: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Forward, up and outward (to `side`) unit vectors of a trunk with this yaw."""
        f = np.array([np.cos(yaw), np.sin(yaw), 0.0])
        left = np.array([-np.sin(yaw), np.cos(yaw), 0.0])
        return f, np.array([0.0, 0.0, 1.0]), left if side == "left" else -left

    def shoulder(self, pelvis, yaw: float, side: str) -> np.ndarray:
        return np.array(self._shoulder(pelvis, math.cos(yaw), math.sin(yaw), side))

    def _shoulder(self, pelvis, c: float, s: float, side: str) -> tuple[float, float, float]:
        """Shoulder point of a trunk with yaw cosine c and sine s (outward o = ±(−s, c, 0))."""
        w = self._shoulder_out if side == "left" else -self._shoulder_out
        px, py, pz = pelvis
        return px - w * s, py + w * c, pz + self._shoulder_up

    def head_center(self, pelvis) -> np.ndarray:
        return np.asarray(pelvis, float) + [0.0, 0.0, self._head_up]

    def look_at(self, pelvis, yaw: float, point) -> tuple[float, float]:
        """Head yaw and pitch (relative to the trunk, unclamped) pointing the gaze at `point`."""
        dx, dy = point[0] - pelvis[0], point[1] - pelvis[1]
        dz = point[2] - pelvis[2] - self._head_up
        head_yaw = (math.atan2(dy, dx) - yaw + math.pi) % (2 * math.pi) - math.pi
        return float(head_yaw), float(math.atan2(-dz, math.hypot(dx, dy)))

    def arm(self, pelvis, yaw: float, side: str, target=None) -> ArmPose:
        """The arm reaching for `target` (None: at rest), within `ARM_RANGES_DEG`."""
        c, s = math.cos(yaw), math.sin(yaw)
        pose = self._arm(pelvis, c, s, yaw, side, target)
        if not isinstance(pose, tuple):
            return pose
        points, angles = pose
        return ArmPose(*(np.array(p) for p in points), *angles)

    def _arm(self, pelvis, c: float, s: float, yaw: float, side: str, target):
        """`arm` as (4 point tuples, 4 angles), or an `ArmPose` from the swivel search."""
        sh = self._shoulder(pelvis, c, s, side)
        if target is None:
            r = self._rest[side]
            points = [sh]
            for x, y, z in self._rest_points[side]:
                points.append((sh[0] + c * x - s * y, sh[1] + s * x + c * y, sh[2] + z))
            return points, (r.flexion, r.abduction, r.rotation, r.elbow_flexion)
        t = (float(target[0]), float(target[1]), float(target[2]))
        key = (sh, yaw, t)
        memo = self._memo.get(side)
        if memo is not None and memo[0] == key:
            return memo[1]
        pose = self._solve(sh, t, c, s, yaw, side)
        self._memo[side] = (key, pose)
        return pose

    def _solve(self, sh, target, c: float, s: float, yaw: float, side: str):
        """Preferred-swivel IK in scalar math; the vectorised search if it breaks a range."""
        l1, l2 = self.upper_arm, self.forearm
        dx, dy, dz = target[0] - sh[0], target[1] - sh[1], target[2] - sh[2]
        d = math.sqrt(dx * dx + dy * dy + dz * dz)
        n = (dx / d, dy / d, dz / d) if d > 1e-9 else (c, s, 0.0)
        d = min(max(d, self._d_min), l1 + l2)
        t = (sh[0] + d * n[0], sh[1] + d * n[1], sh[2] + d * n[2])
        a = (l1 * l1 - l2 * l2 + d * d) / (2 * d)
        radius = math.sqrt(max(l1 * l1 - a * a, 0.0))
        ox, oy = (-s, c) if side == "left" else (s, -c)
        # Preferred swivel b0: (-u + o/2) without its component along n.
        px, py, pz = 0.5 * ox, 0.5 * oy, -1.0
        k = px * n[0] + py * n[1] + pz * n[2]
        bx, by, bz = px - k * n[0], py - k * n[1], pz - k * n[2]
        if math.sqrt(bx * bx + by * by + bz * bz) < 1e-6:
            return self._search(sh, t, yaw, side)
        bx, by, bz = _unit3(bx, by, bz)
        ex = sh[0] + a * n[0] + radius * bx
        ey = sh[1] + a * n[1] + radius * by
        ez = sh[2] + a * n[2] + radius * bz
        angles = self._angles1(sh, (ex, ey, ez), t, c, s, ox, oy, side)
        (f0, f1), (a0, a1), (r0, r1), (k0, k1) = self._bounds
        flex, abd, rot, elbow = angles
        if not (f0 <= flex <= f1 and a0 <= abd <= a1 and r0 <= rot <= r1 and k0 <= elbow <= k1):
            return self._search(sh, t, yaw, side)
        g = self._wrist_fraction  # the wrist lies on the forearm link
        wrist = (ex + g * (t[0] - ex), ey + g * (t[1] - ey), ez + g * (t[2] - ez))
        return (sh, (ex, ey, ez), wrist, t), angles

    def _angles1(self, sh, e, t, c, s, ox, oy, side) -> tuple[float, float, float, float]:
        """`_angles` of one elbow, in scalar math."""
        e1 = _unit3(e[0] - sh[0], e[1] - sh[1], e[2] - sh[2])
        e2 = _unit3(t[0] - e[0], t[1] - e[1], t[2] - e[2])
        flex = math.atan2(e1[0] * c + e1[1] * s, -e1[2])
        abd = math.asin(_clip1(e1[0] * ox + e1[1] * oy))
        cos_elbow = e1[0] * e2[0] + e1[1] * e2[1] + e1[2] * e2[2]
        elbow = math.acos(_clip1(cos_elbow))
        if elbow < 1e-6:
            return flex, abd, 0.0, elbow
        cf, sf = math.cos(flex), math.sin(flex)
        w0 = (cf * c, cf * s, sf)
        k = w0[0] * e1[0] + w0[1] * e1[1] + w0[2] * e1[2]
        w0 = _unit3(w0[0] - k * e1[0], w0[1] - k * e1[1], w0[2] - k * e1[2])
        sign = 1.0 if side == "right" else -1.0
        kx = sign * (w0[1] * e1[2] - w0[2] * e1[1])
        ky = sign * (w0[2] * e1[0] - w0[0] * e1[2])
        kz = sign * (w0[0] * e1[1] - w0[1] * e1[0])
        wx, wy, wz = e2[0] - cos_elbow * e1[0], e2[1] - cos_elbow * e1[1], e2[2] - cos_elbow * e1[2]
        rot = math.atan2(wx * kx + wy * ky + wz * kz, wx * w0[0] + wy * w0[1] + wz * w0[2])
        return flex, abd, rot, elbow

    def _search(self, s, t, yaw: float, side: str) -> ArmPose:
        """Least-violating of 72 swivels (and the preferred one), clamped if none is in range."""
        s, t = np.array(s), np.array(t)
        d_vec = t - s
        d = float(np.linalg.norm(d_vec))
        n = d_vec / d
        l1, l2 = self.upper_arm, self.forearm
        a = (l1**2 - l2**2 + d**2) / (2 * d)
        radius = np.sqrt(max(l1**2 - a**2, 0.0))
        f, u, o = self.trunk_axes(yaw, side)
        pref = -u + 0.5 * o
        b0 = pref - (pref @ n) * n
        if np.linalg.norm(b0) < 1e-6:
            b0 = f - (f @ n) * n
        b0 = _unit(b0)
        b1 = _cross(n, b0)
        phis = np.concatenate([[0.0], np.linspace(-np.pi, np.pi, _SWIVEL_SAMPLES, endpoint=False)])
        elbows = s + a * n + radius * (np.cos(phis)[:, None] * b0 + np.sin(phis)[:, None] * b1)
        angles = self._angles(s, elbows, t, yaw, side)
        violation = self._violation(angles)
        # Prefer in-range swivels closest to the preferred one (index 0 is phi = 0).
        best = int(np.argmin(violation + 1e-3 * np.abs(phis)))
        if violation[best] == 0.0:
            return self._pose(s, elbows[best], t, *angles[best])
        return self._forward(s, yaw, side, *self._clamp(angles[best]))

    def _angles(self, s, elbows, t, yaw, side) -> np.ndarray:
        """(N, 4) flexion, abduction, rotation, elbow flexion for N candidate elbows."""
        f, u, o = self.trunk_axes(yaw, side)
        e1 = _unit(elbows - s)
        e2 = _unit(t - elbows)
        flex = np.arctan2(e1 @ f, -(e1 @ u))
        abd = np.arcsin(np.clip(e1 @ o, -1.0, 1.0))
        elbow = np.arccos(np.clip(np.sum(e1 * e2, axis=1), -1.0, 1.0))
        w0, k = self._rotation_basis(flex, e1, yaw, side)
        w = e2 - np.sum(e2 * e1, axis=1)[:, None] * e1
        rot = np.arctan2(np.sum(w * k, axis=1), np.sum(w * w0, axis=1))
        rot = np.where(elbow < 1e-6, 0.0, rot)
        return np.stack([flex, abd, rot, elbow], axis=1)

    def _rotation_basis(self, flex, e1, yaw, side):
        """Neutral bending direction w0 ⊥ e1 and the inward-positive k = ±w0 × e1."""
        f, u, _ = self.trunk_axes(yaw, side)
        flex = np.atleast_1d(flex)[:, None]
        w0 = np.cos(flex) * f + np.sin(flex) * u  # d(e1)/d(flexion) at zero abduction
        w0 = _unit(w0 - np.sum(w0 * e1, axis=1)[:, None] * e1)
        return w0, (1.0 if side == "right" else -1.0) * _cross(w0, e1)

    def _violation(self, angles: np.ndarray) -> np.ndarray:
        excess = np.maximum(self._lo - angles, 0.0) + np.maximum(angles - self._hi, 0.0)
        return np.sum(excess, axis=1)

    def _clamp(self, angles: np.ndarray) -> np.ndarray:
        return np.clip(angles, self._lo, self._hi)

    def _forward(self, s, yaw, side, flex, abd, rot, elbow) -> ArmPose:
        """Arm points from joint angles (the inverse of `_angles`)."""
        f, u, o = self.trunk_axes(yaw, side)
        v = -np.cos(flex) * u + np.sin(flex) * f
        e1 = np.cos(abd) * v + np.sin(abd) * o
        w0, k = self._rotation_basis(flex, e1[None, :], yaw, side)
        w = np.cos(rot) * w0[0] + np.sin(rot) * k[0]
        e2 = np.cos(elbow) * e1 + np.sin(elbow) * w
        e = s + self.upper_arm * e1
        return self._pose(s, e, e + self.forearm * e2, flex, abd, rot, elbow)

    def _pose(self, s, e, h, flex, abd, rot, elbow) -> ArmPose:
        wrist = e + self.lengths["forearm"] * _unit(h - e)
        return ArmPose(s, e, wrist, h, float(flex), float(abd), float(rot), float(elbow))

    def state(
        self,
        name: str,
        pelvis,
        yaw: float = 0.0,
        head_yaw: float = 0.0,
        head_pitch: float = 0.0,
        hand_targets: dict | None = None,
        intents: dict | None = None,
        velocity=None,
        hand_velocities: dict | None = None,
        previous: HumanState | None = None,
        dt: float = 0.0,
    ) -> HumanState:
        """Full `HumanState` of the compact posture (head angles clamped to their limits, yaw
        wrapped to [-pi, pi]). With `previous` (and its age `dt` > 0), the pelvis and hand
        velocities are the finite differences from it (overriding `velocity`,
        `hand_velocities`); else they are the given ones, zero by default."""
        px, py, pz = (float(v) for v in pelvis)
        yaw = math.atan2(math.sin(yaw), math.cos(yaw))
        c, s = math.cos(yaw), math.sin(yaw)
        lim, (lo, hi) = self._head_yaw_limit, self._head_pitch_range
        hy = min(max(float(head_yaw), -lim), lim)
        hp = min(max(float(head_pitch), lo), hi)
        cp = math.cos(hp)
        gaze = (cp * math.cos(yaw + hy), cp * math.sin(yaw + hy), -math.sin(hp))
        hz = pz + self._head_up
        k = self._eye_forward
        targets = hand_targets or {}
        arms = {}  # side -> shoulder, elbow, wrist, hand as float tuples
        for side in SIDES:
            pose = self._arm((px, py, pz), c, s, yaw, side, targets.get(side))
            if isinstance(pose, tuple):
                arms[side] = pose[0]
            else:
                arms[side] = [tuple(p.tolist()) for p in (pose.shoulder, pose.elbow, pose.wrist)]
                arms[side].append(tuple(pose.hand.tolist()))
        (ls, le, lw, lh), (rs, re, rw, rh) = arms["left"], arms["right"]
        if previous is not None:
            k_dt = 1.0 / dt
            x, y, z = previous.pelvis.tolist()
            velocity = ((px - x) * k_dt, (py - y) * k_dt, (pz - z) * k_dt)
            (ax, ay, az), (bx, by, bz) = (previous.hands[k].tolist() for k in SIDES)
            hand_velocities = {
                "left": np.array(((lh[0] - ax) * k_dt, (lh[1] - ay) * k_dt, (lh[2] - az) * k_dt)),
                "right": np.array(((rh[0] - bx) * k_dt, (rh[1] - by) * k_dt, (rh[2] - bz) * k_dt)),
            }
        intents = intents or {}
        return HumanState(
            name=name,
            pelvis=np.array((px, py, pz)),
            yaw=yaw,
            velocity=np.zeros(3) if velocity is None else np.array(velocity, dtype=float),
            head=np.array((px, py, hz)),
            eye=np.array((px + k * gaze[0], py + k * gaze[1], hz + k * gaze[2])),
            gaze=np.array(gaze),
            feet=np.array((px, py, 0.0)),
            shoulders={"left": np.array(ls), "right": np.array(rs)},
            elbows={"left": np.array(le), "right": np.array(re)},
            wrists={"left": np.array(lw), "right": np.array(rw)},
            hands={"left": np.array(lh), "right": np.array(rh)},
            hand_velocities=hand_velocities or {"left": np.zeros(3), "right": np.zeros(3)},
            intents={
                "left": intents.get("left", INTENT_NONE),
                "right": intents.get("right", INTENT_NONE),
            },
            height=self.height,
        )
