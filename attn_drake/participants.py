"""Simulated participants of the paper's Section 3.2.2 experiment: traits and a reactive policy.

A participant's *traits* are drawn once per (experiment seed, participant) by `draw_traits`
(ranges in `Traits`); a trial varies what is drawn per trial from its own seed
(`TrialDraws`: reaction times, gaze lapses, tremor phases, arrival delay). Everything is a
pure function of those seeds.

The participant does the paper's story once per trial (`step`, a state machine on what the
participant sees of the robot, the Holder's `held_by`):

    away --(the robot has placed `arrive_after_places` objects, + arrival delay)--> walk in
    at the table: the robot *presents* (holds an object) and my hand is empty
        --(reaction time)--> hold the hand out to take (intent "take")
    taking: the object is in my hand --(reaction)--> withdraw, keep it `hold_s`;
            no progress for `patience_s` --> withdraw, wait `retry_pause_s`, take again
    holding: the robot's gripper is free (it *asks*) --(reaction)--> offer it (intent "offer")
    offering: the robot has it --(reaction)--> withdraw, leave;
              no progress for `patience_s` --> withdraw, wait, offer again
    left.

Patience counts the time the robot makes no progress toward the held-out hand: from the hand
being out, and again from each time the tool came `PROGRESS_M` closer to the hand than ever
before in this attempt (a person waits for a robot that is visibly coming, not for one that
does not answer). Without the tool's position (`tool_distance` None) it counts from the hand
being out.

Reactions wait a lognormal time around `reaction_median_s` (the k-th reaction of a trial uses
the k-th draw). Gaze lapses (`gaze_lapse_rate_hz`, a Poisson process while at the table) turn
the head away for `gaze_lapse_s`. Hand tremor is smooth, low-frequency motion: a sum of three
sines (0.6, 1.0, 1.4 × `tremor_hz`) with random phases and amplitude `tremor_m` (never white
noise: the hand stays "still" for the offer model at the defaults, peak speed ≈ 2π f A).

The policy emits `human_script.Action`s with absolute `at` times (walk, look, take, offer,
withdraw, leave); the driver (`systems/participant.py`) compiles them into a `Timeline`, so
the body, head and hand motion are the scripted human's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from attn_drake.human import SIDES
from attn_drake.human_script import Action

AWAY, WALKING, AT_TABLE, TAKING, HOLDING, OFFERING, LEAVING = (
    "away", "walking", "at_table", "taking", "holding", "offering", "leaving",
)  # fmt: skip
MODES = (AWAY, WALKING, AT_TABLE, TAKING, HOLDING, OFFERING, LEAVING)
HAND_BLEND_S = 1.0  # s, a hand moving out or back (as the shipped scripts)
LOOK_BLEND_S = 0.3  # s, the head turning
REACTIONS = 64  # reaction times drawn per trial (more than a trial uses)
PROGRESS_M = 0.02  # the tool this much closer to the hand than before: the robot is coming

# Trait ranges (`draw_traits`): uniform unless said otherwise
HEIGHT_M = (1.50, 1.95)
LEFT_HANDED = 0.1  # probability
WALK_SPEED = (0.9, 1.4)  # m/s
REACTION_MEDIAN_S = 0.5  # lognormal median of the population's median
REACTION_SIGMA = 0.25  # log-space spread of a participant's median, and within a participant
PATIENCE_S = (6.0, 15.0)
RETRY_PAUSE_S = (1.0, 3.0)
GAZE_LAPSE_RATE_HZ = (0.01, 0.05)  # look-aways per second
GAZE_LAPSE_S = (0.4, 1.2)
TREMOR_M = (0.002, 0.008)
TREMOR_HZ = (0.3, 0.8)
HOLD_S = (2.0, 5.0)  # keeping the received object before giving it back
ARRIVAL_DELAY_S = (0.0, 3.0)  # per trial: after the robot's place, before walking in
STAND_JITTER_M = 0.10  # per trial: where at the table (uniform square of this half-side)


@dataclass
class Traits:
    """One participant (YAML-loadable, the `ParticipantDriver`'s fields): height (m), body
    mass (kg), `side` the handedness (the hand that takes and offers), walking speed (m/s),
    reaction time (lognormal: median s and log-space sigma), patience before withdrawing an
    unanswered offer (s) and the pause before retrying (s), gaze lapses (rate per s, length
    s), tremor (amplitude m, base frequency Hz), how long a received object is kept (s)."""

    height: float = 1.75
    body_mass: float = 75.0
    side: str = "right"
    walk_speed: float = 1.2
    reaction_median_s: float = 0.5
    reaction_sigma: float = REACTION_SIGMA
    patience_s: float = 10.0
    retry_pause_s: float = 2.0
    gaze_lapse_rate_hz: float = 0.02
    gaze_lapse_s: float = 0.8
    tremor_m: float = 0.004
    tremor_hz: float = 0.5
    hold_s: float = 3.0

    def validate(self) -> None:
        if self.side not in SIDES:
            raise ValueError(f"Traits.side: {self.side!r} is not one of {SIDES}")
        if not 0.0 < self.walk_speed <= 3.0:
            raise ValueError(f"Traits.walk_speed: must be in (0, 3] m/s, got {self.walk_speed}")
        positive = ("reaction_median_s", "patience_s", "gaze_lapse_s", "tremor_hz")
        for name in positive:
            if not getattr(self, name) > 0.0:
                raise ValueError(f"Traits.{name}: must be > 0, got {getattr(self, name)}")
        for name in ("reaction_sigma", "retry_pause_s", "gaze_lapse_rate_hz", "tremor_m",
                     "hold_s"):  # fmt: skip
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"Traits.{name}: must be >= 0, got {getattr(self, name)}")


def draw_traits(seed: int, participant: int) -> Traits:
    """Participant `participant`'s traits in the experiment of `seed` (ranges above)."""
    rng = np.random.default_rng([seed, participant, 0xA77])
    u = rng.uniform
    height = u(*HEIGHT_M)
    return Traits(
        height=round(height, 3),
        body_mass=round(22.0 * height**2 * u(0.9, 1.15), 1),  # BMI about 20-25
        side="left" if rng.random() < LEFT_HANDED else "right",
        walk_speed=round(u(*WALK_SPEED), 3),
        reaction_median_s=round(REACTION_MEDIAN_S * math.exp(REACTION_SIGMA * rng.normal()), 3),
        patience_s=round(u(*PATIENCE_S), 2),
        retry_pause_s=round(u(*RETRY_PAUSE_S), 2),
        gaze_lapse_rate_hz=round(u(*GAZE_LAPSE_RATE_HZ), 4),
        gaze_lapse_s=round(u(*GAZE_LAPSE_S), 2),
        tremor_m=round(u(*TREMOR_M), 4),
        tremor_hz=round(u(*TREMOR_HZ), 3),
        hold_s=round(u(*HOLD_S), 2),
    )


@dataclass(frozen=True)
class TrialDraws:
    """What one trial draws (`draw_trial`): reaction times (s), gaze lapse start times (s),
    tremor phases (3 sines × 3 axes, rad), the arrival delay (s), the stand offset (m)."""

    reactions: tuple
    lapses: tuple
    phases: tuple
    arrival_delay_s: float
    stand_offset: tuple


def draw_trial(traits: Traits, seed: int, horizon_s: float = 600.0) -> TrialDraws:
    """The trial of `seed`: `REACTIONS` lognormal reaction times around the participant's
    median, Poisson gaze-lapse times over `horizon_s`, tremor phases, arrival and stand."""
    rng = np.random.default_rng([seed, 0x7121])
    reactions = traits.reaction_median_s * np.exp(
        traits.reaction_sigma * rng.normal(size=REACTIONS)
    )
    lapses, t = [], 0.0
    rate = traits.gaze_lapse_rate_hz
    while rate > 0.0:
        t += rng.exponential(1.0 / rate)
        if t > horizon_s:
            break
        lapses.append(round(float(t), 3))
    return TrialDraws(
        reactions=tuple(round(float(r), 3) for r in reactions),
        lapses=tuple(lapses),
        phases=tuple(float(p) for p in rng.uniform(0.0, 2 * math.pi, 9)),
        arrival_delay_s=round(float(rng.uniform(*ARRIVAL_DELAY_S)), 3),
        stand_offset=tuple(round(float(v), 3) for v in rng.uniform(-1, 1, 2) * STAND_JITTER_M),
    )


def tremor(traits: Traits, draws: TrialDraws, t: float) -> tuple[float, float, float]:
    """The hand's tremor offset (m) at time t: smooth, zero-mean, bounded by 3 `tremor_m`."""
    out = []
    for axis in range(3):
        v = 0.0
        for k, f in enumerate((0.6, 1.0, 1.4)):
            v += math.sin(2 * math.pi * f * traits.tremor_hz * t + draws.phases[3 * axis + k])
        out.append(traits.tremor_m * v / 1.5)
    return out[0], out[1], out[2]


def lapse_weight(traits: Traits, draws: TrialDraws, t: float) -> float:
    """How far the head is turned away at t (0: at the robot, 1: away), minimum-jerk blends
    of `LOOK_BLEND_S` into and out of each lapse."""
    for start in draws.lapses:
        if start > t:
            break
        end = start + traits.gaze_lapse_s
        if t <= end + LOOK_BLEND_S:
            s = min(
                (t - start) / LOOK_BLEND_S, 1.0, max((end + LOOK_BLEND_S - t) / LOOK_BLEND_S, 0)
            )
            return s**3 * (10 - 15 * s + 6 * s**2)
    return 0.0


@dataclass(frozen=True)
class Observation:
    """What the participant sees at time t: whether the robot holds an object, the objects in
    the participant's own hands, how many times the robot has let an object go (a place or a
    handover: its holds that ended)."""

    t: float
    robot_holds: bool
    i_hold: tuple = ()
    robot_releases: int = 0
    tool_distance: float | None = None  # m, the gripper's tool point to my taking hand


@dataclass(frozen=True)
class Memory:
    """The policy's state: its mode and since when, the time a decided action will start
    (None: none pending; `pending` the mode it leads to), the reactions used, the attempts of
    the current handover, the actions emitted so far (absolute `at` times) and a log of
    (time, event) for tests and reports."""

    mode: str = AWAY
    since: float = 0.0
    pending: str | None = None
    pending_at: float | None = None
    reactions: int = 0
    attempts: int = 0
    progress_t: float = 0.0  # the last time the robot came closer to the held-out hand
    closest: float = math.inf  # the tool's closest distance to it in this attempt
    actions: tuple = ()
    log: tuple = ()


@dataclass
class Protocol:
    """Where the story happens (YAML-loadable part of the driver): start [x, y, yaw] (away),
    stand [x, y, yaw] at the table, the places the robot does before the participant comes
    (`arrive_after_places`), whether they take an object from the robot (`take`) and give
    one back (`give_back`), and where they leave to (`leave`: [] = radially away)."""

    start: list[float] = field(default_factory=lambda: [5.5, 1.5, math.pi])
    stand: list[float] = field(default_factory=lambda: [1.25, -0.15, math.pi])
    arrive_after_places: int = 1
    take: bool = True
    give_back: bool = True
    leave: list[float] = field(default_factory=list)


def _react(memory: Memory, draws: TrialDraws, t: float, to: str) -> Memory:
    r = draws.reactions[memory.reactions % len(draws.reactions)]
    return replace(memory, pending=to, pending_at=t + r, reactions=memory.reactions + 1)


def _emit(memory: Memory, *actions: Action, event: str = "") -> Memory:
    log = memory.log + ((actions[0].at, event),) if event else memory.log
    return replace(memory, actions=memory.actions + actions, log=log)


def _enter(memory: Memory, mode: str, t: float) -> Memory:
    return replace(memory, mode=mode, since=t, pending=None, pending_at=None)


def walk_time(protocol: Protocol, traits: Traits, draws: TrialDraws) -> float:
    (x0, y0, _), (x1, y1) = protocol.start, stand_point(protocol, draws)[:2]
    return math.hypot(x1 - x0, y1 - y0) / traits.walk_speed


def stand_point(protocol: Protocol, draws: TrialDraws) -> tuple[float, float, float]:
    x, y, yaw = protocol.stand
    return x + draws.stand_offset[0], y + draws.stand_offset[1], yaw


def step(
    traits: Traits, protocol: Protocol, draws: TrialDraws, memory: Memory, obs: Observation
) -> Memory:
    """The policy after observing `obs` (module docstring); pure."""
    t, m, side = obs.t, memory, traits.side
    hand_out = "take" if m.mode == TAKING else "offer"
    # 1. a decided action starts now
    if m.pending is not None and t >= m.pending_at:
        at, to = m.pending_at, m.pending
        if to == WALKING:
            target = list(stand_point(protocol, draws))
            m = _emit(m, Action(kind="walk", at=at, target=target, speed=traits.walk_speed),
                      Action(kind="look", at=at, toward="robot", duration=LOOK_BLEND_S),
                      event="walk in")  # fmt: skip
            return _enter(m, WALKING, at)
        if to in (TAKING, OFFERING):
            kind = "take" if to == TAKING else "offer"
            m = _emit(m, Action(kind=kind, at=at, side=side, duration=HAND_BLEND_S), event=kind)
            m = replace(m, attempts=m.attempts + 1, progress_t=at + HAND_BLEND_S,
                        closest=math.inf)  # fmt: skip
            return _enter(m, to, at)
        if to in ("retry_take", "retry_offer"):  # the pause after a withdraw ended
            return _enter(m, AT_TABLE if to == "retry_take" else HOLDING, at)
        if to == HOLDING:  # got it: hand back in
            m = _emit(m, Action(kind="withdraw", at=at, side=side, duration=HAND_BLEND_S),
                      event="withdraw with the object")  # fmt: skip
            return _enter(replace(m, attempts=0), HOLDING, at)
        if to == LEAVING:
            m = _emit(m, Action(kind="withdraw", at=at, side=side, duration=HAND_BLEND_S),
                      Action(kind="leave", at=at + HAND_BLEND_S, speed=traits.walk_speed,
                             target=list(protocol.leave)),
                      event="withdraw and leave")  # fmt: skip
            return _enter(m, LEAVING, at)
    if m.pending is not None:
        return m
    # 2. what the participant sees decides the next action (after a reaction time)
    if m.mode == AWAY and obs.robot_releases >= protocol.arrive_after_places:
        return replace(m, pending=WALKING, pending_at=t + draws.arrival_delay_s)
    if m.mode == WALKING and t >= m.since + walk_time(protocol, traits, draws):
        m = _enter(m, AT_TABLE, t)
    if m.mode == AT_TABLE:
        if obs.i_hold and protocol.give_back:
            return _enter(m, HOLDING, t)
        if protocol.take and obs.robot_holds and not obs.i_hold:
            return _react(m, draws, t, TAKING)  # the robot presents an object
        if not protocol.take and not protocol.give_back:
            return _react(m, draws, t, LEAVING)
        return m
    if m.mode in (TAKING, OFFERING):
        done = bool(obs.i_hold) if m.mode == TAKING else not obs.i_hold
        if done:
            after = HOLDING if m.mode == TAKING and protocol.give_back else LEAVING
            m = replace(m, log=m.log + ((t, f"{hand_out} done"),))
            return _react(m, draws, t, after)
        d = obs.tool_distance
        if d is not None and d < m.closest - PROGRESS_M:  # the robot is coming
            m = replace(m, closest=d, progress_t=max(t, m.progress_t))
        if t >= m.progress_t + traits.patience_s:  # patience ran out
            m = _emit(m, Action(kind="withdraw", at=t, side=side, duration=HAND_BLEND_S),
                      event=f"patience: withdraw the {hand_out}")  # fmt: skip
            again = "retry_take" if m.mode == TAKING else "retry_offer"
            pause = t + HAND_BLEND_S + traits.retry_pause_s
            return replace(m, pending=again, pending_at=pause, since=t)
        return m
    if m.mode == HOLDING:
        if not obs.i_hold:  # dropped or taken meanwhile: nothing to give back
            return _react(m, draws, t, LEAVING)
        if t >= m.since + traits.hold_s and not obs.robot_holds:
            return _react(m, draws, t, OFFERING)  # the robot's gripper is free: it asks
    return m


@dataclass
class ParticipantDriver:
    """A simulated participant as a human driver (`driver: !ParticipantDriver`): `traits`
    (the human's `height` and `body_mass` should be the traits', as `sims/experiment.py`
    writes them), the story's `protocol` and where "look robot" looks (`robot_point`); the
    trial's draws (`draw_trial`) are seeded from the run's generator."""

    traits: Traits = field(default_factory=Traits)
    protocol: Protocol = field(default_factory=Protocol)
    robot_point: list[float] = field(default_factory=lambda: [0.0, 0.0, 1.1])

    def validate(self) -> None:
        self.traits.validate()
        for name, value, sizes in (("protocol.start", self.protocol.start, (3,)),
                                   ("protocol.stand", self.protocol.stand, (3,)),
                                   ("protocol.leave", self.protocol.leave, (0, 3)),
                                   ("robot_point", self.robot_point, (3,))):  # fmt: skip
            if len(value) not in sizes:
                raise ValueError(f"ParticipantDriver.{name}: expected {sizes} numbers, got {value}")
        if self.protocol.arrive_after_places < 0:
            raise ValueError("ParticipantDriver.protocol.arrive_after_places: must be >= 0")
