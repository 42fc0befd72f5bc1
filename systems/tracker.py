"""The tracker's LeafSystem: the perceived human, `latency_cycles` late, through the
`attn_drake.tracking.TrackingModel` (noise, dropout, field of view)."""

import dataclasses
from dataclasses import dataclass

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from attn_drake.human import HumanState
from attn_drake.immutable import Immutable
from attn_drake.systems.human_drivers import PERIOD
from attn_drake.tracking import TrackingConfig, TrackingModel


@dataclass(frozen=True)
class _TrackerState(Immutable):
    buffer: tuple  # of HumanState, oldest first
    perceived: HumanState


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
        self.model = TrackingModel(config, random_seed)
        self._input = self.DeclareAbstractInputPort("human_state", AbstractValue.Make(initial))
        buffer = (initial,) * (config.latency_cycles + 1)
        # the first perception obeys the sensor too: a human out of its view is never seen
        first = self.model.perceive(initial, 0.0, 0)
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
        if self.model.ideal and all(b is truth for b in buffer):
            return  # a still human seen ideally: the state stays the same
        buffer = buffer[1:] + (truth,)
        t = context.get_time()
        perceived = self.model.perceive(buffer[0], t, round(t / PERIOD))
        last = context.get_abstract_state(self._index).get_value().perceived
        if not perceived.tracked and self.model.exited(last):
            perceived = dataclasses.replace(perceived, exited=True)
        state.get_mutable_abstract_state(self._index).set_value(_TrackerState(buffer, perceived))
