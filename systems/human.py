"""The kinematic human in the diagram: drivers, the tracker (the paper's Kinect) and geometry.

A scenario picks one driver per human with a YAML tag (`!ScriptedDriver`, `!MocapDriver`,
`!InteractiveDriver`, `!ParticipantDriver`: `systems/participant.py`); `add_human` adds driver,
tracker and geometry and returns the ports.
Every driver's abstract state is the ground-truth `HumanState` at the *end* of the current
10 ms step (the update at t computes the posture at t + 10 ms), so after simulating to T the
state is the posture at T. Velocities are finite differences over one step of the noise-free
posture. Randomness is a pure function of (random_seed, cycle index), so runs are repeatable
without an RNG in the context.
"""

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.common.yaml import yaml_load
from pydrake.geometry import (
    Capsule,
    CollisionFilterDeclaration,
    FramePoseVector,
    GeometryFrame,
    GeometryInstance,
    GeometrySet,
    MakePhongIllustrationProperties,
    ProximityProperties,
    Sphere,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import LeafSystem

from attn_drake.geometry import HUMAN_CAPSULES, HUMAN_RADIUS_FRACTIONS, HUMAN_SPHERES
from attn_drake.holding import ROBOT
from attn_drake.human import INTENT_NONE, INTENT_OFFER, INTENT_TAKE, SIDES, HumanModel, HumanState
from attn_drake.human_script import HOLD_OUT, Action, Timeline, live_keys
from attn_drake.immutable import Immutable
from attn_drake.mocap import (
    DEFAULT_CSV,
    MocapReplay,
    MocapTrack,
    default_data_dir,
    read_recording,
)
from attn_drake.mocap import PLACEMENTS as MOCAP_PLACEMENTS
from attn_drake.mocap import ROLES as MOCAP_ROLES
from attn_drake.mocap import UNITS as MOCAP_UNITS
from attn_drake.mocap import UP as MOCAP_UP
from attn_drake.mocap_joints import MocapError, normalize_map
from attn_drake.participants import ParticipantDriver
from attn_drake.sensor_view import SensorView, at_range_edge, in_view

PERIOD = 0.01


def _check_pose(name: str, value: list[float], size: int = 3) -> None:
    if len(value) != size:
        raise ValueError(f"{name}: expected {size} numbers, got {value}")


@dataclass
class ScriptedDriver:
    """A timeline of `Action`s. start: [x, y, yaw]; noise_std (m): seeded Gaussian noise on
    the pelvis (x, y) and hand targets; robot_point: where "look robot" looks."""

    start: list[float] = field(default_factory=lambda: [1.9, 0.0, np.pi])
    actions: list[Action] = field(default_factory=list)
    noise_std: float = 0.0
    robot_point: list[float] = field(default_factory=lambda: [0.0, 0.0, 1.1])

    def validate(self) -> None:
        _check_pose("ScriptedDriver.start", self.start)
        _check_pose("ScriptedDriver.robot_point", self.robot_point)
        if not self.noise_std >= 0.0:
            raise ValueError(f"ScriptedDriver.noise_std: must be >= 0, got {self.noise_std}")
        last = None  # (index, at) of the last action with an `at`
        for k, action in enumerate(self.actions):
            action.validate()
            if action.at is None:
                continue
            if last is not None and action.at < last[1]:
                raise ValueError(
                    f"ScriptedDriver.actions.{k}.at: {action.at} s is before the at: {last[1]} s "
                    f"of action {last[0]}; actions run in list order, so `at` times must not "
                    "decrease"
                )
            last = (k, action.at)


@dataclass
class MocapDriver:
    """Replays a recording (docs/mocap.md).

    File: `csv` (a joint-position CSV; the KTH handover CSV is one), `bvh` or `c3d` (markers; none:
    the shipped KTH sample); `person`: the CSV column prefix or C3D subject of a file of several
    people ("" for none or the only one); `role`: giver | taker | passerby (the intent of a held-out
    right hand: offer, take, none); `joint_map`: auto | kth | cmu | asf | plugingait (C3D markers) |
    a .yaml map; `units`: auto | m | cm | mm | in | cmu; `up`: the file's up axis ("" = z for CSV
    and C3D, y for BVH); `fps` > 0 overrides the file's frame time or time column.
    Placement: `xyz`, `yaw` of the recording frame (`placement: recording`, rotation about z
    first) or of the pelvis's floor point and facing at the clip's start (`placement: root`).
    Clip: recording time [`start_s`, `end_s`] (None: the end) at `time_scale` recorded
    seconds per simulated second; pause at `hold_at_s` for `hold_for_s` (None: for ever);
    `hold_until: handover`: the pause (by default at the clip's hold segment, where the right
    hand is first held out and still) ends as soon as an object changes hands between this
    human and anyone, `hold_for_s` being the patience; then `loop` (root motion carried
    forward), else hold the last frame. `height`: 0 = measured from the recording (the human's
    `height` is not used)."""

    csv: str = ""
    bvh: str = ""
    c3d: str = ""
    person: str = ""
    role: str = "passerby"
    joint_map: str = "auto"
    units: str = "auto"
    up: str = ""
    fps: float = 0.0
    placement: str = "recording"
    xyz: list[float] = field(default_factory=lambda: [0.82, -0.16, 0.0])
    yaw: float = np.pi  # with xyz: the KTH giver's hip starts at (1.40, 0.00), facing the robot
    start_s: float = 0.0
    end_s: float | None = None
    hold_at_s: float | None = None
    hold_for_s: float | None = None
    hold_until: str = ""
    time_scale: float = 1.0
    loop: bool = False
    height: float = 0.0

    def validate(self) -> None:
        """Field ranges, then the recording itself (read once, cached): a bad file or clip is a
        ValueError `MocapDriver.<field>: <file>: ...`."""
        _check_pose("MocapDriver.xyz", self.xyz)
        if sum(map(bool, (self.csv, self.bvh, self.c3d))) > 1:
            raise ValueError("MocapDriver.bvh: give one recording, csv:, bvh: or c3d:")
        if self.role not in MOCAP_ROLES:
            raise ValueError(f"MocapDriver.role: {self.role!r} is not one of {MOCAP_ROLES}")
        if self.placement not in MOCAP_PLACEMENTS:
            raise ValueError(
                f"MocapDriver.placement: {self.placement!r} is not one of {MOCAP_PLACEMENTS}"
            )
        if self.up not in ("", *MOCAP_UP):
            raise ValueError(f"MocapDriver.up: {self.up!r} is not one of {', '.join(MOCAP_UP)}")
        if self.units not in ("auto", *MOCAP_UNITS):
            raise ValueError(
                f"MocapDriver.units: {self.units!r} is not auto or one of {', '.join(MOCAP_UNITS)}"
            )
        for name in ("fps", "start_s"):
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"MocapDriver.{name}: must be >= 0, got {getattr(self, name)}")
        if not self.time_scale > 0.0:
            raise ValueError(f"MocapDriver.time_scale: must be > 0, got {self.time_scale}")
        if self.height and not 0.5 < self.height < 2.5:
            raise ValueError(f"MocapDriver.height: 0 or in (0.5, 2.5) m, got {self.height}")
        self.replay()

    def path(self) -> str:
        return self.bvh or self.c3d or self.csv or str(default_data_dir() / DEFAULT_CSV)

    def track(self) -> MocapTrack:
        """The recording (cached); a bad one is a ValueError `MocapDriver.<field>: ...`."""
        joint_map, key = self.joint_map, None
        try:
            if joint_map.endswith((".yaml", ".yml")):
                key = _map_key(joint_map)
                joint_map = normalize_map(yaml_load(filename=self.joint_map), self.joint_map)
            kind = "bvh" if self.bvh else "c3d" if self.c3d else "csv"
            return read_recording(
                self.path(), kind, self.person, joint_map, self.units, self.up, self.fps, key
            )
        except MocapError as error:
            raise ValueError(f"MocapDriver.{error.field}: {error}") from None
        except (OSError, RuntimeError, ValueError) as error:  # the YAML map
            raise ValueError(f"MocapDriver.joint_map: {self.joint_map}: {error}") from None

    def replay(self) -> MocapReplay:
        """The placed, clipped replay of `track()`."""
        track = self.track()
        try:
            return MocapReplay(
                track,
                self.xyz,
                self.yaw,
                self.time_scale,
                self.loop,
                self.start_s,
                end_s=self.end_s,
                hold_at_s=self.hold_at_s,
                hold_for_s=self.hold_for_s,
                placement=self.placement,
                role=self.role,
                hold_until=self.hold_until,
            )
        except MocapError as error:
            raise ValueError(f"MocapDriver.{error.field}: {error}") from None


def _map_key(path: str):
    """A cache key of a YAML map file: its path, size and time (a missing one: read to fail)."""
    p = Path(path)
    if not p.is_file():
        raise MocapError("joint_map", f"{path}: no such joint map file")
    stat = p.stat()
    return (str(p.resolve()), stat.st_mtime_ns, stat.st_size)


@dataclass
class InteractiveDriver:
    """A person plays the human from Meshcat (keys: `KEY_HELP`). H is the one handover key:
    it holds out the right hand, asking for the robot's object if the hand is empty, offering
    the object it holds otherwise; H again withdraws it. W/S/A/D step the walk target by
    `step` (forward/back/left/right), Q/E turn it by `turn_step` (deg), G toggles the gaze
    between the robot and away; the sliders place the held-out hand (trunk frame, fractions
    of H). The body walks to the target at `speed`, turning at `turn_rate` (deg/s); the hand
    moves at most `hand_speed` (m/s) toward where it is sent. With `frame_camera`, the
    browser's camera starts behind the human's right shoulder, looking toward the robot."""

    start: list[float] = field(default_factory=lambda: [1.9, 0.0, np.pi])
    step: float = 0.25
    turn_step: float = 15.0
    speed: float = 1.0
    turn_rate: float = 90.0
    hand_speed: float = 0.8
    robot_point: list[float] = field(default_factory=lambda: [0.0, 0.0, 1.1])
    frame_camera: bool = True

    def validate(self) -> None:
        _check_pose("InteractiveDriver.start", self.start)
        for name in ("step", "turn_step", "speed", "turn_rate", "hand_speed"):
            if not getattr(self, name) > 0.0:
                raise ValueError(
                    f"InteractiveDriver.{name}: must be > 0, got {getattr(self, name)}"
                )


@dataclass
class TrackingConfig:
    """The perception of a human. noise_std (m) on every point, gaze_noise_std (rad);
    latency_cycles of delay beyond the one cycle every 10 ms system adds; dropout_probability
    per cycle and dropout_intervals as flat [start, end, start, end, ...] pairs (s);
    sensor: the field of view and range (`SensorView`; default: sees everywhere). The human
    is tracked while their pelvis or head is in view (a skeleton tracker locks on to a
    visible torso or face, so a person half behind the view's edge, or whose legs the table
    hides, is still seen); otherwise, e.g. arriving from behind the robot, lost
    (`tracked=False`). Velocities pass unchanged."""

    noise_std: float = 0.0
    gaze_noise_std: float = 0.0
    latency_cycles: int = 0
    dropout_probability: float = 0.0
    dropout_intervals: list[float] = field(default_factory=list)
    sensor: SensorView = field(default_factory=SensorView)

    def validate(self) -> None:
        for name in ("noise_std", "gaze_noise_std"):
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"TrackingConfig.{name}: must be >= 0, got {getattr(self, name)}")
        if self.latency_cycles < 0:
            raise ValueError(
                f"TrackingConfig.latency_cycles: must be >= 0, got {self.latency_cycles}"
            )
        p = self.dropout_probability
        if not 0.0 <= p <= 1.0:
            raise ValueError(f"TrackingConfig.dropout_probability: must be in [0, 1], got {p}")
        pairs = self.dropout_intervals
        if len(pairs) % 2 or any(a > b for a, b in zip(pairs[::2], pairs[1::2])):
            raise ValueError(
                f"TrackingConfig.dropout_intervals: need [start, end] pairs, got {pairs}"
            )
        self.sensor.validate("TrackingConfig.sensor")


@dataclass
class HumanConfig:
    """One human. holding: object in the right hand at start (None: empty-handed)."""

    name: str = "human"
    height: float = 1.75
    body_mass: float = 75.0
    driver: ScriptedDriver | MocapDriver | InteractiveDriver | ParticipantDriver = field(
        default_factory=ScriptedDriver
    )
    tracking: TrackingConfig = field(default_factory=TrackingConfig)
    holding: str | None = None
    shirt_rgba: list[float] = field(default_factory=lambda: [0.2, 0.35, 0.7, 1.0])

    def validate(self) -> None:
        if not self.name:
            raise ValueError("HumanConfig.name: must not be empty")
        if not 0.5 < self.height < 2.5:
            raise ValueError(f"HumanConfig.height: must be in (0.5, 2.5) m, got {self.height}")
        if not self.body_mass > 0.0:
            raise ValueError(f"HumanConfig.body_mass: must be > 0, got {self.body_mass}")
        _check_pose("HumanConfig.shirt_rgba", self.shirt_rgba, 4)
        if self.holding is not None and not self.holding:
            raise ValueError("HumanConfig.holding: an object name, or null for empty-handed")
        self.driver.validate()
        self.tracking.validate()
        if isinstance(self.driver, ScriptedDriver):  # compiles as it will run (events at once)
            d = self.driver
            model = HumanModel(self.height, self.body_mass)
            try:
                Timeline(d.actions, model, d.start, d.robot_point, (0.0,) * len(d.actions))
            except ValueError as error:
                raise ValueError(f"HumanConfig.driver: the script does not run: {error}") from None


def _noise(seed: int, cycle: int, stream: int) -> np.random.Generator:
    """A generator that is a pure function of its arguments: Philox keyed by the seed, its
    counter set by (cycle, stream); far cheaper to make than a SeedSequence-seeded one."""
    return np.random.Generator(np.random.Philox(key=seed % 2**64, counter=[0, cycle, stream, 0]))


@dataclass(frozen=True)
class _DriverState(Immutable):
    """A driver's abstract state: shared, not deep-copied, on every update (see Immutable)."""

    clean: HumanState  # noise-free, for the velocities
    output: HumanState
    extra: Immutable | None = None  # the driver's own, e.g. the interactive controls


@dataclass(frozen=True)
class _TrackerState(Immutable):
    buffer: tuple  # of HumanState, oldest first
    perceived: HumanState


class _HumanDriver(LeafSystem):
    """Base: abstract state (noise-free state, output state, driver extra), output
    `human_state`; subclasses give `_next(context, clean, extra) -> (clean, output, extra)`."""

    def __init__(self, initial: HumanState, extra=None):
        super().__init__()
        value = _DriverState(initial, initial, extra)
        self._state_index = self.DeclareAbstractState(AbstractValue.Make(value))
        self.DeclareAbstractOutputPort(
            "human_state",
            lambda: AbstractValue.Make(initial),
            self._calc_state,
            prerequisites_of_calc={self.abstract_state_ticket(self._state_index)},
        )
        self.DeclarePeriodicUnrestrictedUpdateEvent(PERIOD, 0.0, self._update)

    def _calc_state(self, context, output):
        output.set_value(context.get_abstract_state(self._state_index).get_value().output)

    def _update(self, context, state):
        s = context.get_abstract_state(self._state_index).get_value()
        clean, output, extra = self._next(context, s.clean, s.extra)
        if clean is s.clean and output is s.output and extra is s.extra:
            return  # a still human: the state stays the same object
        value = _DriverState(clean, output, extra)
        state.get_mutable_abstract_state(self._state_index).set_value(value)


@dataclass(frozen=True)
class _Posture(Immutable):
    """The scripted driver's extra state: the compact posture its clean state was made from,
    the time of that posture and whether that state is at rest (`_at_rest`); the script's
    event times and, while a stand waits for a handover, what the human held when it began."""

    posture: object  # ScriptPosture | None (noisy: not kept)
    t: float
    at_rest: bool
    events: tuple = ()  # times of the script's `until` events so far
    holds: tuple | None = None  # objects this human held when the current wait began


def _at_rest(h: HumanState) -> bool:
    """Whether the pelvis and both hands have zero velocity."""
    return not h.velocity.any() and not any(v.any() for v in h.hand_velocities.values())


def live_port_name(key: str) -> str:
    """The scripted driver's input port of a live point (`human_script.live_key`):
    tool_position, elbow_position, object_position_<object>."""
    if key.startswith("object:"):
        return "object_position_" + key.removeprefix("object:")
    return f"{key}_position"


class ScriptedHuman(_HumanDriver):
    """Plays a `ScriptedDriver` timeline. `tool_position` is read only if a script action
    targets the tool; `elbow_position` (the LWR elbow) and `object_position_<object>` (one
    per object an action names with toward "object") exist only if an action aims there;
    `held_by` (the Holder's) only if a `stand` waits for an event: for `until: handover`, an
    object that changed hands between this human and anyone since the wait began ends it;
    for `until: robot_holds`, the robot holding an object.

    Without noise, a still human keeps its state object: at rest, with the same compact
    posture as the one its state was made from (or no walk or blend of the timeline started
    or running since then, so the posture is not even computed), `HumanModel.state` would
    make an equal state (zero finite-difference velocities); downstream systems recognise
    the same object cheaply.

    .. pydrake_system::

        name: ScriptedHuman
        input_ports:
        - tool_position (optional)
        - elbow_position (only if an action aims at the elbow)
        - object_position_<object> (one per object an action aims at)
        - held_by (only if the script waits for an event)
        output_ports:
        - human_state
    """

    def __init__(self, name: str, model: HumanModel, config: ScriptedDriver, random_seed=0):
        config.validate()
        self._name, self._model, self._config, self._seed = name, model, config, random_seed
        self._plans: dict[tuple, tuple[Timeline, list]] = {}
        timeline, _ = self._plan(())
        super().__init__(self._posture_state(timeline.posture(0.0)))
        # Live points the timeline aims at, by `live_key`: the tool's port always exists.
        self._live = {"tool": self.DeclareVectorInputPort("tool_position", 3)}
        for key in live_keys(config.actions):
            if key != "tool":
                self._live[key] = self.DeclareVectorInputPort(live_port_name(key), 3)
        self._held = None
        if any(a.until for a in config.actions):
            self._held = self.DeclareAbstractInputPort("held_by", AbstractValue.Make({}))

    def _plan(self, events: tuple) -> tuple[Timeline, list]:
        """The timeline compiled with `events` and its busy intervals (memoised: a pure
        function of the event times)."""
        if events not in self._plans:
            c = self._config
            tl = Timeline(c.actions, self._model, c.start, c.robot_point, events)
            blends = [*tl.heads, *(b for side in tl.hands.values() for b in side)]
            busy = [(w.t0, w.t0 + w.length) for w in tl.walks]
            busy += [(b.t0, b.t0 + b.duration) for b in blends]
            self._plans[events] = (tl, busy)
        return self._plans[events]

    def _holds(self, context) -> tuple:
        """The objects this human holds, by the `held_by` input."""
        held_by = self._held.Eval(context) or {}
        return tuple(
            sorted(o for o, who in held_by.items() if (who or "").startswith(f"{self._name}/"))
        )

    def _events(self, context, t: float, extra) -> tuple[tuple, tuple | None]:
        """The event times and wait snapshot after this cycle: an object that changed hands
        between this human and anyone since the current wait began ends a `handover` wait
        at `t`; the robot holding an object ends a `robot_holds` wait."""
        events, holds = (extra.events, extra.holds) if extra is not None else ((), None)
        timeline, _ = self._plan(events)
        if self._held is None or timeline.waiting_since is None or t < timeline.waiting_since:
            return events, holds
        if timeline.waiting_for == "robot_holds":
            held_by = self._held.Eval(context) or {}
            return ((*events, t), None) if ROBOT in held_by.values() else (events, holds)
        now = self._holds(context)
        if holds is None:
            return events, now
        if now != holds:
            return (*events, t), None
        return events, holds

    def _posture_state(self, p, rng=None, **velocities):
        pelvis, targets = p.pelvis, p.hand_targets
        if rng is not None:
            n = (self._config.noise_std * rng.standard_normal(8)).tolist()
            pelvis = (pelvis[0] + n[0], pelvis[1] + n[1], pelvis[2])
            targets = {
                side: None if v is None else (v[0] + n[k], v[1] + n[k + 1], v[2] + n[k + 2])
                for (side, v), k in zip(targets.items(), (2, 5))
            }
        return self._model.state(
            self._name, pelvis, p.yaw, p.head_yaw, p.head_pitch, targets, p.intents, **velocities
        )

    @staticmethod
    def _quiet(timeline: Timeline, busy: list, a: float, b: float) -> bool:
        """Whether the posture is the same at every time of [a, b]: no segment (walk, head or
        hand blend) starts or runs in it and no target follows a live point."""
        if timeline.live:
            return False
        return not any(start <= b and a <= end for start, end in busy)

    def _next(self, context, clean, extra):
        t = context.get_time() + PERIOD
        events, holds = self._events(context, t, extra)
        timeline, busy = self._plan(events)
        same = extra is not None and (events, holds) == (extra.events, extra.holds)
        still = self._config.noise_std == 0.0 and same and extra.at_rest
        if still and self._quiet(timeline, busy, extra.t, t):
            return clean, clean, extra  # the state it would compute equals `clean`
        live = {}
        for key in timeline.live:
            port = self._live[key]
            if port.HasValue(context):
                live[key] = port.Eval(context)
        posture = timeline.posture(t, live)
        if self._config.noise_std == 0.0:
            if still and extra.posture == posture:
                return clean, clean, extra
            new_clean = self._posture_state(posture, previous=clean, dt=PERIOD)
            return new_clean, new_clean, _Posture(posture, t, _at_rest(new_clean), events, holds)
        new_clean = self._posture_state(posture, previous=clean, dt=PERIOD)
        rng = _noise(self._seed, round(t / PERIOD), 0)
        noisy = self._posture_state(
            posture,
            rng,
            velocity=new_clean.velocity,
            hand_velocities=new_clean.hand_velocities,
        )
        return new_clean, noisy, _Posture(None, t, False, events, holds)


@dataclass(frozen=True)
class _MocapHold(Immutable):
    """A reactive replay's extra state: what the human held when its hold began, and the
    simulation time the handover ended the hold (None: not yet)."""

    holds: tuple
    released: float | None = None


class MocapHuman(_HumanDriver):
    """Replays recorded motion (`MocapDriver`). With `hold_until: handover` it reads the
    Holder's `held_by`, as a scripted `stand until: handover` does: an object that changed
    hands between this human and anyone since the hold began ends the hold, and the clip
    plays on from the held frame (a change after the patience ran out changes nothing).

    .. pydrake_system::

        name: MocapHuman
        input_ports:
        - held_by (only with hold_until)
        output_ports:
        - human_state
    """

    def __init__(self, name: str, height: float, config: MocapDriver):
        config.validate()
        self._replay = config.replay()
        self._name = name
        self._height = config.height or self._replay.track.height
        initial = self._replay.state(name, 0.0, self._height)
        super().__init__(initial)
        self._held = None
        if config.hold_until:
            self._held = self.DeclareAbstractInputPort("held_by", AbstractValue.Make({}))

    def _hold(self, context, t: float, extra: _MocapHold | None) -> _MocapHold | None:
        """The hold state after this cycle (the class docstring)."""
        start = self._replay.hold_start
        if self._held is None or t < start or t >= start + self._replay.hold_for_s:
            return extra
        if extra is not None and extra.released is not None:
            return extra
        held_by = self._held.Eval(context) or {}
        prefix = f"{self._name}/"
        now = tuple(sorted(o for o, who in held_by.items() if (who or "").startswith(prefix)))
        if extra is None:
            return _MocapHold(now)
        return extra if now == extra.holds else _MocapHold(extra.holds, t)

    def _next(self, context, clean, extra):
        t = context.get_time() + PERIOD
        extra = self._hold(context, t, extra)
        hold_for = None
        if extra is not None and extra.released is not None:
            hold_for = extra.released - self._replay.hold_start
        new = self._replay.state(self._name, t, self._height, hold_for)
        return new, new, extra


@dataclass(frozen=True)
class _Controls(Immutable):
    """Interactive driver's commanded values and the button clicks already consumed."""

    target: tuple  # x, y, yaw
    pose: tuple  # x, y, yaw now
    gaze_robot: bool = True
    hand_out: bool = False
    take: bool = False  # the held-out hand asks for an object (else offers the one it holds)
    hand: tuple | None = None  # right hand point now (trunk frame: forward, outward, up); rest
    clicks: tuple = ()


_BUTTONS = (
    ("forward", "KeyW"),
    ("back", "KeyS"),
    ("left", "KeyA"),
    ("right", "KeyD"),
    ("turn left", "KeyQ"),
    ("turn right", "KeyE"),
    ("gaze toward/away", "KeyG"),
    ("hand out: offer/ask for the object", "KeyH"),
)
KEY_HELP = "H hand out/back: offer or ask for the object · WASD walk · QE turn · G gaze"
_SLIDERS = (("hand forward", 0.0, 0.45), ("hand outward", -0.3, 0.3), ("hand height", 0.4, 1.0))
_CAMERA_BACK, _CAMERA_RIGHT, _CAMERA_UP = 1.8, 0.6, 2.2  # m, behind the right shoulder


def button_name(human: str, key: str) -> str:
    """The Meshcat button of `human`'s interactive driver for keyboard code `key` ("KeyH")."""
    label = next(label for label, k in _BUTTONS if k == key)
    return f"{human}: {label} ({key[3:]})"


class InteractiveHuman(_HumanDriver):
    """Played from the browser through Meshcat buttons (with keys) and sliders.

    .. pydrake_system::

        name: InteractiveHuman
        input_ports:
        - held_by
        output_ports:
        - human_state
        - player

    `held_by` (the Holder's): whether the right hand holds an object when H holds it out
    (then it offers it, else it asks for one: intent "offer" / "take"). `player` (abstract
    str): the player's own state for the HUD; `key_help` is the key help shown beside it.
    """

    key_help = KEY_HELP

    def __init__(self, name: str, model: HumanModel, config: InteractiveDriver, meshcat):
        config.validate()
        if meshcat is None:
            raise ValueError("InteractiveDriver needs a meshcat")
        self._name, self._model, self._config, self._meshcat = name, model, config, meshcat
        self._buttons = [button_name(name, key) for _, key in _BUTTONS]
        for button, (_, key) in zip(self._buttons, _BUTTONS):
            meshcat.AddButton(button, key)
        self._sliders = [f"{name}: {label}" for label, _, _ in _SLIDERS]
        for slider, (_, lo, hi), value in zip(self._sliders, _SLIDERS, HOLD_OUT):
            if slider in meshcat.GetSliderNames():
                meshcat.DeleteSlider(slider)
            meshcat.AddSlider(slider, lo, hi, 0.01, value)
        rest = model.arm([0.0, 0.0, model.standing_pelvis_height], 0.0, "right").hand
        self._rest = np.array([rest[0], -rest[1], rest[2]])  # forward, outward, up (yaw 0)
        start = tuple(float(v) for v in config.start)
        controls = _Controls(start, start, clicks=(0,) * len(_BUTTONS))
        super().__init__(self._compose(controls), controls)
        self._held = self.DeclareAbstractInputPort("held_by", AbstractValue.Make({}))
        self.DeclareAbstractOutputPort(
            "player",
            lambda: AbstractValue.Make(""),
            self._calc_player,
            prerequisites_of_calc={self.abstract_state_ticket(self._state_index)},
        )
        self.DeclareInitializationUnrestrictedUpdateEvent(self._ignore_earlier_clicks)
        if config.frame_camera:
            self.DeclareInitializationPublishEvent(self._frame_camera)

    def _ignore_earlier_clicks(self, context, state):
        """A new simulation starts from the clicks made so far (Meshcat counts from its start)."""
        s = context.get_abstract_state(self._state_index).get_value()
        clicks = tuple(self._meshcat.GetButtonClicks(b) for b in self._buttons)
        value = dataclasses.replace(s, extra=dataclasses.replace(s.extra, clicks=clicks))
        state.get_mutable_abstract_state(self._state_index).set_value(value)

    def _frame_camera(self, context):
        """The camera behind the human's right shoulder, looking past them at the robot."""
        x, y, yaw = context.get_abstract_state(self._state_index).get_value().extra.pose
        f, _, o = self._model.trunk_axes(yaw, "right")
        eye = np.array([x, y, 0.0]) - _CAMERA_BACK * f + _CAMERA_RIGHT * o
        eye[2] = _CAMERA_UP
        robot = np.asarray(self._config.robot_point, float)
        look = 0.5 * (np.array([x, y, 1.0]) + robot)
        self._meshcat.SetCameraPose(camera_in_world=eye, target_in_world=look)

    def _calc_player(self, context, output):
        c = context.get_abstract_state(self._state_index).get_value().extra
        moving = np.hypot(c.target[0] - c.pose[0], c.target[1] - c.pose[1]) > 1e-3
        if c.hand_out:
            hand = "hand out (ask)" if c.take else "hand out (offer)"
        else:
            hand = "hand back" if c.hand is not None else "hand down"
        gaze = "gaze: robot" if c.gaze_robot else "gaze: away"
        output.set_value(" · ".join((["walking"] if moving else []) + [hand, gaze]))

    def _holds(self, context) -> bool:
        """Whether the right hand holds an object (the Holder's record)."""
        held_by = self._held.Eval(context) if self._held.HasValue(context) else {}
        return f"{self._name}/right" in (held_by or {}).values()

    def _compose(self, c: _Controls, previous: HumanState | None = None) -> HumanState:
        m, (x, y, yaw) = self._model, c.pose
        pelvis = np.array([x, y, m.standing_pelvis_height])
        robot = np.asarray(self._config.robot_point, float)
        look = robot if c.gaze_robot else 2 * m.head_center(pelvis) - robot
        head_yaw, head_pitch = m.look_at(pelvis, yaw, look)
        targets, intents = {}, {s: INTENT_NONE for s in SIDES}
        if c.hand is not None:
            f, u, o = m.trunk_axes(yaw, "right")
            fw, out, up = c.hand
            targets["right"] = np.array([x, y, 0.0]) + fw * f + out * o + up * u
        if c.hand_out:
            intents["right"] = INTENT_TAKE if c.take else INTENT_OFFER
        elif c.take and c.hand is not None:  # an asking hand keeps what it got on the way back
            intents["right"] = INTENT_TAKE
        return m.state(
            self._name,
            pelvis,
            yaw,
            head_yaw,
            head_pitch,
            targets,
            intents,
            previous=previous,
            dt=PERIOD,
        )

    def _next(self, context, clean, c):
        clicks = tuple(self._meshcat.GetButtonClicks(b) for b in self._buttons)
        new = dict(zip((label for label, _ in _BUTTONS), np.subtract(clicks, c.clicks)))
        x, y, yaw = c.target
        fwd, left = np.array([np.cos(yaw), np.sin(yaw)]), np.array([-np.sin(yaw), np.cos(yaw)])
        step = self._config.step
        dx, dy = step * ((new["forward"] - new["back"]) * fwd + (new["left"] - new["right"]) * left)
        yaw += np.radians(self._config.turn_step) * (new["turn left"] - new["turn right"])
        hand_out = c.hand_out ^ bool(new["hand out: offer/ask for the object"] % 2)
        take = (not self._holds(context)) if hand_out and not c.hand_out else c.take
        c = dataclasses.replace(
            c,
            target=(x + dx, y + dy, yaw),
            pose=self._walk(c.pose, (x + dx, y + dy, yaw)),
            gaze_robot=c.gaze_robot ^ bool(new["gaze toward/away"] % 2),
            hand_out=hand_out,
            take=take,
            hand=self._move_hand(c.hand, hand_out),
            clicks=clicks,
        )
        human = self._compose(c, clean)
        return human, human, c

    def _move_hand(self, hand, out: bool):
        """One step of the right hand (trunk frame) toward the sliders' point (held out) or
        its rest, at most `hand_speed`; None once back at rest."""
        if hand is None and not out:
            return None
        m = self._model
        goal = (
            np.array([self._meshcat.GetSliderValue(s) * m.height for s in self._sliders])
            if out
            else self._rest
        )
        now = self._rest if hand is None else np.asarray(hand)
        d = goal - now
        dist, max_step = float(np.linalg.norm(d)), self._config.hand_speed * PERIOD
        if dist <= max_step:
            return None if not out else tuple(float(v) for v in goal)
        return tuple(float(v) for v in now + d * (max_step / dist))

    def _walk(self, pose, target):
        """One step of walking toward the target pose at the configured speed and turn rate."""
        d = np.subtract(target[:2], pose[:2])
        dist, max_step = np.linalg.norm(d), self._config.speed * PERIOD
        xy = np.asarray(pose[:2]) + (d if dist <= max_step else d * max_step / dist)
        dyaw = (target[2] - pose[2] + np.pi) % (2 * np.pi) - np.pi
        max_turn = np.radians(self._config.turn_rate) * PERIOD
        return (float(xy[0]), float(xy[1]), float(pose[2] + np.clip(dyaw, -max_turn, max_turn)))


class Tracker(LeafSystem):
    """The human perception (the paper's Kinect): delay, noise and dropout of `human_state`.

    The update at cycle k pushes the input into a ring buffer of latency_cycles + 1 states
    and perceives its oldest, so the output lags the truth by latency_cycles + 1 cycles (one
    being every 10 ms system's own lag). Dropout (probability per cycle, inside a scripted
    interval, or out of the sensor's view: pelvis and head outside it) outputs the state
    with `tracked=False`; a track lost with its last perception at the far edge of the
    sensor's range (`attn_drake.sensor_view.at_range_edge`) is marked `exited` until seen
    again: the person walked out of the range, as unknown as one never seen.

    .. pydrake_system::

        name: Tracker
        input_ports:
        - human_state
        output_ports:
        - perceived_human
    """

    def __init__(self, config: TrackingConfig, initial: HumanState, random_seed: int = 0):
        super().__init__()
        config.validate()
        self._config, self._seed = config, random_seed
        pairs = config.dropout_intervals
        self._intervals = list(zip(pairs[::2], pairs[1::2]))
        # An ideal sensor (no dropout, noise or range) passes the truth through unchanged.
        self._ideal = not (
            self._intervals
            or config.dropout_probability > 0.0
            or not config.sensor.unlimited
            or config.noise_std > 0.0
            or config.gaze_noise_std > 0.0
        )
        self._input = self.DeclareAbstractInputPort("human_state", AbstractValue.Make(initial))
        buffer = (initial,) * (config.latency_cycles + 1)
        # the first perception obeys the sensor too: a human out of its view is never seen
        first = self.perceive(initial, 0.0, 0)
        self._index = self.DeclareAbstractState(AbstractValue.Make(_TrackerState(buffer, first)))
        self.DeclareAbstractOutputPort(
            "perceived_human",
            lambda: AbstractValue.Make(initial),
            self._calc,
            prerequisites_of_calc={self.abstract_state_ticket(self._index)},
        )
        self.DeclarePeriodicUnrestrictedUpdateEvent(PERIOD, 0.0, self._update)

    def _calc(self, context, output):
        output.set_value(context.get_abstract_state(self._index).get_value().perceived)

    def _update(self, context, state):
        buffer = context.get_abstract_state(self._index).get_value().buffer
        truth = self._input.Eval(context)
        if self._ideal and all(b is truth for b in buffer):
            return  # a still human seen ideally: the state stays the same
        buffer = buffer[1:] + (truth,)
        t = context.get_time()
        perceived = self.perceive(buffer[0], t, round(t / PERIOD))
        if not perceived.tracked and self._exited(context):
            perceived = dataclasses.replace(perceived, exited=True)
        state.get_mutable_abstract_state(self._index).set_value(_TrackerState(buffer, perceived))

    def _exited(self, context) -> bool:
        """A lost track left through the far edge of the range: it was lost there (last
        perception tracked, pelvis or head within `EXIT_MARGIN` of the range) or had already."""
        last = context.get_abstract_state(self._index).get_value().perceived
        if last.exited:
            return True
        view = self._config.sensor
        return last.tracked and (at_range_edge(last.pelvis, view) or at_range_edge(last.head, view))

    def perceive(self, truth: HumanState, t: float, cycle: int) -> HumanState:
        """The sensed version of `truth` at cycle `cycle` (time t)."""
        if self._ideal:
            return truth
        c = self._config
        dropped = any(a <= t < b for a, b in self._intervals)
        if c.dropout_probability > 0.0:
            dropped |= _noise(self._seed, cycle, 1).uniform() < c.dropout_probability
        if not dropped and not c.sensor.unlimited:
            dropped = not (in_view(truth.pelvis, c.sensor) or in_view(truth.head, c.sensor))
        if dropped:
            return dataclasses.replace(truth, tracked=False)
        if c.noise_std == 0.0 and c.gaze_noise_std == 0.0:
            return truth
        rng = _noise(self._seed, cycle, 2)
        sides = list(truth.shoulders)
        noise = iter(rng.normal(0.0, c.noise_std, (4 + 4 * len(sides), 3)))
        gaze = truth.gaze + rng.normal(0.0, c.gaze_noise_std, 3)

        def per_side(points: dict) -> dict:
            return {side: points[side] + next(noise) for side in sides}

        return dataclasses.replace(
            truth,
            pelvis=truth.pelvis + next(noise),
            head=truth.head + next(noise),
            eye=truth.eye + next(noise),
            gaze=gaze / np.linalg.norm(gaze),
            feet=truth.feet + next(noise) * [1.0, 1.0, 0.0],
            shoulders=per_side(truth.shoulders),
            elbows=per_side(truth.elbows),
            wrists=per_side(truth.wrists),
            hands=per_side(truth.hands),
        )


SKIN_RGBA = (0.87, 0.70, 0.58, 1.0)
TROUSERS_RGBA = (0.25, 0.25, 0.3, 1.0)


CAPSULES, SPHERES = HUMAN_CAPSULES, HUMAN_SPHERES
# Radii as fractions of H: the capsules the spatial reasoning measures distances to.
_RADII = HUMAN_RADIUS_FRACTIONS


def _segments(state: HumanState) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """End points a, b (7, 3) of the `CAPSULES` and centres (3, 3) of the `SPHERES`."""
    h = state.height
    px, py, pz = state.pelvis.tolist()
    dx, dy = -0.05 * h * math.sin(state.yaw), 0.05 * h * math.cos(state.yaw)  # to the left hip
    sl, sr = state.shoulders["left"].tolist(), state.shoulders["right"].tolist()
    el, er = state.elbows["left"].tolist(), state.elbows["right"].tolist()
    wl, wr = state.wrists["left"].tolist(), state.wrists["right"].tolist()
    foot = 0.04 * h
    neck = (0.5 * (sl[0] + sr[0]), 0.5 * (sl[1] + sr[1]), 0.5 * (sl[2] + sr[2]))
    left_hip, right_hip = (px + dx, py + dy), (px - dx, py - dy)
    points = np.array(
        [
            (px, py, pz),
            (*left_hip, pz),
            (*right_hip, pz),
            sl,
            sr,
            el,
            er,
            neck,
            (*left_hip, foot),
            (*right_hip, foot),
            el,
            er,
            wl,
            wr,
            state.head.tolist(),
            state.hands["left"].tolist(),
            state.hands["right"].tolist(),
        ]
    )
    return points[:7], points[7:14], points[14:]


class HumanGeometry(LeafSystem):
    """Capsules and spheres of one human in SceneGraph, posed from `human_state`.

    Registers a geometry source `human_<name>` with one frame `<name>/<segment>` per segment
    (trunk, head, left/right_leg, _upper_arm, _forearm, _hand; Meshcat path
    `/drake/<visualizer prefix>/<name>/<segment>`), each with illustration (skin, shirt,
    trousers) and proximity roles. Capsule lengths are those of the initial state. The poses
    are a direct function of the input (a driver's state output, which never depends on
    SceneGraph), so no algebraic loop can form; they depend on the input only, so SceneGraph's
    several reads per cycle (plant step, visualizer) compute them once.

    .. pydrake_system::

        name: HumanGeometry
        input_ports:
        - human_state
        output_ports:
        - geometry_pose
    """

    def __init__(self, scene_graph, initial: HumanState, shirt_rgba=(0.2, 0.35, 0.7, 1.0)):
        super().__init__()
        self.source_id = scene_graph.RegisterSource(f"human_{initial.name}")
        self.geometry_ids = []
        h = initial.height
        a, b, _ = _segments(initial)
        lengths = np.linalg.norm(b - a, axis=1)
        shapes = [Capsule(_RADII[_kind(n)] * h, float(x)) for n, x in zip(CAPSULES, lengths)]
        shapes += [Sphere(_RADII[_kind(n)] * h) for n in SPHERES]
        self._capsules, self._spheres = [], []
        for name, shape in zip(CAPSULES + SPHERES, shapes):
            kind = _kind(name)
            frame = scene_graph.RegisterFrame(
                self.source_id, GeometryFrame(f"{initial.name}/{name}")
            )
            gi = GeometryInstance(RigidTransform(), shape, name)
            rgba = shirt_rgba if kind in ("trunk", "upper_arm") else SKIN_RGBA
            rgba = TROUSERS_RGBA if kind == "leg" else rgba
            gi.set_illustration_properties(MakePhongIllustrationProperties(list(rgba)))
            gi.set_proximity_properties(ProximityProperties())
            self.geometry_ids.append(scene_graph.RegisterGeometry(self.source_id, frame, gi))
            (self._capsules if name in CAPSULES else self._spheres).append(frame)
        # A one-entry memo of `_frame_poses` (a pure function of the immutable input): a still
        # human's driver keeps its state object, so its poses are computed once.
        self._memo = [None, None]
        self._input = self.DeclareAbstractInputPort("human_state", AbstractValue.Make(initial))
        self.DeclareAbstractOutputPort(
            "geometry_pose",
            lambda: AbstractValue.Make(FramePoseVector()),
            self._calc,
            prerequisites_of_calc={self.input_port_ticket(self._input.get_index())},
        )

    def _calc(self, context, output):
        human = self._input.Eval(context)
        if self._memo[0] is not human:
            self._memo[:] = [human, self._frame_poses(human)]
        output.set_value(self._memo[1])  # one copy in C++

    def _frame_poses(self, state: HumanState) -> FramePoseVector:
        """Poses of the `CAPSULES` then `SPHERES` frames: a capsule's z along its segment
        (RotationMatrix.MakeFromOneVector), origin at its middle; a sphere's unrotated, at
        the centre."""
        a, b, centres = _segments(state)
        poses = FramePoseVector()
        for frame, axis, middle in zip(self._capsules, b - a, 0.5 * (a + b)):
            R = RotationMatrix.MakeFromOneVector(axis, 2)
            poses.set_value(frame, RigidTransform(R, middle))
        for frame, centre in zip(self._spheres, centres):
            poses.set_value(frame, RigidTransform(_IDENTITY, centre))
        return poses


def _kind(name: str) -> str:
    """Segment kind: the name without its side ("left_upper_arm" -> "upper_arm")."""
    return name.split("_", 1)[-1] if "_" in name else name


_IDENTITY = RotationMatrix()


@dataclass
class HumanHandle:
    """What `add_human` added: systems and the ports to wire."""

    config: HumanConfig
    driver: _HumanDriver
    tracker: Tracker
    geometry: HumanGeometry

    @property
    def human_state(self):
        return self.driver.GetOutputPort("human_state")

    @property
    def perceived_human(self):
        return self.tracker.GetOutputPort("perceived_human")

    @property
    def tool_position(self):
        """The scripted driver's optional `tool_position` input (None for other drivers)."""
        return self._input("tool_position")

    @property
    def elbow_position(self):
        """The scripted driver's `elbow_position` input (None unless an action aims there)."""
        return self._input("elbow_position")

    @property
    def object_positions(self) -> dict:
        """Object name -> the scripted driver's `object_position_<object>` input, for the
        objects its actions aim at (empty for other drivers)."""
        if not isinstance(self.config.driver, ScriptedDriver):
            return {}
        keys = live_keys(self.config.driver.actions)
        names = [k.removeprefix("object:") for k in keys if k.startswith("object:")]
        return {n: self.driver.GetInputPort(live_port_name(f"object:{n}")) for n in names}

    @property
    def held_by(self):
        """The scripted driver's `held_by` input (None unless its script waits for events)."""
        return self._input("held_by")

    def _input(self, name: str):
        return self.driver.GetInputPort(name) if self.driver.HasInputPort(name) else None


def add_human(builder, scene_graph, config: HumanConfig, meshcat=None, random_seed=0):
    """Adds driver `<name>_driver`, tracker `<name>_tracker`, geometry `<name>_geometry`."""
    config.validate()
    name, model = config.name, HumanModel(config.height, config.body_mass)
    d = config.driver
    if isinstance(d, ScriptedDriver):
        driver = ScriptedHuman(name, model, d, random_seed)
    elif isinstance(d, MocapDriver):
        driver = MocapHuman(name, config.height, d)
    elif isinstance(d, ParticipantDriver):  # a simulated participant (systems/participant.py)
        from attn_drake.systems.participant import ParticipantHuman

        driver = ParticipantHuman(name, model, d)
    else:
        driver = InteractiveHuman(name, model, d, meshcat)
    builder.AddNamedSystem(f"{name}_driver", driver)
    initial = driver.GetOutputPort("human_state").Allocate().get_value()
    tracker = builder.AddNamedSystem(
        f"{name}_tracker", Tracker(config.tracking, initial, random_seed + 1)
    )
    geometry = builder.AddNamedSystem(
        f"{name}_geometry", HumanGeometry(scene_graph, initial, config.shirt_rgba)
    )
    builder.Connect(driver.GetOutputPort("human_state"), tracker.get_input_port())
    builder.Connect(driver.GetOutputPort("human_state"), geometry.get_input_port())
    builder.Connect(
        geometry.get_output_port(), scene_graph.get_source_pose_port(geometry.source_id)
    )
    return HumanHandle(config, driver, tracker, geometry)


def exclude_human_collisions(scene_graph, humans: list[HumanHandle]) -> None:
    """Filters each human's geometry against itself and every other geometry (the plant's,
    other humans'). Call once all geometry is registered (after the plant is finalised)."""
    all_ids = scene_graph.model_inspector().GetAllGeometryIds()
    manager = scene_graph.collision_filter_manager()
    for human in humans:
        own = set(human.geometry.geometry_ids)
        others = [g for g in all_ids if g not in own]
        declaration = CollisionFilterDeclaration().ExcludeWithin(GeometrySet(list(own)))
        if others:
            declaration.ExcludeBetween(GeometrySet(list(own)), GeometrySet(others))
        manager.Apply(declaration)
