"""The planning benchmark's ratios, on hand-made trials (sims/bench/planning.py)."""

import pytest

from attn_drake.sims.bench.planning import _ratios, summarise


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


def sweep_trial(trrt, rrtc, opt):
    """A human-in-the-sweep trial (pick then place) from (cost, clearance, time) triples."""

    def phases(values):
        out = {}
        for name, (cost, clearance, time) in zip(("pick", "place"), values):
            m = phase(cost, time=time)
            m["min_human_clearance"] = clearance
            out[name] = m
        return out

    return {
        "family": "sweep", "cluttered": False, "beside": False, "phases": ("pick", "place"),
        "trrt": phases(trrt), "rrtconnect": phases(rrtc), "optimizer": phases(opt),
    }  # fmt: skip


def test_sweep_family_keys_and_ratios_by_hand():
    from attn_drake.sims.bench.planning import _flat

    s1 = sweep_trial(
        [(2.0, 0.30, 0.1), (1.0, 0.40, 0.3)],
        [(3.0, 0.10, 0.1), (1.0, 0.40, 0.2)],
        [(2.5, 0.20, 1.0), (1.0, 0.40, 1.2)],
    )
    s2 = sweep_trial(
        [(1.0, 0.20, 0.2), (1.0, 0.50, 0.4)],
        [(1.0, 0.20, 0.1), (2.0, 0.30, 0.3)],
        [(1.0, 0.20, 0.6), (1.5, 0.30, 0.9)],
    )
    flat = _flat(summarise([A, B, s1, s2]))
    # T-RRT total 2 + 1 + 1 + 1 = 5 over RRTConnect's 3 + 1 + 1 + 2 = 7 and the optimizer's
    # 2.5 + 1 + 1 + 1.5 = 6; clearance: the mean over trials of each trial's smaller phase
    # value, T-RRT (0.30 + 0.20) / 2 over RRTConnect's (0.10 + 0.20) / 2; planning time
    # 1.0 over 3.7.
    assert flat["sweep.ratio.cost_trrt_over_rrtconnect"] == pytest.approx(5 / 7)
    assert flat["sweep.ratio.clearance_trrt_over_rrtconnect"] == pytest.approx(0.5 / 0.3)
    assert flat["sweep.ratio.cost_trrt_over_optimizer"] == pytest.approx(5 / 6)
    assert flat["sweep.ratio.plan_time_trrt_over_optimizer"] == pytest.approx(1.0 / 3.7)
    assert flat["sweep.trrt.success_rate"] == 1.0
    assert flat["sweep.trrt.place.plan_time_s.max"] == pytest.approx(0.4)
    # the paper family keeps its keys (A, B: no optimizer, pick then give)
    assert flat["trrt.success_rate"] == 1.0
    assert flat["trrt.give.plan_time_s.p95"] == pytest.approx(0.1)
    assert flat["ratio.cost_trrt_over_rrtconnect"] == pytest.approx(8 / 9)
    assert "ratio.cost_trrt_over_optimizer" not in flat


def test_field_of_view_by_hand():
    import numpy as np

    from attn_drake.sims.bench.planning import in_view

    # eye at the origin looking along +x; 60° is the half angle: atan(1.7) = 59.5° is in,
    # atan(1.8) = 60.9° is out, behind is out.
    points = np.array([[1.0, 0.0, 0.0], [1.0, 1.7, 0.0], [1.0, 0.0, -1.8], [-1.0, 0.0, 0.0]])
    np.testing.assert_array_equal(in_view(points, [0, 0, 0], [2.0, 0, 0]), [1, 1, 0, 0])
