"""Fail-safe perception in the closed loop: a tracker dropout near the arm stops it, and it
resumes once the person is seen again (issue 10, DESIGN.md safety model)."""

import numpy as np
import pytest

from attn_drake.sims.run import simulate
from attn_drake.sims.scenario import load_scenario

pytestmark = pytest.mark.slow


def _joint_speed(signals, t0, t1):
    t, arm = signals["t"], signals["arm_state"]
    inside = (t >= t0) & (t <= t1)
    return np.max(np.abs(arm[inside, 7:]), axis=1)


@pytest.mark.parametrize("gap", [0.5, 2.0])
def test_dropout_near_the_arm_stops_it_until_seen_again(gap, tmp_path):
    """carol stands 1.2 m from the base while the arm picks the tape box; her tracker loses
    her from 4 s for `gap` s. The arm (moving before) is at rest from 4.2 s (a protective stop
    at the arm's limits, and the PD settling) to the end of the gap, and moves again within 1 s."""
    end = 4.0 + gap
    _, scenario = load_scenario(
        "too_close", [f"duration={end + 3.0}", f"humans.0.tracking.dropout_intervals=[4.0, {end}]"]
    )
    scenario.stop_when_done = False
    simulate(scenario, "dropout", tmp_path, live_meshcat=False, progress=False)
    with np.load(tmp_path / "signals.npz") as data:
        signals = {k: data[k] for k in data.files}
    assert np.max(_joint_speed(signals, 3.0, 4.0)) > 0.02  # the arm was moving
    # at rest (< 0.01 rad/s, about 1 cm/s at the tool: the campaign's "moving" threshold)
    # while she is unseen: the PD arm settles within 0.2 s of the protective stop
    assert np.max(_joint_speed(signals, 4.2, end)) < 0.01
    assert np.max(_joint_speed(signals, end, end + 1.0)) > 0.01  # resumed once seen again
