"""Run metrics of the paper's Tables 3 and 4, and safety figures, from logged signals; their
aggregate over a batch of runs.

Activation rate (Table 3) = cycles of the phase in which the behaviour's perceptual schema ran
÷ all cycles of the phase (DESIGN.md). Velocity attenuation cost(t) = 1 − α(t), α the
executive's output, averaged over the phase's *motion* cycles: those in which a trajectory is
running (`time_scaling` progress: duration > 0 and not done). The paper defines the cost as
"the percentage of velocity subtracted by the attentional system"; the executive's α is also 0
in IDLE, while it waits for a plan and while the gripper acts, which no attention caused, so
those cycles are left out and reported as the phase's `wait_share` (waiting cycles ÷ all).
A stop that AVOID or the visibility clause imposes mid-motion is a running trajectory held at
α = 0: full attenuation, counted. `mean_cost_all_cycles` keeps the old figure (all cycles).
Without a `time_scaling` signal every cycle counts as motion. Signals are sampled once per
10 ms cycle on `t`.
"""

from __future__ import annotations

import numpy as np

from attn_drake.signals import column


def phase_metrics(phases: list[dict], signals: dict) -> list[dict]:
    """Per phase: duration, dominant and AVOID activation rates, mean velocity attenuation
    over the motion cycles, the share of waiting cycles, the attenuation over all cycles."""
    t = signals.get("t")
    rows = []
    for phase in phases:
        task = phase["task"]
        row = {
            "task": task,
            "duration_s": phase["end_s"] - phase["start_s"],
            "dominant_activation_rate": float("nan"),
            "avoid_activation_rate": float("nan"),
            "mean_cost": float("nan"),
            "wait_share": float("nan"),
            "mean_cost_all_cycles": float("nan"),
        }
        if t is not None and len(t):
            inside = (t >= phase["start_s"]) & (t < phase["end_s"])
            if inside.any():
                row["dominant_activation_rate"] = _rate(signals, task.lower(), inside)
                row["avoid_activation_rate"] = _rate(signals, "avoid", inside)
                if "executive" in signals:
                    alpha = column(signals, "executive", "alpha")[inside]
                    cost = 1.0 - np.clip(alpha, -1.0, 1.0)
                    moving = _motion(signals, inside)
                    row["mean_cost_all_cycles"] = float(np.mean(cost))
                    row["wait_share"] = float(1.0 - np.mean(moving))
                    if moving.any():
                        row["mean_cost"] = float(np.mean(cost[moving]))
        rows.append(row)
    return rows


def aggregate_phases(rows: list[dict]) -> dict[str, dict]:
    """Per task over many runs: the phases' count, failure rate and the mean, std, n of the
    `phase_metrics` figures. `rows` are `phase_metrics` rows with the phase's `success` and
    `reason`. Decision (Table 4: "from behavior selection till the success or the failure"):
    a phase that ended "switched to ..." is neither, the executive chose another task, so it
    is left out; every other phase counts, a failed one as a failure."""
    out = {}
    for task in sorted({r["task"] for r in rows}):
        mine = [r for r in rows if r["task"] == task and not r["reason"].startswith("switched to")]
        if not mine:
            continue
        out[task] = {
            "phases": len(mine),
            "failure_rate": sum(not r["success"] for r in mine) / len(mine),
            **{key: _stats([r.get(key) for r in mine]) for key in FIGURES},
        }
    return out


FIGURES = (
    "duration_s", "dominant_activation_rate", "avoid_activation_rate", "mean_cost",
    "wait_share", "mean_cost_all_cycles",
)  # fmt: skip


def _motion(signals: dict, inside: np.ndarray) -> np.ndarray:
    """The cycles of `inside` in which a trajectory runs (module docstring)."""
    if "time_scaling" not in signals:
        return np.ones(int(inside.sum()), dtype=bool)
    duration = column(signals, "time_scaling", "duration")[inside]
    return (duration > 0.0) & (column(signals, "time_scaling", "done")[inside] < 0.5)


def _stats(values: list[float]) -> dict:
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return {"mean": None, "std": None, "n": 0}
    return {"mean": float(v.mean()), "std": float(v.std()), "n": int(v.size)}


def _rate(signals: dict, behavior: str, inside: np.ndarray) -> float:
    """Activation rate; the dominant behaviour of task PICK is `pick`, and so on."""
    key = f"behavior.{behavior}"
    if key not in signals:
        return float("nan")
    return float(np.mean(column(signals, key, "activated")[inside] > 0.5))


def separation(distances: np.ndarray) -> tuple[int, float]:
    """Contacts (entries into distance ≤ 0) and the minimum separation of a distance series.

    Unknown samples (NaN: human untracked) are skipped.
    """
    d = np.asarray(distances, dtype=float)
    d = d[np.isfinite(d)]
    if d.size == 0:
        return 0, float("nan")
    touching = d <= 0.0
    entries = int(touching[0]) + int(np.count_nonzero(touching[1:] & ~touching[:-1]))
    return entries, float(d.min())
