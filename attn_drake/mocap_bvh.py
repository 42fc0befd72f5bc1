"""BVH reader through `pybvh` (hierarchy, per-joint channels and Euler orders, frame time,
vectorised forward kinematics); we add the joint map, the facing and gaze directions.

The facing at rest is the horizontal normal of the shoulder line (up × (right − left)) of
the rest pose (all angles zero); at a frame it is the root's world rotation applied to it, and
the gaze the head's world rotation applied to it. Values stay in the file's units and axes
(`attn_drake.mocap.build_track` converts). End sites are named `EndSite<parent>`.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from attn_drake.mocap_csv import check_file
from attn_drake.mocap_joints import MocapError, resolve

_PYBVH_UP = {"x": "+x", "y": "+y", "z": "+z", "-x": "-x", "-y": "-y", "-z": "-z"}


def read_bvh(path, joint_map="auto", fps: float = 0.0, up: str = "y") -> dict:
    """The recording as {times, points, facing, gaze, map} in file units and axes (`up`: the
    file's up axis); a file that is not one is a MocapError of `bvh` naming the file."""
    import pybvh  # here: only a BVH recording needs it

    path = Path(path)
    check_file(path, "bvh")
    try:
        with open(path) as f:
            first = f.readline().split()
    except UnicodeDecodeError:
        raise MocapError("bvh", f"{path}: not a text (BVH) file") from None
    if first[:1] != ["HIERARCHY"]:
        hint = "; it looks like a CSV: give it as csv:" if first and "," in first[0] else ""
        raise MocapError("bvh", f"{path}: not a BVH file (the first line must be HIERARCHY){hint}")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            bvh = pybvh.read_bvh_file(path, world_up=_PYBVH_UP[up])
            positions = bvh.node_positions()  # (F, N, 3)
            _, local = bvh.to_rotmat()  # (F, J, 3, 3)
    except (ValueError, IndexError, KeyError) as error:
        raise MocapError("bvh", f"{path}: {error}") from None
    if bvh.frame_count < 2:
        raise MocapError("bvh", f"{path}: needs at least 2 frames, has {bvh.frame_count}")
    nodes = bvh.node_index
    name, chosen = resolve(joint_map, nodes, str(path), "joints")
    frame_time = 1.0 / fps if fps > 0.0 else bvh.frame_time
    points = {p: positions[:, nodes[j], :] for p, j in chosen.items()}
    rest = bvh.rest_pose_positions()
    up_vec = np.zeros(3)
    up_vec["xyz".index(up[-1])] = -1.0 if up.startswith("-") else 1.0
    across = rest[nodes[chosen["right_shoulder"]]] - rest[nodes[chosen["left_shoulder"]]]
    forward = np.cross(up_vec, across)
    forward -= up_vec * (forward @ up_vec)
    if not np.linalg.norm(forward) > 0.0:
        raise MocapError("bvh", f"{path}: the rest pose's shoulders lie along the up axis {up}")
    forward /= np.linalg.norm(forward)
    by_name = {n.name: n for n in bvh.nodes}
    joints = bvh.joint_index

    def world_rotation(joint: str) -> np.ndarray:
        chain, node = [], by_name[joint]
        while node is not None:
            if node.name in joints:
                chain.append(joints[node.name])
            node = node.parent
        R = np.broadcast_to(np.eye(3), local.shape[:1] + (3, 3)).copy()
        for j in reversed(chain):
            R = R @ local[:, j]
        return R

    return {
        "times": np.arange(bvh.frame_count) * frame_time,
        "points": points,
        "facing": world_rotation(bvh.root.name) @ forward,
        "gaze": world_rotation(chosen["head"]) @ forward,
        "map": name,
    }
