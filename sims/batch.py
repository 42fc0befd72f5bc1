"""Batches of seeded runs of one scenario: the paper's Tables 3 and 4 as means ± std.

    attn-drake batch [SCENARIO] --trials N [--seed S] [--jobs J | --scheduler ADDR] [--out DIR]
                     [--set ...]

Trial k runs the scenario with `random_seed` = `attn_drake.seeding.derive(S, k)` (the seed of the
run's one generator: humans' and trackers' noise, the planner's searches), headless, through
`simulate`, so every trial keeps its own replay, signals, summary and report in DIR/trial_<k>/. The
trials run on the Dask runner (`attn_drake.sims.runner`: a LocalCluster of `--jobs` workers, default
one per core, `--jobs 1` in this process, or `--scheduler tcp://host:port`); each finished trial is
a row of DIR/results.csv, so a rerun resumes, and a trial that fails is counted (`errors`) and left
out of the figures. The aggregate goes to DIR/batch.json and DIR/batch.md: per task, the phase
times, failure rates, dominant and AVOID activation rates and the velocity attenuation, beside the
paper's Tables 3 and 4 (20 trials there), plus how many trials met the scenario's criteria.
What counts as a phase and a failure: `attn_drake.metrics.aggregate_phases`.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from attn_drake.metrics import aggregate_phases, phase_metrics
from attn_drake.seeding import derive
from attn_drake.sims.report import PAPER_FAILURES, PAPER_TABLE3, PAPER_TIME
from attn_drake.sims.runner import Trial, run_trials
from attn_drake.sims.scenario import ScenarioError, load_scenario


def run_trial(out_dir: Path, name: str, overrides: list[str], seed: int) -> dict:
    """One seeded run into `out_dir`: its summary and per-phase metrics (`phase_metrics`)."""
    from attn_drake.sims.run import simulate

    sets = [*overrides, f"random_seed={seed}"]
    _, scenario = load_scenario(name, sets)
    summary = simulate(scenario, name, out_dir, live_meshcat=False, progress=False)
    with np.load(Path(out_dir) / "signals.npz") as data:
        signals = {k: data[k] for k in data.files}
    return {
        "seed": seed,
        "success": summary["success"],
        "contacts": summary["contacts"],
        "phases": summary["phases"],
        "metrics": phase_metrics(summary["phases"], signals),
    }


def run_batch(
    name: str,
    overrides: list[str],
    trials: int,
    seed: int,
    jobs: int | None,
    out_dir: Path,
    scheduler: str | None = None,
) -> dict:
    """`trials` seeded runs (module docstring); writes and returns the aggregate."""
    if trials < 1 or (jobs is not None and jobs < 1):
        raise ScenarioError(f"batch: --trials and --jobs must be >= 1, got {trials}, {jobs}")
    load_scenario(name, overrides)  # a bad scenario or override fails here, not in a worker
    out_dir = Path(out_dir)
    work = [
        Trial(f"trial_{k}", run_trial, (name, list(overrides), derive(seed, k)))
        for k in range(trials)
    ]
    outcomes = run_trials(work, out_dir, jobs=jobs, scheduler=scheduler, desc="batch")
    results = [r.value for r in outcomes if r.ok]
    batch = {
        "scenario": name,
        "overrides": overrides,
        "trials": trials,
        "errors": {r.id: r.error for r in outcomes if not r.ok},
        "seeds": [seed + k for k in range(trials)],
        "runs_meeting_criteria": sum(bool(r["success"]) for r in results),
        "contacts": sum(r["contacts"] for r in results),
        "identical_runs": bool(results)
        and all(r["phases"] == results[0]["phases"] for r in results),
        "tasks": aggregate_phases([row for r in results for row in _rows(r)]),
    }
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "batch.json").write_text(json.dumps(batch, indent=2) + "\n")
    (out_dir / "batch.md").write_text(markdown(batch))
    return batch


def _rows(result: dict) -> list[dict]:
    """The run's phase metrics with each phase's success and reason."""
    return [
        {**m, "success": p["success"], "reason": p["reason"]}
        for p, m in zip(result["phases"], result["metrics"])
    ]


def _pm(stats: dict) -> str:
    return "—" if stats["n"] == 0 else f"{stats['mean']:.2f} ± {stats['std']:.2f}"


def markdown(batch: dict) -> str:
    """The aggregate as a Markdown table beside the paper's Tables 3 and 4."""
    lines = [
        f"# {batch['scenario']}: {batch['trials']} trials (seeds {batch['seeds'][0]}…)",
        "",
        f"- runs meeting the scenario's criteria: {batch['runs_meeting_criteria']} of "
        f"{batch['trials']}; robot-human contacts: {batch['contacts']}",
        "",
    ]
    for trial, error in batch.get("errors", {}).items():
        lines += [f"- {trial} failed (left out): {error}"]
    if batch.get("errors"):
        lines.append("")
    if batch["trials"] > 1 and batch["identical_runs"]:
        lines += [
            "- every trial ran the same: nothing in this scenario depends on the seed. Add "
            "noise, e.g. `--set humans.0.driver.noise_std=0.02` or "
            "`--set humans.0.tracking.noise_std=0.01`.",
            "",
        ]
    lines += [
        "| task | phases | time (s) | paper | failures | paper | dominant act. | paper "
        "| avoid act. | paper | cost 1-α | paper |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for task, row in batch["tasks"].items():
        time, std = PAPER_TIME.get(task, (None, None))
        dom, avoid, cost = PAPER_TABLE3.get(task, (None,) * 3)
        lines.append(
            f"| {task} | {row['phases']} | {_pm(row['duration_s'])} | {time} ± {std} "
            f"| {100 * row['failure_rate']:.0f} % | {PAPER_FAILURES.get(task)} % "
            f"| {_pm(row['dominant_activation_rate'])} | {dom} "
            f"| {_pm(row['avoid_activation_rate'])} | {avoid} | {_pm(row['mean_cost'])} | {cost} |"
        )
    return "\n".join(lines) + "\n"
