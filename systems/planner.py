"""The planner's LeafSystem: each new plan request planned by the human-aware planner.

The planning and the replan check are `attn_drake.systems.planning.HumanAwarePlanner`'s;
what is published when (latency, replanning) is `attn_drake.planning.planner_state`'s. This
adapter reads the ports into them and keeps their `PlannerState` in its abstract state.
"""

from __future__ import annotations

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from attn_drake import lwr
from attn_drake.holding import ROBOT
from attn_drake.human import HumanState
from attn_drake.planning.config import PlannerConfig
from attn_drake.planning.planner_state import PlannerState
from attn_drake.station import StationConfig
from attn_drake.systems.planning import HumanAwarePlanner


class Planner(LeafSystem):
    """Plans each new request (a new `request_id`) and publishes the `PlanResult`.

    .. pydrake_system::

        name: Planner
        input_ports:
        - plan_request
        - arm_state
        - human_<name> (one per human)
        - held_by
        - progress
        - body_poses (only with station_plant)
        output_ports:
        - plan

    `plan_request`: abstract `PlanRequest` or None; `arm_state`: 14 (q, v); `human_<name>`:
    abstract `HumanState`; `held_by`: abstract dict object -> holder ("robot" or a human's
    name); `body_poses`: the station plant's body poses, from which the planning scene takes
    the graspable objects' poses at each request (without it they stay where the
    `StationConfig` puts them); `progress` (4, optional): TimeScaling's tau, duration,
    alpha_s, done, for online replanning (`PlannerConfig.replan`).
    `plan`: abstract `PlanResult` (request_id −1 before any request). Planning runs inside
    the 10 ms update that first sees the request (latency and replanning: module docstring
    of `attn_drake.systems.planning.human_aware`); the planning scene is a cache rebuilt
    from the inputs at each request.
    """

    def __init__(
        self,
        human_names: list[str],
        station: StationConfig | None = None,
        config: PlannerConfig | None = None,
        planner: HumanAwarePlanner | None = None,
        period: float = 0.01,
        station_plant=None,
        handover_envelope: float | None = None,
        costmaps=None,
        seed: int = 0,
    ):
        """`planner`: the core to use (default: one made from `station`, `config`, the
        diagram's `costmaps`, `handover_envelope` and the run's planner `seed`)."""
        super().__init__()
        self.core = planner or HumanAwarePlanner(station, config, costmaps, handover_envelope, seed)
        self.body_poses_port = None
        if station_plant is not None:
            self.body_poses_port = self.DeclareAbstractInputPort(
                "body_poses", station_plant.get_body_poses_output_port().Allocate()
            )
            plant = station_plant
            self.object_bodies = {  # object -> index of its body in `body_poses`
                n: int(plant.GetBodyIndices(plant.GetModelInstanceByName(n))[0])
                for n in self.core.scene.objects
            }
        self.request_port = self.DeclareAbstractInputPort("plan_request", AbstractValue.Make(None))
        self.arm_port = self.DeclareVectorInputPort("arm_state", BasicVector(2 * lwr.NUM_JOINTS))
        self.human_ports = {
            n: self.DeclareAbstractInputPort(f"human_{n}", AbstractValue.Make(HumanState(n)))
            for n in human_names
        }
        self.held_port = self.DeclareAbstractInputPort("held_by", AbstractValue.Make({}))
        self.progress_port = self.DeclareVectorInputPort("progress", BasicVector(4))
        self._period = period
        initial = PlannerState()
        self.state_index = self.DeclareAbstractState(AbstractValue.Make(initial))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)
        self.DeclareAbstractOutputPort(
            "plan",
            lambda: AbstractValue.Make(initial.published),
            self._output,
            prerequisites_of_calc={self.abstract_state_ticket(self.state_index)},
        )

    def observe(self, context):
        """(q, humans, held, held_by) as the update reads them at `context`, the core's
        planning scene and grasps set from them (`sims/plan_once.py` plans from this too)."""
        q, humans = self._arm_and_humans(context)
        held_by = self.held_port.Eval(context) or {}
        held = next((o for o, who in held_by.items() if who == ROBOT), None)
        poses = None
        if self.body_poses_port is not None:
            X_WB = self.body_poses_port.Eval(context)
            poses = {name: X_WB[index] for name, index in self.object_bodies.items()}
        grasps = context.get_abstract_state(self.state_index).get_value().grasps
        self.core.observe(dict(grasps), q, held, poses)
        return q, humans, held, held_by

    def _update(self, context, state) -> None:
        s: PlannerState = context.get_abstract_state(self.state_index).get_value()
        request = self.request_port.Eval(context)
        t, c = context.get_time(), self.core.config
        check = self.progress_port.HasValue(context) and s.check_due(t, self._period, c)
        if s.is_new(request):
            result = self.core.plan(request, *self.observe(context))
            s = s.planned(request.request_id, result, t, c.latency, self.core.grasps)
        elif request is not None and check:
            blocker = self._blocker(context, request, s.published)
            if blocker is not None:
                s = s.blocked(request.request_id, blocker)
        state.get_mutable_abstract_state(self.state_index).set_value(s.released(t))

    def _blocker(self, context, request, plan) -> str | None:
        """Who blocks the rest of `plan`'s running trajectory, if anyone."""
        tau, duration, _, done = self.progress_port.Eval(context)
        if plan.trajectory is None or done >= 0.5:
            return None
        q, humans = self._arm_and_humans(context)
        return self.core.blocker_ahead(request, q, humans, plan.trajectory, tau, duration)

    def _arm_and_humans(self, context):
        q = self.arm_port.Eval(context)[: lwr.NUM_JOINTS]
        return q, {n: p.Eval(context) for n, p in self.human_ports.items()}

    def _output(self, context, output) -> None:
        output.set_value(context.get_abstract_state(self.state_index).get_value().published)
