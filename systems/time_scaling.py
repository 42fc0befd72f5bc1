"""TimeScaling LeafSystem: runs the planner's trajectory at the executive's speed α (eq. 20).

A thin adapter over `attn_drake.time_scaling.step`. A READY `PlanResult` with a request id not
seen before starts its trajectory at τ = 0 (the planner planned it from the current state);
α_s and its rate carry over, so a new trajectory never makes α_s jump. Without a trajectory
(or after it ends) the system holds the last desired configuration, initially `initial_q`
(when `initial_q` is None, the measured `arm_state` position of the first update).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from attn_drake.planning.trajectory import JointTrajectory
from attn_drake.tasks import PLANNING, READY, PlanResult
from attn_drake.time_scaling import ScalingState, TimeScalingConfig, step

TAU, ALPHA_S, RATE = 0, 1, 2


@dataclass(frozen=True)
class _Motion:
    request_id: int = -1  # of the last trajectory started
    trajectory: JointTrajectory | None = None
    hold: tuple[float, ...] | None = None  # where to stay without a trajectory


class TimeScaling(LeafSystem):
    """Executes TR(τ(t)), τ(t) = τ(t − Δt) + α_s(t) Δt, for the arm's PD controller.

    .. pydrake_system::

        name: TimeScaling
        input_ports:
        - plan
        - alpha
        - arm_state
        output_ports:
        - desired_state
        - progress

    ``plan``: abstract `PlanResult`; ``alpha`` (1): commanded speed ratio in [−1, 1] (1 when
    unconnected); ``arm_state`` (2n): measured positions and velocities. ``desired_state``
    (2n): q(τ), q'(τ)·α_s. ``progress`` (4): τ, duration, α_s, done (1 when τ ≥ duration).
    """

    def __init__(
        self,
        num_joints: int = 7,
        dt: float = 0.01,
        config: TimeScalingConfig | None = None,
        initial_q: np.ndarray | None = None,
    ):
        super().__init__()
        self._n, self._dt = num_joints, dt
        self._config = (config or TimeScalingConfig()).validate()
        if initial_q is not None and len(initial_q) != num_joints:
            raise ValueError(f"initial_q needs {num_joints} values, got {len(initial_q)}")
        hold = None if initial_q is None else tuple(float(x) for x in initial_q)
        self._plan = self.DeclareAbstractInputPort(
            "plan", AbstractValue.Make(PlanResult(request_id=-1, status=PLANNING))
        )
        self._alpha = self.DeclareVectorInputPort("alpha", 1)
        self._arm_state = self.DeclareVectorInputPort("arm_state", 2 * num_joints)
        self._scaling = self.DeclareDiscreteState(np.array([0.0, 1.0, 0.0]))
        self._motion = self.DeclareAbstractState(AbstractValue.Make(_Motion(hold=hold)))
        self.DeclarePeriodicUnrestrictedUpdateEvent(dt, 0.0, self._update)
        state = {self.all_state_ticket()}
        self.DeclareVectorOutputPort(
            "desired_state", 2 * num_joints, self._calc_desired, prerequisites_of_calc=state
        )
        self.DeclareVectorOutputPort(
            "progress", BasicVector(4), self._calc_progress, prerequisites_of_calc=state
        )

    def _update(self, context, state) -> None:
        motion = context.get_abstract_state(self._motion).get_value()
        x = context.get_discrete_state(self._scaling).get_value()
        scaling = ScalingState(float(x[TAU]), float(x[ALPHA_S]), float(x[RATE]))
        if motion.hold is None and motion.trajectory is None and self._arm_state.HasValue(context):
            q = self._arm_state.Eval(context)[: self._n]
            motion = _Motion(motion.request_id, None, tuple(float(v) for v in q))
        plan = self._plan.Eval(context) if self._plan.HasValue(context) else None
        if (
            plan is not None
            and plan.status == READY
            and plan.trajectory is not None
            and plan.request_id != motion.request_id
        ):
            motion = _Motion(plan.request_id, plan.trajectory, motion.hold)
            scaling = ScalingState(0.0, scaling.alpha_s, scaling.alpha_rate)
        alpha = float(self._alpha.Eval(context)[0]) if self._alpha.HasValue(context) else 1.0
        if motion.trajectory is not None:
            scaling = step(scaling, alpha, self._dt, motion.trajectory.duration, self._config)
            hold = tuple(float(v) for v in motion.trajectory.value(scaling.tau))
            motion = _Motion(motion.request_id, motion.trajectory, hold)
        else:
            scaling = step(scaling, alpha, self._dt, 0.0, self._config)
        state.get_mutable_abstract_state(self._motion).set_value(motion)
        state.get_mutable_discrete_state(self._scaling).set_value(
            [scaling.tau, scaling.alpha_s, scaling.alpha_rate]
        )

    def _calc_desired(self, context, output) -> None:
        motion = context.get_abstract_state(self._motion).get_value()
        x = context.get_discrete_state(self._scaling).get_value()
        out = np.zeros(2 * self._n)
        if motion.trajectory is not None:
            out[: self._n] = motion.trajectory.value(x[TAU])
            out[self._n :] = motion.trajectory.derivative(x[TAU], 1) * x[ALPHA_S]
        elif motion.hold is not None:
            out[: self._n] = motion.hold
        output.SetFromVector(out)

    def _calc_progress(self, context, output) -> None:
        motion = context.get_abstract_state(self._motion).get_value()
        x = context.get_discrete_state(self._scaling).get_value()
        duration = motion.trajectory.duration if motion.trajectory is not None else 0.0
        done = 1.0 if x[TAU] >= duration else 0.0
        output.SetFromVector([x[TAU], duration, x[ALPHA_S], done])
