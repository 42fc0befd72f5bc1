"""The kinematic human: posture value type (and, below, the model that computes it).

World frame, z up, metres. `HumanState` is what a human driver outputs each cycle and what
the tracker, the spatial reasoning, the planner and the holder read.
"""

from __future__ import annotations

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
    lost the human: every other field is then meaningless and must not be used.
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
        rest = np.radians([REST_ARM_DEG[k] for k in ("flexion", "abduction", "rotation", "elbow")])
        # Rest arms at yaw 0, shoulder at the origin: rotated and shifted per posture.
        self._rest = {side: self._forward(np.zeros(3), 0.0, side, *rest) for side in SIDES}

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

    def shoulder(self, pelvis: np.ndarray, yaw: float, side: str) -> np.ndarray:
        _, u, o = self.trunk_axes(yaw, side)
        up = (SHOULDER_HEIGHT - PELVIS_HEIGHT) * self.height
        return np.asarray(pelvis, float) + up * u + SHOULDER_HALF_WIDTH * self.height * o

    def head_center(self, pelvis: np.ndarray) -> np.ndarray:
        return np.asarray(pelvis, float) + [0.0, 0.0, (HEAD_HEIGHT - PELVIS_HEIGHT) * self.height]

    def look_at(self, pelvis: np.ndarray, yaw: float, point: np.ndarray) -> tuple[float, float]:
        """Head yaw and pitch (relative to the trunk, unclamped) pointing the gaze at `point`."""
        d = np.asarray(point, float) - self.head_center(pelvis)
        head_yaw = np.arctan2(d[1], d[0]) - yaw
        head_yaw = (head_yaw + np.pi) % (2 * np.pi) - np.pi
        return float(head_yaw), float(np.arctan2(-d[2], np.hypot(d[0], d[1])))

    def arm(self, pelvis: np.ndarray, yaw: float, side: str, target=None) -> ArmPose:
        """The arm reaching for `target` (None: at rest), within `ARM_RANGES_DEG`."""
        s = self.shoulder(pelvis, yaw, side)
        if target is None:
            r = self._rest[side]
            c, sn = np.cos(yaw), np.sin(yaw)
            rot = np.array([[c, -sn, 0.0], [sn, c, 0.0], [0.0, 0.0, 1.0]])
            points = [s + rot @ p for p in (r.elbow, r.wrist, r.hand)]
            return ArmPose(s, *points, r.flexion, r.abduction, r.rotation, r.elbow_flexion)
        t = np.asarray(target, float)
        d_vec = t - s
        d = np.linalg.norm(d_vec)
        l1, l2 = self.upper_arm, self.forearm
        theta_max = self._ranges["elbow_flexion"][1]
        d_min = np.sqrt(l1**2 + l2**2 - 2 * l1 * l2 * np.cos(np.pi - theta_max))
        n = _unit(d_vec) if d > 1e-9 else self.trunk_axes(yaw, side)[0]
        d = float(np.clip(d, d_min, l1 + l2))
        t = s + d * n
        a = (l1**2 - l2**2 + d**2) / (2 * d)
        radius = np.sqrt(max(l1**2 - a**2, 0.0))
        f, u, o = self.trunk_axes(yaw, side)
        # Swivel basis of the elbow circle: b0 the preferred (down and outward) direction.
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
            e = elbows[best]
            return self._pose(s, e, t, *angles[best])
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
    ) -> HumanState:
        """Full `HumanState` of the compact posture (head angles clamped to their limits, yaw
        wrapped to [-pi, pi])."""
        pelvis = np.asarray(pelvis, float)
        yaw = float(np.arctan2(np.sin(yaw), np.cos(yaw)))
        hy = np.clip(head_yaw, *np.radians([-HEAD_YAW_LIMIT_DEG, HEAD_YAW_LIMIT_DEG]))
        hp = np.clip(head_pitch, *np.radians(HEAD_PITCH_RANGE_DEG))
        gaze = np.array([np.cos(hp) * np.cos(yaw + hy), np.cos(hp) * np.sin(yaw + hy), -np.sin(hp)])
        head = self.head_center(pelvis)
        targets = hand_targets or {}
        arms = {side: self.arm(pelvis, yaw, side, targets.get(side)) for side in SIDES}
        return HumanState(
            name=name,
            pelvis=pelvis,
            yaw=float(yaw),
            velocity=np.zeros(3) if velocity is None else np.asarray(velocity, float),
            head=head,
            eye=head + EYE_FORWARD * self.height * gaze,
            gaze=gaze,
            feet=np.array([pelvis[0], pelvis[1], 0.0]),
            shoulders={k: a.shoulder for k, a in arms.items()},
            elbows={k: a.elbow for k, a in arms.items()},
            wrists={k: a.wrist for k, a in arms.items()},
            hands={k: a.hand for k, a in arms.items()},
            hand_velocities=hand_velocities or {k: np.zeros(3) for k in SIDES},
            intents={k: (intents or {}).get(k, INTENT_NONE) for k in SIDES},
            height=self.height,
        )
