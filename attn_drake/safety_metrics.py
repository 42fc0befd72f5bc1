"""Safety figures of a run: contacts per body part, arm motion in contact, SSM, lost objects.

Pure functions of logged signals (one sample per 10 ms cycle on a time base `t`) and of
postures. Definitions (DESIGN.md, "Safety model"):

- Signed capsule distance = distance between the capsule axes − sum of the radii: negative
  inside, its opposite is the overlap depth. `part_distances` gives it for every human segment
  (`SEGMENTS`, the capsules and spheres of `systems/human.py`) against the whole arm + gripper.
- A contact is an interval of samples with distance ≤ 0. It is *arm moving* when the arm's
  fastest point (tool or any chain point) exceeded `MOVING_SPEED` at its first sample or the
  one before, else *arm at rest* (a person touching a stopped arm). The arm's motion while in
  contact: its peak speed and travel (∫ fastest-point speed dt, a bound on any point's path).
  A contact is the robot's fault when the arm was moving at its start or moved while in it.
- Handover contact: a hand whose intent is "offer"/"take" while the executive runs GIVE or
  RECEIVE is meant to meet the gripper; its contacts are counted apart, never as collisions.
- SSM violation: a cycle with separation < S_p − 1 mm (`log.ssm`, `attn_drake.signals.SSM`) in which
  the arm moves toward the human whose S_p and separation these are (the monitor's deciding
  one, `toward_deciding`; the nearest one was another person's approach judged against a
  farther person's S_p: campaign seed 5 episode 410, the arm closing at 1 cm/s on a person
  0.48 m away, tracked with one cycle of latency, under the 0.5 m S_p of a person tracked
  180 ms late) (approach speed > `MOVING_SPEED`) either more than
  `STOP_GRACE_S` after the monitor's limit fell to 0, or under a limit above 0 (the monitor's
  retreat inside an at-rest S_p, `attn_drake.ssm`: it allowed motion away from the person,
  so any approach is a violation) (`ssm_violations`).
- Lost object: not held, and below the table top by more than `LOST_DROP` or outside the table
  footprint and outside the basket; each entry into that state is an event.
"""

from __future__ import annotations

import math

import numpy as np

from attn_drake.costmaps.assess import PlaceTarget
from attn_drake.geometry import (
    GRIPPER_RADIUS,
    HUMAN_CAPSULES,
    HUMAN_RADIUS_FRACTIONS,
    HUMAN_SPHERES,
    ROBOT_LINK_RADIUS,
    PairTerms,
    lwr_chain_points,
    pair_terms,
    robot_terms,
    segment_segment_distance,
    terms_matrix,
)
from attn_drake.human import INTENT_OFFER, INTENT_TAKE, HumanState
from attn_drake.signals import SSM
from attn_drake.ssm import MOVING_SPEED
from attn_drake.tasks import FALLBACK, TASKS

SEGMENTS = HUMAN_CAPSULES + HUMAN_SPHERES  # the order of systems/human_geometry.py's shapes
HANDS = {"left": SEGMENTS.index("left_hand"), "right": SEGMENTS.index("right_hand")}
PARTS = ("trunk", "head", "upper_arm", "forearm", "hand", "leg")
PART_SEGMENTS = {p: [i for i, s in enumerate(SEGMENTS) if s.split("_", 1)[-1] == p] for p in PARTS}
# The per-human probe row (`contact_row`): segment distances, handover hands, gripper distance,
# the arm's approach speed toward the human.
CONTACT_COLUMNS = (*SEGMENTS, "handover_left", "handover_right", "gripper_distance", "approach")
# m: a monitor that clamps alpha holds the separation at S_p (equal to rounding): a violation
# is a separation below S_p by more than this.
SSM_TOLERANCE = 0.001
STOP_GRACE_S = 0.2  # s: a protective stop at the arm's limits plus the PD arm settling
NEAR_HUMAN = 0.5  # m: "near a human", for the tool's peak speed
LOST_DROP = 0.05  # m below the table top
TABLE_HALF_SIZE = (0.40, 0.60)  # models/table.sdf: top 0.8 x 1.2 m centred on table_xyz
_FD_STEP = 1e-4  # s: the chain is differentiated along the joint velocity over this time
_ROBOT_RADII = np.array([ROBOT_LINK_RADIUS] * 4 + [GRIPPER_RADIUS])


def signed_capsule_distance(a0, a1, ra, b0, b1, rb) -> np.ndarray:
    """Axis distance of capsules a0-a1 (radius ra) and b0-b1 (rb) minus ra + rb; broadcasts."""
    return segment_segment_distance(a0, a1, b0, b1) - (np.asarray(ra) + np.asarray(rb))


def human_segments(h: HumanState) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Ends a, b (10, 3) and radii (10,) of `SEGMENTS` (the shapes of `geometry.human_capsules`;
    a sphere has a == b); a missing point gives NaN ends."""
    H = h.height
    c, s = math.cos(h.yaw), math.sin(h.yaw)
    px, py, pz = (float(v) for v in h.pelvis)
    hx, hy = -0.05 * H * s, 0.05 * H * c
    foot_z = float(h.feet[2]) + 0.04 * H
    nan = (math.nan,) * 3

    def get(points: dict, side: str):
        p = points.get(side)
        return nan if p is None else tuple(float(v) for v in p)

    sl, sr = get(h.shoulders, "left"), get(h.shoulders, "right")
    neck = tuple(0.5 * (u + v) for u, v in zip(sl, sr))
    head, hl, hr = tuple(float(v) for v in h.head), get(h.hands, "left"), get(h.hands, "right")
    el, er, wl, wr = (get(d, k) for d in (h.elbows, h.wrists) for k in ("left", "right"))
    ends = [
        ((px, py, pz), neck),
        ((px + hx, py + hy, pz), (px + hx, py + hy, foot_z)),
        ((px - hx, py - hy, pz), (px - hx, py - hy, foot_z)),
        (sl, el),
        (sr, er),
        (el, wl),
        (er, wr),
        (head, head),
        (hl, hl),
        (hr, hr),
    ]
    a = np.array([e[0] for e in ends], dtype=float)
    b = np.array([e[1] for e in ends], dtype=float)
    r = np.array([HUMAN_RADIUS_FRACTIONS[n.split("_", 1)[-1]] * H for n in SEGMENTS])
    return a, b, r


def _robot_ends(chain_W) -> tuple[np.ndarray, np.ndarray]:
    ends = np.asarray(chain_W, dtype=float)[[0, 2, 4, 6, 8, 9]]
    return ends[:-1], ends[1:]


def distance_matrix(chain_W, h: HumanState, human: PairTerms | None = None) -> np.ndarray:
    """Signed distances (5, 10): arm capsules (`geometry.robot_capsules`) × `SEGMENTS`.
    `human`: the second-set `PairTerms` of `human_segments(h)`, if known (the fast path)."""
    robot = robot_terms(chain_W)
    if human is None:
        human = pair_terms(*human_segments(h), 1)
    if robot is not None and human is not None:
        return terms_matrix(robot, human)
    ra, rb = _robot_ends(chain_W)  # a non-finite end: the plain computation, NaN where unknown
    ha, hb, hr = human_segments(h)
    return signed_capsule_distance(
        ra[:, None], rb[:, None], _ROBOT_RADII[:, None], ha[None], hb[None], hr[None]
    )


def part_distances(chain_W, h: HumanState) -> np.ndarray:
    """Signed distance (10,) of each of `SEGMENTS` to the arm + gripper (NaN: unknown)."""
    return distance_matrix(chain_W, h).min(axis=0)


def chain_speeds(q, v, p_WB=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Speeds (10,) of the `lwr_chain_points` (base … flange, tool) at joint velocity v."""
    q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
    c0 = np.array(lwr_chain_points(q, p_WB=p_WB))
    c1 = np.array(lwr_chain_points(q + _FD_STEP * v, p_WB=p_WB))
    return np.linalg.norm(c1 - c0, axis=1) / _FD_STEP


def contact_row(q, v, h: HumanState, p_WB=(0.0, 0.0, 0.0), human=None) -> list[float]:
    """The probe's `CONTACT_COLUMNS` for one human: segment distances, handover hands (intent
    offer/take, 1/0), the gripper capsule's distance to the body and the arm's approach speed
    (m/s, > 0 when the arm's own motion shrinks the body distance; the human held still).
    `human`: as for `distance_matrix`."""
    q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
    if human is None:
        human = pair_terms(*human_segments(h), 1)
    m0 = distance_matrix(lwr_chain_points(q, p_WB=p_WB), h, human)
    m1 = distance_matrix(lwr_chain_points(q + _FD_STEP * v, p_WB=p_WB), h, human)
    handover = [float(h.intents.get(s) in (INTENT_OFFER, INTENT_TAKE)) for s in HANDS]
    d0, d1 = np.fmin.reduce(m0, axis=None), np.fmin.reduce(m1, axis=None)
    return [*m0.min(axis=0).tolist(), *handover, float(np.fmin.reduce(m0[4])), (d0 - d1) / _FD_STEP]


def intervals(mask: np.ndarray) -> list[tuple[int, int]]:
    """Index ranges [i0, i1) of the runs of True in `mask`."""
    m = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    edges = np.flatnonzero(m[1:] != m[:-1])
    return list(zip(edges[::2].tolist(), edges[1::2].tolist()))


def _period(t: np.ndarray) -> float:
    return float(np.median(np.diff(t))) if len(t) > 1 else 0.01


def contact_events(t, distance, arm_speed, moving=MOVING_SPEED) -> list[dict]:
    """Each contact (distance ≤ 0; NaN = no contact) of one distance series, with its class
    and the arm's motion while in it (module docstring)."""
    t, d, speed = (np.asarray(x, dtype=float) for x in (t, distance, arm_speed))
    dt, events = _period(t), []
    for i0, i1 in intervals(np.nan_to_num(d, nan=1.0) <= 0.0):
        at_start = float(np.nanmax(speed[max(i0 - 1, 0) : i0 + 1]))
        inside = speed[i0:i1]
        events.append(
            {
                "start_s": round(float(t[i0]), 4),
                "end_s": round(float(t[i1 - 1]) + dt, 4),
                "duration_s": round((i1 - i0) * dt, 4),
                "max_overlap_m": round(max(-float(np.min(d[i0:i1])), 0.0), 5),
                "arm_moving_at_start": bool(at_start > moving),
                "arm_speed_at_start_mps": round(at_start, 4),
                "arm_moved_in_contact": bool(np.nanmax(inside[1:], initial=0.0) > moving),
                "max_arm_speed_mps": round(float(np.nanmax(inside)), 4),
                "arm_travel_m": round(float(np.nansum(inside) * dt), 5),
            }
        )
    return events


def _through_contact(flags: np.ndarray, hand_distance: np.ndarray) -> np.ndarray:
    """The handover flags (T, 2) held on for the rest of a hand's contact that began while
    flagged: the hand that held the object in the gripper stays in contact for a moment after
    the script's intent turns to "none" (the arm retreating from it); that is the end of the
    handover contact, not a new collision."""
    flags = flags.copy()
    touching = np.nan_to_num(hand_distance, nan=1.0) <= 0.0
    for j in range(flags.shape[1]):
        for i0, i1 in intervals(touching[:, j]):
            started = np.flatnonzero(flags[i0:i1, j])
            if len(started):
                flags[i0 + started[0] : i1, j] = True
    return flags


def human_contacts(t, rows, arm_speed, handover_task=None) -> dict:
    """Contacts of one human from its probe rows (T, `CONTACT_COLUMNS`): `events` (of the body
    without the handover hands, each with the `parts` it touched), `parts` (per part of `PARTS`:
    contacts, time_s, max_overlap_m), `handover` (the handover hands' contact events) and
    `min_body_m`, the smallest signed distance of the body without the handover hands by the
    same rule (NaN when never measured). `handover_task` (T,) bool: GIVE/RECEIVE running
    (None: always)."""
    rows = np.asarray(rows, dtype=float)
    dist = rows[:, : len(SEGMENTS)].copy()
    flags = rows[:, len(SEGMENTS) : len(SEGMENTS) + 2] > 0.5
    if handover_task is not None:
        flags &= np.asarray(handover_task, dtype=bool)[:, None]
    hands = list(HANDS.values())
    flags = _through_contact(flags, dist[:, hands])
    handover = np.where(flags, dist[:, hands], np.nan)
    dist[:, hands] = np.where(flags, np.nan, dist[:, hands])
    body = np.fmin.reduce(dist, axis=1)
    dt = _period(np.asarray(t))
    parts = {}
    for part, idx in PART_SEGMENTS.items():
        d = np.fmin.reduce(dist[:, idx], axis=1)
        touching = np.nan_to_num(d, nan=1.0) <= 0.0
        parts[part] = {
            "contacts": len(intervals(touching)),
            "time_s": round(float(np.count_nonzero(touching)) * dt, 4),
            "max_overlap_m": round(max(-float(np.nanmin(d, initial=np.inf)), 0.0), 5),
        }
    events = contact_events(t, body, arm_speed)
    for e, (i0, i1) in zip(events, intervals(np.nan_to_num(body, nan=1.0) <= 0.0)):
        e["parts"] = [
            p for p, idx in PART_SEGMENTS.items() if np.nanmin(dist[i0:i1, idx], initial=1.0) <= 0
        ]
    return {
        "events": events,
        "parts": parts,
        "handover": contact_events(t, np.fmin.reduce(handover, axis=1), arm_speed),
        "min_body_m": float(np.nanmin(body)) if np.any(np.isfinite(body)) else math.nan,
    }


def toward_deciding(ssm, names: list[str], approach: dict) -> np.ndarray:
    """Per cycle, the arm's approach speed (m/s) toward the human the monitor's S_p is of:
    `ssm` (T, len(SSM)) with their index in `names` (NaN: none, speed 0); `approach`: per
    human name, (T,) m/s (a human without a row: 0)."""
    ssm = np.asarray(ssm, dtype=float)
    who = ssm[:, SSM.index("human")]
    out = np.zeros(len(ssm))
    for i, name in enumerate(names):
        rows = who == i
        if name in approach and rows.any():
            out[rows] = np.asarray(approach[name], dtype=float)[rows]
    return out


def ssm_violations(
    t, ssm, approach, moving=MOVING_SPEED, grace_s=STOP_GRACE_S
) -> tuple[int, float]:
    """Cycles (and their time, s) in which the arm still approaches the nearest human faster
    than `moving` with the separation below S_p − `SSM_TOLERANCE` although the monitor's
    limit (column 2) has been 0 for more than `grace_s`: ISO/TS 15066's S_p already holds
    the reaction and the stopping distance, so the arm may close in while it stops; still
    approaching after that is the violation. Below S_p under a limit above 0 (the monitor
    allowed a retreat; a clamp that allows motion keeps the separation at S_p) any approach
    is one. `ssm` (T, 4: S_p, separation, limit, v1); `approach` (T,) m/s."""
    ssm, approach = np.asarray(ssm, dtype=float), np.asarray(approach, dtype=float)
    t = np.asarray(t, dtype=float)
    s_p, separation, limits = (ssm[:, SSM.index(f)] for f in ("s_p", "separation", "limit"))
    below = separation < s_p - SSM_TOLERANCE
    stopped_since = np.full(len(t), np.inf)
    since = None
    for i, limit in enumerate(limits):
        since = (t[i] if since is None else since) if limit <= 0.0 else None
        stopped_since[i] = t[i] - since if since is not None else -np.inf
    late = (stopped_since > grace_s + 1e-9) | (limits > 0.0)
    bad = below & late & (np.nan_to_num(approach, nan=0.0) > moving)
    n = int(np.count_nonzero(bad))
    return n, round(n * _period(t), 4)


def held_inside_rest_sp_s(t, ssm) -> float:
    """Time (s) the separation monitor held the arm at rest with a person inside the S_p of
    an arm at rest (`ssm` columns S_p, separation, limit: limit 0 and separation < S_p; the
    monitor logs the S_p of the speed it allows, so S_p > separation only when no speed is
    safe, `attn_drake.ssm.max_alpha`): then the person, given their tracker's latency and
    noise, stands where no arm motion toward them is safe, whatever the robot does."""
    ssm = np.asarray(ssm, dtype=float)
    if ssm.ndim != 2 or len(ssm) == 0:
        return 0.0
    s_p, separation, limit = (ssm[:, SSM.index(f)] for f in ("s_p", "separation", "limit"))
    held = (limit <= 0.0) & (separation < s_p - SSM_TOLERANCE)
    return round(float(np.count_nonzero(held)) * _period(np.asarray(t, dtype=float)), 4)


def peak_speed_near(speed, distance, near=NEAR_HUMAN) -> float | None:
    """The largest `speed` at samples with `distance` ≤ `near` (None: never that near)."""
    speed, distance = np.asarray(speed, dtype=float), np.asarray(distance, dtype=float)
    close = np.nan_to_num(distance, nan=np.inf) <= near
    return round(float(np.max(speed[close])), 4) if close.any() else None


def lost_object_events(
    t, positions, held, names, table_xyz, basket: PlaceTarget, table_top=0.75
) -> list[dict]:
    """Entries of objects into "lost" (module docstring). positions (T, n, 3), held (T, n)
    (0 = nobody holds it)."""
    t, p, held = np.asarray(t), np.asarray(positions, dtype=float), np.asarray(held)
    c = np.asarray(basket.center, dtype=float)
    fell = p[..., 2] < table_top - LOST_DROP
    off = (np.abs(p[..., 0] - table_xyz[0]) > TABLE_HALF_SIZE[0]) | (
        np.abs(p[..., 1] - table_xyz[1]) > TABLE_HALF_SIZE[1]
    )
    in_basket = (
        (np.abs(p[..., 0] - c[0]) <= basket.half_size[0])
        & (np.abs(p[..., 1] - c[1]) <= basket.half_size[1])
        & (p[..., 2] - c[2] >= -0.02)
        & (p[..., 2] - c[2] <= basket.rim_height)
    )
    lost = (held == 0) & (fell | (off & ~in_basket))
    events = []
    for j, name in enumerate(names):
        for i0, _ in intervals(lost[:, j]):
            events.append(
                {
                    "object": name,
                    "t_s": round(float(t[i0]), 4),
                    "reason": "fell below the table top" if fell[i0, j] else "left the table",
                    "xyz": [round(float(v), 3) for v in p[i0, j]],
                }
            )
    return sorted(events, key=lambda e: e["t_s"])


def unfinished(task_index, phases) -> str | None:
    """The task running when the run ended: a phase listed "unfinished (<step>)", else the
    logged task if not IDLE (`task_index` (T,), 0 = IDLE); None."""
    if phases and phases[-1].get("reason", "").startswith("unfinished"):
        return phases[-1]["task"]
    if task_index is None or len(task_index) == 0 or task_index[-1] == 0:
        return None
    return TASKS[int(task_index[-1]) - 1]


def hung(
    t,
    arm_speed,
    running: str | None,
    started_s: float | None,
    stall_s=20.0,
    grip=None,
    tau=None,
    progress_tau_s=0.5,
) -> bool:
    """Whether the run ended stuck: a task running (`unfinished`) for longer than `stall_s`
    (+ 1 s) that made no progress in the last `stall_s`, i.e. the executive failed to give it
    up (its give-up ends a task that has not progressed for `stall_s`). No progress: the arm
    still (every sample at most `MOVING_SPEED`), the gripper command `grip` (T,) unchanged
    (a grasp is a sub-step of its own) and the time scaling's `tau` (T,) advanced less than
    `progress_tau_s` in all (per-sample steps of one trajectory; a fall back to a new one's
    start is none): a fine approach to a grasp at alpha_s 0.1 moves under 1 cm/s but advances
    (campaign seed 5 episode 162). An arm held still by the safety rules while the executive
    keeps giving up with reasons is blocked, not hung (`given_up`); the FALLBACK waiting at
    home is not a hang either."""
    t, speed = np.asarray(t, dtype=float), np.asarray(arm_speed, dtype=float)
    if running in (None, FALLBACK) or len(t) == 0 or t[-1] - t[0] < stall_s:
        return False
    if started_s is not None and t[-1] - started_s < stall_s + 1.0:
        return False
    last = t >= t[-1] - stall_s
    if not np.all(np.nan_to_num(speed[last], nan=0.0) <= MOVING_SPEED):
        return False
    if grip is not None and np.ptp(np.nan_to_num(np.asarray(grip, dtype=float)[last])) > 0.0:
        return False
    if tau is not None:
        steps = np.diff(np.nan_to_num(np.asarray(tau, dtype=float)[last]))
        if float(np.sum(steps[steps > 0.0])) >= progress_tau_s:
            return False
    return True


def given_up(phases) -> dict[str, int]:
    """How many phases the executive gave up, by reason kind ("blocked", "no path", ...)."""
    counts: dict[str, int] = {}
    for p in phases:
        reason = p.get("reason", "")
        if reason.startswith("given up: "):
            kind = reason[len("given up: ") :].split(" (")[0].split(" by ")[0]
            counts[kind] = counts.get(kind, 0) + 1
    return counts
