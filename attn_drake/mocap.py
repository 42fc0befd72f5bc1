"""Recorded human motion: reader and replay of the KTH handover CSV (Khanna et al. 2023).

The CSV (120 Hz) has, per person (giver / taker) and segment, `<person>_<seg>_{x,y,z,qx,qy,qz,qw}`
(quaternion order x, y, z, w; segment local −y is the facing direction, z up). Mapping to
`HumanState`: pelvis ← hip, head and eye ← head (no eye offset), gaze ← head local −y,
yaw ← hip local −y projected on the floor, shoulders ← L/RUArm, elbows ← L/RFArm,
wrists and hands ← L/RHand (the hand segment origin; the recording has no finger points).
Velocities are the central differences of the recording. Every point of a replayed state is
a view into one interpolated table row (one allocation per query). Decision: a right hand held out
by the offer model's one test (`attn_drake.offer.held_out`: more than the reach ahead of
its shoulder along the facing, at waist height or above) gets the person's intent, "offer"
for the giver, "take" for the taker; else "none". The intent is the hand's real action (the
Holder's); the robot perceives offers from posture with the same test and the same reach.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import attn_drake.models
from attn_drake.human import INTENT_NONE, INTENT_OFFER, INTENT_TAKE, HumanState
from attn_drake.offer import OfferParams, held_out

PERSONS = ("giver", "taker")
SEGMENTS = ("hip", "head", "LUArm", "LFArm", "LHand", "RUArm", "RFArm", "RHand")
SIDE_PREFIX = {"left": "L", "right": "R"}
DEFAULT_CSV = "kth_handover/kth_handover_sample_merged.csv"


def default_data_dir() -> Path:
    """The project's shipped copy (package data `attn_drake.models`, `human_motion/`) if it
    holds the sample, else the shared `../shared/data/human_motion/` next to the project root
    (a development checkout without the copy)."""
    shipped = Path(attn_drake.models.__file__).resolve().parent / "human_motion"
    if (shipped / DEFAULT_CSV).exists():
        return shipped
    return Path(__file__).resolve().parents[1].parent / "shared" / "data" / "human_motion"


@dataclass(frozen=True)
class MocapTrack:
    """One person's recording: times (N,), and per segment positions (N, 3), quats (N, 4)."""

    person: str
    times: np.ndarray
    positions: dict
    quaternions: dict


def load_track(path: str | Path, person: str) -> MocapTrack:
    """Reads one person of the handover CSV; a file that is not one is a ValueError naming
    the file and what is wrong (missing, not text, columns missing, a bad row)."""
    if person not in PERSONS:
        raise ValueError(f"mocap person: {person!r} is not one of {PERSONS}")
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: {'is a folder' if path.is_dir() else 'no such file'}")
    try:
        with open(path) as f:
            header = f.readline().strip().split(",")
    except UnicodeDecodeError:
        raise ValueError(f"{path}: not a text (CSV) file") from None
    col = {name: i for i, name in enumerate(header)}
    needed = ["t"] + [
        f"{person}_{s}_{c}" for s in SEGMENTS for c in (*"xyz", "qx", "qy", "qz", "qw")
    ]
    missing = [name for name in needed if name not in col]
    if missing:
        raise ValueError(
            f"{path}: not a KTH handover CSV with the {person}: {len(missing)} columns missing "
            f"({', '.join(missing[:3])}{', ...' if len(missing) > 3 else ''}); the first line "
            "must name t and <person>_<segment>_<x|y|z|qx|qy|qz|qw> (BVH is not read)"
        )
    try:
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except ValueError as error:
        raise ValueError(f"{path}: {error}") from None
    if data.shape[0] < 2 or data.shape[1] != len(header):
        raise ValueError(f"{path}: needs at least 2 rows of {len(header)} numbers")
    used = data[:, [col[name] for name in needed]]
    if not np.isfinite(used).all():
        row = int(np.argmax(~np.isfinite(used).all(axis=1)))
        raise ValueError(f"{path}: line {row + 2} has a value that is not a finite number")
    if not np.all(np.diff(data[:, col["t"]]) > 0.0):
        raise ValueError(f"{path}: the times t must increase from row to row")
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


# Rows of 3 columns of the replay table: points of every segment, velocities of these, gaze,
# and (yaw, 0, 0).
_VELOCITY_SEGMENTS = ("hip", "LHand", "RHand")
_ROW = {seg: i for i, seg in enumerate(SEGMENTS)}
_VEL = {seg: len(SEGMENTS) + i for i, seg in enumerate(_VELOCITY_SEGMENTS)}
_GAZE = len(SEGMENTS) + len(_VELOCITY_SEGMENTS)
_YAW = _GAZE + 1


class MocapReplay:
    """A track placed in the workcell (rotation `yaw` about z, then translation `xyz`), played
    from recording time `start_s` at `time_scale` recorded seconds per simulated second, looped
    (back to the recording's start) or held at the last frame.

    Every per-frame quantity is packed in one table row at construction, so a query is one
    bisection and one row interpolation (the driver asks every 10 ms)."""

    def __init__(
        self,
        track: MocapTrack,
        xyz=(0.0, 0.0, 0.0),
        yaw=0.0,
        time_scale=1.0,
        loop=False,
        start_s=0.0,
        offer: OfferParams | None = None,
    ):
        if not time_scale > 0.0:
            raise ValueError(f"mocap time_scale: must be > 0, got {time_scale}")
        duration = float(track.times[-1] - track.times[0])
        if not 0.0 <= start_s < duration:
            raise ValueError(f"mocap start_s: must lie in [0, {duration:.3f}) s, got {start_s}")
        self.start_s = start_s
        self.offer = OfferParams() if offer is None else offer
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
        columns = [self.points[seg] for seg in SEGMENTS]
        columns += [self.velocities[seg] for seg in _VELOCITY_SEGMENTS]
        yaw = np.zeros((len(self.yaw), 3))
        yaw[:, 0] = self.yaw
        self._table = np.hstack([*columns, self.gaze, yaw])
        self._times = self.times.tolist()
        self._role = INTENT_OFFER if track.person == "giver" else INTENT_TAKE

    def recording_time(self, t: float) -> float:
        """Recording time shown at simulation time t."""
        tr = self.start_s + t * self.time_scale
        return tr % self.duration if self.loop else min(max(tr, 0.0), self.duration)

    def _row(self, tr: float) -> np.ndarray:
        """The table interpolated linearly at recording time tr."""
        times = self._times
        i = min(max(bisect_right(times, tr) - 1, 0), len(times) - 2)
        w = min(max((tr - times[i]) / (times[i + 1] - times[i]), 0.0), 1.0)
        a = self._table[i]
        return a + w * (self._table[i + 1] - a)

    def state(self, name: str, t: float, height: float = 1.75) -> HumanState:
        """The replayed human at simulation time t."""
        tr = self.recording_time(t)
        held = not self.loop and tr >= self.duration
        p = list(self._row(tr).reshape(-1, 3))  # views, one per point
        hip, hand, yaw = p[_ROW["hip"]].tolist(), p[_ROW["RHand"]].tolist(), float(p[_YAW][0])
        shoulder = p[_ROW["RUArm"]].tolist()
        out = held_out(hand, shoulder, hip[2], p[_ROW["head"]][2], yaw, self.offer)
        gx, gy, gz = p[_GAZE].tolist()
        zero = np.zeros(3)  # the velocities of a held last frame
        hands = {"left": p[_ROW["LHand"]], "right": p[_ROW["RHand"]]}
        return HumanState(
            name=name,
            pelvis=p[_ROW["hip"]],
            yaw=(yaw + math.pi) % (2 * math.pi) - math.pi,
            velocity=zero if held else p[_VEL["hip"]],
            head=p[_ROW["head"]],
            eye=p[_ROW["head"]],
            gaze=p[_GAZE] / math.sqrt(gx * gx + gy * gy + gz * gz),
            feet=np.array((hip[0], hip[1], 0.0)),
            shoulders={"left": p[_ROW["LUArm"]], "right": p[_ROW["RUArm"]]},
            elbows={"left": p[_ROW["LFArm"]], "right": p[_ROW["RFArm"]]},
            wrists=dict(hands),
            hands=hands,
            hand_velocities={
                "left": zero if held else p[_VEL["LHand"]],
                "right": zero if held else p[_VEL["RHand"]],
            },
            intents={
                "left": INTENT_NONE,
                "right": self._role if out else INTENT_NONE,
            },
            height=height,
        )
