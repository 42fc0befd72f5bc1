"""The run report's plots and their computed series, on synthetic logs of the `simulate` shape."""

from __future__ import annotations

import matplotlib.image as mpimg
import numpy as np
import pytest

from attn_drake.sims.report import (
    BEHAVIOR_ORDER,
    activation_rate,
    alpha_note,
    give_window,
    phase_spans,
    write_report,
)

DT = 0.01
PHASES = [
    {"task": "PICK", "human": None, "object": "box", "start_s": 0.2, "end_s": 5.0},
    {"task": "GIVE", "human": "alice", "object": "box", "start_s": 5.0, "end_s": 8.0},
]
for phase in PHASES:
    phase.update(success=True, reason="done")


def _signals(duration_s: float = 10.0, periods: dict | None = None) -> dict:
    """Logs every 10 ms: each behaviour fires every `period` cycles and is released half
    of the time; α and α_s start as the time scaling's and executive's initial states do."""
    n = round(duration_s / DT)
    t = np.arange(n) * DT
    signals = {"t": t}
    for i, name in enumerate(BEHAVIOR_ORDER):
        period = (periods or {}).get(name, 2 + i)
        fired = (np.arange(n) % period) == 0
        released = t >= duration_s / 2
        signals[f"behavior.{name}"] = np.column_stack(
            [np.full(n, period), fired, released, np.ones(n)]
        ).astype(float)
    alpha = np.where(t > 0.15, 0.4, 0.0)
    alpha_s = np.ones(n) * 0.4
    alpha_s[0] = 1.0
    signals["executive"] = np.column_stack([np.ones(n), alpha, np.zeros(n)])
    signals["time_scaling"] = np.column_stack([t / 2, np.full(n, 5.0), alpha_s, np.zeros(n)])
    hand = np.column_stack([np.ones((n, 3)), 1.0 - t / duration_s, np.sin(t) ** 2])
    hand[0] = np.nan  # the first sample of a human logger is before any update
    signals["human.alice"] = hand
    separation = 1.0 - t / duration_s
    signals["ssm"] = np.column_stack([np.full(n, 0.2), separation, np.ones((n, 2)), np.zeros(n)])
    return signals


def test_activation_rate_counts_activations_per_second():
    t = np.arange(1000) * DT
    edges, rate = activation_rate(t, (np.arange(1000) % 4) == 0)  # period 4 cycles
    np.testing.assert_allclose(edges, np.arange(11.0))
    np.testing.assert_allclose(rate, 25.0)  # 100 / 4 per second
    t = np.arange(250) * DT  # 2.5 s: a last bin of half a second
    edges, rate = activation_rate(t, (np.arange(250) % 10) == 0)
    np.testing.assert_allclose(edges, [0.0, 1.0, 2.0, 2.5])
    np.testing.assert_allclose(rate, [10.0, 10.0, 10.0])
    edges, rate = activation_rate(t, np.zeros(250), bin_s=0.5)
    assert len(rate) == 5 and not rate.any()


def test_phase_spans_label_task_and_target():
    assert phase_spans(PHASES) == [(0.2, 5.0, "PICK box"), (5.0, 8.0, "GIVE alice")]


def test_give_window_is_in_cycles_with_a_lead_before_selection():
    signals = _signals()
    window = give_window(PHASES, signals, lead_s=2.0)
    assert window["phase"]["task"] == "GIVE"
    np.testing.assert_array_equal(window["cycle"], np.arange(500))  # 3.0 s to 8.0 s
    assert window["selected_cycle"] == 200
    give = signals["behavior.give"][300:800]
    np.testing.assert_array_equal(window["give"]["activated"], give[:, 1] > 0.5)
    np.testing.assert_array_equal(window["avoid"]["period"], np.full(500, 4.0))
    np.testing.assert_allclose(window["hand_speed_mps"], signals["human.alice"][300:800, 4])
    np.testing.assert_allclose(window["hand_tool_m"][0], 0.7)
    assert give_window(PHASES[:1], signals) is None  # no GIVE phase


def test_give_window_prefers_a_successful_give():
    failed = dict(PHASES[1], start_s=1.0, end_s=2.0, success=False, reason="stall")
    window = give_window([failed, PHASES[1]], _signals(), lead_s=0.0)
    assert window["phase"]["start_s"] == 5.0 and window["selected_cycle"] == 0


def test_alpha_note_tells_how_the_log_starts():
    signals = _signals()
    assert alpha_note(signals) == "at t = 0 the log has α = 0.00 and α_s = 1.00 (initial states)"
    signals["time_scaling"][0, 2] = 0.0
    assert alpha_note(signals) is None


@pytest.mark.parametrize("duration_s", [10.0, 150.0])
def test_write_report_writes_every_plot(tmp_path, duration_s):
    summary = {
        "scenario": "synthetic",
        "description": "",
        "sim_time_s": duration_s,
        "wall_time_s": 1.0,
        "real_time_factor": duration_s,
        "phases": PHASES,
    }
    report = write_report(tmp_path, summary, _signals(duration_s)).read_text()
    for name in ("attention.png", "motion.png", "give.png"):
        image = mpimg.imread(tmp_path / name)
        assert image.shape[0] > 300 and image.shape[1] > 600
        assert f"({name})" in report


def test_write_report_without_give_or_logs(tmp_path):
    summary = {"scenario": "s", "sim_time_s": 1.0, "wall_time_s": 1.0, "real_time_factor": 1.0}
    write_report(tmp_path, dict(summary, phases=PHASES[:1]), _signals(2.0))
    assert (tmp_path / "attention.png").is_file() and not (tmp_path / "give.png").exists()
    nobody = {k: v for k, v in _signals(2.0).items() if k not in ("human.alice", "ssm")}
    (tmp_path / "nobody").mkdir()
    write_report(tmp_path / "nobody", summary, nobody)
    assert mpimg.imread(tmp_path / "nobody" / "motion.png").shape[0] > 150  # α and τ only
    empty = tmp_path / "empty"
    empty.mkdir()
    assert write_report(empty, summary, {}).is_file()
    assert sorted(p.name for p in empty.iterdir()) == ["report.md"]
