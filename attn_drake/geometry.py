"""Vectorised segment distances and capsule sets, for c_dist(h, r).

c_dist(h, r) (the minimal robot-human body distance of AVOID) is computed from capsules, pure
and fast (no SceneGraph query): the robot links are capsules along the `attn_drake.lwr.fk`
joint points, radius 0.07 m (the model's link collision shapes have radii 0.06-0.075 m), plus
the gripper (flange to tool, 0.05 m); the human is the capsules and spheres that
`HumanGeometry` shows (trunk, head, legs, upper arms, forearms, hands), from `HumanState`."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from attn_drake import lwr
from attn_drake.costmaps.exact import point_segment_distance
from attn_drake.human import SIDES, HumanState

__all__ = [
    "Capsules",
    "capsule_distance",
    "human_capsules",
    "lwr_chain",
    "point_segment_distance",
    "robot_capsules",
    "segment_segment_distance",
]

ROBOT_LINK_RADIUS = 0.07
GRIPPER_RADIUS = 0.05
# Human radii as fractions of the height H (those of systems/human.py's HumanGeometry).
HUMAN_RADIUS_FRACTIONS = {
    "trunk": 0.075,
    "head": 0.062,
    "leg": 0.035,
    "upper_arm": 0.028,
    "forearm": 0.022,
    "hand": 0.025,
}


def _dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.einsum("...i,...i->...", u, v)


def segment_segment_distance(a0, a1, b0, b1) -> np.ndarray:
    """Minimal distance between segments a0-a1 and b0-b1, broadcasting over leading axes.

    Clamped closest-point parameters (Ericson, Real-Time Collision Detection, 5.1.9); a point
    (zero-length segment) is handled by a tiny length floor, s is re-solved for the clamped t.
    """
    a0, a1, b0, b1 = (np.asarray(v, dtype=float) for v in (a0, a1, b0, b1))
    d1, d2, r = a1 - a0, b1 - b0, a0 - b0
    a = np.maximum(_dot(d1, d1), 1e-12)
    e = np.maximum(_dot(d2, d2), 1e-12)
    b, c, f = _dot(d1, d2), _dot(d1, r), _dot(d2, r)
    s = np.clip((b * f - c * e) / np.maximum(a * e - b * b, 1e-12), 0.0, 1.0)
    t = np.clip((b * s + f) / e, 0.0, 1.0)
    s = np.clip((t * b - c) / a, 0.0, 1.0)
    return np.linalg.norm(r + s[..., None] * d1 - t[..., None] * d2, axis=-1)


@dataclass(frozen=True)
class Capsules:
    """A set of capsules: segments a-b (N, 3) with radii r (N,). A sphere has a == b."""

    a: np.ndarray
    b: np.ndarray
    r: np.ndarray


def capsule_distance(x: Capsules, y: Capsules) -> float:
    """Minimal surface distance between two capsule sets (negative when they overlap).

    All pairs at once (Ericson's 5.1.9, as `segment_segment_distance`): every dot product
    comes out of one Gram matrix and the squared distance is expanded in them, so the call
    costs a fixed ~35 numpy ufuncs whatever the number of capsules (the per-cycle c_dist(h, r)).
    """
    n, m = len(x.r), len(y.r)
    d1, d2 = x.b - x.a, y.b - y.a
    P = np.concatenate([x.a, d1])  # (2n, 3)
    Q = np.concatenate([y.a, d2])  # (2m, 3)
    G = P @ Q.T
    ab, a_d2, d1_b, b = G[:n, :m], G[:n, m:], G[n:, :m], G[n:, m:]
    pp = np.einsum("ij,ij->i", P, P)
    qq = np.einsum("ij,ij->i", Q, Q)
    a = np.maximum(pp[n:], 1e-12)[:, None]
    e = np.maximum(qq[m:], 1e-12)[None, :]
    c = np.einsum("ij,ij->i", d1, x.a)[:, None] - d1_b  # d1 . r, r = a0 - b0
    f = a_d2 - np.einsum("ij,ij->i", d2, y.a)[None, :]  # d2 . r
    rr = pp[:n, None] + qq[None, :m] - 2.0 * ab
    mx, mn = np.maximum, np.minimum
    s = mn(mx((b * f - c * e) / mx(a * e - b * b, 1e-12), 0.0), 1.0)
    t = mn(mx((b * s + f) / e, 0.0), 1.0)
    s = mn(mx((t * b - c) / a, 0.0), 1.0)  # re-solved for the clamped t (no-op if inside)
    d2_min = rr + s * (s * a + 2.0 * (c - t * b)) + t * (t * e - 2.0 * f)
    return float(np.min(np.sqrt(mx(d2_min, 0.0)) - x.r[:, None] - y.r[None]))


def lwr_chain(q) -> np.ndarray:
    """Base origin, J1..J7, flange and tool points (10, 3) of one configuration, base frame.

    The kinematics of `attn_drake.lwr.fk` specialised to one configuration in plain floats (its
    joint axes are +-z and +-y, so each joint mixes two columns of the rotation): several
    times faster than the batched numpy version for a single call.
    """
    x, y, z = [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]  # rotation columns
    pos = [0.0, 0.0, 0.0]
    out = [tuple(pos)]
    for i in range(lwr.NUM_JOINTS):
        off = float(lwr.LINK_OFFSETS_Z[i])
        pos = [pos[k] + z[k] * off for k in range(3)]
        out.append(tuple(pos))
        c, s = math.cos(q[i]), math.sin(q[i])
        ax = _AXES[i]
        if ax[2] != 0.0:  # about +-z: x' = c x + s y, y' = -s x + c y
            s *= ax[2]
            x, y = [c * x[k] + s * y[k] for k in range(3)], [c * y[k] - s * x[k] for k in range(3)]
        else:  # about +-y: x' = c x - s z, z' = s x + c z
            s *= ax[1]
            x, z = [c * x[k] - s * z[k] for k in range(3)], [s * x[k] + c * z[k] for k in range(3)]
    flange = [pos[k] + z[k] * _FLANGE for k in range(3)]
    out.append(tuple(flange))
    out.append(tuple(flange[k] + z[k] * lwr.FLANGE_TO_TOOL for k in range(3)))
    return np.array(out)


_AXES = [tuple(float(v) for v in a) for a in lwr.JOINT_AXES]
_FLANGE = float(lwr.LINK_OFFSETS_Z[-1])


def robot_capsules(chain_W: np.ndarray) -> Capsules:
    """The LWR as capsules from the world-frame chain points (10, 3) `lwr_chain(q) @ R_WB.T +
    p_WB`: base-J2, J2-J4, J4-J6, J6-flange (each pair of links is collinear whatever q, as J1,
    J3, J5, J7 turn about the link axis) and the gripper flange-tool."""
    ends = chain_W[[0, 2, 4, 6, 8, 9]]
    r = np.array([ROBOT_LINK_RADIUS] * 4 + [GRIPPER_RADIUS])
    return Capsules(ends[:-1], ends[1:], r)


def human_capsules(h: HumanState) -> Capsules:
    """The body of `h` (world frame) as capsules; segments with non-finite ends are left out.

    The shapes of `attn_drake.systems.human.HumanGeometry` (what SceneGraph and Meshcat
    show): trunk pelvis to mid-shoulders, two legs from the hips (0.05 H to each side) down to
    0.04 H above the feet, upper arms, forearms (elbow to wrist), spheres at the head and hands,
    radii `HUMAN_RADIUS_FRACTIONS` of the height.
    """
    H = h.height
    c, s = math.cos(h.yaw), math.sin(h.yaw)
    pelvis = np.asarray(h.pelvis, dtype=float)
    hip = np.array([-0.05 * H * s, 0.05 * H * c, 0.0])
    foot_z = float(np.asarray(h.feet, dtype=float)[2]) + 0.04 * H
    segs = [("head", h.head, h.head)]
    for sign in (1.0, -1.0):  # left, right hip
        p = pelvis + sign * hip
        segs.append(("leg", p, (p[0], p[1], foot_z)))
    if "left" in h.shoulders and "right" in h.shoulders:
        neck = 0.5 * (np.asarray(h.shoulders["left"]) + np.asarray(h.shoulders["right"]))
        segs.append(("trunk", pelvis, neck))
    for side in SIDES:
        chain = [h.shoulders.get(side), h.elbows.get(side), h.wrists.get(side)]
        for name, a, b in zip(("upper_arm", "forearm"), chain[:-1], chain[1:]):
            if a is not None and b is not None:
                segs.append((name, a, b))
        if h.hands.get(side) is not None:
            segs.append(("hand", h.hands[side], h.hands[side]))
    ab = np.array([p for s in segs for p in s[1:]], dtype=float).reshape(-1, 2, 3)
    r = np.array([HUMAN_RADIUS_FRACTIONS[s[0]] * H for s in segs])
    ok = np.isfinite(ab).all(axis=(1, 2))
    return Capsules(ab[ok, 0], ab[ok, 1], r[ok])
