"""Pure LWR kinematics: hand-worked poses, and the batched and single paths agree."""

import numpy as np
import pytest

from attn_drake import lwr


def test_zero_configuration_is_a_vertical_chain():
    points, R = lwr.fk(np.zeros(7))
    assert points[lwr.FLANGE] == pytest.approx([0, 0, 1.178])
    assert points[lwr.TOOL] == pytest.approx([0, 0, 1.178 + lwr.FLANGE_TO_TOOL])
    assert np.linalg.norm(points[3] - points[1]) == pytest.approx(0.40)  # J2 -> J4
    assert np.linalg.norm(points[5] - points[3]) == pytest.approx(0.39)  # J4 -> J6
    assert R == pytest.approx(np.eye(3))


def test_shoulder_bend_by_hand():
    """J2 turns about -y: +90 deg tips the upper chain toward -x."""
    q = np.zeros(7)
    q[1] = np.pi / 2
    points, _ = lwr.fk(q)
    assert points[3] == pytest.approx([-0.40, 0.0, 0.31])
    assert points[lwr.FLANGE] == pytest.approx([-(0.40 + 0.39 + 0.078), 0.0, 0.31])


def test_batch_equals_single():
    qs = np.random.default_rng(1).uniform(-2, 2, (25, 7))
    batch_points, batch_R = lwr.fk(qs)
    for q, points, R in zip(qs, batch_points, batch_R):
        single_points, single_R = lwr.fk(q)
        assert single_points == pytest.approx(points, abs=1e-12)
        assert single_R == pytest.approx(R, abs=1e-12)


def test_bad_shape_is_refused():
    with pytest.raises(ValueError, match="7 joints"):
        lwr.fk(np.zeros(6))
