"""The paper's evaluation (Section 3.2.2) with simulated participants, and its ablation.

    attn-drake experiment paper [--participants 5 --trials 4] [--seed S]
                                [--jobs J | --scheduler ADDR] [--out OUT]
    attn-drake experiment ablation [the same] [--conditions a,b,...]

Participant p has the traits `participants.draw_traits(S, p)`; their trial k
(`trial_seed(S, p, k)`) is the 3.2.2 story (`story_yaml`): the tape box and the cube on the
table, nobody there; the robot picks and places the tape box; the participant walks in
(`Protocol.arrive_after_places` = 1), takes the cube when the robot presents it (GIVE), keeps
it a while and gives it back (RECEIVE), and the robot places it: PICK, PLACE, PICK, GIVE,
RECEIVE, PLACE. Per trial the objects lie up to `OBJECT_JITTER_M` from their spots, and the
tracker has Kinect-like noise (`TRACKER_NOISE_M`). Every trial is one `runner.Trial` (its
scenario.yaml, the run's outputs and plan.json in `OUT/trials/<condition>_p<p>_t<k>/`), so
`paper` and `ablation` share the attentional trials and every rerun resumes.

`paper` writes `OUT/paper/`: Table 2 (planning and execution of the PICK before the GIVE and of
the GIVE, total), Table 3 (dominant and AVOID activation rates, cost = 1 − α, per phase),
Table 4 (time and failures per phase), Figure 6 (one GIVE), each as mean ± std beside the
paper's numbers with a sentence on every difference larger than the paper's std, `report.md`
with the plots, `experiment.json` with every figure.

`ablation` runs the same participants and seeds under each of `CONDITIONS` and writes
`OUT/ablation/`: per condition, activations per behaviour (per cycle), the attentional part's
µs per cycle (wall time inside its update callbacks), story time, failures, contacts,
minimum separation, SSM violations; and the paper's claim tested: activations of
`attentional` over `fixed_1` (every behaviour every cycle) with bootstrap 95 % CIs, failures
and robot-fault contacts not worse.

Measurement (in the worker, `_instruments`): the time each behaviour's and the executive's
update takes (`time.perf_counter_ns` around `AttentionalBehavior._update` and
`Executive._update`), and each plan's wall time, status and duration (around
`HumanAwarePlanner.plan`; the planner's latency is "instant", so a plan costs no simulated
time and Table 2's planning column is this wall time). Execution = the phase's simulated
duration (it includes the jerk stretch of every plan, the gripper and the handover waits).
"""

from __future__ import annotations

import contextlib
import json
import math
import time
from pathlib import Path

import numpy as np

from attn_drake.behaviors import BEHAVIORS
from attn_drake.metrics import aggregate_phases, phase_metrics
from attn_drake.participants import draw_traits
from attn_drake.seeding import derive
from attn_drake.signals import column
from attn_drake.sims.runner import Trial, run_trials

OBJECT_JITTER_M = 0.02  # per trial, each object's x and y
TRACKER_NOISE_M = 0.01  # the tracker's position noise (a Kinect's order)
STORY_DURATION_S = 200.0  # at most; the run stops once the criteria hold
STORY = ("PICK", "PLACE", "PICK", "GIVE", "RECEIVE", "PLACE")
OBJECTS = (
    ("tape_box", "tape_box.sdf", (0.60, 0.10, 0.80)),
    ("cube", "cube.sdf", (0.70, 0.30, 0.775)),
)
P_MAX = 10
CONDITIONS = {
    "attentional": ("the paper's attentional clocks", []),
    "fixed_1": ("every behaviour every cycle (period 1)", ["behaviors.fixed_period_all=1"]),
    "fixed_pmax": (f"every behaviour at period p_max = {P_MAX}",
                   [f"behaviors.fixed_period_all={P_MAX}"]),
    "no_avoid": ("AVOID left out", [
        "behaviors.enabled=[" + ", ".join(b for b in BEHAVIORS if b != "avoid") + "]"
    ]),
    "rrtconnect": ("RRTConnect instead of T-RRT", ["planner.algorithm=!RRTConnect {}"]),
    "ssm_off": ("the separation monitor off", ["safety.ssm=false"]),
}  # fmt: skip

# The paper's figures: Table 2 (53 trials of pick and give), Tables 3 and 4 (20 trials)
PAPER_TABLE2 = {
    "pick_planning_s": (1.29, 0.81),
    "pick_execution_s": (6.61, 3.51),
    "give_planning_s": (2.75, 2.01),
    "give_execution_s": (10.20, 3.75),
    "total_s": (20.85, 5.5),
}
PAPER_TABLE3 = {  # task: (dominant, avoid, cost) as (mean, std)
    "PICK": ((0.28, 0.15), (0.26, 0.12), (0.49, 0.20)),
    "GIVE": ((0.18, 0.04), (0.61, 0.25), (0.62, 0.24)),
    "PLACE": ((0.27, 0.09), (0.31, 0.15), (0.45, 0.17)),
    "RECEIVE": ((0.11, 0.05), (0.72, 0.25), (0.59, 0.20)),
}
PAPER_TABLE4 = {  # task: (time mean, std), failures %
    "PICK": ((12.3, 6.3), 10),
    "GIVE": ((14.0, 1.4), 10),
    "PLACE": ((12.3, 3.4), 9),
    "RECEIVE": ((15.8, 6.1), 20),
}
TASKS = ("PICK", "GIVE", "PLACE", "RECEIVE")  # the paper's column order


def trial_seed(seed: int, participant: int, trial: int) -> int:
    """The `random_seed` of participant `participant`'s trial `trial` in experiment `seed`."""
    return derive(seed, participant, trial)


def story_yaml(seed: int, participant: int, trial: int, duration: float = STORY_DURATION_S) -> str:
    """The scenario of participant `participant`'s trial `trial` (module docstring)."""
    traits = draw_traits(seed, participant)
    s = trial_seed(seed, participant, trial)
    rng = np.random.default_rng([s, 0x0B1])
    objects = []
    for name, model, (x, y, z) in OBJECTS:
        dx, dy = rng.uniform(-OBJECT_JITTER_M, OBJECT_JITTER_M, 2)
        objects.append(
            f"  - {{name: {name}, model: {model}, xyz: [{x + dx:.4f}, {y + dy:.4f}, {z}]}}"
        )
    fields = ", ".join(f"{k}: {json.dumps(v)}" for k, v in vars(traits).items())
    return "\n".join([
        f'description: "participant {participant}, trial {trial} (seed {seed}): pick, place, '
        'pick, give, receive, place"',
        f"duration: {duration}",
        f"random_seed: {s}",
        "station:",
        "  objects:",
        *objects,
        "humans:",
        f"- name: p{participant}",
        f"  height: {traits.height}",
        f"  body_mass: {traits.body_mass}",
        f"  tracking: {{noise_std: {TRACKER_NOISE_M}}}",
        "  driver: !ParticipantDriver",
        f"    traits: {{{fields}}}",
        "criteria:",
        f"  in_basket: [{', '.join(o[0] for o in OBJECTS)}]",
        f"  phases: [{', '.join(STORY)}]",
        "",
    ])  # fmt: skip


@contextlib.contextmanager
def _instruments():
    """Times the attentional part's and the executive's updates and records every plan
    (module docstring), in this process, while the block runs."""
    from attn_drake.systems import attention
    from attn_drake.systems.planning import HumanAwarePlanner

    record = {"behaviors_ns": 0, "behavior_calls": 0, "executive_ns": 0, "plans": []}
    behavior, executive = attention.AttentionalBehavior._update, attention.Executive._update
    plan = HumanAwarePlanner.plan

    def timed_behavior(self, context, state):
        t0 = time.perf_counter_ns()
        behavior(self, context, state)
        record["behaviors_ns"] += time.perf_counter_ns() - t0
        record["behavior_calls"] += 1

    def timed_executive(self, context, state):
        t0 = time.perf_counter_ns()
        executive(self, context, state)
        record["executive_ns"] += time.perf_counter_ns() - t0

    def recorded_plan(self, request, *args, **kwargs):
        result = plan(self, request, *args, **kwargs)
        duration = result.trajectory.duration if result.trajectory is not None else None
        record["plans"].append({
            "task": request.task, "step": request.step, "status": result.status,
            "plan_time_s": result.plan_time_s, "duration_s": duration,
        })  # fmt: skip
        return result

    attention.AttentionalBehavior._update = timed_behavior
    attention.Executive._update = timed_executive
    HumanAwarePlanner.plan = recorded_plan
    try:
        yield record
    finally:
        attention.AttentionalBehavior._update = behavior
        attention.Executive._update = executive
        HumanAwarePlanner.plan = plan


def run_story(folder: Path, text: str, overrides: list[str], name: str) -> dict:
    """One trial (a `runner.Trial` function): scenario.yaml, the run, its figures."""
    from attn_drake.sims.run import simulate
    from attn_drake.sims.scenario import load_scenario

    folder = Path(folder)
    path = folder / "scenario.yaml"
    path.write_text(text)
    _, scenario = load_scenario(str(path), overrides)
    with _instruments() as record:
        t0 = time.process_time()
        summary = simulate(scenario, name, folder, live_meshcat=False, progress=False)
        cpu = time.process_time() - t0
    (folder / "plans.json").write_text(json.dumps(record["plans"], indent=1) + "\n")
    with np.load(folder / "signals.npz") as data:
        signals = {k: data[k] for k in data.files}
    return trial_figures(summary, signals, record, cpu)


def trial_figures(summary: dict, signals: dict, record: dict, cpu_s: float = 0.0) -> dict:
    """What the tables need of one run: per-phase metrics, activations, CPU, safety."""
    t = signals.get("t", np.zeros(0))
    cycles = max(len(t), 1)
    activations = {}
    for b in BEHAVIORS:
        key = f"behavior.{b}"
        if key in signals:
            activations[b] = float(np.mean(column(signals, key, "activated") > 0.5))
        else:
            activations[b] = None
    phases = summary["phases"]
    metrics = [
        {**m, "success": p["success"], "reason": p["reason"]}
        for p, m in zip(phases, phase_metrics(phases, signals))
    ]
    return {
        "success": bool(summary["success"]),
        "story_time_s": summary["sim_time_s"] if summary["success"] else None,
        "sim_time_s": summary["sim_time_s"],
        "wall_time_s": summary["wall_time_s"],
        "cpu_s": round(cpu_s, 3),
        "cycles": int(cycles),
        "phases": phases,
        "metrics": metrics,
        "activations": activations,  # per behaviour: activated cycles / all cycles
        "activations_per_cycle": float(sum(v for v in activations.values() if v is not None)),
        "attention_us_per_cycle": record["behaviors_ns"] / 1e3 / cycles,
        "executive_us_per_cycle": record["executive_ns"] / 1e3 / cycles,
        "plans": record["plans"],
        "failed_phases": sum(
            not m["success"] for m in metrics if not m["reason"].startswith("switched to")
        ),
        "contacts": summary.get("contacts", 0),
        "contacts_robot_fault": summary.get("contacts_robot_fault", 0),
        "min_separation_m": summary.get("min_separation_m"),
        "ssm_violations": summary.get("ssm_violations"),
    }


def trials(condition: str, participants: int, per: int, seed: int, duration: float) -> list:
    overrides = CONDITIONS[condition][1]
    out = []
    for p in range(participants):
        for k in range(per):
            name = f"{condition}_p{p}_t{k}"
            text = story_yaml(seed, p, k, duration)
            out.append(Trial(name, run_story, (text, list(overrides), name)))
    return out


# ---------------------------------------------------------------- the paper's tables


def _stats(values) -> dict:
    v = np.asarray([x for x in values if x is not None], dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return {"mean": None, "std": None, "n": 0}
    return {"mean": float(v.mean()), "std": float(v.std()), "n": int(v.size)}


def table2(results: list[dict]) -> dict:
    """Per trial, the PICK just before the first GIVE and that GIVE: planning = the wall time
    of their plans (successful or not), execution = their simulated durations; total the
    sum of the four; mean ± std over trials that have both phases."""
    rows = {k: [] for k in PAPER_TABLE2}
    for r in results:
        phases = r["phases"]
        gi = next((i for i, p in enumerate(phases) if p["task"] == "GIVE"), None)
        if gi is None or gi == 0 or phases[gi - 1]["task"] not in ("PICK", "PLACE"):
            continue
        pick = next((p for p in reversed(phases[:gi]) if p["task"] == "PICK"), None)
        if pick is None:
            continue
        give = phases[gi]
        plans = _plans_by_phase(r["plans"], phases)
        figures = {
            "pick_planning_s": sum(x["plan_time_s"] for x in plans[phases.index(pick)]),
            "pick_execution_s": pick["end_s"] - pick["start_s"],
            "give_planning_s": sum(x["plan_time_s"] for x in plans[gi]),
            "give_execution_s": give["end_s"] - give["start_s"],
        }
        figures["total_s"] = sum(figures.values())
        for k, v in figures.items():
            rows[k].append(v)
    out = {}
    for k, v in rows.items():
        s = _stats(v)
        s.update(min=min(v) if v else None, max=max(v) if v else None)
        out[k] = s
    return out


def _plans_by_phase(plans: list[dict], phases: list[dict]) -> list[list[dict]]:
    """The recorded plans of each phase, in order (plans are requested within their phase's
    task; the k-th run of a task's requests belongs to its k-th phase)."""
    out: list[list[dict]] = [[] for _ in phases]
    i = 0
    for plan in plans:
        while i < len(phases) and phases[i]["task"] != plan["task"]:
            j = next((k for k in range(i + 1, len(phases)) if phases[k]["task"] == plan["task"]),
                     None)  # fmt: skip
            if j is None:
                break
            i = j
        if i < len(phases) and phases[i]["task"] == plan["task"]:
            out[i].append(plan)
    return out


def phase_tables(results: list[dict]) -> dict:
    """Tables 3 and 4: `metrics.aggregate_phases` over every trial's phases."""
    return aggregate_phases([m for r in results for m in r["metrics"]])


def _pm(s: dict, scale: float = 1.0, digits: int = 2) -> str:
    if not s or s.get("n", 0) == 0 or s["mean"] is None:
        return "—"
    return f"{scale * s['mean']:.{digits}f} ± {scale * s['std']:.{digits}f}"


def differences(label: str, ours: dict, paper: tuple[float, float], unit: str = "") -> str | None:
    """A sentence when our mean differs from the paper's by more than the paper's std."""
    if not ours or ours.get("mean") is None:
        return f"- {label}: no value here (no such phase ran), paper {paper[0]}{unit}."
    gap = ours["mean"] - paper[0]
    if abs(gap) <= paper[1]:
        return None
    word = "higher" if gap > 0 else "lower"
    return (
        f"- {label}: {ours['mean']:.2f}{unit} is {word} than the paper's {paper[0]}{unit} by "
        f"{abs(gap):.2f}{unit}, more than its std {paper[1]}{unit}."
    )


def paper_markdown(exp: dict) -> str:
    """report.md of `paper`: Tables 2-4 and Figure 6 beside the paper, the differences."""
    n, runs = exp["participants"] * exp["trials"], exp["results"]
    ok = sum(r["success"] for r in runs if r)
    missing = sum(e == "not run yet" for e in exp["errors"].values())
    failed = {k: e for k, e in exp["errors"].items() if e != "not run yet"}
    lines = [
        f"# The paper's evaluation (3.2.2) with {exp['participants']} simulated participants "
        f"× {exp['trials']} trials (seed {exp['seed']})",
        "",
        f"- trials: {n}; the story (PICK, PLACE, PICK, GIVE, RECEIVE, PLACE) completed in "
        f"{ok}; trials that raised: {len(failed)}; not run yet: {missing} (the tables are "
        f"over the {len(runs)} finished); robot-fault contacts: "
        f"{sum(r['contacts_robot_fault'] or 0 for r in runs if r)}",
        f"- wall time of this invocation: {exp['wall_time_s']:.0f} s ({exp['where']})",
        "- the participants' traits: `participants.json`; every trial's folder: "
        "`../trials/attentional_p<p>_t<k>/` (replay.html, report.md, scenario.yaml)",
        *[f"- {k} raised: {e}" for k, e in failed.items()],
        "",
        "## Table 2: planning and execution (the PICK before the GIVE, and the GIVE)",
        "",
        "| | pick planning | pick execution | give planning | give execution | total |",
        "|---|---|---|---|---|---|",
    ]
    t2 = exp["table2"]
    keys = list(PAPER_TABLE2)
    lines.append("| ours (s) | " + " | ".join(_pm(t2[k]) for k in keys) + " |")
    lines.append("| paper (s) | " + " | ".join(f"{m} ± {s}" for m, s in PAPER_TABLE2.values())
                 + " |")  # fmt: skip
    lines.append("| ours min–max | " + " | ".join(
        "—" if t2[k]["min"] is None else f"{t2[k]['min']:.2f}–{t2[k]['max']:.2f}" for k in keys
    ) + " |")  # fmt: skip
    n2 = t2["total_s"]["n"]
    lines += ["", f"(n = {n2} trials with a PICK then a GIVE; planning is wall time, "
              "execution simulated time incl. each plan's jerk stretch.)", ""]  # fmt: skip
    tasks = exp["tasks"]
    lines += [
        "## Table 3: activation rates and velocity attenuation per phase",
        "",
        "| | " + " | ".join(f"{t} ours | {t} paper" for t in TASKS) + " |",
        "|---" * (1 + 2 * len(TASKS)) + "|",
    ]
    for label, key, i in (
        ("Dom.", "dominant_activation_rate", 0),
        ("Avoid", "avoid_activation_rate", 1),
        ("cost 1−α", "mean_cost", 2),
    ):
        cells = []
        for t in TASKS:
            m, s = PAPER_TABLE3[t][i]
            cells += [_pm(tasks.get(t, {}).get(key)), f"{m} ± {s}"]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")  # fmt: skip
    waits = [c for t in TASKS for c in (_pm(tasks.get(t, {}).get("wait_share")), "—")]
    lines.append("| waits (share of cycles, ours) | " + " | ".join(waits) + " |")
    lines += ["", "(cost = 1 − α over the cycles a trajectory runs; waits for a plan or the "
              "gripper, where the executive holds α = 0, are the waits row: "
              "`attn_drake/metrics.py`.)"]  # fmt: skip
    lines += ["", "## Table 4: time and failures per phase", "",
              "| | " + " | ".join(f"{t} ours | {t} paper" for t in TASKS) + " |",
              "|---" * (1 + 2 * len(TASKS)) + "|"]  # fmt: skip
    cells_t, cells_f, cells_n = [], [], []
    for t in TASKS:
        (m, s), f = PAPER_TABLE4[t]
        row = tasks.get(t)
        cells_t += [_pm(row["duration_s"], digits=1) + " s" if row else "—", f"{m} ± {s} s"]
        cells_f += [f"{100 * row['failure_rate']:.0f} %" if row else "—", f"{f} %"]
        cells_n += [str(row["phases"]) if row else "0", "20"]
    lines += ["| Time | " + " | ".join(cells_t) + " |", "| Failures | " + " | ".join(cells_f)
              + " |", "| phases | " + " | ".join(cells_n) + " |"]  # fmt: skip
    fig = exp.get("figure6")
    lines += ["", "## Figure 6: one GIVE", ""]
    if fig:
        lines += [
            f"Trial `{fig['trial']}` (the first completed GIVE), {fig['cycles']} cycles from "
            f"{fig['lead_s']} s before the GIVE was selected: ![figure6](figure6.png)",
            "",
            "| | ours | paper (read from Figure 6 and its text) |",
            "|---|---|---|",
            f"| cycles of the GIVE | {fig['give_cycles']} | ≈ 600 |",
            f"| GIVE activations / cycle | {fig['give_activation_rate']:.2f} | low (period "
            "p_max = 10) before the hand is reachable, high near the exchange |",
            f"| first cycle the motor schema runs (released) | {fig['first_release_cycle']} | "
            "≈ 230 |",
            f"| GIVE mean period, first vs last 100 cycles | {fig['period_first']:.1f} vs "
            f"{fig['period_last']:.1f} | high (10) vs low (near 1) at the exchange |",
        ]
    else:
        lines.append("No trial had a GIVE phase with its signals.")
    lines += ["", "## Differences larger than the paper's std", ""]
    lines += exp["differences"] or ["- none"]
    lines += [
        "",
        "## Not reproduced",
        "",
        "- Tables 5–7 (the questionnaire) need people. The quantities the paper relates them "
        "to are above: per phase the time, failures, α (cost) and AVOID activations; and per "
        "trial the minimum separation and the contacts (`experiment.json`).",
        "",
    ]
    return "\n".join(lines) + "\n"


def paper_differences(exp: dict) -> list[str]:
    out = []
    for k, paper in PAPER_TABLE2.items():
        out.append(differences(f"Table 2 {k}", exp["table2"][k], paper, " s"))
    for t in TASKS:
        row = exp["tasks"].get(t, {})
        for label, key, i in (("dominant activations", "dominant_activation_rate", 0),
                              ("AVOID activations", "avoid_activation_rate", 1),
                              ("cost 1−α", "mean_cost", 2)):  # fmt: skip
            out.append(differences(f"Table 3 {t} {label}", row.get(key), PAPER_TABLE3[t][i]))
        out.append(differences(f"Table 4 {t} time", row.get("duration_s"), PAPER_TABLE4[t][0],
                               " s"))  # fmt: skip
    return [s for s in out if s]


def figure6(results: dict[str, dict], out_dir: Path, trials_dir: Path) -> dict | None:
    """Figure 6 from the first trial (in id order) with a successful GIVE: its plot and
    figures; None without one."""
    from attn_drake.sims.report import give_window

    for trial, r in results.items():
        if not r or not any(p["task"] == "GIVE" and p["success"] for p in r["phases"]):
            continue
        path = trials_dir / trial / "signals.npz"
        if not path.is_file():
            continue
        with np.load(path) as data:
            signals = {k: data[k] for k in data.files}
        lead = 2.0
        window = give_window(r["phases"], signals, lead_s=lead)
        if window is None or "give" not in window:
            continue
        _plot_figure6(window, out_dir / "figure6.png", trial)
        give = window["give"]
        sel = window["selected_cycle"]
        after = slice(sel, None)
        released = np.flatnonzero(give["released"][after] & give["activated"][after])
        period = give["period"][after]
        return {
            "trial": trial,
            "lead_s": lead,
            "cycles": int(len(window["cycle"])),
            "give_cycles": int(len(window["cycle"]) - sel),
            "give_activation_rate": float(np.mean(give["activated"][after])),
            "first_release_cycle": int(released[0]) if released.size else None,
            "period_first": float(np.mean(period[:100])) if period.size else math.nan,
            "period_last": float(np.mean(period[-100:])) if period.size else math.nan,
            "hand_speed_max_mps": float(np.nanmax(window.get("hand_speed_mps", [np.nan]))),
            "hand_tool_min_m": float(np.nanmin(window.get("hand_tool_m", [np.nan]))),
        }
    return None


def _plot_figure6(window: dict, path: Path, trial: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cycle = window["cycle"] - window["selected_cycle"]
    fig, axes = plt.subplots(4, 1, figsize=(10, 8), sharex=True)
    for ax, name in zip(axes[:2], ("give", "avoid")):
        b = window.get(name)
        if b is None:
            continue
        ax.vlines(cycle[b["activated"]], 0, b["period"][b["activated"]], color="0.3", lw=0.6)
        on = b["activated"] & b["released"]
        ax.plot(cycle[on], b["period"][on], "o", mfc="none", color="tab:red", ms=3)
        ax.set_ylim(0, 11)
        ax.set_ylabel(f"{name.upper()}\nperiod (cycles)")
    axes[2].plot(cycle, window.get("hand_speed_mps", np.full(len(cycle), np.nan)))
    axes[2].set_ylabel("hand speed\n(m/s)")
    axes[3].plot(cycle, window.get("hand_tool_m", np.full(len(cycle), np.nan)))
    axes[3].set_ylabel("hand–tool\n(m)")
    axes[3].set_xlabel("cycle (0 = GIVE selected)")
    axes[0].set_title(f"Figure 6 (ours): one GIVE, {trial}; bars activations, circles released")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _where(jobs, scheduler) -> str:
    import os

    if scheduler:
        return f"Dask cluster {scheduler}"
    if jobs == 1:
        return "in one process"
    return f"local Dask cluster, {jobs or os.cpu_count()} workers"


def _run(condition, participants, per, seed, jobs, scheduler, out_dir, duration, run=True):
    work = trials(condition, participants, per, seed, duration)
    folder = Path(out_dir) / "trials"
    outcomes = run_trials(work, folder, jobs=jobs, scheduler=scheduler, desc=condition, run=run)
    results = {r.id: _refresh(r.value, folder / r.id) for r in outcomes if r.ok}
    return results, {r.id: r.error for r in outcomes if not r.ok}


def _refresh(result: dict, folder: Path) -> dict:
    """The per-phase metrics recomputed from the trial's signals with the current
    `metrics.phase_metrics` (a trial's row keeps what its worker computed)."""
    path = folder / "signals.npz"
    if not path.is_file():
        return result
    with np.load(path) as data:
        signals = {k: data[k] for k in data.files}
    phases = result["phases"]
    metrics = [
        {**m, "success": p["success"], "reason": p["reason"]}
        for p, m in zip(phases, phase_metrics(phases, signals))
    ]
    return {**result, "metrics": metrics}


def _check(participants, per, jobs):
    from attn_drake.sims.scenario import ScenarioError

    if participants < 1 or per < 1 or (jobs is not None and jobs < 1):
        raise ScenarioError(
            f"experiment: --participants, --trials and --jobs must be >= 1, "
            f"got {participants}, {per}, {jobs}"
        )


def run_paper(participants=5, per=4, seed=0, jobs=None, scheduler=None,
              out_dir=Path("out/experiment"), duration=STORY_DURATION_S,
              run=True) -> dict:  # fmt: skip
    """`experiment paper` (module docstring); writes OUT/paper/ and returns the figures
    (with `run` False, of the trials finished so far: the others are listed as errors)."""
    _check(participants, per, jobs)
    start = time.perf_counter()
    results, errors = _run("attentional", participants, per, seed, jobs, scheduler, out_dir,
                           duration, run)  # fmt: skip
    out = Path(out_dir) / "paper"
    out.mkdir(parents=True, exist_ok=True)
    runs = list(results.values())
    exp = {
        "participants": participants, "trials": per, "seed": seed,
        "wall_time_s": time.perf_counter() - start, "where": _where(jobs, scheduler),
        "errors": errors, "table2": table2(runs), "tasks": phase_tables(runs),
        "story_completed": sum(r["success"] for r in runs),
        "figure6": figure6(results, out, Path(out_dir) / "trials"),
        "results": runs,
    }  # fmt: skip
    exp["differences"] = paper_differences(exp)
    traits = {f"p{p}": vars(draw_traits(seed, p)) for p in range(participants)}
    (out / "participants.json").write_text(json.dumps(traits, indent=2) + "\n")
    (out / "experiment.json").write_text(json.dumps(exp, indent=1, default=str) + "\n")
    (out / "report.md").write_text(paper_markdown(exp))
    return exp


# ---------------------------------------------------------------- the ablation


def bootstrap_ci(values, stat=np.mean, n=2000, seed=0) -> tuple[float, float, float]:
    """The statistic and its percentile bootstrap 95 % CI (resampling the rows)."""
    v = np.asarray(values, dtype=float)
    rng = np.random.default_rng(seed)
    if v.size == 0:
        return math.nan, math.nan, math.nan
    idx = rng.integers(0, len(v), size=(n, len(v)))
    boots = np.array([stat(v[i]) for i in idx])
    return float(stat(v)), float(np.percentile(boots, 2.5)), float(np.percentile(boots, 97.5))


def ratio_ci(a, b, n=2000, seed=0) -> tuple[float, float, float]:
    """mean(a) / mean(b) for paired rows (the same participant and seed), bootstrap 95 % CI."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, len(a), size=(n, len(a)))
    boots = a[idx].mean(axis=1) / b[idx].mean(axis=1)
    return (
        float(a.mean() / b.mean()),
        float(np.percentile(boots, 2.5)),
        float(np.percentile(boots, 97.5)),
    )


CLAIM_RATIO = 0.3  # the result we expect: attentional activations <= 0.3 x fixed-1


def condition_row(runs: list[dict]) -> dict:
    acts = {b: _stats([r["activations"].get(b) for r in runs]) for b in BEHAVIORS}
    phases = [m for r in runs for m in r["metrics"] if not m["reason"].startswith("switched")]
    return {
        "trials": len(runs),
        "activations": acts,
        "activations_per_cycle": _stats([r["activations_per_cycle"] for r in runs]),
        "attention_us_per_cycle": _stats([r["attention_us_per_cycle"] for r in runs]),
        "story_time_s": _stats([r["story_time_s"] for r in runs]),
        "story_completed": sum(r["success"] for r in runs),
        "failed_phases": sum(r["failed_phases"] for r in runs),
        "phases": len(phases),
        "contacts_robot_fault": sum(r["contacts_robot_fault"] or 0 for r in runs),
        "contacts": sum(r["contacts"] or 0 for r in runs),
        "min_separation_m": min((r["min_separation_m"] for r in runs
                                 if r["min_separation_m"] is not None), default=None),
        "ssm_violations": sum(r["ssm_violations"] or 0 for r in runs),
    }  # fmt: skip


def verdict(att: dict[str, dict], fixed: dict[str, dict]) -> dict:
    """The claim on paired trials (the same participant, trial and seed in both)."""
    keys = sorted(set(att) & set(fixed), key=lambda k: k.split("_", 1)[1])
    pairs = [(att[k], fixed[k]) for k in keys]
    if not pairs:
        return {"pairs": 0, "holds": None, "text": "no paired trials"}
    a = [p[0]["activations_per_cycle"] for p in pairs]
    b = [p[1]["activations_per_cycle"] for p in pairs]
    ratio = ratio_ci(a, b)
    fail = bootstrap_ci([p[0]["failed_phases"] - p[1]["failed_phases"] for p in pairs])
    contact = bootstrap_ci(
        [(p[0]["contacts_robot_fault"] or 0) - (p[1]["contacts_robot_fault"] or 0) for p in pairs]
    )
    fewer = ratio[2] <= CLAIM_RATIO
    # not worse: no evidence of more failures / contacts (the CI's lower end is <= 0)
    fail_ok, contact_ok = fail[1] <= 0.0, contact[1] <= 0.0
    holds = fewer and fail_ok and contact_ok
    text = (
        f"attentional / fixed-1 activations per cycle = {ratio[0]:.3f} "
        f"(95 % CI {ratio[1]:.3f}–{ratio[2]:.3f}; the claim needs <= {CLAIM_RATIO}); failed "
        f"phases per trial, attentional − fixed-1 = {fail[0]:+.2f} "
        f"({fail[1]:+.2f}…{fail[2]:+.2f}); "
        f"robot-fault contacts per trial {contact[0]:+.2f} ({contact[1]:+.2f}…{contact[2]:+.2f}): "
        + ("the claim HOLDS" if holds else "the claim does NOT hold")
        + ("" if fewer else " (activations not reduced enough)")
        + ("" if fail_ok else " (more failures)")
        + ("" if contact_ok else " (more contacts)")
    )
    return {"pairs": len(pairs), "ratio": ratio, "failed_phases_diff": fail,
            "contacts_diff": contact, "holds": holds, "text": text}  # fmt: skip


def ablation_markdown(abl: dict) -> str:
    lines = [
        f"# Ablation: {abl['participants']} participants × {abl['trials']} trials per condition "
        f"(seed {abl['seed']})",
        "",
        f"- wall time: {abl['wall_time_s']:.0f} s ({abl['where']}); errors: "
        f"{sum(len(e) for e in abl['errors'].values())}",
        "",
        "| condition | trials | story done | activations / cycle | "
        + " | ".join(BEHAVIORS)
        + " | attention µs / cycle | story time (s) | failed phases "
        "| robot-fault contacts | min separation (m) | SSM violations |",
        "|---" * (10 + len(BEHAVIORS)) + "|",
    ]
    for name, row in abl["conditions"].items():
        acts = " | ".join(_pm(row["activations"][b]) for b in BEHAVIORS)
        sep = "—" if row["min_separation_m"] is None else f"{row['min_separation_m']:.3f}"
        lines.append(
            f"| {name} | {row['trials']} | {row['story_completed']} "
            f"| {_pm(row['activations_per_cycle'])} | {acts} "
            f"| {_pm(row['attention_us_per_cycle'], digits=0)} "
            f"| {_pm(row['story_time_s'], digits=1)} "
            f"| {row['failed_phases']}/{row['phases']} | {row['contacts_robot_fault']} | {sep} "
            f"| {row['ssm_violations']} |"
        )
    lines += ["", "Conditions: " + "; ".join(f"`{k}` {CONDITIONS[k][0]}"
                                             for k in abl["conditions"]), ""]  # fmt: skip
    lines += ["## The claim (3.2.2): fewer activations, failures and safety not worse", "",
              f"- {abl['verdict']['text']}", ""]  # fmt: skip
    return "\n".join(lines) + "\n"


def run_ablation(participants=5, per=4, seed=0, jobs=None, scheduler=None,
                 out_dir=Path("out/experiment"), conditions=tuple(CONDITIONS),
                 duration=STORY_DURATION_S, run=True) -> dict:  # fmt: skip
    """`experiment ablation` (module docstring); writes OUT/ablation/, returns the figures."""
    _check(participants, per, jobs)
    unknown = sorted(set(conditions) - set(CONDITIONS))
    if unknown:
        from attn_drake.sims.scenario import ScenarioError

        raise ScenarioError(f"experiment: unknown conditions {unknown}; known {list(CONDITIONS)}")
    start = time.perf_counter()
    results, errors = {}, {}
    for c in conditions:
        results[c], errors[c] = _run(c, participants, per, seed, jobs, scheduler, out_dir,
                                     duration, run)  # fmt: skip
    out = Path(out_dir) / "ablation"
    out.mkdir(parents=True, exist_ok=True)
    strip = {c: {k.split("_p", 1)[1]: v for k, v in r.items()} for c, r in results.items()}
    abl = {
        "participants": participants, "trials": per, "seed": seed,
        "wall_time_s": time.perf_counter() - start, "where": _where(jobs, scheduler),
        "errors": errors,
        "conditions": {c: condition_row(list(r.values())) for c, r in results.items()},
        "verdict": verdict(strip.get("attentional", {}), strip.get("fixed_1", {})),
    }  # fmt: skip
    (out / "ablation.json").write_text(json.dumps(abl, indent=1, default=str) + "\n")
    (out / "ablation.md").write_text(ablation_markdown(abl))
    return abl
