"""The planning benchmark's ratios, on hand-made trials (sims/bench_planning.py)."""

import pytest

from attn_drake.sims.bench_planning import _ratios, summarise


def phase(cost, searched=False, optimum=None, time=0.1):
    m = {
        "status": "ready", "reason": "", "plan_time_s": time, "cost": cost,
        "mechanical_work": cost / 10, "min_human_clearance": 0.3, "execution_s": 3.0,
        "grasp": None, "searched": searched,
    }  # fmt: skip
    if optimum is not None:
        m["optimum_cost"] = optimum
    return m


def trial(trrt, rrtc, beside=False):
    return {"cluttered": False, "beside": beside, "trrt": trrt, "rrtconnect": rrtc}


A = trial(
    {"pick": phase(2.0, optimum=1.9), "give": phase(3.0, True, optimum=2.5)},
    {"pick": phase(2.0, optimum=1.9), "give": phase(4.0, True, optimum=2.8)},
)
B = trial(
    {"pick": phase(1.0, optimum=0.95), "give": phase(2.0, optimum=1.8)},
    {"pick": phase(1.0, optimum=0.95), "give": phase(2.0, optimum=1.9)},
    beside=True,
)


def test_cost_ratio_free_edge_share_and_optimum_by_hand():
    r = _ratios([A, B])
    # RRTConnect total 2 + 4 + 1 + 2 = 9, T-RRT 2 + 3 + 1 + 2 = 8; the free-edge phases
    # (neither searched) hold 2 + 1 + 2 = 5 of RRTConnect's 9; the best optimum per phase
    # 1.9 + 2.5 + 0.95 + 1.8 = 7.15.
    assert r["paired_trials"] == 2
    assert r["cost_trrt_over_rrtconnect"] == pytest.approx(8 / 9)
    assert r["free_edge_cost_share"] == pytest.approx(5 / 9)
    assert r["cost_optimum_over_rrtconnect"] == pytest.approx(7.15 / 9)


def test_failed_trials_are_left_out_of_the_ratios_and_counted_in_success():
    # The T-RRT give of the third trial failed: success 2/3, the ratios over A and B only.
    failed = trial(
        {"pick": phase(1.0), "give": {"status": "failed", "reason": "x", "plan_time_s": 2.0}},
        {"pick": phase(1.0), "give": phase(5.0)},
    )
    s = summarise([A, B, failed])
    assert s["trrt"]["success_rate"] == pytest.approx(2 / 3)
    assert s["rrtconnect"]["success_rate"] == 1.0
    assert s["trrt"]["give"]["failures"] == ["x"]
    assert s["ratio"]["paired_trials"] == 2
    assert s["ratio"]["cost_optimum_over_rrtconnect"] == pytest.approx(7.15 / 9)
    assert s["ratio_beside"]["cost_trrt_over_rrtconnect"] == pytest.approx(1.0)
