"""Scripted human: a timeline of actions evaluated into a compact posture at time t.

Actions run one after the other: an action starts when all earlier ones have ended, or at
its `at` time if given (so it can overlap a running one, e.g. a reach while walking). Each
action acts on one channel: the body (walk, leave, stand), the head (look) or one hand
(reach, offer, take, withdraw). Decisions:

- A walk goes straight at `speed` and turns the trunk yaw linearly to the target yaw over the
  walk (turning on the spot at `TURN_RATE` if it does not move). `leave` walks radially away
  from the robot base to `LEAVE_DISTANCE` from it and faces away.
- Head and hand changes blend from the previous target to the new one over `duration` with a
  minimum-jerk profile; both ends are evaluated at the current time, so a moving target
  (the robot's tool, a walking body's rest hand) is tracked. The posture is thus a pure
  function of (t, tool position).
- "look away" aims the gaze at the point mirrored through the eye from the robot (the head
  then stops at its yaw limit). With no tool position known, "tool" targets fall back to the
  robot point.
- offer and take toward "point" without a target hold the hand out in front of the trunk at
  `HOLD_OUT` (forward, outward, height as fractions of H), intents "offer" / "take"; with a
  target (or toward "tool") the hand goes there. reach has intent "none"; withdraw returns to rest.
"""

from dataclasses import dataclass, field

import numpy as np

from attn_drake.human import INTENT_NONE, INTENT_OFFER, INTENT_TAKE, SIDES, HumanModel

KINDS = ("walk", "stand", "look", "reach", "offer", "take", "withdraw", "leave")
BODY_KINDS, HAND_KINDS = ("walk", "stand", "leave"), ("reach", "offer", "take", "withdraw")
TOWARDS = ("point", "robot", "tool", "away")
TURN_RATE = np.pi / 2  # rad/s, turning on the spot
LEAVE_DISTANCE = 5.5  # m from the robot base: outside the 5 m interaction workspace
HOLD_OUT = (0.25, 0.08, 0.66)  # hand held out: forward, outward, height (fractions of H)


@dataclass
class Action:
    """One step of a human script (YAML-loadable).

    kind: one of `KINDS`. at: start time (s), None = when the previous action ends.
    duration: stand time, or the blend time of a look / hand action (s). target: walk/leave
    [x, y, yaw]; look/reach/take a point [x, y, z]. toward: look/reach/take target kind,
    one of `TOWARDS`. side: hand. speed: walking speed (m/s).
    """

    kind: str = "stand"
    at: float | None = None
    duration: float = 1.0
    target: list[float] = field(default_factory=list)
    toward: str = "point"
    side: str = "right"
    speed: float = 1.0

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
        if not self.speed > 0.0:
            raise ValueError(f"Action.speed: must be > 0, got {self.speed}")
        expected = {"walk": (3,), "leave": (0, 3), "stand": (0,), "withdraw": (0,)}
        sizes = expected.get(self.kind, (0, 3))
        if len(self.target) not in sizes:
            raise ValueError(
                f"Action.target: {self.kind} takes {' or '.join(map(str, sizes))} numbers, "
                f"got {self.target}"
            )
        if self.kind in ("look", "reach") and self.toward == "point" and not self.target:
            raise ValueError(f"Action.target: {self.kind} toward 'point' needs [x, y, z]")


@dataclass(frozen=True)
class ScriptPosture:
    """Compact posture: the input of `HumanModel.state`."""

    pelvis: np.ndarray
    yaw: float
    head_yaw: float
    head_pitch: float
    hand_targets: dict
    intents: dict


@dataclass(frozen=True)
class _Walk:
    t0: float
    length: float
    start: np.ndarray  # x, y, yaw
    end: np.ndarray

    def pose(self, t: float) -> np.ndarray:
        s = 1.0 if self.length <= 0.0 else float(np.clip((t - self.t0) / self.length, 0, 1))
        dyaw = (self.end[2] - self.start[2] + np.pi) % (2 * np.pi) - np.pi
        xy = self.start[:2] + s * (self.end[:2] - self.start[:2])
        return np.array([xy[0], xy[1], self.start[2] + s * dyaw])


@dataclass(frozen=True)
class _Blend:
    """A head or hand channel switching to `spec` at t0 over `duration`."""

    t0: float
    duration: float
    spec: tuple  # (toward, point or None)
    intent: str = INTENT_NONE

    def weight(self, t: float) -> float:
        if self.duration <= 0.0:
            return 1.0
        s = float(np.clip((t - self.t0) / self.duration, 0.0, 1.0))
        return s**3 * (10 - 15 * s + 6 * s**2)  # minimum jerk


def _rest() -> _Blend:
    return _Blend(-np.inf, 0.0, ("rest", None))


class Timeline:
    """A compiled script: `posture(t, tool)` gives the compact posture at time t."""

    def __init__(
        self,
        actions: list[Action],
        model: HumanModel,
        start: list[float],
        robot_point=(0.0, 0.0, 1.1),
    ):
        self.model = model
        self.robot_point = np.asarray(robot_point, float)
        self.walks: list[_Walk] = [_Walk(0.0, 0.0, np.asarray(start, float), np.asarray(start))]
        self.heads: list[_Blend] = [_Blend(-np.inf, 0.0, ("robot", None))]
        self.hands = {side: [_rest()] for side in SIDES}
        t = 0.0
        for action in actions:
            action.validate()
            t0 = t if action.at is None else action.at
            if t0 < self.walks[-1].t0:
                raise ValueError(f"Action.at: {action.at} is before an earlier action's start")
            t = max(t, t0 + self._add(action, t0))
        self.end_time = t

    def _add(self, a: Action, t0: float) -> float:
        """Adds the action's segment; returns its length (s)."""
        if a.kind == "stand":
            return a.duration
        if a.kind in ("walk", "leave"):
            here = self.body(t0)
            if a.kind == "walk" or a.target:
                end = np.asarray(a.target, float)
            else:
                away = np.arctan2(here[1], here[0])
                end = np.array([*(LEAVE_DISTANCE * np.array([np.cos(away), np.sin(away)])), away])
            dyaw = abs((end[2] - here[2] + np.pi) % (2 * np.pi) - np.pi)
            length = max(np.linalg.norm(end[:2] - here[:2]) / a.speed, dyaw / TURN_RATE)
            self.walks.append(_Walk(t0, length, here, end))
            return length
        point = np.asarray(a.target, float) if a.target else None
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

    def body(self, t: float) -> np.ndarray:
        """Pelvis x, y and trunk yaw at time t."""
        walk = [w for w in self.walks if w.t0 <= t][-1]
        return walk.pose(t)

    def _point(self, spec, tool) -> np.ndarray:
        toward, point = spec
        if toward == "point":
            return point
        if toward == "tool" and tool is not None:
            return np.asarray(tool, float)
        return self.robot_point

    def _head_angles(self, spec, pelvis, yaw, tool) -> np.ndarray:
        m = self.model
        if spec[0] == "away":
            eye = m.head_center(pelvis)
            return np.array(m.look_at(pelvis, yaw, 2 * eye - self.robot_point))
        return np.array(m.look_at(pelvis, yaw, self._point(spec, tool)))

    def _hand_point(self, spec, side, pelvis, yaw, tool):
        """Target point of a hand spec (None: at rest)."""
        if spec[0] == "rest":
            return None
        if spec[0] == "hold":
            f, u, o = self.model.trunk_axes(yaw, side)
            fw, out, up = np.array(HOLD_OUT) * self.model.height
            return np.array([pelvis[0], pelvis[1], 0.0]) + fw * f + out * o + up * u
        return self._point(spec, tool)

    def posture(self, t: float, tool=None) -> ScriptPosture:
        x, y, yaw = self.body(t)
        pelvis = np.array([x, y, self.model.standing_pelvis_height])

        def blended(segments, value, combine):
            i = max(k for k, s in enumerate(segments) if s.t0 <= t)
            cur = segments[i]
            new = value(cur.spec)
            w = cur.weight(t)
            if w >= 1.0 or i == 0:
                return new, cur.intent
            return combine(value(segments[i - 1].spec), new, w), cur.intent

        head, _ = blended(
            self.heads,
            lambda spec: self._head_angles(spec, pelvis, yaw, tool),
            lambda a, b, w: a + w * ((b - a + np.pi) % (2 * np.pi) - np.pi),
        )
        targets, intents = {}, {}
        for side in SIDES:

            def rest_or(p, side=side):
                return self.model.arm(pelvis, yaw, side).hand if p is None else p

            targets[side], intents[side] = blended(
                self.hands[side],
                lambda spec, side=side: self._hand_point(spec, side, pelvis, yaw, tool),
                lambda a, b, w, r=rest_or: r(a) + w * (r(b) - r(a)),
            )
        return ScriptPosture(pelvis, float(yaw), float(head[0]), float(head[1]), targets, intents)
