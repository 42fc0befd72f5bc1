"""The planner's LeafSystem: each new plan request planned by the human-aware planner.

The planning itself (goal resolution, handovers, T-RRT / RRTConnect, smoothing, timing,
checks; its decisions) is `attn_drake.systems.planning.HumanAwarePlanner`; this adapter reads
the ports, keeps the published result and the objects' grasps in its abstract state, models
the latency (`instant` / `measured`) and checks the running trajectory for online replanning
(`PlannerConfig.replan`).
"""

from __future__ import annotations

from dataclasses import dataclass

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from attn_drake import lwr
from attn_drake.holding import ROBOT
from attn_drake.human import HumanState
from attn_drake.immutable import Immutable
from attn_drake.planning.config import PlannerConfig
from attn_drake.planning.goals import BASKET_SPOTS
from attn_drake.planning.replan import REPLAN, remaining_times
from attn_drake.station import StationConfig
from attn_drake.systems.planning import HumanAwarePlanner
from attn_drake.tasks import FAILED, PLANNING, READY, PlanResult

# the names importers know from here (the planner's core moved to `attn_drake.systems.planning`,
# its configuration to `attn_drake.planning.config`)
__all__ = ["BASKET_SPOTS", "HumanAwarePlanner", "Planner"]


@dataclass(frozen=True)
class _State(Immutable):
    last_id: int | None
    pending: PlanResult | None
    ready_at: float
    published: PlanResult | None
    grasps: tuple  # ((object, X_tool_object), ...)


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
    the 10 ms update that first sees the request; the latency and replanning models are
    described in `attn_drake.systems.planning.human_aware`. The grasp chosen for each object
    (its X_tool_object, used when that object is carried later) lives in the abstract state;
    the planning scene is a cache rebuilt from the inputs at each request.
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
            self.object_bodies = {
                name: int(
                    station_plant.GetBodyIndices(station_plant.GetModelInstanceByName(name))[0]
                )
                for name in self.core.scene.objects
            }
        self.request_port = self.DeclareAbstractInputPort("plan_request", AbstractValue.Make(None))
        self.arm_port = self.DeclareVectorInputPort("arm_state", BasicVector(2 * lwr.NUM_JOINTS))
        self.human_ports = {
            name: self.DeclareAbstractInputPort(
                f"human_{name}", AbstractValue.Make(HumanState(name))
            )
            for name in human_names
        }
        self.held_port = self.DeclareAbstractInputPort("held_by", AbstractValue.Make({}))
        self.progress_port = self.DeclareVectorInputPort("progress", BasicVector(4))
        self._period = period
        initial = PlanResult(-1, FAILED, "no request yet")
        self.state_index = self.DeclareAbstractState(
            AbstractValue.Make(_State(None, None, 0.0, initial, ()))
        )
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)
        self.DeclareAbstractOutputPort(
            "plan",
            lambda: AbstractValue.Make(initial),
            self._output,
            prerequisites_of_calc={self.abstract_state_ticket(self.state_index)},
        )

    def _update(self, context, state) -> None:
        s: _State = context.get_abstract_state(self.state_index).get_value()
        request = self.request_port.Eval(context)
        t = context.get_time()
        if request is not None and request.request_id != s.last_id:
            q = self.arm_port.Eval(context)[: lwr.NUM_JOINTS]
            humans = {n: p.Eval(context) for n, p in self.human_ports.items()}
            held_by = self.held_port.Eval(context) or {}
            held = next((o for o, who in held_by.items() if who == ROBOT), None)
            self.core.grasps = dict(s.grasps)
            if self.body_poses_port is not None:
                poses = self.body_poses_port.Eval(context)
                scene = self.core.scene
                scene.hold(None)
                for name, index in self.object_bodies.items():
                    scene.set_object_pose(name, poses[index])
                if held is not None:  # the grasp as it is, not as it was planned
                    X = scene.X_W_tool(q).inverse() @ poses[self.object_bodies[held]]
                    self.core.grasps[held] = X
            result = self.core.plan(request, q, humans, held, held_by)
            delay = result.plan_time_s if self.core.config.latency == "measured" else 0.0
            pending = PlanResult(request.request_id, PLANNING)
            grasps = tuple(self.core.grasps.items())
            s = _State(request.request_id, result, t + delay, pending, grasps)
        elif request is not None and self._replan_due(context, s, t):
            blocker = self._blocker(context, request, s.published)
            if blocker is not None:
                reason = f"{REPLAN}path blocked by {blocker}"
                failed = PlanResult(request.request_id, FAILED, reason)
                s = _State(s.last_id, None, s.ready_at, failed, s.grasps)
        if s.pending is not None and t >= s.ready_at - 1e-9:
            s = _State(s.last_id, None, s.ready_at, s.pending, s.grasps)
        state.get_mutable_abstract_state(self.state_index).set_value(s)

    def _replan_due(self, context, s: _State, t: float) -> bool:
        """Whether to check the running trajectory now (module docstring)."""
        c = self.core.config
        if not (c.replan and self.progress_port.HasValue(context)):
            return False
        if s.pending is not None or s.published is None or s.published.status != READY:
            return False
        k = max(1, int(round(c.replan_period_s / self._period)))
        return int(round(t / self._period)) % k == 0

    def _blocker(self, context, request, plan: PlanResult) -> str | None:
        """Who blocks the rest of `plan`'s trajectory (`HumanAwarePlanner.blocker`), if anyone."""
        tau, duration, _, done = self.progress_port.Eval(context)
        traj = plan.trajectory
        if traj is None or done >= 0.5:
            return None
        ts = remaining_times(tau, duration, traj.duration, self.core.config.check_dt)
        if len(ts) == 0:
            return None
        q = self.arm_port.Eval(context)[: lwr.NUM_JOINTS]
        humans = {n: p.Eval(context) for n, p in self.human_ports.items()}
        return self.core.blocker(request, q, humans, traj.sample(ts))

    def _output(self, context, output) -> None:
        output.set_value(context.get_abstract_state(self.state_index).get_value().published)
