"""Reachability costmaps (paper eqs. 4-7) of a human arm and of the LWR, vectorised over points.

Human model (frame: pelvis origin, x = facing, z up; all lengths Winter fractions of the height
H, so costs scale exactly with H). Joints q = (torso lean, torso yaw, shoulder flexion,
abduction, rotation, elbow flexion). Torso: Rz(yaw) Ry(lean) about the pelvis, lean > 0 bends
forward. The arm angles are those of `attn_drake.human.HumanModel`: at 0 the arm hangs down,
flexion > 0 raises it forward (range -100..90 deg, so up to horizontal), abduction > 0 raises
it outward, rotation > 0 turns the forearm's bending plane inward, elbow flexion > 0 folds the
forearm forward. The rest posture q0 is the model's `REST_ARM_DEG` with the torso upright.
The reaching point is the hand centre
(forearm + half the hand). The model is the right arm (shoulder at y < 0); the left arm is its
mirror image in y.

GIK: damped least squares on the hand-position error with a small pull toward the rest
posture q0 (torso joints weighted 10x, so the torso stays near rest as the paper says),
joints clipped to their ranges, several seeds, best residual kept. A point is unreachable when
the residual exceeds `tolerance`; it costs 1.

Costs, each normalised to [0, 1]:
- f1 (eq. 4) = sum w_i (q_i - q0_i)^2 / sum w_i (max_dev_i)^2 over the joint box.
- f2 (eq. 5) = sum (m_i g)^2 dz_i^2 over upper arm and forearm (+hand) centres of mass, dz from
  the rest posture, divided by its value at the highest posture (arm straight up).
- f3 (eq. 6) READING: as printed, sum gamma_i dq_i^2 with dq_i the distance to the closest limit
  would be largest mid-range, against the text ("penalizes configurations close to joint
  limits"). We use sum gamma_i (1 - dq_i / half_range_i)^2 / sum gamma_i: 0 mid-range, 1 at a
  limit.
c_reach (eq. 7) = sum w_i f_i / sum w_i, in [0, 1].

Robot: position-only damped-least-squares IK of the tool point with a null-space pull toward
q = 0 (mid-range), seeds, clipped to the limits; cost = weighted mean of the residual / tol,
the joint-limit proximity (mean (q_i / limit_i)^2) and 1 - manipulability / reference (position
Jacobian, sqrt det J J^T; reference = the highest over a fixed sample of configurations);
1 when the residual exceeds the tolerance.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache

import numpy as np

from attn_drake import lwr
from attn_drake.human import (
    ARM_RANGES_DEG,
    PELVIS_HEIGHT,
    REST_ARM_DEG,
    SHOULDER_HALF_WIDTH,
    SHOULDER_HEIGHT,
    segment_lengths,
    segment_masses,
)

G = 9.81
_REST_KEYS = ("flexion", "abduction", "rotation", "elbow")
ARM_JOINTS = ("shoulder_flexion", "shoulder_abduction", "shoulder_rotation", "elbow_flexion")


@dataclass
class HumanReachParams:
    """The human arm model and the comfort weights of eqs. (4)-(7)."""

    height: float = 1.75
    body_mass: float = 75.0
    shoulder_height_fraction: float = SHOULDER_HEIGHT - PELVIS_HEIGHT  # above the pelvis / H
    shoulder_half_width_fraction: float = SHOULDER_HALF_WIDTH
    torso_lean_range_deg: list[float] = field(default_factory=lambda: [-10.0, 30.0])
    torso_yaw_range_deg: list[float] = field(default_factory=lambda: [-30.0, 30.0])
    rest_posture_deg: list[float] = field(
        default_factory=lambda: [0.0, 0.0] + [REST_ARM_DEG[k] for k in _REST_KEYS]
    )
    joint_weights: list[float] = field(default_factory=lambda: [10.0, 10.0, 1.0, 1.0, 1.0, 1.0])
    limit_weights: list[float] = field(default_factory=lambda: [1.0] * 6)
    function_weights: list[float] = field(default_factory=lambda: [1.0, 1.0, 1.0])
    tolerance: float = 0.02  # metres of GIK residual beyond which a point is unreachable
    iterations: int = 40

    def validate(self) -> None:
        for name in ("height", "body_mass", "tolerance"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"HumanReachParams.{name} must be > 0, got {getattr(self, name)}")
        for name, n in (("rest_posture_deg", 6), ("joint_weights", 6), ("limit_weights", 6),
                        ("function_weights", 3), ("torso_lean_range_deg", 2),
                        ("torso_yaw_range_deg", 2)):  # fmt: skip
            v = getattr(self, name)
            if len(v) != n or any(not np.isfinite(x) for x in v):
                raise ValueError(f"HumanReachParams.{name} needs {n} finite numbers, got {v}")
        if any(w < 0 for w in self.joint_weights + self.limit_weights + self.function_weights):
            raise ValueError("HumanReachParams weights must be >= 0")
        if sum(self.function_weights) <= 0:
            raise ValueError(f"HumanReachParams.function_weights sum to 0: {self.function_weights}")
        lo, hi = self.limits()
        q0 = np.deg2rad(self.rest_posture_deg)
        if np.any(q0 < lo) or np.any(q0 > hi):
            raise ValueError(f"HumanReachParams.rest_posture_deg outside the ranges: {q0}")
        if self.iterations < 1:
            raise ValueError(f"HumanReachParams.iterations must be >= 1, got {self.iterations}")

    def limits(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper joint limits (6,), radians."""
        ranges = [self.torso_lean_range_deg, self.torso_yaw_range_deg]
        ranges += [ARM_RANGES_DEG[j] for j in ARM_JOINTS]
        r = np.deg2rad(np.array(ranges, dtype=float))
        return r[:, 0], r[:, 1]


def _rot(axis: int, angle: np.ndarray) -> np.ndarray:
    """Rotations (N, 3, 3) about a coordinate axis."""
    c, s = np.cos(angle), np.sin(angle)
    out = np.zeros(np.shape(angle) + (3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    out[..., axis, axis] = 1.0
    out[..., i, i] = c
    out[..., j, j] = c
    out[..., i, j] = -s
    out[..., j, i] = s
    return out


def human_arm_points(q: np.ndarray, params: HumanReachParams) -> np.ndarray:
    """Shoulder, elbow and hand centre (N, 3, 3) of the right arm, pelvis frame, for q (N, 6)."""
    L = segment_lengths(params.height)
    q = np.atleast_2d(q)
    R_t = _rot(2, q[:, 1]) @ _rot(1, q[:, 0])
    shoulder_t = np.array(
        [0.0, -params.shoulder_half_width_fraction, params.shoulder_height_fraction]
    )
    shoulder = R_t @ (shoulder_t * params.height)
    # Right arm: outward abduction turns the arm toward -y, i.e. about +x by -angle.
    R_s = R_t @ _rot(1, -q[:, 2]) @ _rot(0, -q[:, 3]) @ _rot(2, q[:, 4])
    elbow = shoulder + R_s @ np.array([0.0, 0.0, -L["upper_arm"]])
    fore = np.stack([np.sin(q[:, 5]), np.zeros(len(q)), -np.cos(q[:, 5])], axis=-1)
    hand = elbow + (L["forearm"] + 0.5 * L["hand"]) * np.einsum("nij,nj->ni", R_s, fore)
    return np.stack([shoulder, elbow, hand], axis=1)


def human_comfort(q: np.ndarray, params: HumanReachParams) -> np.ndarray:
    """(f1, f2, f3) (N, 3), each normalised to [0, 1], for postures q (N, 6)."""
    q = np.atleast_2d(q)
    lo, hi = params.limits()
    q0 = np.deg2rad(params.rest_posture_deg)
    w = np.asarray(params.joint_weights)
    max_dev = np.maximum(hi - q0, q0 - lo)
    f1 = ((q - q0) ** 2 @ w) / (max_dev**2 @ w)
    L = segment_lengths(params.height)
    m = segment_masses(params.body_mass)
    m_u, m_f = m["upper_arm"], m["forearm"] + m["hand"]
    z_u, z_f = _arm_com_heights(q, params)
    z_u0, z_f0 = _arm_com_heights(q0[None], params)
    f2 = (m_u * G) ** 2 * (z_u - z_u0) ** 2 + (m_f * G) ** 2 * (z_f - z_f0) ** 2
    up_u, up_f = L["upper_arm"], 2 * L["upper_arm"] + L["forearm"] + 0.5 * L["hand"]
    f2 = f2 / ((m_u * G * up_u) ** 2 + (m_f * G * up_f) ** 2)
    half = 0.5 * (hi - lo)
    dq = np.minimum(q - lo, hi - q)
    g = np.asarray(params.limit_weights)
    f3 = (np.clip(1.0 - dq / half, 0.0, 1.0) ** 2 @ g) / np.sum(g)
    return np.stack([f1, np.minimum(f2, 1.0), f3], axis=-1)


def _arm_com_heights(q: np.ndarray, params: HumanReachParams) -> tuple[np.ndarray, np.ndarray]:
    """Heights of the upper-arm and forearm(+hand) centres of mass (segment midpoints)."""
    pts = human_arm_points(q, params)
    return 0.5 * (pts[:, 0, 2] + pts[:, 1, 2]), 0.5 * (pts[:, 1, 2] + pts[:, 2, 2])


def _human_gik(p: np.ndarray, params: HumanReachParams) -> tuple[np.ndarray, np.ndarray]:
    """GIK postures (N, 6) and hand residuals (N,) toward points p (N, 3), pelvis frame."""
    lo, hi = params.limits()
    q0 = np.deg2rad(params.rest_posture_deg)
    reg = 0.02 * np.sqrt(np.asarray(params.joint_weights))
    seeds = [q0, q0 + np.deg2rad([0, 0, 60, 0, 0, 90]), q0 + np.deg2rad([10, 0, 80, 20, 60, 30])]
    seeds.append(q0 + np.deg2rad([0, 0, -40, 0, 90, 100]))
    best_q = np.tile(q0, (len(p), 1))
    best_r = np.full(len(p), np.inf)
    h = 1e-5
    for seed in seeds:
        q = np.tile(np.clip(seed, lo, hi), (len(p), 1))
        for _ in range(params.iterations):
            x = human_arm_points(q, params)[:, 2]
            e = p - x
            J = np.empty((len(p), 3, 6))
            for k in range(6):
                dq = q.copy()
                dq[:, k] += h
                J[:, :, k] = (human_arm_points(dq, params)[:, 2] - x) / h
            # Stacked least squares [J; diag(reg)] dq = [e; -reg (q - q0)], damped; joints at
            # a limit that the step pushes outward are frozen and the step solved again.
            step = _gik_step(J, e, reg**2 * (q - q0), reg**2 + 1e-4)
            blocked = ((q <= lo + 1e-9) & (step < 0)) | ((q >= hi - 1e-9) & (step > 0))
            step = _gik_step(
                J * ~blocked[:, None, :], e, reg**2 * (q - q0) * ~blocked, reg**2 + 1e-4
            )
            q = np.clip(q + _limit_norm(step, 0.5), lo, hi)
        r = np.linalg.norm(p - human_arm_points(q, params)[:, 2], axis=-1)
        better = r < best_r - 1e-4
        best_q[better], best_r[better] = q[better], r[better]
    return best_q, best_r


def _gik_step(J: np.ndarray, e: np.ndarray, pull: np.ndarray, damping: np.ndarray):
    A = np.einsum("nki,nkj->nij", J, J) + np.diag(damping)
    b = np.einsum("nki,nk->ni", J, e) - pull
    return np.linalg.solve(A, b[..., None])[..., 0]


def _limit_norm(step: np.ndarray, max_norm: float) -> np.ndarray:
    n = np.linalg.norm(step, axis=-1, keepdims=True)
    return step * np.minimum(1.0, max_norm / np.maximum(n, 1e-12))


def human_reachability(p, params: HumanReachParams | None = None, components: bool = False):
    """c_reach(h, p) (eq. 7) of the right arm for points p (N, 3) in the pelvis frame.

    With `components`, also returns the (N, 3) array of f1, f2, f3 at the GIK postures.
    """
    params = params or HumanReachParams()
    p = np.atleast_2d(np.asarray(p, dtype=float))
    cost, f = np.ones(len(p)), np.ones((len(p), 3))
    # Beyond the shoulder's sweep plus the arm's length nothing is reachable: skip the GIK.
    L = segment_lengths(params.height)
    arm = L["upper_arm"] + L["forearm"] + 0.5 * L["hand"]
    shoulder = human_arm_points(np.zeros((1, 6)), params)[0, 0]
    lo, hi = params.limits()
    sweep = np.linalg.norm(shoulder) * (np.max(np.abs([lo[:2], hi[:2]]), axis=0).sum())
    todo = np.flatnonzero(np.linalg.norm(p - shoulder, axis=-1) <= arm + sweep + params.tolerance)
    for s in range(0, len(todo), 4096):
        idx = todo[s : s + 4096]
        q, r = _human_gik(p[idx], params)
        f[idx] = human_comfort(q, params)
        w = np.asarray(params.function_weights)
        cost[idx] = np.where(r <= params.tolerance, (f[idx] @ w) / np.sum(w), 1.0)
    return (cost, f) if components else cost


@dataclass
class RobotReachParams:
    """Weights of the robot reachability cost (residual, joint limits, manipulability)."""

    weights: list[float] = field(default_factory=lambda: [1.0, 1.0, 2.0])
    tolerance: float = 0.01  # metres of IK residual beyond which a point is unreachable
    iterations: int = 60

    def validate(self) -> None:
        if (
            len(self.weights) != 3
            or any(not w >= 0 for w in self.weights)
            or sum(self.weights) <= 0
        ):
            raise ValueError(f"RobotReachParams.weights needs 3 weights >= 0, got {self.weights}")
        if not self.tolerance > 0:
            raise ValueError(f"RobotReachParams.tolerance must be > 0, got {self.tolerance}")
        if self.iterations < 1:
            raise ValueError(f"RobotReachParams.iterations must be >= 1, got {self.iterations}")


def lwr_tool_jacobian(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tool points (N, 3) and position Jacobians (N, 3, 7) of the LWR, base frame."""
    q = np.atleast_2d(q)
    n = len(q)
    rot = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
    pos = np.zeros((n, 3))
    origins = np.empty((n, lwr.NUM_JOINTS, 3))
    axes = np.empty((n, lwr.NUM_JOINTS, 3))
    for i in range(lwr.NUM_JOINTS):
        pos = pos + rot[:, :, 2] * lwr.LINK_OFFSETS_Z[i]
        origins[:, i] = pos
        axes[:, i] = rot @ lwr.JOINT_AXES[i]
        rot = rot @ _axis_rotation(lwr.JOINT_AXES[i], q[:, i])
    tool = pos + rot[:, :, 2] * (lwr.LINK_OFFSETS_Z[-1] + lwr.FLANGE_TO_TOOL)
    J = np.cross(axes, tool[:, None, :] - origins).transpose(0, 2, 1)
    return tool, J


def _axis_rotation(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0.0]])
    s, c = np.sin(angle)[:, None, None], np.cos(angle)[:, None, None]
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)


def _manipulability(J: np.ndarray) -> np.ndarray:
    return np.sqrt(np.maximum(np.linalg.det(J @ J.transpose(0, 2, 1)), 0.0))


@cache
def reference_manipulability() -> float:
    """The highest position manipulability over a fixed sample of LWR configurations."""
    rng = np.random.default_rng(0)
    q = rng.uniform(-1, 1, size=(20000, lwr.NUM_JOINTS)) * lwr.POSITION_LIMITS
    return float(np.max(_manipulability(lwr_tool_jacobian(q)[1])))


def _robot_ik(p: np.ndarray, params: RobotReachParams) -> tuple[np.ndarray, np.ndarray]:
    lim = lwr.POSITION_LIMITS
    seeds = np.deg2rad([[0, 30, 0, -60, 0, 60, 0], [0, -30, 0, 60, 0, -60, 0]])
    seeds = [s for s in seeds] + [np.deg2rad([0, 60, 0, 60, 0, -30, 0])]
    best_q = np.zeros((len(p), lwr.NUM_JOINTS))
    best_r = np.full(len(p), np.inf)
    yaw = np.arctan2(p[:, 1], p[:, 0])
    for seed in seeds:
        q = np.tile(seed, (len(p), 1))
        q[:, 0] = np.clip(yaw, -lim[0], lim[0])
        for _ in range(params.iterations):
            x, J = lwr_tool_jacobian(q)
            e = p - x
            JJt = J @ J.transpose(0, 2, 1) + 1e-3 * np.eye(3)
            Jp = J.transpose(0, 2, 1) @ np.linalg.inv(JJt)  # (N, 7, 3)
            dq = np.einsum("nij,nj->ni", Jp, e)
            null = -0.1 * q / lim**2
            dq += null - np.einsum("nij,nj->ni", Jp @ J, null)
            q = np.clip(q + dq, -lim, lim)
        r = np.linalg.norm(p - lwr_tool_jacobian(q)[0], axis=-1)
        better = r < best_r - 1e-4
        best_q[better], best_r[better] = q[better], r[better]
    return best_q, best_r


def robot_reachability(p, params: RobotReachParams | None = None) -> np.ndarray:
    """c_reach(r, p) in [0, 1] of the LWR tool for points p (N, 3) in the robot base frame."""
    params = params or RobotReachParams()
    p = np.atleast_2d(np.asarray(p, dtype=float))
    cost = np.ones(len(p))
    reach = float(np.sum(lwr.LINK_OFFSETS_Z[2:])) + lwr.FLANGE_TO_TOOL  # J2 to tool, stretched
    todo = np.flatnonzero(np.linalg.norm(p - lwr.JOINT_ORIGINS[1], axis=-1) <= reach)
    for s in range(0, len(todo), 4096):
        idx = todo[s : s + 4096]
        cost[idx] = _robot_cost(p[idx], params)
    return cost


def _robot_cost(p: np.ndarray, params: RobotReachParams) -> np.ndarray:
    q, r = _robot_ik(p, params)
    f_res = np.clip(r / params.tolerance, 0.0, 1.0)
    f_lim = np.mean((q / lwr.POSITION_LIMITS) ** 2, axis=-1)
    f_man = 1.0 - np.clip(
        _manipulability(lwr_tool_jacobian(q)[1]) / reference_manipulability(), 0, 1
    )
    w = np.asarray(params.weights)
    cost = (w[0] * f_res + w[1] * f_lim + w[2] * f_man) / np.sum(w)
    return np.where(r <= params.tolerance, cost, 1.0)
