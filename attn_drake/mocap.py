"""Recorded human motion: reader and replay of the KTH handover CSV (Khanna et al. 2023).

The CSV (120 Hz) has, per person (giver / taker) and segment, `<person>_<seg>_{x,y,z,qx,qy,qz,qw}`
(quaternion order x, y, z, w; segment local −y is the facing direction, z up). Mapping to
`HumanState`: pelvis ← hip, head and eye ← head (no eye offset), gaze ← head local −y,
yaw ← hip local −y projected on the floor, shoulders ← L/RUArm, elbows ← L/RFArm,
wrists and hands ← L/RHand (the hand segment origin; the recording has no finger points).
Velocities are the central differences of the recording. Decision: a right hand held more
than `HOLD_OUT_DISTANCE` in front of the hip (along the facing) gets the person's intent,
"offer" for the giver, "take" for the taker; else "none".
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from attn_drake.human import INTENT_NONE, INTENT_OFFER, INTENT_TAKE, SIDES, HumanState

PERSONS = ("giver", "taker")
SEGMENTS = ("hip", "head", "LUArm", "LFArm", "LHand", "RUArm", "RFArm", "RHand")
SIDE_PREFIX = {"left": "L", "right": "R"}
HOLD_OUT_DISTANCE = 0.30  # m
DEFAULT_CSV = "kth_handover/kth_handover_sample_merged.csv"


def default_data_dir() -> Path:
    """The project's own copy `models/human_motion/` if it holds the sample, else the shared
    `../shared/data/human_motion/` next to the project root (absent in a user checkout)."""
    root = Path(__file__).resolve().parents[1]
    shipped = root / "models" / "human_motion"
    if (shipped / DEFAULT_CSV).exists():
        return shipped
    return root.parent / "shared" / "data" / "human_motion"


@dataclass(frozen=True)
class MocapTrack:
    """One person's recording: times (N,), and per segment positions (N, 3), quats (N, 4)."""

    person: str
    times: np.ndarray
    positions: dict
    quaternions: dict


def load_track(path: str | Path, person: str) -> MocapTrack:
    """Reads one person of the handover CSV."""
    if person not in PERSONS:
        raise ValueError(f"mocap person: {person!r} is not one of {PERSONS}")
    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    col = {name: i for i, name in enumerate(header)}
    positions, quaternions = {}, {}
    for seg in SEGMENTS:
        positions[seg] = data[:, [col[f"{person}_{seg}_{c}"] for c in "xyz"]]
        quaternions[seg] = data[:, [col[f"{person}_{seg}_q{c}"] for c in "xyzw"]]
    return MocapTrack(person, data[:, col["t"]], positions, quaternions)


def rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotates vector v by unit quaternions q (..., 4) in (x, y, z, w) order."""
    xyz, w = q[..., :3], q[..., 3:]
    t = 2.0 * np.cross(xyz, v)
    return v + w * t + np.cross(xyz, t)


def facing(q: np.ndarray) -> np.ndarray:
    """The segment's facing direction (its local −y) in the recording frame."""
    return rotate(q, np.array([0.0, -1.0, 0.0]))


class MocapReplay:
    """A track placed in the workcell (rotation `yaw` about z, then translation `xyz`), played
    at `time_scale` recorded seconds per simulated second, looped or held at the last frame."""

    def __init__(self, track: MocapTrack, xyz=(0.0, 0.0, 0.0), yaw=0.0, time_scale=1.0, loop=False):
        if not time_scale > 0.0:
            raise ValueError(f"mocap time_scale: must be > 0, got {time_scale}")
        c, s = np.cos(yaw), np.sin(yaw)
        self.R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        self.p = np.asarray(xyz, float)
        self.track, self.time_scale, self.loop = track, time_scale, loop
        self.times = track.times - track.times[0]
        self.duration = float(self.times[-1])
        self.points = {seg: track.positions[seg] @ self.R.T + self.p for seg in SEGMENTS}
        self.velocities = {
            seg: np.gradient(pts, self.times, axis=0) * time_scale
            for seg, pts in self.points.items()
        }
        self.gaze = facing(track.quaternions["head"]) @ self.R.T
        hip_facing = facing(track.quaternions["hip"]) @ self.R.T
        self.yaw = np.unwrap(np.arctan2(hip_facing[:, 1], hip_facing[:, 0]))

    def recording_time(self, t: float) -> float:
        """Recording time shown at simulation time t."""
        tr = t * self.time_scale
        return tr % self.duration if self.loop else min(max(tr, 0.0), self.duration)

    def _interp(self, arr: np.ndarray, tr: float) -> np.ndarray:
        i = int(np.clip(np.searchsorted(self.times, tr, side="right") - 1, 0, len(self.times) - 2))
        w = (tr - self.times[i]) / (self.times[i + 1] - self.times[i])
        w = float(np.clip(w, 0.0, 1.0))
        return (1.0 - w) * arr[i] + w * arr[i + 1]

    def state(self, name: str, t: float, height: float = 1.75) -> HumanState:
        """The replayed human at simulation time t."""
        tr = self.recording_time(t)
        held = not self.loop and tr >= self.duration
        pt = {seg: self._interp(self.points[seg], tr) for seg in SEGMENTS}
        vel = {
            seg: np.zeros(3) if held else self._interp(self.velocities[seg], tr)
            for seg in ("hip", "LHand", "RHand")
        }
        gaze = self._interp(self.gaze, tr)
        yaw = float(self._interp(self.yaw, tr))
        forward = np.array([np.cos(yaw), np.sin(yaw), 0.0])
        hand = {side: pt[SIDE_PREFIX[side] + "Hand"] for side in SIDES}
        extended = (hand["right"] - pt["hip"]) @ forward > HOLD_OUT_DISTANCE
        role = INTENT_OFFER if self.track.person == "giver" else INTENT_TAKE
        return HumanState(
            name=name,
            pelvis=pt["hip"],
            yaw=(yaw + np.pi) % (2 * np.pi) - np.pi,
            velocity=vel["hip"],
            head=pt["head"],
            eye=pt["head"],
            gaze=gaze / np.linalg.norm(gaze),
            feet=np.array([pt["hip"][0], pt["hip"][1], 0.0]),
            shoulders={side: pt[SIDE_PREFIX[side] + "UArm"] for side in SIDES},
            elbows={side: pt[SIDE_PREFIX[side] + "FArm"] for side in SIDES},
            wrists=dict(hand),
            hands=hand,
            hand_velocities={side: vel[SIDE_PREFIX[side] + "Hand"] for side in SIDES},
            intents={"left": INTENT_NONE, "right": role if extended else INTENT_NONE},
            height=height,
        )
