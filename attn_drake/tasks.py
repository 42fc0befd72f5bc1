"""Messages between the executive, the planner and the controller (Drake-free value types).

The executive asks for motions with a `PlanRequest` naming a semantic `Goal`; the planner
answers with a `PlanResult` that carries a timed joint trajectory or a failure reason. Request
ids increase by one per request, so a late answer to an abandoned request is recognised.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from attn_drake.immutable import Immutable

# Tasks (the executive's states besides IDLE) and their dominant behaviours.
IDLE, PICK, PLACE, GIVE, RECEIVE = "IDLE", "PICK", "PLACE", "GIVE", "RECEIVE"
FALLBACK = "FALLBACK"  # the safe fallback after a task was given up (executive)
TASKS = (PICK, PLACE, GIVE, RECEIVE, FALLBACK)

# Goal kinds understood by the planner.
GOAL_GRASP = "grasp"  # reach a grasp of `object` (grasp planner chooses the grasp)
GOAL_PLACE = "place"  # bring the held object above the place target `target`
GOAL_HANDOVER = "handover"  # reach the transfer point of `human`'s `hand`
GOAL_CONFIG = "config"  # reach the joint configuration `q`
GOAL_OFFSET = "offset"  # move the tool by `offset` (world frame, metres) from where it is
GOAL_RETREAT = "retreat"  # move the tool `offset` = (back, left, up) m away from `human`'s `hand`
GOAL_KINDS = (GOAL_GRASP, GOAL_PLACE, GOAL_HANDOVER, GOAL_CONFIG, GOAL_OFFSET, GOAL_RETREAT)

# Planner status values.
PLANNING, READY, FAILED = "planning", "ready", "failed"


@dataclass(frozen=True)
class Goal(Immutable):
    kind: str
    object: str | None = None
    target: str | None = None
    human: str | None = None
    hand: str | None = None
    q: tuple[float, ...] | None = None
    offset: tuple[float, float, float] | None = None

    def __post_init__(self):
        if self.kind not in GOAL_KINDS:
            raise ValueError(f"unknown goal kind {self.kind!r}; expected one of {GOAL_KINDS}")


@dataclass(frozen=True)
class PlanRequest(Immutable):
    request_id: int
    task: str  # one of TASKS
    step: str  # the task's sub-step, e.g. "approach", "lift", "retract"
    goal: Goal
    holding: str | None = None  # object carried along the motion (collision-checked)


@dataclass(frozen=True)
class PlanResult(Immutable):
    request_id: int
    status: str  # PLANNING, READY or FAILED
    reason: str = ""
    trajectory: Any = None  # attn_drake.planning.trajectory.JointTrajectory when READY
    plan_time_s: float = 0.0
    cost: float = 0.0
    info: tuple[tuple[str, Any], ...] = ()  # e.g. (("grasp", "top_yaw90"),)
