"""LeafSystems of the attentional system: one per behaviour, and the executive.

Thin adapters over `attn_drake.behaviors.step` and `attn_drake.executive.Executive.step`: the
behaviour status and the executive state are abstract state updated by a 10 ms periodic
unrestricted update; every output is computed from state only, so the executive <-> planner and
executive <-> controller loops close one cycle late without algebraic loops.

Speed: the numbers read every cycle (the executive's alpha and grip, and the logged
``status_numbers`` / ``task_numbers``) are discrete state groups written by the same update,
exposed as state output ports: Drake copies them in C++, no Python runs to output or log them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from attn_drake.assessment import Assessment
from attn_drake.behaviors import BehaviorStatus
from attn_drake.behaviors import step as behavior_step
from attn_drake.clock import Clock, rho
from attn_drake.executive import Executive as ExecutiveCore
from attn_drake.executive import ExecutiveState, handover_of
from attn_drake.params import AttentionParams
from attn_drake.signals import TASK_INDEX

NOTHING_KNOWN = Assessment()  # what an unconnected assessment reads as (immutable: shared)


def status_numbers(s: BehaviorStatus) -> list[float]:
    """`attn_drake.signals.STATUS` of a status as floats (an unknown alpha is NaN)."""
    alpha = math.nan if s.alpha is None else float(s.alpha)
    return [float(s.period), float(s.activated), float(s.released), alpha]


def task_numbers(s: ExecutiveState) -> list[float]:
    """`attn_drake.signals.TASK` of an executive state: task index (`TASK_INDEX`), alpha, grip."""
    return [float(TASK_INDEX[s.task]), float(s.alpha), float(s.grip)]


def _input_or(port, context, default):
    """The port's value, or `default` if it has none (unconnected, in tests): one Eval when it
    has a value (HasValue would evaluate the port a second time)."""
    try:
        return port.Eval(context)
    except RuntimeError:
        if port.HasValue(context):
            raise  # an error upstream, not a missing value
        return default


_ABSENT = object()


class AttentionalBehavior(LeafSystem):
    """One attentional behaviour with its clock (Algorithm 1, one cycle per 10 ms).

    .. pydrake_system::

        name: AttentionalBehavior
        input_ports:
        - assessment
        output_ports:
        - status
        - status_numbers

    ``status`` is the `BehaviorStatus` held in state (abstract), ``status_numbers`` (4) its
    `attn_drake.signals.STATUS` (`status_numbers`); an unconnected ``assessment`` reads as an
    empty one (nothing known).
    """

    def __init__(self, behavior, clock: Clock, time_step: float = 0.01):
        super().__init__()
        self._behavior, self._clock = behavior, clock.validate()
        self._assessment = self.DeclareAbstractInputPort(
            "assessment", AbstractValue.Make(Assessment())
        )
        initial = behavior.initial_status()
        self._status = self.DeclareAbstractState(AbstractValue.Make(initial))
        self._numbers = self.DeclareDiscreteState(status_numbers(initial))
        self.DeclarePeriodicUnrestrictedUpdateEvent(time_step, 0.0, self._update)
        self.DeclareStateOutputPort("status", self._status)
        self.DeclareStateOutputPort("status_numbers", self._numbers)

    def _update(self, context, state) -> None:
        status = context.get_abstract_state(self._status).get_value()
        c = status.clock
        # Not due (Algorithm 1's rho = 0): `behaviors.step` only ticks the clock and reads no
        # assessment, so none is fetched (an activation-free cycle costs next to nothing).
        due = rho(c.t + 1, c.t_last, c.period)
        a = _input_or(self._assessment, context, NOTHING_KNOWN) if due else NOTHING_KNOWN
        new = behavior_step(self._behavior, self._clock, status, a)
        state.get_mutable_abstract_state(self._status).set_value(new)
        if (new.period, new.activated, new.released, new.alpha) != (
            status.period,
            status.activated,
            status.released,
            status.alpha,
        ):
            state.get_mutable_discrete_state(self._numbers).set_value(status_numbers(new))


class Executive(LeafSystem):
    """The executive: task selection and switching, alpha, sub-step sequencing.

    .. pydrake_system::

        name: Executive
        input_ports:
        - status_<behavior> (one per behaviour present)
        - assessment
        - plan
        - progress
        output_ports:
        - task
        - plan_request
        - alpha
        - grip
        - task_numbers
        - handover

    ``task`` is the `ExecutiveState` (abstract), ``plan_request`` the current `PlanRequest`
    or None (abstract, the same request until a new one replaces it), ``handover`` the
    (human, hand) of the executing handover or None (abstract, `handover_of`, for the spatial
    reasoning's exemption input), ``alpha`` (1) the speed
    modulation, ``grip`` (1: 1 close, 0 open), ``task_numbers`` (3) the `attn_drake.signals.TASK`
    (`task_numbers`). ``plan`` (abstract `PlanResult`) and ``progress`` (4: tau, duration,
    alpha_s, done) may be unconnected in tests.
    """

    def __init__(
        self,
        params: AttentionParams,
        behavior_names: Sequence[str],
        home_q: Sequence[float],
        time_step: float = 0.01,
    ):
        super().__init__()
        self._core = ExecutiveCore(params, home_q, time_step)
        self._statuses = {
            name: self.DeclareAbstractInputPort(f"status_{name}", AbstractValue.Make(object()))
            for name in behavior_names
        }
        self._assessment = self.DeclareAbstractInputPort(
            "assessment", AbstractValue.Make(Assessment())
        )
        self._plan = self.DeclareAbstractInputPort("plan", AbstractValue.Make(object()))
        self._progress = self.DeclareVectorInputPort("progress", 4)
        initial = ExecutiveState()
        self._state = self.DeclareAbstractState(AbstractValue.Make(initial))
        self._alpha = self.DeclareDiscreteState([initial.alpha])
        self._grip = self.DeclareDiscreteState([initial.grip])
        self._numbers = self.DeclareDiscreteState(task_numbers(initial))
        self.DeclarePeriodicUnrestrictedUpdateEvent(time_step, 0.0, self._update)
        self.DeclareStateOutputPort("task", self._state)
        self.DeclareAbstractOutputPort(
            "plan_request",
            lambda: AbstractValue.Make(object()),
            self._calc_request,
            prerequisites_of_calc={self.abstract_state_ticket(self._state)},
        )
        self.DeclareStateOutputPort("alpha", self._alpha)
        self.DeclareStateOutputPort("grip", self._grip)
        self.DeclareStateOutputPort("task_numbers", self._numbers)
        self.DeclareAbstractOutputPort(
            "handover",
            lambda: AbstractValue.Make(None),
            lambda context, output: output.set_value(handover_of(self._get(context))),
            prerequisites_of_calc={self.abstract_state_ticket(self._state)},
        )

    def _get(self, context) -> ExecutiveState:
        return context.get_abstract_state(self._state).get_value()

    def _update(self, context, state) -> None:
        statuses = {}
        for name, port in self._statuses.items():
            status = _input_or(port, context, _ABSENT)
            if status is not _ABSENT:
                statuses[name] = status
        a = _input_or(self._assessment, context, NOTHING_KNOWN)
        plan = _input_or(self._plan, context, None)
        progress = _input_or(self._progress, context, (0.0, 0.0, 0.0, 0.0))
        old = self._get(context)
        new, _ = self._core.step(old, statuses, a, plan, progress, context.get_time())
        if new is old:
            return
        state.get_mutable_abstract_state(self._state).set_value(new)
        if new.alpha != old.alpha:
            state.get_mutable_discrete_state(self._alpha).set_value([new.alpha])
        if new.grip != old.grip:
            state.get_mutable_discrete_state(self._grip).set_value([new.grip])
        if (new.task, new.alpha, new.grip) != (old.task, old.alpha, old.grip):
            state.get_mutable_discrete_state(self._numbers).set_value(task_numbers(new))

    def _calc_request(self, context, output) -> None:
        output.set_value(self._get(context).request)
