"""Gripper command: a binary grip (1 close, 0 open) to a rate-limited finger desired state.

Each finger's opening q (distance of its pad from the centre plane; width = 2 q) moves towards
0 (closed) or `open_width / 2` at `speed` m/s, one 10 ms step at a time. Commanding "closed"
drives the fingers to width 0; on an object they stop at its width and squeeze it with the
finger PD force (plant gains `StationConfig.gripper_kp`, effort ≤ 20 N per finger).
"""

from __future__ import annotations

from pydrake.systems.framework import BasicVector, LeafSystem

from attn_drake.gripper import GripperConfig, step_opening


class GripperCommand(LeafSystem):
    """Binary grip command to the fingers' desired state (both fingers move symmetrically).

    .. pydrake_system::

        name: GripperCommand
        input_ports:
        - grip
        output_ports:
        - desired_state
        - width

    `desired_state` (4) = [q_left, q_right, v_left, v_right] for the plant's gripper
    desired-state input; `width` (1) is the commanded opening 2 q. State: [q, v].
    """

    def __init__(self, config: GripperConfig | None = None, initial_width: float = 0.10):
        super().__init__()
        self._config = config or GripperConfig()
        self._config.validate()
        self._grip = self.DeclareVectorInputPort("grip", 1)
        self._state = self.DeclareDiscreteState([initial_width / 2.0, 0.0])
        self.DeclarePeriodicDiscreteUpdateEvent(self._config.period, 0.0, self._update)
        ticket = {self.discrete_state_ticket(self._state)}
        self.DeclareVectorOutputPort("desired_state", 4, self._calc_desired, ticket)
        self.DeclareVectorOutputPort("width", 1, self._calc_width, ticket)

    def _update(self, context, discrete_state):
        q, v = context.get_discrete_state(self._state).value().tolist()
        new = step_opening(q, self._grip.Eval(context)[0], self._config)
        if new != (q, v):
            discrete_state.get_mutable_vector(self._state).SetFromVector(new)

    def _calc_desired(self, context, output: BasicVector):
        q, v = context.get_discrete_state(self._state).value().tolist()
        output.SetFromVector([q, q, v, v])

    def _calc_width(self, context, output: BasicVector):
        output.SetAtIndex(0, 2.0 * context.get_discrete_state(self._state).GetAtIndex(0))
