"""The perception of a human (the paper's Kinect) as a model: noise, dropout, field of view.

`TrackingModel.perceive` turns a ground-truth `HumanState` into the perceived one at a cycle;
`systems/tracker.py` adds the latency (a ring buffer in the context). Randomness is a pure
function of (seed, cycle index, stream) (`noise`), so runs repeat without an RNG in the
context.
"""

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from attn_drake.human import HumanState
from attn_drake.sensor_view import SensorView, at_range_edge, in_view


def noise(seed: int, cycle: int, stream: int) -> np.random.Generator:
    """A generator that is a pure function of its arguments: Philox keyed by the seed, its
    counter set by (cycle, stream); far cheaper to make than a SeedSequence-seeded one."""
    return np.random.Generator(np.random.Philox(key=seed % 2**64, counter=[0, cycle, stream, 0]))


class Noise:
    """`noise(seed, cycle, stream)` for one seed, ~10x cheaper: one Philox and its Generator,
    reset at each call to the state a new `Philox(key, counter)` has (its key, that counter,
    an empty buffer, no spare 32 bits). A Generator keeps no state of its own, so it draws
    exactly the numbers of `noise`'s. The returned Generator is valid until the next call."""

    def __init__(self, seed: int):
        bits = np.random.Philox(key=seed % 2**64)
        self._state, self._bits = bits.state, bits
        self._rng = np.random.Generator(bits)

    def __call__(self, cycle: int, stream: int) -> np.random.Generator:
        state = self._state
        state["state"]["counter"] = np.array([0, cycle, stream, 0], dtype=np.uint64)
        self._bits.state = state
        return self._rng


@dataclass
class TrackingConfig:
    """The perception of a human. noise_std (m) on every point, gaze_noise_std (rad);
    latency_cycles of delay beyond the one cycle every 10 ms system adds; dropout_probability
    per cycle and dropout_intervals as flat [start, end, start, end, ...] pairs (s);
    sensor: the field of view and range (`SensorView`; default: sees everywhere). The human
    is tracked while any point of their skeleton (pelvis, head, a shoulder, elbow, wrist or
    hand) is in view, and then the whole skeleton is reported (a tracker fits the body to
    the part it sees; a safety sensor detects whatever enters its view, so a hand reaching in
    from outside it is seen: the poster's unseen-space guard, `attn_drake.costmaps.assess`,
    then only has to cover the space the sensor does not see, not a reach beyond it);
    otherwise, e.g. arriving from behind the robot, lost (`tracked=False`). Velocities pass
    unchanged."""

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


def _skeleton(h: HumanState):
    """The points the sensor may see a person by: pelvis and head first (most often seen),
    then each side's shoulder, elbow, wrist and hand."""
    yield h.pelvis
    yield h.head
    for points in (h.shoulders, h.elbows, h.wrists, h.hands):
        yield from points.values()


class TrackingModel:
    """A `TrackingConfig` with its seed: what the sensor makes of the truth at each cycle."""

    def __init__(self, config: TrackingConfig, seed: int = 0):
        config.validate()
        self.config, self.seed = config, seed
        self._noise = Noise(seed)
        pairs = config.dropout_intervals
        self.intervals = list(zip(pairs[::2], pairs[1::2]))
        # An ideal sensor (no dropout, noise or range) passes the truth through unchanged.
        self.ideal = not (
            self.intervals
            or config.dropout_probability > 0.0
            or not config.sensor.unlimited
            or config.noise_std > 0.0
            or config.gaze_noise_std > 0.0
        )

    def exited(self, last: HumanState) -> bool:
        """Whether a track lost now left through the far edge of the range: its `last`
        perception was tracked with the pelvis or head at the range's edge
        (`at_range_edge`), or had exited already."""
        if last.exited:
            return True
        view = self.config.sensor
        return last.tracked and (at_range_edge(last.pelvis, view) or at_range_edge(last.head, view))

    def perceive(self, truth: HumanState, t: float, cycle: int) -> HumanState:
        """The sensed version of `truth` at cycle `cycle` (time t)."""
        if self.ideal:
            return truth
        c = self.config
        dropped = any(a <= t < b for a, b in self.intervals)
        if c.dropout_probability > 0.0:
            dropped |= self._noise(cycle, 1).uniform() < c.dropout_probability
        if not dropped and not c.sensor.unlimited:
            dropped = not any(in_view(p, c.sensor) for p in _skeleton(truth))
        if dropped:
            return dataclasses.replace(truth, tracked=False)
        if c.noise_std == 0.0 and c.gaze_noise_std == 0.0:
            return truth
        rng = self._noise(cycle, 2)
        sides = list(truth.shoulders)
        offsets = iter(rng.normal(0.0, c.noise_std, (4 + 4 * len(sides), 3)))
        gaze = truth.gaze + rng.normal(0.0, c.gaze_noise_std, 3)

        def per_side(points: dict) -> dict:
            return {side: points[side] + next(offsets) for side in sides}

        return dataclasses.replace(
            truth,
            pelvis=truth.pelvis + next(offsets),
            head=truth.head + next(offsets),
            eye=truth.eye + next(offsets),
            gaze=gaze / np.linalg.norm(gaze),
            feet=truth.feet + next(offsets) * [1.0, 1.0, 0.0],
            shoulders=per_side(truth.shoulders),
            elbows=per_side(truth.elbows),
            wrists=per_side(truth.wrists),
            hands=per_side(truth.hands),
        )
