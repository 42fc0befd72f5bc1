"""TimeScaling LeafSystem: runs the planner's trajectory at the executive's speed α (eq. 20).

A thin adapter over `attn_drake.time_scaling`. A READY `PlanResult` with a request id not
seen before starts its trajectory at τ = 0 (the planner planned it from the current state),
slowed down by `executable` so that the time-scaled jerk stays within `config.jerk_limit`;
α_s and its rate carry over, so a new trajectory never makes α_s jump. Without a trajectory
(or after it ends) the system holds the last desired configuration, initially `initial_q`
(when `initial_q` is None, the measured `arm_state` position of the first update). α_s starts
at `initial_alpha_s`, by default 0 (the arm at rest, as the executive's α = 0 in IDLE), so a
first trajectory ramps up under the comfort bounds instead of starting at full speed.

The trajectory is evaluated once per cycle, in the update: the desired state and the progress
are discrete state groups and the outputs are Drake state output ports (copies made in C++),
because the plant reads the desired state on every step and loggers read both.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from attn_drake.ssm import stop_rate
from attn_drake.tasks import PLANNING, READY, PlanResult
from attn_drake.time_scaling import (
    RESUME_WINDOW,
    TimeScalingConfig,
    advance,
    advance_protected,
    executable,
)

# Discrete state group `tracker`: α̇_c, id of the last plan started, whether a hold q is set,
# α_c (the comfort tracker's α, `advance_protected`; α_s without a monitor).
RATE, REQUEST_ID, HELD, COMFORT = 0, 1, 2, 3


class TimeScaling(LeafSystem):
    """Executes TR(τ(t)), τ(t) = τ(t − Δt) + α_s(t) Δt, for the arm's PD controller.

        .. pydrake_system::

            name: TimeScaling
            input_ports:
            - plan
            - alpha
            - arm_state
            - alpha_limit (optional)
            output_ports:
            - desired_state
            - progress
            - path_velocity
            - trajectory

        ``plan``: abstract `PlanResult`; ``alpha`` (1): commanded speed ratio in [−1, 1] (1 when
        unconnected); ``arm_state`` (2n): measured positions and velocities. ``desired_state``
        (2n): q(τ), q'(τ)·α_s. ``progress`` (4): τ, duration, α_s, done (1 when τ ≥ duration) of
    the trajectory being run (the plan slowed down by `jerk_stretch`). ``alpha_limit`` (1,
    optional, the separation monitor's): |α_s| is brought within it at the protective
    deceleration `stop_accel` (rad/s² per joint), and back up to the comfort tracker's α_c
    at the same rate after a dip (`attn_drake.time_scaling.advance_protected`; the last
    `RESUME_WINDOW` limits in the state group ``limits``). ``path_velocity`` (n): q'(τ), the
    path derivative at α = 1 (zero without a trajectory), and ``trajectory`` (abstract: that
    trajectory, None before the first plan), for the monitor.
    """

    def __init__(
        self,
        num_joints: int = 7,
        dt: float = 0.01,
        config: TimeScalingConfig | None = None,
        initial_q: np.ndarray | None = None,
        stop_accel: list[float] | None = None,
        initial_alpha_s: float = 0.0,
    ):
        super().__init__()
        self._n, self._dt = num_joints, dt
        self._stop_accel = stop_accel
        self._config = (config or TimeScalingConfig()).validate()
        if initial_q is not None and len(initial_q) != num_joints:
            raise ValueError(f"initial_q needs {num_joints} values, got {len(initial_q)}")
        limit = self._config.jerk_limit
        if limit is not None and len(limit) != num_joints:
            raise ValueError(f"jerk_limit needs {num_joints} values, got {len(limit)}")
        self._plan = self.DeclareAbstractInputPort(
            "plan", AbstractValue.Make(PlanResult(request_id=-1, status=PLANNING))
        )
        self._alpha = self.DeclareVectorInputPort("alpha", 1)
        self._arm_state = self.DeclareVectorInputPort("arm_state", 2 * num_joints)
        self._limit = self.DeclareVectorInputPort("alpha_limit", 1)
        desired = np.zeros(2 * num_joints)
        if initial_q is not None:
            desired[:num_joints] = initial_q
        self._desired = self.DeclareDiscreteState(desired)
        self._progress = self.DeclareDiscreteState(np.array([0.0, 0.0, initial_alpha_s, 1.0]))
        held = 0.0 if initial_q is None else 1.0
        self._tracker = self.DeclareDiscreteState(np.array([0.0, -1.0, held, initial_alpha_s]))
        self._limits = self.DeclareDiscreteState(np.zeros(RESUME_WINDOW - 1))  # oldest first
        self._path_velocity = self.DeclareDiscreteState(np.zeros(num_joints))
        self._trajectory = self.DeclareAbstractState(AbstractValue.Make(None))
        self.DeclarePeriodicUnrestrictedUpdateEvent(dt, 0.0, self._update)
        self.DeclareStateOutputPort("desired_state", self._desired)
        self.DeclareStateOutputPort("progress", self._progress)
        self.DeclareStateOutputPort("path_velocity", self._path_velocity)
        self.DeclareStateOutputPort("trajectory", self._trajectory)

    def _update(self, context, state) -> None:
        discrete = context.get_discrete_state()
        tau, duration, alpha_s, _ = discrete.value(self._progress).tolist()
        tracker = discrete.value(self._tracker).tolist()
        rate, request_id, held, comfort = tracker
        trajectory = context.get_abstract_state(self._trajectory).get_value()
        if not held and self._arm_state.HasValue(context):
            hold = np.zeros(2 * self._n)
            hold[: self._n] = self._arm_state.Eval(context)[: self._n]
            state.get_mutable_discrete_state(self._desired).set_value(hold)
            held = 1.0
        plan = self._plan.Eval(context) if self._plan.HasValue(context) else None
        started = False
        if (
            plan is not None
            and plan.request_id != request_id
            and plan.status == READY
            and plan.trajectory is not None
        ):
            trajectory = executable(plan.trajectory, self._config)
            request_id, started = float(plan.request_id), True
            tau, duration = 0.0, trajectory.duration
            state.get_mutable_abstract_state(self._trajectory).set_value(trajectory)
        alpha = float(self._alpha.Eval(context)[0]) if self._alpha.HasValue(context) else 1.0
        if self._stop_accel is not None and self._limit.HasValue(context):
            q_prime = context.get_discrete_state(self._path_velocity).value()
            rate_max = stop_rate(q_prime, self._stop_accel)
            earlier = discrete.value(self._limits).tolist()
            limits = [*earlier, float(self._limit.Eval(context)[0])]
            new_tau, new_alpha_s, comfort, rate = advance_protected(
                tau, alpha_s, comfort, rate, alpha, limits, rate_max, self._dt, duration,
                self._config,
            )  # fmt: skip
            if limits[1:] != earlier:
                state.get_mutable_discrete_state(self._limits).set_value(limits[1:])
        else:
            new_tau, new_alpha_s, rate = advance(
                tau, alpha_s, rate, alpha, self._dt, duration, self._config
            )
            comfort = new_alpha_s
        # compared with the stored state (a protective stop changes α_s without moving τ)
        if started or new_tau != tau or new_alpha_s != alpha_s:  # else nothing moves or changes
            tau, alpha_s = new_tau, new_alpha_s
            if trajectory is not None:
                desired = trajectory.state(tau, alpha_s)
                state.get_mutable_discrete_state(self._desired).set_value(desired)
                path = trajectory.derivative(tau, 1) if tau < duration else np.zeros(self._n)
                state.get_mutable_discrete_state(self._path_velocity).set_value(path)
            done = 1.0 if tau >= duration else 0.0
            state.get_mutable_discrete_state(self._progress).set_value(
                [tau, duration, alpha_s, done]
            )
        if [rate, request_id, held, comfort] != tracker:
            state.get_mutable_discrete_state(self._tracker).set_value(
                [rate, request_id, held, comfort]
            )
