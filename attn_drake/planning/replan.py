"""Online replanning around people (issue 13): the words the planner and the executive share.

The planner's LeafSystem (`attn_drake.systems.planner.Planner`, `PlannerConfig.replan`)
watches the rest of the trajectory being run; when it comes within the human clearance of a
person who moved into it (the arm where it is now still clear), it publishes the running
request as FAILED with a reason starting with `REPLAN`. The executive then plans the same
sub-step again from the arm's current state (a new request), instead of letting the arm run
into the person's clearance or wait for the stall timeout; that new plan is READY (a new
trajectory) or FAILED with its own reason, handled as any plan.
"""

from __future__ import annotations

import numpy as np

REPLAN = "replan: "  # prefix of a PlanResult reason that asks for a new plan of the step


def is_replan(reason: str) -> bool:
    return reason.startswith(REPLAN)


def moving(h, still_speed: float) -> bool:
    """Whether the pelvis or a hand of `h` (a `HumanState`) moves faster than `still_speed`
    (m/s): such a person is not replanned around yet (AVOID guards meanwhile)."""
    speeds = [np.linalg.norm(h.velocity), *(np.linalg.norm(v) for v in h.hand_velocities.values())]
    return bool(np.max(np.nan_to_num(speeds, nan=np.inf)) > still_speed)


def remaining_times(tau: float, run_duration: float, plan_duration: float, dt: float):
    """Plan times from the running trajectory's tau to its end, `dt` apart (the end
    included). The run may be the plan slowed down uniformly (TimeScaling's jerk stretch,
    `run_duration` ≥ `plan_duration`): tau maps to tau · plan_duration / run_duration."""
    if run_duration <= 0.0 or plan_duration <= 0.0:
        return np.zeros(0)
    s = min(max(tau, 0.0) * plan_duration / run_duration, plan_duration)
    return np.append(np.arange(s, plan_duration, dt), plan_duration)
