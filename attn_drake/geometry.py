"""Vectorised segment distances and capsule sets, for c_dist(h, r).

c_dist(h, r) (the minimal robot-human body distance of AVOID) is computed from capsules: the
robot links are capsules between consecutive `attn_drake.lwr.fk` joint points (radius 0.07 m,
about the model's collision radii) plus the gripper (flange to tool, 0.05 m); the human is a
trunk (pelvis to neck), a head sphere, legs (pelvis to feet) and per side an upper arm, forearm
and hand, from `HumanState`. These are the shapes the model's collision geometry is built
from, and the computation is pure and fast (no SceneGraph query needed).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from attn_drake import lwr
from attn_drake.costmaps.exact import point_segment_distance
from attn_drake.human import SIDES, HumanState

__all__ = [
    "Capsules",
    "capsule_distance",
    "human_capsules",
    "point_segment_distance",
    "robot_capsules",
    "segment_segment_distance",
]

ROBOT_LINK_RADIUS = 0.07
GRIPPER_RADIUS = 0.05
HUMAN_RADII = {
    "trunk": 0.15,
    "head": 0.11,
    "legs": 0.12,
    "upper_arm": 0.05,
    "forearm": 0.04,
    "hand": 0.04,
}


def segment_segment_distance(a0, a1, b0, b1) -> np.ndarray:
    """Minimal distance between segments a0-a1 and b0-b1, broadcasting over leading axes.

    Clamped closest-point parameters (Ericson, Real-Time Collision Detection, 5.1.9), with
    the degenerate (point) cases handled.
    """
    d1 = a1 - a0
    d2 = b1 - b0
    r = a0 - b0
    a = np.einsum("...i,...i->...", d1, d1)
    e = np.einsum("...i,...i->...", d2, d2)
    f = np.einsum("...i,...i->...", d2, r)
    c = np.einsum("...i,...i->...", d1, r)
    b = np.einsum("...i,...i->...", d1, d2)
    eps = 1e-12
    denom = a * e - b * b
    s = np.where(denom > eps, np.clip((b * f - c * e) / np.where(denom > eps, denom, 1.0), 0, 1), 0)
    s = np.where(a > eps, s, 0.0)
    t = np.where(e > eps, (b * s + f) / np.where(e > eps, e, 1.0), 0.0)
    # t outside [0, 1]: clamp it and recompute s for the clamped t.
    t_c = np.clip(t, 0.0, 1.0)
    s = np.where(
        (t != t_c) & (a > eps), np.clip((t_c * b - c) / np.where(a > eps, a, 1.0), 0, 1), s
    )
    p = a0 + s[..., None] * d1
    q = b0 + t_c[..., None] * d2
    return np.linalg.norm(p - q, axis=-1)


@dataclass(frozen=True)
class Capsules:
    """A set of capsules: segments a-b (N, 3) with radii r (N,). A sphere has a == b."""

    a: np.ndarray
    b: np.ndarray
    r: np.ndarray


def capsule_distance(x: Capsules, y: Capsules) -> float:
    """Minimal surface distance between two capsule sets (negative when they overlap)."""
    d = segment_segment_distance(x.a[:, None], x.b[:, None], y.a[None], y.b[None])
    return float(np.min(d - x.r[:, None] - y.r[None]))


def robot_capsules(q: np.ndarray, R_WB: np.ndarray, p_WB: np.ndarray) -> Capsules:
    """The LWR links base-J1-...-flange and the gripper (flange-tool), world frame."""
    points, _ = lwr.fk(np.asarray(q, dtype=float))
    chain = np.vstack([np.zeros(3), points]) @ R_WB.T + p_WB  # base, J1..J7, flange, tool
    r = np.full(len(chain) - 1, ROBOT_LINK_RADIUS)
    r[-1] = GRIPPER_RADIUS
    return Capsules(chain[:-1], chain[1:], r)


def human_capsules(h: HumanState) -> Capsules:
    """The body of `h` (world frame) as capsules; segments with non-finite ends are left out."""
    segs = [("legs", h.pelvis, h.feet), ("head", h.head, h.head)]
    if all(s in h.shoulders for s in SIDES):
        neck = 0.5 * (np.asarray(h.shoulders["left"]) + np.asarray(h.shoulders["right"]))
        segs.append(("trunk", h.pelvis, neck))
    for side in SIDES:
        chain = [h.shoulders.get(side), h.elbows.get(side), h.wrists.get(side), h.hands.get(side)]
        for name, a, b in zip(("upper_arm", "forearm", "hand"), chain[:-1], chain[1:]):
            if a is not None and b is not None:
                segs.append((name, a, b))
    a = np.array([np.asarray(s[1], dtype=float) for s in segs])
    b = np.array([np.asarray(s[2], dtype=float) for s in segs])
    r = np.array([HUMAN_RADII[s[0]] for s in segs])
    ok = np.isfinite(a).all(axis=1) & np.isfinite(b).all(axis=1)
    return Capsules(a[ok], b[ok], r[ok])
