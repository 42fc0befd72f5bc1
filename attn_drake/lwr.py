"""KUKA LWR-IV kinematics and limits, Drake-free (the numbers the model in models/ is built from).

Frames: every joint frame is parallel to the base frame at q = 0; joint i sits at
`JOINT_ORIGINS[i]` (base frame, metres) and turns about `JOINT_AXES[i]`. The chain offsets are
the published 0.31 / 0.40 / 0.39 / 0.078 m (base to J2, J2 to J4, J4 to J6, J6 to flange).
The tool frame lies between the gripper's fingers, `FLANGE_TO_TOOL` beyond the flange.
"""

from __future__ import annotations

import numpy as np

NUM_JOINTS = 7

# Parent-to-child offsets along the chain: base->J1, J1->J2, ..., J6->J7, J7->flange.
LINK_OFFSETS_Z = np.array([0.11, 0.20, 0.20, 0.20, 0.20, 0.19, 0.04, 0.038])
JOINT_ORIGINS = np.stack([np.array([0.0, 0.0, z]) for z in np.cumsum(LINK_OFFSETS_Z)[:NUM_JOINTS]])
FLANGE_Z = float(np.sum(LINK_OFFSETS_Z))  # 1.178 m at q = 0
FLANGE_TO_TOOL = 0.10  # flange to the point between the closed fingers, metres

JOINT_AXES = np.array(
    [
        [0.0, 0.0, 1.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
    ]
)

POSITION_LIMITS = np.deg2rad([170.0, 120.0, 170.0, 120.0, 170.0, 120.0, 170.0])
VELOCITY_LIMITS = np.deg2rad([110.0, 110.0, 128.0, 128.0, 204.0, 184.0, 184.0])
EFFORT_LIMITS = np.array([176.0, 176.0, 100.0, 100.0, 100.0, 38.0, 38.0])  # N m
LINK_MASSES = np.array([4.0, 4.0, 3.0, 2.7, 1.7, 1.8, 0.3])  # Gaz, Flacco, De Luca 2014
REACH = 0.79  # metres, shoulder (J2) to flange, as published

# Trajectory bounds the paper's group used for the LWR on Jido (per joint; wrist J5 differs).
PLAN_VELOCITY = np.array([0.475, 0.475, 0.475, 0.475, 0.785, 0.475, 0.475])
PLAN_ACCELERATION = np.array([0.95, 0.95, 0.95, 0.95, 1.57, 0.95, 0.95])
PLAN_JERK = np.array([2.85, 2.85, 2.85, 2.85, 4.71, 2.85, 2.85])

# Indices into the rows of `fk_points`.
ELBOW, WRIST, FLANGE, TOOL = 3, 5, 7, 8


def _cross_matrix(axis: np.ndarray) -> np.ndarray:
    return np.array(
        [
            [0.0, -axis[2], axis[1]],
            [axis[2], 0.0, -axis[0]],
            [-axis[1], axis[0], 0.0],
        ]
    )


# Rodrigues' terms per joint, precomputed: R_i(q) = I + sin(q) K_i + (1 - cos(q)) K_i^2.
_K = np.stack([_cross_matrix(a) for a in JOINT_AXES])
_K2 = _K @ _K
_EYE = np.eye(3)


def fk(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Forward kinematics in the base frame for configurations `q` (N, 7) or (7,).

    Returns `points` (N, 9, 3): the origins of J1..J7, the flange and the tool frame, and
    `R_tool` (N, 3, 3): the tool (= flange) orientation. A (7,) input gives (9, 3), (3, 3).
    """
    q = np.asarray(q, dtype=float)
    single = q.ndim == 1
    qs = np.atleast_2d(q)
    if qs.shape[1] != NUM_JOINTS:
        raise ValueError(f"LWR configurations need {NUM_JOINTS} joints, got shape {q.shape}")
    if single:
        return _fk_single(q)
    n = qs.shape[0]
    s = np.sin(qs)[:, :, None, None]
    c = np.cos(qs)[:, :, None, None]
    joint_rotations = np.eye(3) + s * _K + (1.0 - c) * _K2  # (N, 7, 3, 3)
    points = np.empty((n, NUM_JOINTS + 2, 3))
    rot = np.broadcast_to(np.eye(3), (n, 3, 3))
    pos = np.zeros((n, 3))
    for i in range(NUM_JOINTS):
        pos = pos + rot[:, :, 2] * LINK_OFFSETS_Z[i]  # offsets run along the local z axis
        points[:, i] = pos
        rot = rot @ joint_rotations[:, i]
    points[:, FLANGE] = pos + rot[:, :, 2] * LINK_OFFSETS_Z[NUM_JOINTS]
    points[:, TOOL] = points[:, FLANGE] + rot[:, :, 2] * FLANGE_TO_TOOL
    return points, rot


def _fk_single(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """`fk` for one configuration: the same recursion on 3x3 arrays (6x faster than N = 1)."""
    s, c = np.sin(q), np.cos(q)
    points = np.empty((NUM_JOINTS + 2, 3))
    rot = np.eye(3)
    pos = np.zeros(3)
    for i in range(NUM_JOINTS):
        pos = pos + rot[:, 2] * LINK_OFFSETS_Z[i]
        points[i] = pos
        rot = rot @ (_EYE + s[i] * _K[i] + (1.0 - c[i]) * _K2[i])
    points[FLANGE] = pos + rot[:, 2] * LINK_OFFSETS_Z[NUM_JOINTS]
    points[TOOL] = points[FLANGE] + rot[:, 2] * FLANGE_TO_TOOL
    return points, rot


def within_limits(q: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """True where every joint of `q` (..., 7) lies inside the position limits less `margin`."""
    return np.all(np.abs(np.asarray(q)) <= POSITION_LIMITS - margin, axis=-1)
