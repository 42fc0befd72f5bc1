"""A passer-by recording during `pick_place`: the recorded walker makes TRACK and AVOID react,
never offers, and the pick and place still ends."""

import json
import math

import numpy as np
import pytest

from attn_drake.signals import column
from attn_drake.sims.run import simulate
from attn_drake.sims.scenario import load_scenario, scenario_path

JOINTS = ("Hips", "Head", "LeftArm", "LeftForeArm", "LeftHand")
JOINTS += ("RightArm", "RightForeArm", "RightHand")
STAND_S, SPEED, FROM_Y, TO_Y, X = 3.0, 1.25, -6.0, 6.0, 1.6


def _walk_csv(path):
    """A CMU-named joint-position CSV in mm at 10 Hz: a 1.7 m person standing 3 s at (1.6, -6),
    then walking at 1.25 m/s along +y (facing +y, arms hanging, swinging +-0.15 m) to (1.6, 6):
    past the robot's table 1.6 m from its base, in and out of the 5 m workspace."""
    rows = []
    end = STAND_S + (TO_Y - FROM_Y) / SPEED
    for k in range(int(end * 10) + 1):
        t = k / 10
        y = FROM_Y + SPEED * max(t - STAND_S, 0.0)
        swing = 0.15 * math.sin(2 * math.pi * (t - STAND_S)) if t > STAND_S else 0.0
        pts = [(X, y, 900.0 / 1000), (X, y, 1.479)]
        for side, dx in ((-1.0, swing), (1.0, -swing)):  # left at -x when facing +y
            s = (X + 0.2 * side, y)
            pts += [(s[0], s[1], 1.4), (s[0], s[1] + dx / 2, 1.12), (s[0], s[1] + dx, 0.86)]
        rows.append([t] + [1000.0 * v for p in pts for v in p])
    header = ["t"] + [f"{j}_{a}" for j in JOINTS for a in "xyz"]
    text = ",".join(header) + "\n" + "\n".join(",".join(f"{v:.6g}" for v in r) for r in rows)
    path.write_text(text + "\n")
    return path


@pytest.mark.slow
def test_a_recorded_passer_by_during_pick_place(tmp_path):
    _walk_csv(tmp_path / "walk.csv")
    base = scenario_path("pick_place")[1].read_text()
    scenario_file = tmp_path / "pick_place_walker.yaml"
    scenario_file.write_text(
        base.replace("criteria:\n", "criteria:\n  released: [track, avoid]\n")
        + "humans:\n- name: walker\n  driver: !MocapDriver\n    csv: walk.csv\n"
        "    placement: recording\n    xyz: [0.0, 0.0, 0.0]\n    yaw: 0.0\n"
    )
    name, scenario = load_scenario(str(scenario_file))
    summary = simulate(scenario, name, tmp_path / "out", live_meshcat=False, progress=False)
    failed = {k: v for k, v in summary["criteria"].items() if not v}
    assert summary["success"], f"criteria not met: {failed}; phases {summary['phases']}"
    assert [p["task"] for p in summary["phases"]] == ["PICK", "PLACE"]  # no GIVE to the walker
    assert summary["contacts"] == 0
    signals = dict(np.load(tmp_path / "out" / "signals.npz"))
    t = signals["t"]
    # TRACK and AVOID are released only while the walker is inside the 5 m workspace: |y| <
    # sqrt(25 - 1.6^2) = 4.74 m, from 3 + (6 - 4.74) / 1.25 = 4.0 s to 3 + 10.74 / 1.25 = 11.6 s
    # (measured: TRACK 4.11-11.61 s, AVOID 5.81-9.92 s).
    for behavior in ("track", "avoid"):
        released = t[column(signals, f"behavior.{behavior}", "released") > 0.5]
        assert len(released) and 4.0 - 0.2 <= released.min() <= released.max() <= 11.6 + 0.2
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["success"]
