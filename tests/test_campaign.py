"""Campaigns: seeded random episodes (attn_drake/episodes.py), run and tabled (sims/campaign.py)."""

import json

import pytest

from attn_drake.episodes import BLOCKING, CLASSES, draw_episode, scenario_yaml
from attn_drake.sims.campaign import _aggregate, markdown, run_campaign, run_episode
from attn_drake.sims.cli import main
from attn_drake.sims.scenario import ScenarioError, load_scenario


def test_episodes_are_seeded_and_load_as_scenarios(tmp_path):
    """The same (seed, k) draws the same episode; its YAML loads with the scenario format;
    draws stay inside the documented ranges."""
    assert scenario_yaml(draw_episode(3, 7)) == scenario_yaml(draw_episode(3, 7))
    assert scenario_yaml(draw_episode(3, 7)) != scenario_yaml(draw_episode(4, 7))
    seen = set()
    for k in range(40):
        episode = draw_episode(0, k, duration=30.0)
        seen.add(episode.cls)
        path = tmp_path / f"e{k}.yaml"
        path.write_text(scenario_yaml(episode))
        _, scenario = load_scenario(str(path))
        assert scenario.duration == 30.0 and 1 <= len(scenario.humans) <= 2
        assert scenario.criteria.max_contacts == 0
        for human, drawn in zip(scenario.humans, episode.params["humans"]):
            assert 1.5 <= human.height <= 2.0
            assert 0.0 <= human.tracking.noise_std <= 0.05
            assert 0 <= human.tracking.latency_cycles <= 30
            walk = human.driver.actions[0]
            assert walk.kind == "walk" and 0.5 <= walk.speed <= 3.0
            assert drawn["arrival"] in ("front", "left", "right", "behind")
        assert episode.blocks_task == (episode.cls in BLOCKING)
    assert seen <= set(CLASSES) and len(seen) >= 8


def test_an_ideal_tracker_is_the_same_episode_without_noise_and_latency():
    """tracker="ideal": every draw the same (class, humans, scripts, dropouts, field of view),
    only the trackers' noise and latency 0; an unknown tracker is refused."""
    for k in range(12):
        drawn, ideal = draw_episode(5, k), draw_episode(5, k, tracker="ideal")
        assert ideal.cls == drawn.cls and ideal.blocks_task == drawn.blocks_task
        for a, b in zip(drawn.scenario["humans"], ideal.scenario["humans"]):
            assert b["driver"] == a["driver"] and b["height"] == a["height"]
            ta, tb = dict(a["tracking"]), dict(b["tracking"])
            assert tb.pop("noise_std") == 0.0 and tb.pop("latency_cycles") == 0
            ta.pop("noise_std"), ta.pop("latency_cycles")
            assert tb == ta  # dropouts and the sensor's view kept
        for a, b in zip(drawn.params["humans"], ideal.params["humans"]):
            assert (b["noise_m"], b["latency_cycles"]) == (0.0, 0)
            assert {**a, "noise_m": 0.0, "latency_cycles": 0} == b
    with pytest.raises(ValueError, match="tracker"):
        draw_episode(5, 0, tracker="perfect")


def test_aggregate_and_table_by_hand():
    def row(k, cls, success, moving=0, rest=0, lost=0, hung=False, **extra):
        return {"episode": k, "class": cls, "blocks_task": cls == "block_path",
                "success": success, "contacts_arm_moving": moving, "contacts_arm_at_rest": rest,
                "ssm_violations": None, "lost_objects": lost, "hung": hung, **extra}  # fmt: skip

    rows = [
        row(0, "nominal", True, rest=1, good_sensor=True, rest_sp_m=0.2),
        row(1, "nominal", False, moving=2, lost=1, hung=True, blocked=True, rest_sp_m=0.45),
        row(2, "block_path", False, error="boom"),
        # held 25 s inside the at-rest S_p (>= the 20 s stall timeout): held by its sensor
        row(3, "give", False, held_inside_rest_sp_s=25.0, full_view=False),
        # held 19.9 s: not held by its sensor, but a task was given up by the monitor's clamp;
        # a success is never "held"
        row(4, "give", False, held_inside_rest_sp_s=19.9, monitor_gave_up=True, rest_sp_m=0.61),
        row(5, "give", True, held_inside_rest_sp_s=30.0, full_view=False),
    ]
    total = _aggregate(rows)
    assert total == {
        "episodes": 6, "contacts_arm_moving": 2, "contacts_arm_at_rest": 1,
        "ssm_violations": None, "lost_objects": 1, "hung": 1, "blocked": 1, "errors": 1,
        "sensor_held": 1, "success": 2, "ran": 5, "good_sensor": 1, "success_good_sensor": 1,
        "success_not_blocking": 2, "not_blocking": 5, "success_clear": 2, "clear": 4,
        "success_unclamped": 2, "unclamped": 3, "success_limited_view": 1, "limited_view": 2,
        # not blocking, by S_p at rest: 0 (0.2 m, an upper edge is in its bin), 1, 4; 3 and 5
        "by_sensor": {"<= 0.2 m": [1, 1], "0.4-0.6 m": [0, 1], "> 0.6 m": [0, 1],
                      "limited view": [1, 2]},
    }  # fmt: skip
    classes = {"nominal": _aggregate(rows[:2]), "block_path": _aggregate(rows[2:3]),
               "give": _aggregate(rows[3:])}  # fmt: skip
    campaign = {"episodes": 6, "seed": 0, "duration_s": 10.0, "total": total, "runs": rows,
                "classes": classes}  # fmt: skip
    text = markdown(campaign)
    assert "| nominal | 2 | 2 | 1 | n/a | 1 | 1 | 1 | 0 | 0 | 1/2 |" in text
    assert "| block_path | 1 | 0 | 0 | n/a | 0 | 0 | 0 | 0 | 1 | 0/0 |" in text
    assert "| give | 3 | 0 | 0 | n/a | 0 | 0 | 0 | 1 | 0 | 1/3 |" in text
    assert "2/5 (40 %)" in text and "full view): 1/1" in text
    assert "for >= 20 s): 2/4 (50 %)" in text
    assert "under the speed that progresses): 2/3" in text  # episodes 0, 1 and 5
    assert "anyone is known nowhere): 1/2" in text  # episodes 3 and 5
    assert "the worst of the episode's): <= 0.2 m: 1/1, 0.4-0.6 m: 0/1, > 0.6 m: 0/1, " in text
    assert "- episode 1 (nominal): contacts arm moving 2, hung True, lost 1" in text
    assert "- episode 2 (block_path): boom" in text


def test_campaign_of_two_short_episodes_end_to_end(tmp_path):
    """Two 8 s episodes: each folder holds the scenario, the run's outputs and its summary's
    safety keys; the table has a row per class and the total; a rerun resumes."""
    assert main(["campaign", "--episodes", "2", "--duration", "8", "--seed", "1",
                 "--out", str(tmp_path)]) == 0  # fmt: skip
    campaign = json.loads((tmp_path / "campaign.json").read_text())
    assert campaign["total"]["episodes"] == 2 and campaign["total"]["errors"] == 0
    for k, run in enumerate(campaign["runs"]):
        folder = tmp_path / f"episode_{k}"
        assert run["class"] == draw_episode(1, k, 8.0).cls
        summary = json.loads((folder / "summary.json").read_text())
        assert summary["sim_time_s"] == pytest.approx(8.0)
        keys = ("contacts_arm_moving", "contacts_arm_at_rest", "contact_parts", "ssm_violations",
                "objects_lost", "hung", "peak_tool_speed_near_human_mps")  # fmt: skip
        assert all(key in summary for key in keys)
        assert set(summary["contact_parts"]) == {
            "trunk", "head", "upper_arm", "forearm", "hand", "leg"
        }  # fmt: skip
        assert (folder / "scenario.yaml").is_file() and (folder / "report.md").is_file()
        assert "## Safety" in (folder / "report.md").read_text()
        assert not (folder / "replay.html").exists()  # no media: rerun the YAML to watch
        assert not (folder / "attention.png").exists()
    text = (tmp_path / "campaign.md").read_text()
    assert "| **total** | 2 |" in text
    for cls in {r["class"] for r in campaign["runs"]}:
        assert f"| {cls} |" in text
    # A rerun resumes: the finished episodes are not simulated again.
    stamp = (tmp_path / "episode_0" / "summary.json").stat().st_mtime_ns
    again = run_campaign(2, seed=1, out_dir=tmp_path, duration=8.0, log=lambda *a, **k: None)
    assert (tmp_path / "episode_0" / "summary.json").stat().st_mtime_ns == stamp
    assert again["total"] == campaign["total"]
    # --first 2 of 3: episode 2 alone, its own table; the others untouched
    part = run_campaign(3, seed=1, out_dir=tmp_path, duration=8.0, log=lambda *a, **k: None,
                        first=2)  # fmt: skip
    assert [r["episode"] for r in part["runs"]] == [2] and part["total"]["episodes"] == 1
    assert part["runs"][0]["class"] == draw_episode(1, 2, 8.0).cls
    assert (tmp_path / "episode_0" / "summary.json").stat().st_mtime_ns == stamp
    assert "# Campaign: episodes 2-2 of 3, seed 1" in (tmp_path / "campaign.md").read_text()


def test_ten_episodes_of_the_campaign_meet_the_safety_targets(tmp_path):
    """The issue's CI campaign: episodes 0-9 of seed 5 (the README's campaign), 30 s each, on
    two jobs: no contact with the arm moving, no SSM violation, no lost object, no hang, no
    error. (The same episodes run 90 s in the campaign; their first 30 s are these runs.)"""
    assert main(["campaign", "--episodes", "10", "--duration", "30", "--seed", "5",
                 "--jobs", "2", "--out", str(tmp_path)]) == 0  # fmt: skip
    total = json.loads((tmp_path / "campaign.json").read_text())["total"]
    assert (total["episodes"], total["errors"]) == (10, 0)
    figures = ("contacts_arm_moving", "ssm_violations", "lost_objects", "hung")
    assert {key: total[key] for key in figures} == dict.fromkeys(figures, 0)


def test_a_failing_episode_is_recorded_not_lost(tmp_path):
    """An episode whose run raises (here: a negative duration the scenario rejects) is kept
    with its error; a campaign with bad arguments fails before any run."""
    row = run_episode(2, 0, -1.0, tmp_path)
    assert row["error"].startswith("ScenarioError") and "duration" in row["error"]
    assert "Traceback" in (tmp_path / "episode_0" / "error.txt").read_text()
    assert (tmp_path / "episode_0" / "scenario.yaml").is_file()
    assert _aggregate([row])["errors"] == 1
    with pytest.raises(ScenarioError, match="--episodes"):
        run_campaign(0, out_dir=tmp_path)
    with pytest.raises(ScenarioError, match="--first"):
        run_campaign(3, out_dir=tmp_path, first=3)


def test_good_sensor_from_the_protective_separation_at_rest():
    from attn_drake.sims.campaign import good_sensor, rest_sp_m

    # 1.6 m/s x (2 + 10) cycles x 0.01 s + 3 x 0.02 m + 0.01 m = 0.262 m; the worst of two
    two = {
        "humans": [{"latency_cycles": 5, "noise_m": 0.02}, {"latency_cycles": 10, "noise_m": 0.02}]
    }
    assert rest_sp_m(two) == pytest.approx(0.262)
    assert rest_sp_m({"humans": []}) == 0.0

    # S_p at rest = 1.6 (0.02 + 0.01 latency) + 3 noise + 0.01: 5 cycles, 2 cm: 0.182 m
    assert good_sensor({"humans": [{"latency_cycles": 5, "noise_m": 0.02}]})
    # 10 cycles, 2 cm: 0.262 m > 0.2; a limited field of view: not good
    assert not good_sensor({"humans": [{"latency_cycles": 10, "noise_m": 0.02}]})
    assert not good_sensor({"humans": [{"latency_cycles": 0, "field_of_view": {"xyz": [0, 0, 1]}}]})


def test_overrides_reach_every_episode_and_its_rerun_line(tmp_path, monkeypatch):
    """`--set` goes into each episode's loaded scenario, its rerun line, its row and the
    resume fingerprint; a bad override fails once, before any episode runs."""
    seen = []

    def fake_simulate(scenario, name, folder, **kwargs):  # records what would run
        seen.append((name, scenario.planner.replan, scenario.duration))
        (folder / "summary.json").write_text(json.dumps({"success": True}))

    monkeypatch.setattr("attn_drake.sims.run.simulate", fake_simulate)
    quiet = {"log": lambda *a, **k: None}
    sets = ("planner.replan=true",)
    campaign = run_campaign(2, seed=1, out_dir=tmp_path, duration=8.0, overrides=sets, **quiet)
    assert [s[1:] for s in seen] == [(True, 8.0), (True, 8.0)]
    assert campaign["overrides"] == ["planner.replan=true"]
    assert all(r["overrides"] == ["planner.replan=true"] for r in campaign["runs"])
    text = (tmp_path / "episode_0" / "scenario.yaml").read_text()
    assert "# rerun: attn-drake simulate <this file> --set planner.replan=true\n" in text
    assert "--set planner.replan=true" in (tmp_path / "campaign.md").read_text().splitlines()[0]
    # resumed with the same overrides: nothing runs; without them: both run again
    run_campaign(2, seed=1, out_dir=tmp_path, duration=8.0, overrides=sets, **quiet)
    assert len(seen) == 2
    run_campaign(2, seed=1, out_dir=tmp_path, duration=8.0, **quiet)
    assert [s[1] for s in seen[2:]] == [False, False]
    with pytest.raises(ScenarioError, match="planner.no_such_field"):
        run_campaign(2, seed=1, out_dir=tmp_path, overrides=("planner.no_such_field=1",), **quiet)
    assert len(seen) == 4 and not (tmp_path / ".overrides_check.yaml").exists()
