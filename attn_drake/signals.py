"""The logged signals' columns: one name per column of every `log.<key>` (signals.npz).

`diagrams/build.py` logs each signal from a vector port whose layout is the tuple here (the
systems fill their ports in this order); everything that reads a run's signals (outcome,
metrics, report, campaign, experiment) reads them by name with `column`, never by number.
"""

from __future__ import annotations

import numpy as np

from attn_drake.tasks import IDLE, TASKS

STATUS = ("period", "activated", "released", "alpha")  # behavior.<name>
TASK = ("task", "alpha", "grip")  # executive: task index (`TASK_INDEX`), alpha, grip 1/0
TASK_INDEX = {IDLE: 0, **{task: i + 1 for i, task in enumerate(TASKS)}}
PROGRESS = ("tau", "duration", "alpha_s", "done")  # time_scaling
HUMAN = ("c_dist_rp", "c_dist_hr", "c_visib_hr", "hand_tool_m", "hand_speed")  # human.<name>
ARM_MOTION = ("tool_speed", "arm_speed")  # the tool's and the fastest arm point's, m/s
# the separation monitor (log.ssm); human: the index, in the scenario's humans, of the one
# whose S_p and separation (the running mean the clamp used, `attn_drake.ssm.averaged`) these
# are (NaN: none)
SSM = ("s_p", "separation", "limit", "v1", "human")
LAYOUTS = {
    "executive": TASK,
    "time_scaling": PROGRESS,
    "arm_motion": ARM_MOTION,
    "ssm": SSM,
    "behavior.": STATUS,
    "human.": HUMAN,
}


def layout(key: str) -> tuple[str, ...]:
    """The column names of signal `key` (a prefix ending in "." names a family)."""
    for name, fields in LAYOUTS.items():
        if key == name or (name.endswith(".") and key.startswith(name)):
            return fields
    raise KeyError(f"no column layout for signal {key!r}")


def column(signals, key: str, field: str) -> np.ndarray:
    """Column `field` of signal `key` (T,), e.g. column(signals, "executive", "alpha")."""
    return np.asarray(signals[key])[:, layout(key).index(field)]
