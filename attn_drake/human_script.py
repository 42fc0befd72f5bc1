"""Scripted human: a timeline of actions evaluated into a compact posture at time t.

Actions run one after the other: an action starts when all earlier ones have ended, or at
its `at` time if given (so it can overlap a running one, e.g. a reach while walking). Each
action acts on one channel: the body (walk, leave, stand), the head (look) or one hand
(reach, offer, take, withdraw). Decisions:

- A walk goes straight at up to `speed` (at most `MAX_SPEED`, a run) and turns the trunk yaw
  linearly in time to the target yaw over the walk (turning on the spot at `TURN_RATE` if it
  does not move). With `accel` it starts and ends at rest with a trapezoidal speed profile
  (accelerate at `accel`, cruise, brake at `accel`; a triangle if too short to reach
  `speed`): d at v takes d/v + v/a. Without (the default, so the shipped scenarios keep their
  timing) it moves at `speed` from its first instant. `leave` walks radially away from the
  robot base to `LEAVE_DISTANCE` from it and faces away.
- Head and hand changes blend from the previous target to the new one over `duration` with a
  minimum-jerk profile; both ends are evaluated at the current time, so a moving target
  (the robot's tool or elbow, an object, a walking body's rest hand) is tracked. The posture
  is thus a pure function of (t, live points): `live` maps the keys of `LIVE_TOWARDS` targets
  ("tool", "elbow", "object:<name>", see `live_key`) to their current positions.
- "look away" aims the gaze at the point mirrored through the eye from the robot (the head
  then stops at its yaw limit). With a live point not known, its targets fall back to the
  robot point.
- offer and take toward "point" without a target hold the hand out in front of the trunk at
  `HOLD_OUT` (forward, outward, height as fractions of H), intents "offer" / "take"; with a
  target (or toward "tool") the hand goes there. reach has intent "none"; withdraw returns to rest.
- Events: a `stand` with `until: handover` lasts until this human has handed an object to the
  robot or taken one from it, so a giver withdraws once the robot holds the bottle, whatever
  the robot's speed; with `until: robot_holds`, until the robot holds an object (a taker
  asks for it once the robot has it, the order of the paper's Section 3.2.2). The timeline
  is compiled with the times of the events so far (`events`, one per such stand, in order,
  reported by the driver); at the first stand whose event has not happened, compilation
  stops (`waiting_since` = its start, `waiting_for` its event): the human holds that
  posture, and every later action waits.
"""

import math
from dataclasses import dataclass, field

from attn_drake.human import INTENT_NONE, INTENT_OFFER, INTENT_TAKE, SIDES, HumanModel

KINDS = ("walk", "stand", "look", "reach", "offer", "take", "withdraw", "leave")
BODY_KINDS, HAND_KINDS = ("walk", "stand", "leave"), ("reach", "offer", "take", "withdraw")
TOWARDS = ("point", "robot", "tool", "elbow", "object", "away")
LIVE_TOWARDS = ("tool", "elbow", "object")  # targets read from the driver's inputs each cycle
EVENTS = ("handover", "robot_holds")  # what a stand can wait for (`Action.until`)
TURN_RATE = math.pi / 2  # rad/s, turning on the spot
MAX_SPEED = 3.0  # m/s, a run: the fastest scripted human
LEAVE_DISTANCE = 5.5  # m from the robot base: outside the 5 m interaction workspace
HOLD_OUT = (0.25, 0.08, 0.66)  # hand held out: forward, outward, height (fractions of H)


@dataclass
class Action:
    """One step of a human script (YAML-loadable).

    kind: one of `KINDS`. at: start time (s), None = when the previous action ends.
    duration: stand time, or the blend time of a look / hand action (s). target: walk/leave
    [x, y, yaw]; look/reach/take a point [x, y, z]. toward: look/hand target kind, one of
    `TOWARDS`: "point" (target), "robot" (robot_point), "tool" (the gripper's tool point),
    "elbow" (the LWR elbow, joint 4), "object" (the current position of the station object
    named by `object`), "away" (look only). object: the object of toward "object" (e.g.
    tape_box). side: hand. speed: walking speed, in (0, `MAX_SPEED`] m/s. accel: walk/leave
    acceleration and braking limit (m/s^2, > 0; None: none, full speed at once). until: a
    stand's event, one of `EVENTS` ("" = none; module docstring).

    A fake offer is an offer followed by a withdraw (with `at`) before the robot arrives;
    repeated look-aways are alternating `look away` / `look robot` actions with `at` times.
    """

    kind: str = "stand"
    at: float | None = None
    duration: float = 1.0
    target: list[float] = field(default_factory=list)
    toward: str = "point"
    object: str = ""
    side: str = "right"
    speed: float = 1.0
    accel: float | None = None
    until: str = ""

    def validate(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"Action.kind: unknown kind {self.kind!r} (expected one of {KINDS})")
        if self.toward not in TOWARDS:
            raise ValueError(f"Action.toward: unknown {self.toward!r} (expected one of {TOWARDS})")
        if self.side not in SIDES:
            raise ValueError(f"Action.side: {self.side!r} is not one of {SIDES}")
        if self.at is not None and self.at < 0.0:
            raise ValueError(f"Action.at: must be >= 0, got {self.at}")
        if not self.duration >= 0.0:
            raise ValueError(f"Action.duration: must be >= 0, got {self.duration}")
        if not 0.0 < self.speed <= MAX_SPEED:
            raise ValueError(f"Action.speed: must be in (0, {MAX_SPEED}] m/s, got {self.speed}")
        if self.accel is not None and not (self.accel > 0.0 and math.isfinite(self.accel)):
            raise ValueError(f"Action.accel: must be > 0 m/s^2 or None, got {self.accel}")
        if self.until and (self.until not in EVENTS or self.kind != "stand"):
            raise ValueError(
                f"Action.until: a stand waits for one of {EVENTS}, got {self.until!r} "
                f"on a {self.kind}"
            )
        expected = {"walk": (3,), "leave": (0, 3), "stand": (0,), "withdraw": (0,)}
        sizes = expected.get(self.kind, (0, 3))
        if len(self.target) not in sizes:
            raise ValueError(
                f"Action.target: {self.kind} takes {' or '.join(map(str, sizes))} numbers, "
                f"got {self.target}"
            )
        if self.kind in ("look", "reach") and self.toward == "point" and not self.target:
            raise ValueError(f"Action.target: {self.kind} toward 'point' needs [x, y, z]")
        if (self.toward == "object") != bool(self.object):
            raise ValueError(
                f"Action.object: toward 'object' needs an object name and only it takes one, "
                f"got toward {self.toward!r}, object {self.object!r}"
            )
        aims = self.kind == "look" or self.kind in HAND_KINDS and self.kind != "withdraw"
        if self.toward != "point" and not aims:
            raise ValueError(f"Action.toward: a {self.kind} has no target kind ({self.toward!r})")
        if self.toward == "away" and self.kind != "look":
            raise ValueError(f"Action.toward: only a look can be 'away', not a {self.kind}")


def live_key(action: Action) -> str | None:
    """The key of the action's live point in `Timeline.posture`'s `live` (None: none)."""
    if action.toward == "object":
        return f"object:{action.object}"
    return action.toward if action.toward in LIVE_TOWARDS else None


def live_keys(actions: list[Action]) -> list[str]:
    """The live points a script may read, sorted (what its driver needs as inputs)."""
    return sorted({k for k in map(live_key, actions) if k is not None})


@dataclass(frozen=True)
class ScriptPosture:
    """Compact posture: the input of `HumanModel.state` (points as (x, y, z) tuples)."""

    pelvis: tuple
    yaw: float
    head_yaw: float
    head_pitch: float
    hand_targets: dict
    intents: dict


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi


@dataclass(frozen=True)
class _Walk:
    """A straight walk from `start` to `end` (x, y, yaw) over [t0, t0 + length]: the yaw
    turns linearly in time; the position follows `_Profile` slowed to fill `length` (a walk
    that turns more than it moves takes the turning time)."""

    t0: float
    length: float
    start: tuple  # x, y, yaw
    end: tuple
    profile: "_Profile | None" = None  # None: no motion (the start, or turning on the spot)

    def pose(self, t: float) -> tuple[float, float, float]:
        (x0, y0, yaw0), (x1, y1, yaw1) = self.start, self.end
        if self.length <= 0.0:
            return x1, y1, yaw0 + _wrap(yaw1 - yaw0)
        tau = min(max(t - self.t0, 0.0), self.length)
        s = 1.0 if self.profile is None else self.profile.fraction(tau / self.length)
        return x0 + s * (x1 - x0), y0 + s * (y1 - y0), yaw0 + tau / self.length * _wrap(yaw1 - yaw0)


@dataclass(frozen=True)
class _Profile:
    """Speed profile over `distance` at up to `speed`, with `accel` (None: none): at rest at
    both ends with a trapezoid (cruise at the peak `speed`) or, when too short, a triangle
    (peak sqrt(accel distance)). `time` is its duration: d / v_peak + v_peak / a."""

    distance: float
    speed: float
    accel: float | None

    @property
    def peak(self) -> float:
        if self.accel is None:
            return self.speed
        return min(self.speed, math.sqrt(self.accel * self.distance))

    @property
    def time(self) -> float:
        v = self.peak
        return self.distance / v + (0.0 if self.accel is None else v / self.accel)

    def fraction(self, u: float) -> float:
        """Fraction of the distance covered at fraction `u` of `time`."""
        if self.accel is None:
            return u
        a, v, T = self.accel, self.peak, self.time
        tau, ta = u * T, v / self.accel
        if tau < ta:
            d = 0.5 * a * tau * tau
        elif tau <= T - ta:
            d = v * (tau - ta) + 0.5 * a * ta * ta
        else:
            d = self.distance - 0.5 * a * (T - tau) ** 2
        return min(max(d / self.distance, 0.0), 1.0)


@dataclass(frozen=True)
class _Blend:
    """A head or hand channel switching to `spec` at t0 over `duration`."""

    t0: float
    duration: float
    spec: tuple  # (toward, point tuple or None)
    intent: str = INTENT_NONE

    def weight(self, t: float) -> float:
        if self.duration <= 0.0:
            return 1.0
        s = min(max((t - self.t0) / self.duration, 0.0), 1.0)
        return s**3 * (10 - 15 * s + 6 * s**2)  # minimum jerk


def _rest() -> _Blend:
    return _Blend(-math.inf, 0.0, ("rest", None))


def _current(segments: list, t: float) -> int:
    """Index of the last-listed segment started by t (the first is always started)."""
    for i in range(len(segments) - 1, 0, -1):
        if segments[i].t0 <= t:
            return i
    return 0


def _point3(p) -> tuple[float, float, float]:
    return float(p[0]), float(p[1]), float(p[2])


class Timeline:
    """A compiled script: `posture(t, live)` gives the compact posture at time t;
    `live` the keys (`live_key`) of the live points its segments aim at (no other is read);
    `waiting_since` the start of a stand still waiting for its event (None: none is) and
    `waiting_for` that event.

    Evaluated lazily: a query finds the running segment of each channel and computes only it
    (and, while blending, the previous one), in scalar float math.
    """

    def __init__(
        self,
        actions: list[Action],
        model: HumanModel,
        start: list[float],
        robot_point=(0.0, 0.0, 1.1),
        events: tuple[float, ...] = (),
    ):
        self.model = model
        self.robot_point = _point3(robot_point)
        self.walks: list[_Walk] = [_Walk(0.0, 0.0, _point3(start), _point3(start))]
        self.heads: list[_Blend] = [_Blend(-math.inf, 0.0, ("robot", None))]
        self.hands = {side: [_rest()] for side in SIDES}
        self._pelvis_z = model.standing_pelvis_height
        self._hold = tuple(f * model.height for f in HOLD_OUT)
        t, waits = 0.0, iter(events)
        self.waiting_since: float | None = None
        self.waiting_for = ""
        for action in actions:
            action.validate()
            t0 = t if action.at is None else action.at
            if t0 < self.walks[-1].t0:
                raise ValueError(f"Action.at: {action.at} is before an earlier action's start")
            if action.until:
                event = next(waits, None)
                if event is None:
                    self.waiting_since, self.waiting_for = t0, action.until
                    break
                t = max(t, t0, event)
                continue
            t = max(t, t0 + self._add(action, t0))
        self.end_time = t if self.waiting_since is None else math.inf
        specs = [b.spec for b in self.heads] + [b.spec for v in self.hands.values() for b in v]
        self.live = frozenset(spec[1] for spec in specs if spec[0] in LIVE_TOWARDS)

    def _add(self, a: Action, t0: float) -> float:
        """Adds the action's segment; returns its length (s)."""
        if a.kind == "stand":
            return a.duration
        if a.kind in ("walk", "leave"):
            here = self.body(t0)
            if a.kind == "walk" or a.target:
                end = _point3(a.target)
            else:
                away = math.atan2(here[1], here[0])
                end = (LEAVE_DISTANCE * math.cos(away), LEAVE_DISTANCE * math.sin(away), away)
            dyaw = abs(_wrap(end[2] - here[2]))
            distance = math.hypot(end[0] - here[0], end[1] - here[1])
            profile = _Profile(distance, a.speed, a.accel) if distance > 0.0 else None
            length = max(0.0 if profile is None else profile.time, dyaw / TURN_RATE)
            self.walks.append(_Walk(t0, length, here, end, profile))
            return length
        key = live_key(a)
        point = key if key is not None else (_point3(a.target) if a.target else None)
        if a.kind == "look":
            self.heads.append(_Blend(t0, a.duration, (a.toward, point)))
        elif a.kind == "withdraw":
            self.hands[a.side].append(_Blend(t0, a.duration, ("rest", None)))
        else:
            held_out = a.kind in ("offer", "take") and a.toward == "point" and point is None
            toward = "hold" if held_out else a.toward
            intent = {"offer": INTENT_OFFER, "take": INTENT_TAKE}.get(a.kind, INTENT_NONE)
            self.hands[a.side].append(_Blend(t0, a.duration, (toward, point), intent))
        return a.duration

    def body(self, t: float) -> tuple[float, float, float]:
        """Pelvis x, y and trunk yaw at time t."""
        return self.walks[_current(self.walks, t)].pose(t)

    def _point(self, spec, live) -> tuple:
        toward, point = spec
        if toward == "point":
            return point
        if toward in LIVE_TOWARDS and live is not None and live.get(point) is not None:
            return _point3(live[point])
        return self.robot_point

    def _head_angles(self, spec, pelvis, yaw, live) -> tuple[float, float]:
        if spec[0] == "away":  # the robot point mirrored through the head centre
            mirror = 2 * self.model.head_center(pelvis) - self.robot_point
            return self.model.look_at(pelvis, yaw, mirror)
        return self.model.look_at(pelvis, yaw, self._point(spec, live))

    def _hand_point(self, spec, side, pelvis, yaw, live):
        """Target point of a hand spec (None: at rest)."""
        if spec[0] == "rest":
            return None
        if spec[0] == "hold":
            fw, out, up = self._hold
            c, s = math.cos(yaw), math.sin(yaw)
            ox, oy = (-s, c) if side == "left" else (s, -c)
            return (pelvis[0] + fw * c + out * ox, pelvis[1] + fw * s + out * oy, up)
        return self._point(spec, live)

    def _hand(self, side, pelvis, yaw, live, t):
        """Hand target and intent of one side at time t."""
        segments = self.hands[side]
        i = _current(segments, t)
        cur = segments[i]
        new = self._hand_point(cur.spec, side, pelvis, yaw, live)
        w = cur.weight(t)
        if w >= 1.0 or i == 0:
            return new, cur.intent
        old = self._hand_point(segments[i - 1].spec, side, pelvis, yaw, live)
        if old is None or new is None:
            rest = tuple(self.model.arm(pelvis, yaw, side).hand.tolist())
            old, new = old or rest, new or rest
        return tuple(a + w * (b - a) for a, b in zip(old, new)), cur.intent

    def posture(self, t: float, live=None) -> ScriptPosture:
        x, y, yaw = self.body(t)
        pelvis = (x, y, self._pelvis_z)
        i = _current(self.heads, t)
        cur = self.heads[i]
        hy, hp = self._head_angles(cur.spec, pelvis, yaw, live)
        w = cur.weight(t)
        if w < 1.0 and i > 0:
            oy, op = self._head_angles(self.heads[i - 1].spec, pelvis, yaw, live)
            hy, hp = oy + w * _wrap(hy - oy), op + w * _wrap(hp - op)
        targets, intents = {}, {}
        for side in SIDES:
            targets[side], intents[side] = self._hand(side, pelvis, yaw, live, t)
        return ScriptPosture(pelvis, float(yaw), hy, hp, targets, intents)
