"""Batches of seeded runs: Tables 3 and 4 as means ± std (sims/batch.py, metrics)."""

import json

import pytest

from attn_drake.metrics import aggregate_phases
from attn_drake.sims.batch import run_batch
from attn_drake.sims.cli import main
from attn_drake.sims.scenario import ScenarioError


def row(task, duration, success=True, reason="done", dom=0.5, avoid=0.1, cost=0.4):
    return {
        "task": task, "duration_s": duration, "dominant_activation_rate": dom,
        "avoid_activation_rate": avoid, "mean_cost": cost, "success": success, "reason": reason,
    }  # fmt: skip


def test_aggregate_by_hand():
    rows = [
        row("GIVE", 20.0, cost=0.6),
        row("GIVE", 30.0, success=False, reason="human withdrew", cost=0.8),
        row("PLACE", 0.1, success=False, reason="switched to GIVE"),  # a switch: left out
        row("PLACE", 12.0, dom=float("nan")),  # unknown rate: left out of that figure only
    ]
    out = aggregate_phases(rows)
    give, place = out["GIVE"], out["PLACE"]
    assert give["phases"] == 2 and give["failure_rate"] == 0.5
    assert give["duration_s"] == {"mean": 25.0, "std": 5.0, "n": 2}
    assert give["mean_cost"]["mean"] == pytest.approx(0.7)
    assert place["phases"] == 1 and place["failure_rate"] == 0.0
    assert place["duration_s"]["mean"] == 12.0
    assert place["dominant_activation_rate"] == {"mean": None, "std": None, "n": 0}


def test_batch_of_two_runs_writes_every_trial_and_the_aggregate(tmp_path):
    # pick_place has no human and no noise: both seeds run the same story, PICK then PLACE.
    assert main(["batch", "pick_place", "--trials", "2", "--out", str(tmp_path)]) == 0
    batch = json.loads((tmp_path / "batch.json").read_text())
    assert batch["seeds"] == [0, 1] and batch["runs_meeting_criteria"] == 2
    assert batch["identical_runs"] is True
    assert {t: r["phases"] for t, r in batch["tasks"].items()} == {"PICK": 2, "PLACE": 2}
    assert batch["tasks"]["PICK"]["duration_s"]["std"] == 0.0
    for k in (0, 1):
        assert (tmp_path / f"trial_{k}" / "replay.html").is_file()
    text = (tmp_path / "batch.md").read_text()
    assert "| PICK | 2 |" in text and "nothing in this scenario depends on the seed" in text
    # a rerun resumes: both rows are there, nothing runs again, the same aggregate
    rows = (tmp_path / "results.csv").read_text().splitlines()
    assert len(rows) == 3 and all(",ok," in r for r in rows[1:])
    stamp = (tmp_path / "trial_0" / "summary.json").stat().st_mtime_ns
    again = ["batch", "pick_place", "--trials", "2", "--jobs", "1", "--out", str(tmp_path)]
    assert main(again) == 0
    assert (tmp_path / "results.csv").read_text().splitlines() == rows
    assert (tmp_path / "trial_0" / "summary.json").stat().st_mtime_ns == stamp
    assert json.loads((tmp_path / "batch.json").read_text())["tasks"] == batch["tasks"]


def test_bad_batch_arguments_fail_before_any_run(tmp_path):
    with pytest.raises(ScenarioError, match="--trials"):
        run_batch("pick_place", [], 0, 0, 1, tmp_path)
    assert main(["batch", "pick_place", "--set", "no_such_field=1", "--out", str(tmp_path)]) == 2
    assert not (tmp_path / "trial_0").exists()
