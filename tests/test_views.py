"""Meshcat views: tool traces follow the LWR kinematics; cost colours run green to red."""

import numpy as np
import pytest

from attn_drake import lwr
from attn_drake.planning.timing import time_parametrize
from attn_drake.systems.views import cost_colors, tool_trace


def test_cost_colours_endpoints():
    colours = cost_colors(np.array([0.0, 0.5, 1.0, np.nan]))
    assert colours[:, 0].tolist() == [0, 255, 51]  # green
    assert colours[:, 1].tolist() == [255, 255, 51]  # yellow
    assert colours[:, 2].tolist() == [255, 0, 51]  # red
    assert colours[:, 3].tolist() == [255, 0, 51]  # unknown shows as high cost


def test_tool_trace_starts_and_ends_at_the_tool():
    q0, q1 = np.zeros(7), np.array([0.5, -0.4, 0.0, 1.2, 0.0, -0.8, 0.0])
    trajectory = time_parametrize(np.stack([q0, q1]), lwr.PLAN_VELOCITY, lwr.PLAN_ACCELERATION)
    X_WB = np.eye(4)
    X_WB[:3, 3] = [0.0, 0.0, 0.75]
    trace = tool_trace(trajectory, X_WB, samples=5)
    assert trace.shape == (3, 5)
    assert trace[:, 0] == pytest.approx([0.0, 0.0, 0.75 + 1.178 + lwr.FLANGE_TO_TOOL])
    end, _ = lwr.fk(q1)
    assert trace[:, -1] == pytest.approx(end[lwr.TOOL] + [0.0, 0.0, 0.75], abs=1e-9)
