"""The paper's experiment and the ablation (sims/experiment.py): the figures by hand, and the
pipeline on 2 x 2 short trials (the fixed-1 condition activates every behaviour every cycle)."""

import json

import numpy as np
import pytest

from attn_drake.sims import experiment as ex
from attn_drake.sims.scenario import load_scenario


def test_story_scenarios_load_and_vary_per_trial_not_per_call(tmp_path):
    a, b = ex.story_yaml(0, 1, 0), ex.story_yaml(0, 1, 1)
    assert a == ex.story_yaml(0, 1, 0) and a != b
    path = tmp_path / "s.yaml"
    path.write_text(a)
    _, scenario = load_scenario(str(path), ex.CONDITIONS["fixed_1"][1])
    human = scenario.humans[0]
    assert human.height == human.driver.traits.height == ex.draw_traits(0, 1).height
    assert scenario.behaviors.fixed_period_all == 1
    assert scenario.random_seed == ex.trial_seed(0, 1, 0)
    _, no_avoid = load_scenario(str(path), ex.CONDITIONS["no_avoid"][1])
    assert "avoid" not in no_avoid.behaviors.enabled and len(no_avoid.behaviors.enabled) == 6


def phase(task, start, end, success=True, reason="done"):
    return {"task": task, "start_s": start, "end_s": end, "success": success, "reason": reason}


def test_table2_by_hand():
    phases = [phase("PICK", 0, 10), phase("PLACE", 10, 20), phase("PICK", 20, 26),
              phase("GIVE", 26, 40)]  # fmt: skip
    times = [("PICK", 0.5), ("PICK", 0.25), ("PLACE", 1.0), ("PICK", 2.0), ("GIVE", 3.0),
             ("GIVE", 1.0)]  # fmt: skip
    plans = [{"task": task, "plan_time_s": s} for task, s in times]
    by = ex._plans_by_phase(plans, phases)
    assert [sum(p["plan_time_s"] for p in b) for b in by] == [0.75, 1.0, 2.0, 4.0]
    other = {"phases": phases, "plans": [{"task": "PICK", "plan_time_s": 1.0},
             {"task": "PLACE", "plan_time_s": 1.0}, {"task": "PICK", "plan_time_s": 1.0},
             {"task": "GIVE", "plan_time_s": 2.0}]}  # fmt: skip
    t2 = ex.table2([{"phases": phases, "plans": plans}, other])
    # the PICK before the GIVE is the second one (20-26 s): planning 2.0 and 1.0
    assert t2["pick_planning_s"] == {"mean": 1.5, "std": 0.5, "n": 2, "min": 1.0, "max": 2.0}
    assert t2["pick_execution_s"]["mean"] == 6.0 and t2["give_execution_s"]["mean"] == 14.0
    assert t2["give_planning_s"]["mean"] == 3.0
    assert t2["total_s"]["mean"] == pytest.approx((2 + 6 + 4 + 14 + 1 + 6 + 2 + 14) / 2)


def test_differences_and_verdict_by_hand():
    assert ex.differences("x", {"mean": 1.0, "std": 0.1, "n": 3}, (1.2, 0.3)) is None
    text = ex.differences("x", {"mean": 2.0, "std": 0.1, "n": 3}, (1.2, 0.3), " s")
    assert "higher than the paper's 1.2 s by 0.80 s, more than its std 0.3 s" in text
    assert ex.ratio_ci([1, 1, 1], [4, 4, 4]) == (0.25, 0.25, 0.25)
    mean, lo, hi = ex.bootstrap_ci([0, 0, 1, 1])
    assert mean == 0.5 and 0.0 <= lo <= 0.5 <= hi <= 1.0

    def run(acts, failed=0, contacts=0):
        return {"activations_per_cycle": acts, "failed_phases": failed,
                "contacts_robot_fault": contacts}  # fmt: skip

    att = {f"p0_t{k}": run(1.0) for k in range(4)}
    fixed = {f"p0_t{k}": run(7.0) for k in range(4)}
    v = ex.verdict(att, fixed)
    assert v["pairs"] == 4 and v["ratio"][0] == pytest.approx(1 / 7) and v["holds"] is True
    att["p0_t0"] = run(1.0, failed=1)
    att["p0_t1"] = run(1.0, failed=1)
    att["p0_t2"] = run(1.0, failed=1)
    att["p0_t3"] = run(1.0, failed=1)  # one more failed phase in every trial: worse
    v = ex.verdict(att, fixed)
    assert v["holds"] is False and "(more failures)" in v["text"]
    v = ex.verdict({k: run(3.0) for k in fixed}, fixed)
    assert v["holds"] is False and "not reduced enough" in v["text"]


@pytest.mark.slow
def test_ablation_and_paper_pipeline_on_2x2_short_trials(tmp_path):
    abl = ex.run_ablation(2, 2, seed=0, jobs=2, out_dir=tmp_path, duration=2.0,
                          conditions=("attentional", "fixed_1"))  # fmt: skip
    assert abl["errors"] == {"attentional": {}, "fixed_1": {}}
    fixed, att = abl["conditions"]["fixed_1"], abl["conditions"]["attentional"]
    assert fixed["trials"] == att["trials"] == 4
    # 2 s = 200 cycles logged from t = 0; a fixed period 1 activates in each
    for b in ex.BEHAVIORS:
        assert fixed["activations"][b]["mean"] == pytest.approx(1.0, abs=1 / 200), b
    assert fixed["activations_per_cycle"]["mean"] == pytest.approx(7.0, abs=7 / 200)
    # SEARCH keeps its constant period 10 in the attentional condition: 1 cycle in 10
    assert att["activations"]["search"]["mean"] == pytest.approx(0.1, abs=1 / 200)
    assert abl["verdict"]["pairs"] == 4 and abl["verdict"]["ratio"][0] < 1.0
    assert abl["verdict"]["holds"] in (True, False)
    assert "The claim" in (tmp_path / "ablation" / "ablation.md").read_text()
    rows = (tmp_path / "trials" / "results.csv").read_text().splitlines()
    assert len(rows) == 1 + 8
    # the paper's run reuses the attentional trials: no row is added
    exp = ex.run_paper(2, 2, seed=0, jobs=1, out_dir=tmp_path, duration=2.0)
    assert (tmp_path / "trials" / "results.csv").read_text().splitlines() == rows
    text = (tmp_path / "paper" / "report.md").read_text()
    assert "| paper (s) | 1.29 ± 0.81 | 6.61 ± 3.51 |" in text
    assert "| Dom. |" in text and "| Failures |" in text and "Tables 5–7" in text
    saved = json.loads((tmp_path / "paper" / "experiment.json").read_text())
    assert saved["participants"] == 2 and len(saved["results"]) == 4
    assert all(np.isfinite(r["attention_us_per_cycle"]) for r in exp["results"])
    assert exp["results"][0]["attention_us_per_cycle"] > 0.0
