"""The simulated participant's driver: `attn_drake.participants` in the diagram.

`add_human` builds it for `driver: !ParticipantDriver`. Each 10 ms cycle it reads the
Holder's `held_by` and the tool's position, turns them into what the participant sees
(`Observation`: does the robot hold an object, what is in my hands, how many holds of the
robot have ended, how far the tool is from my taking hand), steps the
pure policy (`participants.step`) and plays the actions the policy has emitted so far as a
`human_script.Timeline` (so walking, looking and hand motion are the scripted human's), then
adds the trial's gaze lapses (head turned away, `participants.lapse_weight`) while at the
table, and the smooth hand tremor (`participants.tremor`) on a held-out hand.

.. pydrake_system::

    name: ParticipantHuman
    input_ports:
    - held_by
    - tool_position (optional: without it patience counts from the hand being out)
    output_ports:
    - human_state
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from pydrake.common.value import AbstractValue

from attn_drake import participants as pm
from attn_drake.holding import ROBOT
from attn_drake.human import INTENT_NONE, HumanModel
from attn_drake.human_script import Timeline
from attn_drake.immutable import Immutable
from attn_drake.systems.human_drivers import PERIOD, _HumanDriver

AT_TABLE_MODES = (pm.AT_TABLE, pm.TAKING, pm.HOLDING, pm.OFFERING)


@dataclass(frozen=True)
class _ParticipantState(Immutable):
    memory: pm.Memory
    robot_objects: tuple = ()  # what the robot held last cycle
    releases: int = 0  # the robot's holds that have ended


class ParticipantHuman(_HumanDriver):
    """Plays a `ParticipantDriver` (module docstring)."""

    def __init__(self, name: str, model: HumanModel, config: pm.ParticipantDriver, seed=0):
        """`seed`: the trial's (`draw_trial`), from the run's generator."""
        config.validate()
        self._name, self._model, self._config = name, model, config
        self._draws = pm.draw_trial(config.traits, seed)
        self._timelines: dict[int, Timeline] = {}
        start = _ParticipantState(pm.Memory())
        super().__init__(self._state(self._timeline(()), 0.0, start), start)
        self._held = self.DeclareAbstractInputPort("held_by", AbstractValue.Make({}))
        self._tool = self.DeclareVectorInputPort("tool_position", 3)

    def _timeline(self, actions: tuple) -> Timeline:
        """The timeline of the actions so far (memoised: the policy only appends)."""
        n = len(actions)
        if n not in self._timelines:
            c = self._config
            self._timelines[n] = Timeline(list(actions), self._model, c.protocol.start,
                                          c.robot_point)  # fmt: skip
        return self._timelines[n]

    def _state(self, timeline: Timeline, t: float, extra: _ParticipantState, previous=None):
        p = timeline.posture(t)
        traits, model = self._config.traits, self._model
        head_yaw, head_pitch = p.head_yaw, p.head_pitch
        if extra.memory.mode in AT_TABLE_MODES:
            w = pm.lapse_weight(traits, self._draws, t)
            if w > 0.0:
                robot = self._config.robot_point
                mirror = 2 * model.head_center(p.pelvis) - robot
                away_yaw, away_pitch = model.look_at(p.pelvis, p.yaw, mirror)
                head_yaw += w * (away_yaw - head_yaw)
                head_pitch += w * (away_pitch - head_pitch)
        targets = dict(p.hand_targets)
        d = pm.tremor(traits, self._draws, t)
        for side, target in targets.items():
            if target is not None and p.intents.get(side, INTENT_NONE) != INTENT_NONE:
                targets[side] = (target[0] + d[0], target[1] + d[1], target[2] + d[2])
        p = replace(p, head_yaw=head_yaw, head_pitch=head_pitch, hand_targets=targets)
        kwargs = {} if previous is None else {"previous": previous, "dt": PERIOD}
        return model.state(self._name, p.pelvis, p.yaw, p.head_yaw, p.head_pitch,
                           p.hand_targets, p.intents, **kwargs)  # fmt: skip

    def _next(self, context, clean, extra: _ParticipantState):
        t = context.get_time() + PERIOD
        held = self._held.Eval(context) or {}
        robot = tuple(sorted(o for o, who in held.items() if who == ROBOT))
        mine = tuple(
            sorted(o for o, who in held.items() if (who or "").startswith(f"{self._name}/"))
        )
        releases = extra.releases + sum(o not in robot for o in extra.robot_objects)
        tool = None
        if self._tool.HasValue(context):
            hand = clean.hands[self._config.traits.side]
            tool = float(np.linalg.norm(np.asarray(self._tool.Eval(context)) - hand))
        obs = pm.Observation(t, bool(robot), mine, releases, tool)
        c = self._config
        memory = pm.step(c.traits, c.protocol, self._draws, extra.memory, obs)
        new_extra = _ParticipantState(memory, robot, releases)
        state = self._state(self._timeline(memory.actions), t, new_extra, previous=clean)
        return state, state, new_extra

    def memory(self, context) -> pm.Memory:
        """The policy's state in `context` (for tests and reports)."""
        return context.get_abstract_state(self._state_index).get_value().extra.memory
