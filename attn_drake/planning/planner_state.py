"""The Planner LeafSystem's abstract state and its transitions, Drake-free.

The LeafSystem (`attn_drake.systems.planner.Planner`) plans a request in the update that
first sees it; this state says what it publishes when: the result held back by the latency
model (`PlannerConfig.latency`), the FAILED result of an online replan
(`attn_drake.planning.replan`), and when the running trajectory is checked for one.
"""

from __future__ import annotations

from dataclasses import dataclass

from attn_drake.immutable import Immutable
from attn_drake.planning.replan import REPLAN
from attn_drake.tasks import FAILED, PLANNING, READY, PlanResult

NO_REQUEST = PlanResult(-1, FAILED, "no request yet")  # published before any request


@dataclass(frozen=True)
class PlannerState(Immutable):
    """`last_id`: the last request planned; `pending`: its result until `ready_at` (s);
    `published`: the result on the `plan` port; `grasps`: ((object, X_tool_object), ...),
    the grasp chosen for each object, used when it is carried later."""

    last_id: int | None = None
    pending: PlanResult | None = None
    ready_at: float = 0.0
    published: PlanResult | None = NO_REQUEST
    grasps: tuple = ()

    def is_new(self, request) -> bool:
        """Whether `request` (a `PlanRequest` or None) is one not planned yet."""
        return request is not None and request.request_id != self.last_id

    def planned(
        self, request_id: int, result: PlanResult, t: float, latency: str, grasps: dict
    ) -> PlannerState:
        """`result` of request `request_id` planned at `t`, PLANNING until it is due: at the
        next cycle (`instant`) or once its planning time has passed (`measured`)."""
        delay = result.plan_time_s if latency == "measured" else 0.0
        pending = PlanResult(request_id, PLANNING)
        return PlannerState(request_id, result, t + delay, pending, tuple(grasps.items()))

    def check_due(self, t: float, period: float, config) -> bool:
        """Whether to check the running trajectory at `t` for a replan: `config` (a
        `PlannerConfig`) replans, a READY result is published, none pending, and `t` is on
        the `replan_period_s` grid of the `period` cycles."""
        if not config.replan:
            return False
        if self.pending is not None or self.published is None or self.published.status != READY:
            return False
        k = max(1, int(round(config.replan_period_s / period)))
        return int(round(t / period)) % k == 0

    def blocked(self, request_id: int, blocker: str) -> PlannerState:
        """Request `request_id` published FAILED: `blocker` stands in the rest of its path."""
        failed = PlanResult(request_id, FAILED, f"{REPLAN}path blocked by {blocker}")
        return PlannerState(self.last_id, None, self.ready_at, failed, self.grasps)

    def released(self, t: float) -> PlannerState:
        """The pending result published once it is due at `t`."""
        if self.pending is not None and t >= self.ready_at - 1e-9:
            return PlannerState(self.last_id, None, self.ready_at, self.pending, self.grasps)
        return self
