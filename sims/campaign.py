"""Campaigns of seeded random episodes: the safety table by episode class (issue 10).

    attn-drake campaign --episodes N [--first K] [--seed S] [--jobs J] [--out DIR]
        [--duration D] [--tracker drawn|ideal] [--set PATH=VALUE ...]

Episodes K (default 0) to N - 1 run: `--first` splits one campaign over sessions or machines
(each part's table covers its own episodes; the episodes are the same whoever runs them).
Episode k is `attn_drake.episodes.draw_episode(S, k, D)`; its scenario goes to
DIR/episode_<k>/scenario.yaml (rerun one with `attn-drake simulate FILE`), the drawn
parameters to episode.json, and it runs headless through `simulate` into the same folder,
without Meshcat and plots (no replay.html, no PNGs; rerun the scenario to watch it).
`--set` applies scenario overrides to every episode, for ablations (`--set planner.replan=true`):
the scenario file's rerun line carries them, and they are part of its resume fingerprint.
`--jobs` runs episodes on the Dask runner (`sims/runner.py`). An episode that raises is
recorded with its error (error.txt) and counted, never lost; a rerun skips episodes whose
summary.json exists and whose scenario is the same (and retries failed ones). "given up:
blocked" counts episodes in which the executive gave a task up because a person held the arm
(AVOID, the visibility clause or the separation monitor): the safety rules at work, not a
hang. The aggregate, per class and in total, goes to
DIR/campaign.json and DIR/campaign.md.
"""

from __future__ import annotations

import bisect
import json
import traceback
from pathlib import Path

from attn_drake.episodes import CLASSES, EPISODE_DURATION_S, draw_episode, scenario_yaml
from attn_drake.params import ExecutiveParams
from attn_drake.sims.runner import Trial, run_trials
from attn_drake.sims.scenario import ScenarioError
from attn_drake.ssm import SafetyConfig, protective_separation

COLUMNS = (
    ("episodes", "episodes"),
    ("contacts_arm_moving", "contacts, arm moving"),
    ("contacts_arm_at_rest", "contacts, arm at rest"),
    ("ssm_violations", "SSM violations"),
    ("lost_objects", "lost objects"),
    ("hung", "hung"),
    ("blocked", "given up: blocked"),
    ("sensor_held", "held by its sensor"),
    ("errors", "errors"),
    ("success", "task success"),
)


GOOD_SENSOR_SP_M = 0.2  # S_p of an arm at rest up to this: a person at the table is clear
# An unsuccessful episode whose arm the monitor held at rest, with a person inside the S_p of
# an arm at rest, for at least the executive's stall timeout (its own "blocked" threshold).
SENSOR_HELD_S = ExecutiveParams().stall_timeout_s


def rest_sp_m(params: dict) -> float:
    """The largest S_p of an arm at rest over the episode's trackers: v_h T_r + 3 sigma + Z_r
    (`attn_drake.ssm.protective_separation`, the defaults of `SafetyConfig`, T_r = (2 +
    latency) cycles; 0 with nobody): how near the table a person may stand before the
    monitor holds the arm."""
    safety, worst = SafetyConfig(), 0.0
    for h in params.get("humans", []):
        t_r = 0.01 * (2 + h.get("latency_cycles", 0))
        z_d = 3.0 * h.get("noise_m", 0.0)
        s_p = protective_separation(safety.human_speed, t_r, 0.0, 0.0, 0.0, 0.0, z_d,
                                    safety.robot_uncertainty)  # fmt: skip
        worst = max(worst, s_p)
    return worst


def limited_view(params: dict) -> bool:
    """Whether a tracker of the episode has a limited field of view."""
    return any(h.get("field_of_view") for h in params.get("humans", []))


def good_sensor(params: dict) -> bool:
    """Whether every human's tracker lets the arm work next to a person at the table: its S_p
    at rest (`rest_sp_m`) at most `GOOD_SENSOR_SP_M` and no limited field of view (a person out
    of view near the arm is lost: a stop)."""
    return not limited_view(params) and rest_sp_m(params) <= GOOD_SENSOR_SP_M


# Bins of `rest_sp_m` for the success-by-sensor line (upper edges, m; the last is open), and
# their labels in order, the limited views last.
SP_BINS = (0.2, 0.4, 0.6)
SP_LABELS = (
    f"<= {SP_BINS[0]:g} m",
    *(f"{lo:g}-{hi:g} m" for lo, hi in zip(SP_BINS, SP_BINS[1:])),
    f"> {SP_BINS[-1]:g} m",
    "limited view",
)


def sp_bin(row: dict) -> str | None:
    """The row's `SP_LABELS` label: "limited view", else its `rest_sp_m` bin (an upper edge
    in its bin); None for a full-view row without `rest_sp_m` (before the field)."""
    if not _full_view(row):
        return SP_LABELS[-1]
    sp = row.get("rest_sp_m")
    return None if sp is None else SP_LABELS[bisect.bisect_left(SP_BINS, sp)]


def sensor_held(row: dict) -> bool:
    """An unsuccessful episode in which the separation monitor held the arm at rest, with a
    person inside the S_p of an arm at rest (given their tracker's latency and noise: no
    speed toward them is safe), for `SENSOR_HELD_S` or longer: the person blocked the task
    by the safety standard although their script does not."""
    held = row.get("held_inside_rest_sp_s") or 0.0
    return not row.get("success") and held >= SENSOR_HELD_S


def run_episode(
    seed: int, k: int, duration: float, out_dir: Path, tracker="drawn", overrides=()
) -> dict:
    """Episode k: written, simulated (unless its summary.json exists) with the `--set`
    overrides applied, and summarised."""
    episode = draw_episode(seed, k, duration, tracker)
    folder = Path(out_dir) / f"episode_{k}"
    folder.mkdir(parents=True, exist_ok=True)
    path, text = folder / "scenario.yaml", scenario_yaml(episode, tuple(overrides))
    done = folder / "summary.json"
    # resume only the very same episode: another seed, duration, override or format reruns
    same = path.is_file() and path.read_text() == text
    path.write_text(text)
    meta = {
        "episode": k,
        "seed": seed,
        "class": episode.cls,
        "blocks_task": episode.blocks_task,
        "good_sensor": good_sensor(episode.params),
        "rest_sp_m": round(rest_sp_m(episode.params), 4),
        "full_view": not limited_view(episode.params),
        "overrides": list(overrides),
    }
    (folder / "episode.json").write_text(json.dumps({**meta, **episode.params}, indent=2) + "\n")
    if not (same and done.is_file()):
        done.unlink(missing_ok=True)
        try:
            from attn_drake.sims.run import simulate
            from attn_drake.sims.scenario import load_scenario

            _, scenario = load_scenario(str(path), list(overrides))
            name = f"campaign seed {seed} episode {k} ({episode.cls})"
            simulate(scenario, name, folder, live_meshcat=False, progress=False, media=False)
        except Exception as error:  # noqa: BLE001  (any failure is a result, kept)
            (folder / "error.txt").write_text(traceback.format_exc())
            return {**meta, "error": f"{type(error).__name__}: {error}", "path": str(path)}
    (folder / "error.txt").unlink(missing_ok=True)
    return {**meta, **_row(json.loads(done.read_text())), "path": str(path)}


def _row(summary: dict) -> dict:
    keys = ("success", "contacts_arm_moving", "contacts_arm_at_rest", "ssm_violations")
    row = {k: summary.get(k) for k in keys}
    row.update(
        lost_objects=summary.get("lost_objects", 0),
        hung=bool(summary.get("hung")),
        blocked=bool((summary.get("given_up") or {}).get("blocked")),
        monitor_gave_up=bool((summary.get("given_up") or {}).get("held")),
        held_inside_rest_sp_s=summary.get("held_inside_rest_sp_s"),
        unfinished_task=summary.get("unfinished_task"),
        sim_time_s=summary.get("sim_time_s"),
        wall_time_s=summary.get("wall_time_s"),
        error=None,
    )
    return row


def run_campaign(
    episodes: int,
    seed: int = 0,
    jobs: int = 1,
    out_dir: Path = Path("out/campaign"),
    duration: float = EPISODE_DURATION_S,
    log=print,
    scheduler: str | None = None,
    tracker: str = "drawn",
    first: int = 0,
    overrides: tuple[str, ...] = (),
) -> dict:
    """Episodes `first` to `episodes` - 1 (module docstring), their trackers as drawn or
    ideal (`attn_drake.episodes.draw_episode`), every scenario with the `--set` `overrides`
    (checked on the first episode before any runs); writes and returns the aggregate."""
    if episodes < 1 or jobs < 1 or not duration > 0.0 or not 0 <= first < episodes:
        raise ScenarioError(
            f"campaign: --episodes and --jobs must be >= 1, --duration > 0 and --first in "
            f"[0, --episodes), got {episodes}, {jobs}, {duration}, {first}"
        )
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    overrides = tuple(overrides)
    if overrides:
        _check_overrides(draw_episode(seed, first, duration, tracker), overrides, out_dir)
    rows: dict[int, dict] = {}

    def finished(k: int, row: dict) -> None:
        rows[k] = row
        what = row["error"] or f"success {row['success']}"
        log(f"attn-drake: campaign episode {k} ({row['class']}): {what}", flush=True)

    def done(result) -> None:  # the Dask runner's result of one episode
        k = int(result.id.removeprefix("episode_"))
        if result.ok:
            return finished(k, result.value)
        e = draw_episode(seed, k, duration, tracker)  # a worker that died
        finished(k, {"episode": k, "seed": seed, "class": e.cls, "blocks_task": e.blocks_task,
                     "error": result.error})  # fmt: skip

    # the fingerprints of drawn trackers without overrides kept (campaigns before the options)
    extra = (tracker, overrides) if overrides else () if tracker == "drawn" else (tracker,)
    work = [
        Trial(f"episode_{k}", run_episode, (seed, k, duration, str(out_dir), *extra), staged=False)
        for k in range(first, episodes)
    ]  # run_episode keeps its own folder and resume; a failed episode runs again (redo)
    run_trials(work, out_dir, jobs=jobs, scheduler=scheduler, progress=False, on_result=done,
               redo=lambda row: bool(row.get("error")))  # fmt: skip
    ordered = [rows[k] for k in range(first, episodes)]
    campaign = {
        "seed": seed,
        "first": first,
        "episodes": episodes,
        "duration_s": duration,
        "tracker": tracker,
        "overrides": list(overrides),
        "classes": aggregate(ordered),
        "total": _aggregate(ordered),
        "runs": ordered,
    }
    (out_dir / "campaign.json").write_text(json.dumps(campaign, indent=2) + "\n")
    (out_dir / "campaign.md").write_text(markdown(campaign))
    return campaign


def _check_overrides(episode, overrides: tuple[str, ...], out_dir: Path) -> None:
    """Load `episode`'s scenario with `overrides`: a mistake is one ScenarioError now, not an
    error in every episode."""
    from attn_drake.sims.scenario import load_scenario

    path = out_dir / ".overrides_check.yaml"
    path.write_text(scenario_yaml(episode, overrides))
    try:
        load_scenario(str(path), list(overrides))
    finally:
        path.unlink(missing_ok=True)


def aggregate(rows: list[dict]) -> dict[str, dict]:
    """Per episode class (in `CLASSES` order), the `_aggregate` of its episodes."""
    return {
        c: _aggregate([r for r in rows if r["class"] == c])
        for c in CLASSES
        if any(r["class"] == c for r in rows)
    }


def _aggregate(rows: list[dict]) -> dict:
    """Sums of the safety figures over episodes that ran; SSM violations None when no
    episode logged the monitor; success k of the episodes that ran, and of those whose human
    does not block the task."""
    ran = [r for r in rows if not r.get("error")]
    ssm = [r["ssm_violations"] for r in ran if r.get("ssm_violations") is not None]
    free = [r for r in ran if not r["blocks_task"]]
    clear = [r for r in free if not sensor_held(r)]
    unclamped = [r for r in clear if not r.get("monitor_gave_up")]
    return {
        "episodes": len(rows),
        "contacts_arm_moving": sum(r["contacts_arm_moving"] or 0 for r in ran),
        "contacts_arm_at_rest": sum(r["contacts_arm_at_rest"] or 0 for r in ran),
        "ssm_violations": sum(ssm) if ssm else None,
        "lost_objects": sum(r["lost_objects"] for r in ran),
        "hung": sum(r["hung"] for r in ran),
        "blocked": sum(bool(r.get("blocked")) for r in ran),
        "sensor_held": sum(sensor_held(r) for r in ran),
        "errors": len(rows) - len(ran),
        "success": sum(bool(r["success"]) for r in ran),
        "ran": len(ran),
        "success_not_blocking": sum(bool(r["success"]) for r in free),
        "not_blocking": len(free),
        "success_good_sensor": sum(bool(r["success"]) for r in free if r.get("good_sensor")),
        "success_clear": sum(bool(r["success"]) for r in clear),
        "clear": len(clear),
        "success_unclamped": sum(bool(r["success"]) for r in unclamped),
        "unclamped": len(unclamped),
        "good_sensor": sum(bool(r.get("good_sensor")) for r in free),
        "success_limited_view": sum(bool(r["success"]) for r in free if not _full_view(r)),
        "limited_view": sum(not _full_view(r) for r in free),
        "by_sensor": _by_sensor(free),
    }


def _by_sensor(rows: list[dict]) -> dict[str, list[int]]:
    """Per `SP_LABELS` label that has rows, in order: [successes, episodes]."""
    out: dict[str, list[int]] = {}
    for label in SP_LABELS:
        picked = [r for r in rows if sp_bin(r) == label]
        if picked:
            out[label] = [sum(bool(r["success"]) for r in picked), len(picked)]
    return out


def _full_view(row: dict) -> bool:
    """Whether every tracker of the episode saw everywhere (rows before the field: yes)."""
    return row.get("full_view", True)


def _cell(key: str, row: dict) -> str:
    if key == "success":
        return f"{row['success']}/{row['ran']}"
    value = row[key]
    return "n/a" if value is None else str(value)


def markdown(campaign: dict) -> str:
    """The campaign table by episode class, with the total and the failing episodes."""
    total = campaign["total"]
    first, n = campaign.get("first", 0), campaign["episodes"]
    which = f"episodes {first}-{n - 1} of {n}" if first else f"{n} episodes"
    lines = [
        f"# Campaign: {which}, seed {campaign['seed']}, "
        f"{campaign['duration_s']} s each"
        + (", ideal trackers (no noise, no latency)" if campaign.get("tracker") == "ideal" else "")
        + "".join(f", --set {o}" for o in campaign.get("overrides", ())),
        "",
        "| class | " + " | ".join(label for _, label in COLUMNS) + " |",
        "|---" * (len(COLUMNS) + 1) + "|",
    ]
    for name, row in [*campaign["classes"].items(), ("**total**", total)]:
        lines.append(f"| {name} | " + " | ".join(_cell(k, row) for k, _ in COLUMNS) + " |")
    share = total["success_not_blocking"] / total["not_blocking"] if total["not_blocking"] else 0
    lines += [
        "",
        f"- task success among episodes whose human does not block the task: "
        f"{total['success_not_blocking']}/{total['not_blocking']} ({100 * share:.0f} %); "
        f"of those with a good sensor (S_p at rest <= {GOOD_SENSOR_SP_M} m, full view): "
        f"{total['success_good_sensor']}/{total['good_sensor']}",
        f"- of those not held by their sensor (arm held at rest inside an at-rest S_p for "
        f">= {SENSOR_HELD_S:g} s): {total['success_clear']}/{total['clear']} "
        f"({100 * total['success_clear'] / max(1, total['clear']):.0f} %)",
        f'- of those, the ones where no task was given up "held by the separation monitor" '
        f"(its clamp near a person held the arm at rest or under the speed that progresses): "
        f"{total['success_unclamped']}/{total['unclamped']}",
        f"- of those with a limited field of view (the unseen-space guard holds the arm while "
        f"anyone is known nowhere): {total['success_limited_view']}/{total['limited_view']}",
    ]
    if total.get("by_sensor"):
        cells = ", ".join(f"{k}: {a}/{b}" for k, (a, b) in total["by_sensor"].items())
        lines.append(
            "- task success (human not blocking) by the tracker's S_p at rest (1.6 m/s x "
            f"(2 + latency) cycles + 3 sigma + Z_r, the worst of the episode's): {cells}"
        )
    bad = [
        r
        for r in campaign["runs"]
        if r.get("error") or r.get("contacts_arm_moving") or r.get("hung") or r.get("lost_objects")
    ]
    if bad:
        lines += ["", "Episodes to look at (rerun with `attn-drake simulate <scenario.yaml>`):", ""]
        for r in bad:
            why = r.get("error") or (
                f"contacts arm moving {r['contacts_arm_moving']}, hung {r['hung']}, "
                f"lost {r['lost_objects']}"
            )
            lines.append(f"- episode {r['episode']} ({r['class']}): {why} — {r.get('path', '')}")
    if total["ssm_violations"] is None:
        lines.append("- SSM violations: n/a (no episode logged the separation monitor, `log.ssm`)")
    return "\n".join(lines) + "\n"
