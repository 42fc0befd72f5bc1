"""Vectorised segment distances and capsule sets, for c_dist(h, r).

c_dist(h, r) (the minimal robot-human body distance of AVOID) is computed from capsules, pure
and fast (no SceneGraph query): the robot links are capsules along the `attn_drake.lwr.fk`
joint points, radius 0.07 m (the model's link collision shapes have radii 0.06-0.075 m), plus
the gripper (flange to tool, 0.05 m); the human is the capsules and spheres that
`HumanGeometry` shows (trunk, head, legs, upper arms, forearms, hands), from `HumanState`.

Per-cycle speed: `lwr_chain_points` (plain floats, in the world frame), `robot_terms` and
`human_terms` (each set's share of the all-pairs distance, `PairTerms`) and `terms_distance`
(one matrix product and ~30 numpy calls for all pairs) serve the spatial reasoning;
`capsule_distance` is the same computation from `Capsules`."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from attn_drake import lwr
from attn_drake.costmaps.exact import point_segment_distance
from attn_drake.human import SIDES, HumanState
from attn_drake.sensor_view import unseen_distance

__all__ = [
    "ARM_BEFORE_WRIST",
    "Capsules",
    "PairTerms",
    "capsule_distance",
    "human_capsules",
    "human_terms",
    "lwr_chain",
    "lwr_chain_points",
    "pair_terms",
    "point_segment_distance",
    "robot_capsules",
    "robot_terms",
    "segment_segment_distance",
    "stacked_robot_terms",
    "terms_distance",
    "terms_matrix",
]

ROBOT_LINK_RADIUS = 0.07
GRIPPER_RADIUS = 0.05
ARM_BEFORE_WRIST = 3  # the first 3 `robot_capsules` (base-J2, J2-J4, J4-J6): not the wrist, gripper
# The human's shapes (systems/human.py's HumanGeometry draws them, in this order).
HUMAN_CAPSULES = (
    "trunk",
    "left_leg",
    "right_leg",
    "left_upper_arm",
    "right_upper_arm",
    "left_forearm",
    "right_forearm",
)
HUMAN_SPHERES = ("head", "left_hand", "right_hand")
# Human radii as fractions of the height H; systems/human.py's HumanGeometry draws these.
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


class PairTerms(NamedTuple):
    """One capsule set's share of the all-pairs distance (`pair_terms`, `terms_distance`).

    With d = b - a: `M`, as the first set of a pair (side 0, (2N, 5)), rows [-2a, |a|^2, 1]
    and [-2d, 2 d.a, 0]; as the second (side 1, (5, 2N)), columns [a, 1, |a|^2] and
    [d, 0, 2 d.a]. `sq`: |d|^2 floored at 1e-12; `msq2`: -2 sq; `sq4`: 4 sq; `r`: the radii;
    all (N, 1) for side 0, (1, N) for side 1."""

    M: np.ndarray
    sq: np.ndarray
    msq2: np.ndarray
    sq4: np.ndarray
    r: np.ndarray


def pair_terms(a, b, r, side: int) -> PairTerms | None:
    """The `PairTerms` of segments a-b (N, 3), radii r (N,), as the first (0) or second (1)
    set; None if a segment end is not finite."""
    a, b = np.asarray(a, dtype=float).tolist(), np.asarray(b, dtype=float).tolist()
    return _terms(list(zip(np.asarray(r, dtype=float).tolist(), a, b)), side)


def _terms(segs: list, side: int) -> PairTerms | None:
    """`pair_terms` of (radius, a, b) float triples (a is b: a sphere) in plain float math,
    one array built; None if an end is not finite (or a square overflows)."""
    m0, m1, sq, total = [], [], [], 0.0
    for _, a, b in segs:
        ax, ay, az = a
        aa = ax * ax + ay * ay + az * az
        if b is a:  # a sphere: d = 0
            m0 += (-2.0 * ax, -2.0 * ay, -2.0 * az, aa, 1.0) if side == 0 else (ax, ay, az, 1.0, aa)
            m1 += _ZERO5
            sq.append(1e-12)
            total += aa
            continue
        bx, by, bz = b
        dx, dy, dz = bx - ax, by - ay, bz - az
        da, dd = dx * ax + dy * ay + dz * az, dx * dx + dy * dy + dz * dz
        total += aa + dd
        if side == 0:
            m0 += (-2.0 * ax, -2.0 * ay, -2.0 * az, aa, 1.0)
            m1 += (-2.0 * dx, -2.0 * dy, -2.0 * dz, 2.0 * da, 0.0)
        else:
            m0 += (ax, ay, az, 1.0, aa)
            m1 += (dx, dy, dz, 0.0, 2.0 * da)
        sq.append(dd if dd > 1e-12 else 1e-12)
    if not math.isfinite(total):
        return None
    n = len(sq)
    flat = m0 + m1 + sq + [-2.0 * v for v in sq] + [4.0 * v for v in sq] + [s[0] for s in segs]
    buf = np.fromiter(flat, float, 14 * n)
    M = buf[: 10 * n].reshape(2 * n, 5)
    q = buf[10 * n :].reshape(4, n, 1) if side == 0 else buf[10 * n :].reshape(4, 1, n)
    return PairTerms(M if side == 0 else M.T, q[0], q[1], q[2], q[3])


def terms_matrix(x: PairTerms, y: PairTerms) -> np.ndarray:
    """All-pairs surface distances (N, M) between two capsule sets (negative when they
    overlap).

    Ericson's clamped closest-point parameters (Real-Time Collision Detection 5.1.9, as
    `segment_segment_distance`). One product x.M @ y.M gives every needed dot product already
    combined: |r|^2, nF = -2 d2.r, C = 2 d1.r and nB = -2 d1.d2 (r = a0 - b0); the squared
    distance is expanded in them. About 30 numpy calls whatever the number of capsules.
    """
    n, m = x.sq.shape[0], y.sq.shape[1]
    G = x.M @ y.M
    rr, nF, C, nB = G[:n, :m], G[:n, m:], G[n:, :m], G[n:, m:]
    mx, mn = np.maximum, np.minimum
    s = mn(mx((nB * nF + C * y.msq2) / mx(x.sq4 * y.sq - nB * nB, 4e-12), 0.0), 1.0)
    t = mn(mx((nB * s + nF) / y.msq2, 0.0), 1.0)
    tnB = t * nB
    s = mn(mx((tnB + C) / x.msq2, 0.0), 1.0)  # re-solved for the clamped t (no-op if inside)
    d2 = rr + s * (s * x.sq + C + tnB) + t * (t * y.sq + nF)
    return np.sqrt(mx(d2, 0.0)) - (x.r + y.r)


def terms_distance(x: PairTerms, y: PairTerms) -> float:
    """Minimal surface distance between two capsule sets (negative when they overlap): the
    minimum of `terms_matrix` (the per-cycle c_dist(h, r))."""
    return float(np.minimum.reduce(terms_matrix(x, y), axis=None))


def capsule_distance(x: Capsules, y: Capsules) -> float:
    """Minimal surface distance between two capsule sets (negative when they overlap; NaN if
    an end is not finite)."""
    tx, ty = pair_terms(x.a, x.b, x.r, 0), pair_terms(y.a, y.b, y.r, 1)
    return math.nan if tx is None or ty is None else terms_distance(tx, ty)


def lwr_chain(q) -> np.ndarray:
    """Base origin, J1..J7, flange and tool points (10, 3) of one configuration, base frame."""
    return np.array(lwr_chain_points(q))


def lwr_chain_points(q, R_WB=None, p_WB=None) -> list[tuple[float, float, float]]:
    """`lwr_chain` as 10 float tuples, in the world frame of the base pose (R_WB, p_WB).

    The kinematics of `attn_drake.lwr.fk` specialised to one configuration in plain floats (its
    joint axes are +-z and +-y, so each joint mixes two columns of the rotation), starting
    from the base pose: several times faster than the batched numpy version for one call.
    """
    if R_WB is None:
        x0, x1, x2, y0, y1, y2, z0, z1, z2 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
    else:
        (x0, y0, z0), (x1, y1, z1), (x2, y2, z2) = np.asarray(R_WB, dtype=float).tolist()
    px, py, pz = (0.0, 0.0, 0.0) if p_WB is None else map(float, p_WB)
    out = [(px, py, pz)]
    q = q.tolist() if isinstance(q, np.ndarray) else q
    for off, about_z, sign, qi in zip(_OFFSETS, _ABOUT_Z, _SIGNS, q):
        px, py, pz = px + z0 * off, py + z1 * off, pz + z2 * off
        out.append((px, py, pz))
        c, s = math.cos(qi), sign * math.sin(qi)
        if about_z:  # x' = c x + s y, y' = -s x + c y
            x0, x1, x2, y0, y1, y2 = (
                c * x0 + s * y0, c * x1 + s * y1, c * x2 + s * y2,
                c * y0 - s * x0, c * y1 - s * x1, c * y2 - s * x2,
            )  # fmt: skip
        else:  # about y: x' = c x - s z, z' = s x + c z
            x0, x1, x2, z0, z1, z2 = (
                c * x0 - s * z0, c * x1 - s * z1, c * x2 - s * z2,
                s * x0 + c * z0, s * x1 + c * z1, s * x2 + c * z2,
            )  # fmt: skip
    px, py, pz = px + z0 * _FLANGE, py + z1 * _FLANGE, pz + z2 * _FLANGE
    out.append((px, py, pz))
    t = lwr.FLANGE_TO_TOOL
    out.append((px + z0 * t, py + z1 * t, pz + z2 * t))
    return out


_OFFSETS = [float(v) for v in lwr.LINK_OFFSETS_Z[: lwr.NUM_JOINTS]]
_ABOUT_Z = [bool(a[2] != 0.0) for a in lwr.JOINT_AXES]
_SIGNS = [float(a[2] if a[2] != 0.0 else a[1]) for a in lwr.JOINT_AXES]
_FLANGE = float(lwr.LINK_OFFSETS_Z[-1])
_ROBOT_RADII = [ROBOT_LINK_RADIUS] * 4 + [GRIPPER_RADIUS]


def robot_capsules(chain_W: np.ndarray) -> Capsules:
    """The LWR as capsules from the world-frame chain points (10, 3) `lwr_chain(q) @ R_WB.T +
    p_WB`: base-J2, J2-J4, J4-J6, J6-flange (each pair of links is collinear whatever q, as J1,
    J3, J5, J7 turn about the link axis) and the gripper flange-tool."""
    ends = np.asarray(chain_W, dtype=float)[[0, 2, 4, 6, 8, 9]]
    return Capsules(ends[:-1], ends[1:], np.array(_ROBOT_RADII))


def robot_terms(chain_W: list[tuple[float, float, float]]) -> PairTerms | None:
    """The first-set `PairTerms` of `robot_capsules`, from `lwr_chain_points` (world)."""
    ends = [chain_W[i] for i in (0, 2, 4, 6, 8, 9)]
    return _terms(list(zip(_ROBOT_RADII, ends[:-1], ends[1:])), 0)


def stacked_robot_terms(*chains_W: list[tuple[float, float, float]]) -> PairTerms | None:
    """The first-set `PairTerms` of the `robot_capsules` of several chains at once (5 rows per
    chain, in order): one `terms_matrix` call then gives each chain's rows, the same numbers
    as one call per chain. None if any end is not finite."""
    segs = []
    for chain_W in chains_W:
        ends = [chain_W[i] for i in (0, 2, 4, 6, 8, 9)]
        segs += zip(_ROBOT_RADII, ends[:-1], ends[1:])
    return _terms(segs, 0)


def human_capsules(h: HumanState) -> Capsules:
    """The body of `h` (world frame) as capsules; segments with non-finite ends are left out.

    The shapes of `attn_drake.systems.human_geometry.HumanGeometry` (what SceneGraph and Meshcat
    show): trunk pelvis to mid-shoulders, two legs from the hips (0.05 H to each side) down to
    0.04 H above the feet, upper arms, forearms (elbow to wrist), spheres at the head and hands,
    radii `HUMAN_RADIUS_FRACTIONS` of the height.
    """
    segs = [x for x in _human_segments(h) if _finite(x[1], x[2])]
    a, b = (np.array([x[k] for x in segs], dtype=float).reshape(-1, 3) for k in (1, 2))
    return Capsules(a, b, np.array([x[0] for x in segs]))


def human_terms(h: HumanState) -> PairTerms | None:
    """The second-set `PairTerms` of `human_capsules(h)`; None if it has no capsule."""
    segs = _human_segments(h)
    terms = _terms(segs, 1)
    if terms is None:  # some end is not finite: leave those segments out
        segs = [x for x in segs if _finite(x[1], x[2])]
        terms = _terms(segs, 1) if segs else None
    return terms


def _human_segments(h: HumanState) -> list[tuple]:
    """(radius, a, b) of every segment of `human_capsules` (unfiltered), plain floats; a
    sphere has b is a."""
    H = h.height
    c, s = math.cos(h.yaw), math.sin(h.yaw)
    px, py, pz = _xyz(h.pelvis)
    hx, hy = -0.05 * H * s, 0.05 * H * c
    foot_z = _xyz(h.feet)[2] + 0.04 * H
    head = _xyz(h.head)
    segs = [(_RADII["head"] * H, head, head)]
    for x, y in ((px + hx, py + hy), (px - hx, py - hy)):  # left, right hip
        segs.append((_RADII["leg"] * H, (x, y, pz), (x, y, foot_z)))
    shoulders = h.shoulders
    if "left" in shoulders and "right" in shoulders:
        (lx, ly, lz), (rx, ry, rz) = _xyz(shoulders["left"]), _xyz(shoulders["right"])
        neck = (0.5 * (lx + rx), 0.5 * (ly + ry), 0.5 * (lz + rz))
        segs.append((_RADII["trunk"] * H, (px, py, pz), neck))
    for side in SIDES:
        chain = [shoulders.get(side), h.elbows.get(side), h.wrists.get(side)]
        for kind, a, b in zip(("upper_arm", "forearm"), chain[:-1], chain[1:]):
            if a is not None and b is not None:
                segs.append((_RADII[kind] * H, _xyz(a), _xyz(b)))
        hand = h.hands.get(side)
        if hand is not None:
            hand = _xyz(hand)
            segs.append((_RADII["hand"] * H, hand, hand))
    return segs


def _xyz(p) -> list[float]:
    return p.tolist() if isinstance(p, np.ndarray) else [float(v) for v in p]


def _finite(a, b) -> bool:
    if math.isfinite(a[0] + a[1] + a[2] + b[0] + b[1] + b[2]):
        return True
    return all(math.isfinite(v) for v in (*a, *b))  # a sum may overflow


_RADII = HUMAN_RADIUS_FRACTIONS
_ZERO5 = (0.0, 0.0, 0.0, 0.0, 0.0)


UNSEEN_SPACING = 0.02  # m between the points `arm_unseen_distance` samples on each capsule axis


def arm_unseen_distance(chain_W, view) -> float:
    """The surface distance (m, >= 0) of the arm (`robot_capsules` of `lwr_chain_points`) to
    the space the sensor `view` does not see (`sensor_view.unseen_distance`; inf for an
    unlimited view): where a person the tracker has not seen may be. Sampled on each capsule
    axis every `UNSEEN_SPACING` at most; the distance to a set changes by at most the travel,
    so taking half a spacing off keeps the value on the near (safe) side."""
    caps = robot_capsules(np.asarray(chain_W, dtype=float))
    points, radii = [], []
    for a, b, r in zip(caps.a, caps.b, caps.r):
        n = max(2, int(math.ceil(float(np.linalg.norm(b - a)) / UNSEEN_SPACING)) + 1)
        points.append(a + np.linspace(0.0, 1.0, n)[:, None] * (b - a))
        radii.append(np.full(n, r))
    d = unseen_distance(np.concatenate(points), view) - np.concatenate(radii)
    return max(0.0, float(np.min(d)) - 0.5 * UNSEEN_SPACING)
