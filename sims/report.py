"""The run report: plots like the paper's Figure 6, a phase table, Tables 3 and 4 beside the paper.

Signals are the arrays `simulate` saves in `signals.npz`, sampled every 10 ms on one time base
`t`: `behavior.<NAME>` (period, activated, released, alpha), `executive` (task index, alpha),
`time_scaling` (tau, duration, alpha_s, done) and `human.<name>` (c_dist_rp, c_dist_hr,
c_visib_hr, hand distance to the tool, hand speed); the ground-truth probes'
`separation.<name>` (body without handover hands, whole body), `contact.<name>`
(`attn_drake.safety_metrics.CONTACT_COLUMNS`), `arm_motion` (tool speed, fastest arm point's
speed) and `objects` (x, y, z, holder per object); `ssm` (`SSM_COLUMNS`) once the separation
monitor logs it.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402

from attn_drake.metrics import phase_metrics  # noqa: E402

# Paper Table 4 (Time row, seconds, mean and std; Failures row) and Table 3 (dominant/avoid
# activation rates, velocity attenuation cost = 1 - alpha), per task.
PAPER_TIME = {
    "PICK": (12.3, 6.3),
    "GIVE": (14.0, 1.4),
    "PLACE": (12.3, 3.4),
    "RECEIVE": (15.8, 6.1),
}
PAPER_FAILURES = {"PICK": 10, "GIVE": 10, "PLACE": 9, "RECEIVE": 20}  # Table 4, per cent
PAPER_TABLE3 = {
    "PICK": (0.28, 0.26, 0.49),
    "GIVE": (0.18, 0.61, 0.62),
    "PLACE": (0.27, 0.31, 0.45),
    "RECEIVE": (0.11, 0.72, 0.59),
}


def write_report(out_dir: Path, summary: dict, signals: dict) -> Path:
    """Write `report.md` and its PNG plots into `out_dir`; return the report's path."""
    out_dir = Path(out_dir)
    plots = [_plot_attention(out_dir, signals), _plot_motion(out_dir, signals)]
    lines = [
        f"# {summary['scenario']}",
        "",
        summary.get("description", ""),
        "",
        f"- success: **{summary.get('success')}**",
        f"- simulated {summary['sim_time_s']} s in {summary['wall_time_s']} s "
        f"(real-time factor {summary['real_time_factor']})",
        f"- robot-human contacts: {summary.get('contacts')} "
        f"(arm moving: {summary.get('contacts_arm_moving')}), "
        f"minimum separation: {summary.get('min_separation_m')} m",
        "",
    ]
    for name, ok in summary.get("criteria", {}).items():
        lines.append(f"- criterion `{name}`: {'met' if ok else 'NOT met'}")
    lines += safety_lines(summary)
    lines += ["", "## Phases", "", "| task | target | start (s) | end (s) | success | reason |"]
    lines.append("|---|---|---|---|---|---|")
    for p in summary.get("phases", []):
        lines.append(
            f"| {p['task']} | {_target(p)} | {p['start_s']:.2f} | {p['end_s']:.2f} "
            f"| {p['success']} | {p['reason']} |"
        )
    metrics = phase_metrics(summary.get("phases", []), signals)
    lines += ["", "## Beside the paper (Tables 3 and 4)", ""]
    lines.append(
        "| task | time (s) | paper time (s) | dominant act. | paper | avoid act. | paper "
        "| cost 1-α | paper |"
    )
    lines.append("|---|---|---|---|---|---|---|---|---|")
    for m in metrics:
        mean, std = PAPER_TIME.get(m["task"], (float("nan"), float("nan")))
        dom, avo, cost = PAPER_TABLE3.get(m["task"], (float("nan"),) * 3)
        lines.append(
            f"| {m['task']} | {m['duration_s']:.1f} | {mean} ± {std} | "
            f"{m['dominant_activation_rate']:.2f} | {dom} | {m['avoid_activation_rate']:.2f} "
            f"| {avo} | {m['mean_cost']:.2f} | {cost} |"
        )
    lines += ["", "## Plots", ""] + [f"![{p.stem}]({p.name})" for p in plots if p]
    path = out_dir / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def safety_lines(summary: dict) -> list[str]:
    """The report's "Safety" section: contact classes, per body part, events, SSM, lost."""
    if "contacts_arm_moving" not in summary:
        return []
    s = summary
    lines = [
        "",
        "## Safety",
        "",
        f"- contacts with the arm moving: **{s['contacts_arm_moving']}**, with the arm at rest "
        f"(touched by a person): {s['contacts_arm_at_rest']}, of them with arm motion while "
        f"in contact: {s['contacts_arm_moved_in_contact']}; robot's fault: "
        f"**{s['contacts_robot_fault']}**; handover contacts: {s['handover_contacts']}",
        f"- contact time {s['contact_time_s']} s, deepest overlap {s['max_overlap_m']} m; arm "
        f"in contact: peak speed {s['arm_max_speed_in_contact_mps']} m/s, travel "
        f"{s['arm_travel_in_contact_m']} m",
        f"- SSM violations: {_or_na(s['ssm_violations'])} cycles "
        f"({_or_na(s['ssm_violation_time_s'])} s); tool peak speed within 0.5 m of a human: "
        f"{_or_na(s['peak_tool_speed_near_human_mps'])} m/s",
        f"- objects lost: {s['lost_objects']}; task running at the end: "
        f"{s['unfinished_task'] or 'none'}{' (hung: no progress)' if s['hung'] else ''}",
        "",
        "| body part | contacts | time (s) | deepest overlap (m) |",
        "|---|---|---|---|",
    ]
    for part, row in s["contact_parts"].items():
        lines.append(f"| {part} | {row['contacts']} | {row['time_s']} | {row['max_overlap_m']} |")
    if s["contact_events"]:
        lines += [
            "",
            "| human | parts | start (s) | duration (s) | overlap (m) | arm at start "
            "| arm peak speed (m/s) | arm travel (m) |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for e in s["contact_events"]:
            state = (
                f"moving {e['arm_speed_at_start_mps']} m/s" if e["arm_moving_at_start"] else "rest"
            )
            lines.append(
                f"| {e['human']} | {', '.join(e['parts'])} | {e['start_s']} | {e['duration_s']} "
                f"| {e['max_overlap_m']} | {state} | {e['max_arm_speed_mps']} "
                f"| {e['arm_travel_m']} |"
            )
    for e in s["objects_lost"]:
        lines.append(f"- lost: {e['object']} at {e['t_s']} s ({e['reason']}, at {e['xyz']})")
    return lines


def _or_na(value) -> str:
    return "n/a" if value is None else str(value)


def _target(phase: dict) -> str:
    """The task's object, and the human it was given to or received from."""
    human = f" ({phase['human']})" if phase.get("human") else ""
    return f"{phase.get('object') or ''}{human}"


def _plot_attention(out_dir: Path, signals: dict) -> Path | None:
    names = sorted(k.split(".", 1)[1] for k in signals if k.startswith("behavior."))
    if not names:
        return None
    t = signals["t"]
    fig, axes = plt.subplots(len(names), 1, figsize=(10, 1.3 * len(names) + 1), sharex=True)
    for ax, name in zip(np.atleast_1d(axes), names):
        period, activated, released, _ = signals[f"behavior.{name}"].T
        ax.plot(t, period, color="tab:blue", lw=1)
        fired = activated > 0.5
        ax.vlines(t[fired], 0, period[fired], color="tab:gray", lw=0.5)
        on = released > 0.5
        ax.plot(t[on & fired], period[on & fired], "o", color="tab:red", ms=2)
        ax.set_ylabel(name, rotation=0, ha="right")
        ax.set_ylim(0, 11)
    np.atleast_1d(axes)[-1].set_xlabel("time (s)")
    fig.suptitle("periods (line), activations (bars), released activations (red)")
    path = out_dir / "attention.png"
    fig.savefig(path, dpi=90, bbox_inches="tight")
    plt.close(fig)
    return path


def _plot_motion(out_dir: Path, signals: dict) -> Path | None:
    if "time_scaling" not in signals:
        return None
    t = signals["t"]
    humans = [k for k in signals if k.startswith("human.")]
    fig, axes = plt.subplots(4, 1, figsize=(10, 8), sharex=True)
    if "executive" in signals:
        axes[0].plot(t, signals["executive"][:, 1], label="α (executive)")
    axes[0].plot(t, signals["time_scaling"][:, 2], label="α_s (smoothed)")
    axes[0].legend(loc="lower right")
    axes[0].set_ylabel("α")
    axes[1].plot(t, signals["time_scaling"][:, 0], label="τ")
    axes[1].plot(t, signals["time_scaling"][:, 1], "--", label="duration")
    axes[1].legend(loc="upper left")
    axes[1].set_ylabel("τ (s)")
    for key in humans:
        axes[2].plot(t, signals[key][:, 3], label=key.split(".", 1)[1])
        axes[3].plot(t, signals[key][:, 4], label=key.split(".", 1)[1])
    if humans:
        axes[2].legend(loc="upper right")
    axes[2].set_ylabel("hand–tool (m)")
    axes[3].set_ylabel("hand speed (m/s)")
    axes[3].set_xlabel("time (s)")
    path = out_dir / "motion.png"
    fig.savefig(path, dpi=90, bbox_inches="tight")
    plt.close(fig)
    return path
