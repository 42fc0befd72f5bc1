"""Joint-name maps of recorded motion: which joint of a recording is which point of ours.

A map names, for each of our points (`POINTS` required, `OPTIONAL` if present), the recording's
joint, or a list of candidate names (the first the file has wins). Built in:

- `kth`: the KTH handover CSV (OptiTrack segments: hip, head, L/RUArm, L/RFArm, L/RHand); its
  hip and head carry quaternions whose local −y is the facing (`FRAMES`).
- `cmu`: the CMU BVH conversions (Hips, Head, LeftArm = shoulder, LeftForeArm = elbow,
  LeftHand = wrist, LeftFingerBase or LeftHandIndex1 = hand); the same names serve a
  joint-position CSV. Also the common Mixamo / Motionbuilder names (`mixamorig:` stripped).
- `asf`: CMU ASF/AMC bone names, each bone at its *end* point (AMC parsers' joint
  coordinates): root = pelvis, lclavicle = shoulder, lhumerus = elbow, lradius = wrist,
  lhand = hand, upperneck = head joint, head = top of the head.

A YAML map (read by the driver) is a mapping of the same form, e.g. `{pelvis: pelvis_joint,
head: [Head, head], left_shoulder: L_Shoulder, ...}`.
"""

from __future__ import annotations


class MocapError(ValueError):
    """A recording that cannot be read as asked; `field` is the driver field to change."""

    def __init__(self, field: str, message: str):
        super().__init__(message)
        self.field = field


POINTS = (
    "pelvis",
    "head",
    "left_shoulder",
    "left_elbow",
    "left_wrist",
    "right_shoulder",
    "right_elbow",
    "right_wrist",
)
OPTIONAL = ("left_hand", "right_hand", "head_top")

JOINT_MAPS: dict[str, dict[str, list[str]]] = {
    "kth": {
        "pelvis": ["hip"],
        "head": ["head"],
        "left_shoulder": ["LUArm"],
        "left_elbow": ["LFArm"],
        "left_wrist": ["LHand"],
        "right_shoulder": ["RUArm"],
        "right_elbow": ["RFArm"],
        "right_wrist": ["RHand"],
    },
    "cmu": {
        "pelvis": ["Hips", "hip", "Hip", "pelvis"],
        "head": ["Head"],
        "left_shoulder": ["LeftArm", "LeftUpArm"],
        "left_elbow": ["LeftForeArm", "LeftLowArm"],
        "left_wrist": ["LeftHand"],
        "right_shoulder": ["RightArm", "RightUpArm"],
        "right_elbow": ["RightForeArm", "RightLowArm"],
        "right_wrist": ["RightHand"],
        "left_hand": ["LeftFingerBase", "LeftHandIndex1", "LeftHandMiddle1"],
        "right_hand": ["RightFingerBase", "RightHandIndex1", "RightHandMiddle1"],
        "head_top": ["EndSiteHead", "HeadTop_End", "HeadEnd"],
    },
    "asf": {
        "pelvis": ["root"],
        "head": ["upperneck"],
        "left_shoulder": ["lclavicle"],
        "left_elbow": ["lhumerus"],
        "left_wrist": ["lradius"],
        "right_shoulder": ["rclavicle"],
        "right_elbow": ["rhumerus"],
        "right_wrist": ["rradius"],
        "left_hand": ["lhand"],
        "right_hand": ["rhand"],
        "head_top": ["head"],
    },
}

# Joints whose rotation gives a frame, and that frame's local forward (facing) axis.
FRAMES = {"kth": {"facing": "hip", "gaze": "head", "forward": (0.0, -1.0, 0.0)}}


def normalize_map(raw: dict, where: str) -> dict[str, list[str]]:
    """A user map (point -> name or list of names) checked against our point names."""
    if not isinstance(raw, dict):
        raise ValueError(f"{where}: a joint map is a mapping of our points to joint names")
    unknown = sorted(set(raw) - set(POINTS) - set(OPTIONAL))
    if unknown:
        raise ValueError(
            f"{where}: unknown points {unknown}; the points are {', '.join(POINTS + OPTIONAL)}"
        )
    missing = [p for p in POINTS if p not in raw]
    if missing:
        raise ValueError(f"{where}: the map lacks the points {', '.join(missing)}")
    out = {}
    for point, names in raw.items():
        names = [names] if isinstance(names, str) else names
        if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
            raise ValueError(f"{where}: {point}: expected a joint name or a list of them")
        out[point] = list(names)
    return out


def resolve(
    joint_map: str | dict, available, where: str, what: str = "joints"
) -> tuple[str, dict[str, str]]:
    """(map name, point -> the file's joint) for the joints `available` in a file. `joint_map`
    is a built-in name, "auto" (the first built-in map whose points the file has all of) or a
    map (`normalize_map`). A required point the file lacks is a ValueError listing them."""
    have = set(available)
    if isinstance(joint_map, dict):
        candidates = {"the map": joint_map}
    elif joint_map == "auto":
        candidates = JOINT_MAPS
    elif joint_map in JOINT_MAPS:
        candidates = {joint_map: JOINT_MAPS[joint_map]}
    else:
        raise MocapError(
            "joint_map",
            f"{where}: unknown joint map {joint_map!r}; built in: auto, {', '.join(JOINT_MAPS)}, "
            "or a .yaml file",
        )
    best = None
    for name, m in candidates.items():
        chosen = {p: next((n for n in names if n in have), None) for p, names in m.items()}
        missing = [p for p in POINTS if chosen.get(p) is None]
        if not missing:
            return name, {p: n for p, n in chosen.items() if n is not None}
        if best is None or len(missing) < len(best[1]):
            best = (name, missing, m)
    name, missing, m = best
    wanted = ", ".join(f"{p} ({' or '.join(m[p])})" for p in missing)
    some = ", ".join(sorted(have)[:12]) + (", ..." if len(have) > 12 else "")
    tried = f"no joint map of {', '.join(candidates)} fits; " if len(candidates) > 1 else ""
    raise ValueError(
        f"{where}: {what} missing: {tried}the {name} map lacks {wanted}; the file's joints: "
        f"{some or 'none'} (set joint_map: to a built-in map or a .yaml map, docs/mocap.md)"
    )
