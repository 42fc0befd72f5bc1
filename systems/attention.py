"""LeafSystems of the attentional system: one per behaviour, and the executive.

Thin adapters over `attn_drake.behaviors.step` and `attn_drake.executive.Executive.step`: the
behaviour status and the executive state are abstract state updated by a 10 ms periodic
unrestricted update; every output is computed from state only, so the executive <-> planner and
executive <-> controller loops close one cycle late without algebraic loops.
"""

from __future__ import annotations

from collections.abc import Sequence
from importlib import resources

from pydrake.common.value import AbstractValue
from pydrake.common.yaml import yaml_load_typed
from pydrake.systems.framework import BasicVector, LeafSystem

from attn_drake.assessment import Assessment
from attn_drake.behaviors import step as behavior_step
from attn_drake.clock import Clock
from attn_drake.executive import Executive as ExecutiveCore
from attn_drake.executive import ExecutiveState
from attn_drake.params import AttentionParams

DEFAULT_PARAMS = "attention_params.yaml"


def load_attention_params(filename: str | None = None) -> AttentionParams:
    """Load and validate AttentionParams (default: the shipped attention_params.yaml)."""
    if filename is None:
        filename = str(resources.files("attn_drake").joinpath(DEFAULT_PARAMS))
    return yaml_load_typed(schema=AttentionParams, filename=filename).validate()


def _input_or(port, context, default):
    return port.Eval(context) if port.HasValue(context) else default


class AttentionalBehavior(LeafSystem):
    """One attentional behaviour with its clock (Algorithm 1, one cycle per 10 ms).

    .. pydrake_system::

        name: AttentionalBehavior
        input_ports:
        - assessment
        output_ports:
        - status

    ``status`` is the `BehaviorStatus` held in state (abstract); an unconnected
    ``assessment`` reads as an empty one (nothing known).
    """

    def __init__(self, behavior, clock: Clock, time_step: float = 0.01):
        super().__init__()
        self._behavior, self._clock = behavior, clock.validate()
        self._assessment = self.DeclareAbstractInputPort(
            "assessment", AbstractValue.Make(Assessment())
        )
        self._status = self.DeclareAbstractState(AbstractValue.Make(behavior.initial_status()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(time_step, 0.0, self._update)
        self.DeclareStateOutputPort("status", self._status)

    def _update(self, context, state) -> None:
        status = context.get_abstract_state(self._status).get_value()
        a = _input_or(self._assessment, context, Assessment())
        new = behavior_step(self._behavior, self._clock, status, a)
        state.get_mutable_abstract_state(self._status).set_value(new)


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

    ``task`` is the `ExecutiveState` (abstract), ``plan_request`` the current `PlanRequest`
    or None (abstract, the same request until a new one replaces it), ``alpha`` (1) the speed
    modulation, ``grip`` (1: 1 close, 0 open). ``plan`` (abstract `PlanResult`) and
    ``progress`` (4: tau, duration, alpha_s, done) may be unconnected in tests.
    """

    def __init__(
        self,
        params: AttentionParams,
        behavior_names: Sequence[str],
        home_q: Sequence[float],
        time_step: float = 0.01,
    ):
        super().__init__()
        self._core = ExecutiveCore(params, home_q)
        self._statuses = {
            name: self.DeclareAbstractInputPort(f"status_{name}", AbstractValue.Make(object()))
            for name in behavior_names
        }
        self._assessment = self.DeclareAbstractInputPort(
            "assessment", AbstractValue.Make(Assessment())
        )
        self._plan = self.DeclareAbstractInputPort("plan", AbstractValue.Make(object()))
        self._progress = self.DeclareVectorInputPort("progress", 4)
        self._state = self.DeclareAbstractState(AbstractValue.Make(ExecutiveState()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(time_step, 0.0, self._update)
        ticket = {self.abstract_state_ticket(self._state)}
        self.DeclareStateOutputPort("task", self._state)
        self.DeclareAbstractOutputPort(
            "plan_request",
            lambda: AbstractValue.Make(object()),
            self._calc_request,
            prerequisites_of_calc=ticket,
        )
        self.DeclareVectorOutputPort("alpha", 1, self._calc_alpha, prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("grip", 1, self._calc_grip, prerequisites_of_calc=ticket)

    def _get(self, context) -> ExecutiveState:
        return context.get_abstract_state(self._state).get_value()

    def _update(self, context, state) -> None:
        statuses = {
            name: port.Eval(context)
            for name, port in self._statuses.items()
            if port.HasValue(context)
        }
        a = _input_or(self._assessment, context, Assessment())
        plan = _input_or(self._plan, context, None)
        progress = _input_or(self._progress, context, (0.0, 0.0, 0.0, 0.0))
        new, _ = self._core.step(
            self._get(context), statuses, a, plan, progress, context.get_time()
        )
        state.get_mutable_abstract_state(self._state).set_value(new)

    def _calc_request(self, context, output) -> None:
        output.set_value(self._get(context).request)

    def _calc_alpha(self, context, output: BasicVector) -> None:
        output.SetAtIndex(0, self._get(context).alpha)

    def _calc_grip(self, context, output: BasicVector) -> None:
        output.SetAtIndex(0, self._get(context).grip)
