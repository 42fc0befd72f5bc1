"""The run report: plots like the paper's Figure 6, a phase table, Tables 3 and 4 beside the paper.

Signals are the arrays `simulate` saves in `signals.npz`, sampled every 10 ms on one time base
`t`: `behavior.<NAME>` (period, activated, released, alpha), `executive` (task index, alpha),
`time_scaling` (tau, duration, alpha_s, done) and `human.<name>` (c_dist_rp, c_dist_hr,
c_visib_hr, hand distance to the tool, hand speed); the ground-truth probes' `contact.<name>`
(`attn_drake.safety_metrics.CONTACT_COLUMNS`), `arm_motion` (tool speed, fastest arm point's
speed) and `objects` (x, y, z, holder per object); `ssm` once the separation monitor logs it.
Every column is read by its name (`attn_drake.signals`).

Plots (phase bands from the summary's phases, legends right of the axes): `attention.png`
(activations and released activations per second per behaviour in 1 s bins, clock periods in
cycles), `motion.png` (α and α_s as logged from t = 0, τ, hand–tool distance, hand speed,
separation and S_p) and, with a GIVE phase, `give.png` (the paper's Figure 6 in cycles).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402

from attn_drake.metrics import phase_metrics  # noqa: E402
from attn_drake.signals import column

# Paper Table 4 (Time row, seconds, mean and std; Failures row) and Table 3 (dominant/avoid
# activation rates, velocity attenuation cost = 1 - alpha), per task.
PAPER_TIME = {
    "PICK": (12.3, 6.3),
    "GIVE": (14.0, 1.4),
    "PLACE": (12.3, 3.4),
    "RECEIVE": (15.8, 6.1),
}
BEHAVIOR_ORDER = ("search", "track", "avoid", "pick", "place", "give", "receive")  # Figure 5
PAPER_FAILURES = {"PICK": 10, "GIVE": 10, "PLACE": 9, "RECEIVE": 20}  # Table 4, per cent
PAPER_TABLE3 = {
    "PICK": (0.28, 0.26, 0.49),
    "GIVE": (0.18, 0.61, 0.62),
    "PLACE": (0.27, 0.31, 0.45),
    "RECEIVE": (0.11, 0.72, 0.59),
}


def write_report(out_dir: Path, summary: dict, signals: dict, plots: bool = True) -> Path:
    """Write `report.md` and (with `plots`) its PNG plots into `out_dir`; return the
    report's path."""
    out_dir = Path(out_dir)
    phases = summary.get("phases", [])
    drawn = [_plot_attention, _plot_motion, _plot_give] if plots else []
    plots = [draw(out_dir, signals, phases) for draw in drawn]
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
        f"{_or_na(s['peak_tool_speed_near_human_mps'])} m/s; arm held at rest with a person "
        f"inside the S_p of an arm at rest: {_or_na(s.get('held_inside_rest_sp_s'))} s",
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


# Plot style shared by the figures: one colour per task's band, legends right of the axes.
PHASE_COLORS = {
    "PICK": "#4e79a7",
    "PLACE": "#59a14f",
    "GIVE": "#e15759",
    "RECEIVE": "#b07aa1",
    "FALLBACK": "#9c755f",
}
LEGEND = {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "fontsize": 8, "frameon": False}
DPI = 90


def activation_rate(
    t: np.ndarray, fired: np.ndarray, bin_s: float = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    """Activations per second in consecutive `bin_s` windows from t[0]: (bin edges, rate).
    A behaviour of period p cycles of 10 ms gives 100 / p per second; a last partial bin is
    divided by its own length."""
    t, fired = np.asarray(t, float), np.asarray(fired) > 0.5
    if len(t) == 0:
        return np.array([0.0]), np.array([])
    dt = float(np.median(np.diff(t))) if len(t) > 1 else bin_s
    edges = np.arange(t[0], t[-1] + dt, bin_s)
    edges = np.append(edges, t[-1] + dt) if edges[-1] < t[-1] + dt - 1e-9 else edges
    counts, _ = np.histogram(t[fired], bins=edges)
    # Each sample stands for one cycle [t, t + dt): a bin's length in cycles times dt.
    cycles, _ = np.histogram(t, bins=edges)
    return edges, counts / np.maximum(cycles * dt, 1e-12)


def phase_spans(phases: list[dict]) -> list[tuple[float, float, str]]:
    """(start s, end s, label) per phase of the summary, e.g. "GIVE alice"."""
    spans = []
    for p in phases:
        who = p.get("human") or p.get("object") or ""
        spans.append((float(p["start_s"]), float(p["end_s"]), f"{p['task']} {who}".strip()))
    return spans


def _bands(axes, phases: list[dict], label_top: bool = True) -> None:
    """Shade every phase on every axis; write its label above the first axis."""
    axes = list(np.atleast_1d(axes))
    low, high = axes[0].get_xlim()
    last_x, row = -np.inf, 0
    for start, end, label in phase_spans(phases):
        task = label.split(" ", 1)[0]
        color = PHASE_COLORS.get(task, "#bab0ac")
        for ax in axes:
            ax.axvspan(start, end, color=color, alpha=0.12, lw=0)
        if label_top:
            top, x = axes[0], (start + end) / 2
            row = 1 - row if x - last_x < 0.12 * (high - low) else 0  # stagger close labels
            last_x = x
            top.text(
                x,
                1.02 + 0.16 * row,
                label,
                transform=top.get_xaxis_transform(),
                ha="center",
                va="bottom",
                fontsize=8,
                color=color,
                clip_on=False,
            )


def _plot_attention(out_dir: Path, signals: dict, phases: list[dict] = ()) -> Path | None:
    """Per behaviour: activations and released activations per second (1 s bins), and the
    clock period in cycles on the right axis; phase bands behind."""
    logged = {k.split(".", 1)[1] for k in signals if k.startswith("behavior.")}
    names = [n for n in BEHAVIOR_ORDER if n in logged] + sorted(logged - set(BEHAVIOR_ORDER))
    if not names or "t" not in signals:
        return None
    t = signals["t"]
    fig, axes = plt.subplots(len(names), 1, figsize=(11, 1.25 * len(names) + 1.2), sharex=True)
    axes = np.atleast_1d(axes)
    for ax, name in zip(axes, names):
        key = f"behavior.{name}"
        period, activated, released = (
            column(signals, key, field) for field in ("period", "activated", "released")
        )
        edges, rate = activation_rate(t, activated)
        _, rate_released = activation_rate(t, (activated > 0.5) & (released > 0.5))
        ax.stairs(rate, edges, fill=True, color="tab:gray", alpha=0.6, label="activations")
        ax.stairs(rate_released, edges, color="tab:red", lw=1.2, label="released activations")
        ax.set_ylim(0, 105)
        ax.set_ylabel(f"{name.upper()}\n(1/s)", rotation=0, ha="right", va="center", fontsize=9)
        right = ax.twinx()
        right.plot(t, period, color="tab:blue", lw=0.8, label="period")
        right.set_ylim(0, 11)
        right.set_ylabel("period\n(cycles)", fontsize=7, color="tab:blue")
        right.tick_params(labelsize=7, colors="tab:blue")
    axes[-1].set_xlim(t[0], t[-1])
    _bands(axes, phases)
    handles = axes[0].get_legend_handles_labels()
    period_handle = plt.Line2D([], [], color="tab:blue", lw=0.8)
    axes[0].legend(
        handles[0] + [period_handle],
        handles[1] + ["clock period (cycles, right)"],
        **{**LEGEND, "bbox_to_anchor": (1.08, 1.0)},
    )
    axes[-1].set_xlabel("time (s)")
    fig.suptitle("Attention: activations per second of each behaviour (1 s bins), clock periods")
    return _save(fig, out_dir / "attention.png")


def alpha_note(signals: dict) -> str | None:
    """How α and α_s start in the log (row 0 is the initial state, before any update), when
    they differ: α_s is the time scaling's own state, not a copy of α."""
    if "executive" not in signals or "time_scaling" not in signals:
        return None
    alpha = column(signals, "executive", "alpha")[0]
    alpha_s = column(signals, "time_scaling", "alpha_s")[0]
    if np.isclose(alpha, alpha_s):
        return None
    return f"at t = 0 the log has α = {alpha:.2f} and α_s = {alpha_s:.2f} (initial states)"


def _plot_motion(out_dir: Path, signals: dict, phases: list[dict] = ()) -> Path | None:
    """α and α_s, τ and the trajectory's duration, and when there are humans their hand–tool
    distance and hand speed, and (when the separation monitor logged any) separation and S_p,
    all from the first logged sample."""
    if "time_scaling" not in signals:
        return None
    t = signals["t"]
    humans = [k for k in signals if k.startswith("human.")]
    ssm = signals.get("ssm")
    has_ssm = ssm is not None and bool(
        np.isfinite(column(signals, "ssm", "s_p")).any()
        or np.isfinite(column(signals, "ssm", "separation")).any()
    )
    rows = 2 + 2 * bool(humans) + has_ssm
    fig, axes = plt.subplots(rows, 1, figsize=(11, 1.9 * rows + 0.8), sharex=True)
    if "executive" in signals:
        alpha = column(signals, "executive", "alpha")
        axes[0].step(t, alpha, where="post", lw=1, label="α (executive)")
    alpha_s = column(signals, "time_scaling", "alpha_s")
    axes[0].plot(t, alpha_s, lw=1.2, label="α_s (time scaling)")
    axes[0].set_ylabel("α (1 = planned speed)")
    axes[0].set_ylim(-1.1, 1.1)
    note = alpha_note(signals)
    if note:
        axes[0].text(0.005, 0.04, note, transform=axes[0].transAxes, fontsize=7, color="0.3")
    axes[1].plot(t, column(signals, "time_scaling", "tau"), label="τ (path time)")
    duration = column(signals, "time_scaling", "duration")
    axes[1].plot(t, duration, "--", label="trajectory duration")
    axes[1].set_ylabel("τ (s)")
    if humans:
        for key in humans:
            who = key.split(".", 1)[1]
            axes[2].plot(t, column(signals, key, "hand_tool_m"), lw=1, label=who)
            axes[3].plot(t, column(signals, key, "hand_speed"), lw=1, label=who)
        axes[2].set_ylabel("hand–tool (m)")
        axes[3].set_ylabel("hand speed (m/s)")
    if has_ssm:
        axes[-1].plot(t, column(signals, "ssm", "separation"), lw=1, label="separation")
        axes[-1].plot(t, column(signals, "ssm", "s_p"), "--", lw=1, label="S_p (protective)")
        axes[-1].set_ylabel("distance (m)")
    for ax in axes:
        if ax.get_legend_handles_labels()[0]:
            ax.legend(**LEGEND)
    axes[-1].set_xlim(t[0], t[-1])
    _bands(axes, phases)
    axes[-1].set_xlabel("time (s)")
    return _save(fig, out_dir / "motion.png")


def give_window(phases: list[dict], signals: dict, lead_s: float = 2.0) -> dict | None:
    """The series of the paper's Figure 6 for the first GIVE phase (the first successful one
    if any), from `lead_s` before the executive selected it to its end, in cycles from the
    window's start: GIVE and AVOID period / activated / released, the target hand's speed and
    distance to the tool, and `selected_cycle` (the phase's start). None without a GIVE phase
    or its signals."""
    gives = [p for p in phases if p["task"] == "GIVE"]
    gives = [p for p in gives if p.get("success")] or gives
    if not gives or "t" not in signals or "behavior.give" not in signals:
        return None
    phase, t = gives[0], signals["t"]
    inside = (t >= phase["start_s"] - lead_s) & (t < phase["end_s"])
    if not inside.any():
        return None
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.01
    t0 = t[inside][0]
    out = {
        "phase": phase,
        "cycle": np.rint((t[inside] - t0) / dt).astype(int),
        "selected_cycle": int(np.rint((max(phase["start_s"], t0) - t0) / dt)),
    }
    for name in ("give", "avoid"):
        if f"behavior.{name}" in signals:
            key = f"behavior.{name}"
            period, activated, released = (
                column(signals, key, field)[inside] for field in ("period", "activated", "released")
            )
            out[name] = {"period": period, "activated": activated > 0.5, "released": released > 0.5}
    human = f"human.{phase.get('human')}"
    if human in signals:
        out["hand_tool_m"] = column(signals, human, "hand_tool_m")[inside]
        out["hand_speed_mps"] = column(signals, human, "hand_speed")[inside]
    return out


def _plot_give(out_dir: Path, signals: dict, phases: list[dict]) -> Path | None:
    """Figure 6 for one GIVE: a) activations (bars, height the period) and releases (red
    circles) of GIVE and AVOID per cycle, b) hand speed, c) hand–tool distance."""
    window = give_window(phases, signals)
    if window is None:
        return None
    cycle, behaviors = window["cycle"], [n for n in ("give", "avoid") if n in window]
    fig, axes = plt.subplots(
        len(behaviors) + 2, 1, figsize=(11, 1.8 * (len(behaviors) + 2) + 0.8), sharex=True
    )
    for ax, name in zip(axes, behaviors):
        b = window[name]
        ax.vlines(cycle[b["activated"]], 0, b["period"][b["activated"]], color="0.3", lw=0.6)
        on = b["activated"] & b["released"]
        ax.plot(cycle[on], b["period"][on], "o", mfc="none", color="tab:red", ms=3)
        ax.set_ylim(0, 11)
        ax.set_ylabel(f"{name.upper()}\nperiod (cycles)")
        ax.axvline(window["selected_cycle"], color="tab:red", ls=":", lw=1)
        ax.legend(
            [
                plt.Line2D([], [], color="0.3"),
                plt.Line2D([], [], ls="", marker="o", mfc="none", color="tab:red"),
                plt.Line2D([], [], ls=":", color="tab:red"),
            ],
            ["activation (height: period)", "released", "GIVE selected"],
            **LEGEND,
        )
    speed, distance = axes[len(behaviors)], axes[len(behaviors) + 1]
    if "hand_speed_mps" in window:
        speed.plot(cycle, window["hand_speed_mps"], color="tab:blue", lw=1)
        distance.plot(cycle, window["hand_tool_m"], color="tab:green", lw=1)
    speed.set_ylabel("hand speed (m/s)")
    distance.set_ylabel("hand–tool (m)")
    for ax in (speed, distance):
        ax.axvline(window["selected_cycle"], color="tab:red", ls=":", lw=1)
    distance.set_xlabel("cycle (10 ms)")
    distance.set_xlim(cycle[0], cycle[-1])
    p = window["phase"]
    fig.suptitle(
        f"GIVE {p.get('object') or ''} to {p.get('human')}: {p['start_s']:.2f}–{p['end_s']:.2f} s "
        f"({'done' if p.get('success') else p.get('reason')}); cf. the paper's Figure 6"
    )
    return _save(fig, out_dir / "give.png")


def _save(fig, path: Path) -> Path:
    fig.savefig(path, dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return path
