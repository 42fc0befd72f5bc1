"""Table 3/4 metrics and separation figures on hand-made signals."""

import numpy as np
import pytest

from attn_drake.metrics import phase_metrics, separation


def test_phase_metrics_hand_counted():
    t = np.arange(10) * 0.01
    pick = np.zeros((10, 4))
    pick[[0, 2, 4, 6, 8], 1] = 1.0  # PICK fires every other cycle
    avoid = np.zeros((10, 4))
    avoid[[1, 6], 1] = 1.0
    executive = np.zeros((10, 2))
    executive[:, 1] = 0.75
    signals = {"t": t, "behavior.pick": pick, "behavior.avoid": avoid, "executive": executive}
    phases = [{"task": "PICK", "start_s": 0.0, "end_s": 0.05, "success": True, "reason": ""}]
    (row,) = phase_metrics(phases, signals)
    assert row["duration_s"] == pytest.approx(0.05)
    assert row["dominant_activation_rate"] == pytest.approx(3 / 5)  # cycles 0, 2, 4 of 0..4
    assert row["avoid_activation_rate"] == pytest.approx(1 / 5)
    assert row["mean_cost"] == pytest.approx(0.25)


def test_separation_counts_entries_and_skips_unknown():
    d = np.array([0.5, 0.2, 0.0, -0.01, 0.1, np.nan, -0.02, 0.3])
    contacts, minimum = separation(d)
    assert contacts == 2
    assert minimum == pytest.approx(-0.02)
    assert separation(np.array([np.nan]))[0] == 0


def test_cost_counts_motion_cycles_only_and_reports_the_waits():
    """Issue 12: cost = 1 - alpha over the cycles a trajectory runs (as the paper defines the
    attenuation); waiting for a plan / the gripper (alpha 0, no trajectory) is `wait_share`."""
    t = np.arange(10) * 0.01
    executive = np.zeros((10, 2))
    executive[4:8, 1] = 0.5  # moving at half speed
    executive[8:, 1] = 0.0  # a stop mid-motion (AVOID): full attenuation, counted
    progress = np.zeros((10, 4))
    progress[:4] = [0.0, 2.0, 1.0, 1.0]  # cycles 0-3: the last plan done, waiting
    progress[4:] = [0.5, 2.0, 0.5, 0.0]  # cycles 4-9: a 2 s trajectory running
    signals = {"t": t, "executive": executive, "time_scaling": progress}
    phases = [{"task": "PICK", "start_s": 0.0, "end_s": 0.1, "success": True, "reason": ""}]
    (row,) = phase_metrics(phases, signals)
    assert row["mean_cost"] == pytest.approx((4 * 0.5 + 2 * 1.0) / 6)
    assert row["wait_share"] == pytest.approx(0.4)
    assert row["mean_cost_all_cycles"] == pytest.approx((4 * 1.0 + 4 * 0.5 + 2 * 1.0) / 10)
