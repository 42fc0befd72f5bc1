"""Attention parameters loading/validation and the behaviour and executive LeafSystems."""

import copy
import dataclasses

import pytest
from pydrake.common.value import AbstractValue
from pydrake.common.yaml import yaml_load_typed
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantValueSource, ConstantVectorSource

from attn_drake.assessment import Assessment, ObjectAssessment
from attn_drake.behaviors import BEHAVIORS, BehaviorStatus, Target, make_behavior
from attn_drake.clock import AttentionalClock, FixedPeriod
from attn_drake.executive import ExecutiveState
from attn_drake.params import (
    AttentionParams,
    AvoidParams,
    ExecutiveParams,
    HandoverParams,
    SearchParams,
)
from attn_drake.systems.attention import AttentionalBehavior, Executive
from attn_drake.tasks import GOAL_GRASP, IDLE, PICK, READY, PlanResult

P = AttentionParams()
HOME = (0.0,) * 7
SCENE = Assessment(objects=(ObjectAssessment("tape_box", d_go=0.35, c_reach_ro=0.2),))


def test_defaults_are_table_1():
    p = AttentionParams().validate()
    assert (p.track.beta, p.track.gamma, p.track.delta) == (4.5, 0.33, -11.5)
    assert (p.avoid.beta, p.avoid.gamma, p.avoid.delta, p.avoid.lam) == (2.01, 1.08, 0.33, 1.67)
    assert (p.give.beta, p.receive.beta, p.pick.d_max, p.place.d_max) == (0.8, 0.75, 0.7, 0.7)
    assert (p.k_visibility, p.k_reachability, p.executive.k_new_old) == (0.5, 0.5, 3)
    assert (p.search.period, p.p_min, p.p_max, p.v_max, p.robot_max_speed) == (10, 1, 10, 3.0, 2.0)


@pytest.mark.parametrize(
    "changes, message",
    [
        ({"p_min": 11}, "p_min = 11 exceeds p_max = 10"),
        ({"avoid": AvoidParams(beta=-1.0)}, "avoid.beta = -1.0 must be >= 0"),
        ({"k_visibility": 1.5}, "k_visibility = 1.5 must lie in [0, 1]"),
        ({"receive": HandoverParams(beta=2.0)}, "receive.beta = 2.0"),
        ({"executive": ExecutiveParams(repeat_activations=0)}, "executive.repeat_activations = 0"),
        ({"avoid": AvoidParams(stop_distance=-0.1)}, "avoid.stop_distance = -0.1 must be >= 0"),
        ({"avoid": AvoidParams(resume_distance=0.2)}, "avoid.resume_distance = 0.2 must exceed"),
        ({"search": SearchParams(period=12)}, "search.period = 12"),
    ],
)
def test_validate_names_the_field(changes, message):
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("]", r"\]")):
        dataclasses.replace(AttentionParams(), **changes).validate()


def _simulate(system, context, t):
    sim = Simulator(system, context)
    sim.AdvanceTo(t)
    return sim.get_context()


def test_behavior_system_fix_value_eval():
    system = AttentionalBehavior(make_behavior("pick", P), AttentionalClock())
    context = system.CreateDefaultContext()
    system.GetInputPort("assessment").FixValue(context, SCENE)
    initial = system.GetOutputPort("status").Eval(context)
    assert (initial.released, initial.level) == (False, 10)
    # Updates at t = 0 (activation, d_go 0.35 -> period 5), 0.01 .. 0.04 (no activation).
    status = system.GetOutputPort("status").Eval(_simulate(system, context, 0.045))
    assert (status.released, status.period, status.alpha) == (True, 5, 0.5)
    assert (status.clock.t, status.clock.t_last, status.activated) == (5, 1, False)


def test_status_numbers_follow_the_status():
    system = AttentionalBehavior(make_behavior("pick", P), AttentionalClock())
    context = system.CreateDefaultContext()
    system.GetInputPort("assessment").FixValue(context, SCENE)
    numbers = system.GetOutputPort("status_numbers")
    assert list(numbers.Eval(context)) == [1.0, 0.0, 0.0, 1.0]  # initial: period 1, alpha 1
    context = _simulate(system, context, 0.005)  # the activation at t = 0
    assert list(numbers.Eval(context)) == [5.0, 1.0, 1.0, 0.5]  # d_go 0.35: period 5
    context = _simulate(system, context, 0.015)  # t = 0.01: the clock only ticks
    assert list(numbers.Eval(context)) == [5.0, 0.0, 1.0, 0.5]
    for i in range(system.num_input_ports()):
        assert not system.HasDirectFeedthrough(i, 1)


class _Broken(LeafSystem):
    """An assessment source whose calculation fails."""

    def __init__(self):
        super().__init__()
        self.DeclareAbstractOutputPort(
            "assessment", lambda: AbstractValue.Make(Assessment()), self._calc
        )

    def _calc(self, context, output):
        raise RuntimeError("assessment failed upstream")


def test_an_upstream_error_is_not_read_as_an_unconnected_input():
    builder = DiagramBuilder()
    source = builder.AddSystem(_Broken())
    behavior = builder.AddSystem(AttentionalBehavior(make_behavior("pick", P), AttentionalClock()))
    builder.Connect(source.get_output_port(), behavior.GetInputPort("assessment"))
    with pytest.raises(RuntimeError, match="assessment failed upstream"):
        Simulator(builder.Build()).AdvanceTo(0.01)


def test_executive_system_fix_value_eval():
    system = Executive(P, ["pick", "avoid"], HOME)
    names = [system.get_input_port(i).get_name() for i in range(system.num_input_ports())]
    assert names == ["status_pick", "status_avoid", "assessment", "plan", "progress"]
    context = system.CreateDefaultContext()
    pick = BehaviorStatus(  # as if PICK were activated every cycle (fixed period 1)
        "pick", activated=True, released=True, level=5, alpha=0.5, target=Target(object="x")
    )
    system.GetInputPort("status_pick").FixValue(context, pick)
    assert system.GetOutputPort("task").Eval(context).task == IDLE
    assert system.GetOutputPort("plan_request").Eval(context) is None
    context = _simulate(system, context, 0.025)  # three activations: the repeat filter passes
    assert system.GetOutputPort("task").Eval(context).task == PICK
    request = system.GetOutputPort("plan_request").Eval(context)
    assert (request.request_id, request.goal.kind, request.goal.object) == (1, GOAL_GRASP, "x")
    assert system.GetOutputPort("alpha").Eval(context)[0] == 0.0
    system.GetInputPort("plan").FixValue(context, PlanResult(1, READY))
    context = _simulate(system, context, 0.035)
    assert system.GetOutputPort("alpha").Eval(context)[0] == 0.5
    assert system.GetOutputPort("grip").Eval(context)[0] == 0.0
    assert list(system.GetOutputPort("task_numbers").Eval(context)) == [1.0, 0.5, 0.0]  # PICK
    for i in range(system.num_input_ports()):
        for j in range(system.num_output_ports()):
            assert not system.HasDirectFeedthrough(i, j)


def test_fixed_period_one_activates_every_cycle_in_a_diagram():
    builder = DiagramBuilder()
    scene = builder.AddSystem(ConstantValueSource(AbstractValue.Make(SCENE)))
    every = builder.AddNamedSystem(
        "pick_every", AttentionalBehavior(make_behavior("pick", P), FixedPeriod(1))
    )
    attentional = builder.AddNamedSystem(
        "pick", AttentionalBehavior(make_behavior("pick", P), AttentionalClock())
    )
    executive = builder.AddNamedSystem("executive", Executive(P, ["pick"], HOME))
    progress = builder.AddSystem(ConstantVectorSource([0.0, 0.0, 0.0, 0.0]))
    for system in (every, attentional):
        builder.Connect(scene.get_output_port(0), system.GetInputPort("assessment"))
    builder.Connect(scene.get_output_port(0), executive.GetInputPort("assessment"))
    builder.Connect(attentional.GetOutputPort("status"), executive.GetInputPort("status_pick"))
    builder.Connect(progress.get_output_port(0), executive.GetInputPort("progress"))
    diagram = builder.Build()
    sim = Simulator(diagram)
    fired_every, fired_attn = 0, 0
    for k in range(1, 21):
        sim.AdvanceTo(k * 0.01 - 0.005)
        ctx = sim.get_context()
        s1 = every.GetOutputPort("status").Eval(every.GetMyContextFromRoot(ctx))
        s2 = attentional.GetOutputPort("status").Eval(attentional.GetMyContextFromRoot(ctx))
        fired_every += s1.activated
        fired_attn += s2.activated
        assert s1.clock.t == k and s1.period == 1 and s1.level == 5
    assert fired_every == 20
    assert fired_attn == 4  # cycles 1, 6, 11, 16 (period 5)
    task = executive.GetOutputPort("task").Eval(executive.GetMyContextFromRoot(sim.get_context()))
    assert task.task == PICK and task.target == Target(object="tape_box")


def test_all_behaviours_initial_status():
    for name in BEHAVIORS:
        system = AttentionalBehavior(make_behavior(name, P), AttentionalClock())
        status = system.GetOutputPort("status").Eval(system.CreateDefaultContext())
        assert (status.name, status.period, status.level, status.released) == (name, 1, 10, False)


@dataclasses.dataclass
class ClockChoice:
    clock: AttentionalClock | FixedPeriod = dataclasses.field(default_factory=AttentionalClock)


def test_clock_picked_by_yaml_tag():
    assert yaml_load_typed(schema=ClockChoice, data="clock: !FixedPeriod {p: 1}").clock == (
        FixedPeriod(1)
    )
    chosen = yaml_load_typed(schema=ClockChoice, data="clock: !AttentionalClock {}")
    assert chosen.clock == AttentionalClock()
    with pytest.raises(ValueError, match="FixedPeriod.p"):
        AttentionalBehavior(make_behavior("pick", P), FixedPeriod(0))


def test_state_values_are_shared_by_deepcopy():
    """Drake deep-copies abstract state on every update; immutable values need no copy."""
    status = BehaviorStatus("pick", target=Target(object="x"))
    state = ExecutiveState(task=PICK, target=Target(object="x"))
    assert copy.deepcopy(status) is status and copy.deepcopy(state) is state
