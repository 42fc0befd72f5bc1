"""The Planner's state transitions (`attn_drake.planning.planner_state`), by hand."""

from dataclasses import replace

from attn_drake.planning.config import PlannerConfig
from attn_drake.planning.planner_state import NO_REQUEST, PlannerState
from attn_drake.planning.replan import is_replan
from attn_drake.tasks import FAILED, PLANNING, READY, PlanRequest, PlanResult


def _request(k):
    return PlanRequest(k, "PICK", "approach", None)


def test_a_result_is_held_back_until_its_planning_time_has_passed():
    s = PlannerState()
    assert s.published == NO_REQUEST and s.is_new(_request(1)) and not s.is_new(None)
    result = replace(PlanResult(1, READY), plan_time_s=0.25)
    measured = s.planned(1, result, 2.0, "measured", {"box": "X"})
    assert not measured.is_new(_request(1)) and measured.is_new(_request(2))
    assert measured.published == PlanResult(1, PLANNING) and measured.grasps == (("box", "X"),)
    assert measured.released(2.24).published.status == PLANNING  # due at 2.25 s
    assert measured.released(2.25).published == result and measured.released(2.25).pending is None
    instant = s.planned(1, result, 2.0, "instant", {})
    assert instant.released(2.0).published == result  # due at once: the next cycle publishes


def test_the_replan_check_runs_on_its_grid_only_while_a_ready_plan_runs():
    config = PlannerConfig(replan=True, replan_period_s=0.05)
    ready = PlannerState(1, None, 0.0, PlanResult(1, READY))
    assert [ready.check_due(k * 0.01, 0.01, config) for k in range(10, 16)] == [
        True, False, False, False, False, True
    ]  # fmt: skip
    assert not ready.check_due(0.10, 0.01, PlannerConfig(replan=False))
    assert not PlannerState(1, PlanResult(1, READY), 0.2, PlanResult(1, PLANNING)).check_due(
        0.10, 0.01, config
    )
    blocked = ready.blocked(1, "fay")
    assert blocked.published.status == FAILED and is_replan(blocked.published.reason)
    assert "fay" in blocked.published.reason and not blocked.check_due(0.10, 0.01, config)
