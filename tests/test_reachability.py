"""Human (eqs. 4-7) and robot reachability costs."""

import numpy as np
import pytest

from attn_drake.costmaps.reach import (
    HumanReachParams,
    human_arm_points,
    human_comfort,
    human_reachability,
    robot_reachability,
)
from attn_drake.human import HumanModel, segment_lengths, segment_masses

P = HumanReachParams()
SHOULDER = human_arm_points(np.zeros((1, 6)), P)[0, 0]  # right shoulder, pelvis frame


def test_arm_model_at_rest_hangs_down():
    L = segment_lengths(1.75)
    pts = human_arm_points(np.zeros((1, 6)), P)[0]
    np.testing.assert_allclose(SHOULDER, [0.0, -0.1295 * 1.75, (0.818 - 0.543) * 1.75])
    np.testing.assert_allclose(pts[1], SHOULDER - [0, 0, L["upper_arm"]])
    np.testing.assert_allclose(pts[2], pts[1] - [0, 0, L["forearm"] + 0.5 * L["hand"]])


@pytest.mark.parametrize("target", [(0.35, -0.1, 1.3), (0.5, -0.4, 1.1), (0.2, -0.5, 1.5)])
def test_arm_angles_agree_with_human_model(target):
    """Our joint conventions are HumanModel's: its angles give its joint points."""
    arm = HumanModel().arm(np.array([0.0, 0.0, 0.95]), 0.0, "right", np.array(target))
    q = np.array([[0.0, 0.0, arm.flexion, arm.abduction, arm.rotation, arm.elbow_flexion]])
    pts = human_arm_points(q, P)[0] + [0.0, 0.0, 0.95]
    np.testing.assert_allclose(pts, [arm.shoulder, arm.elbow, arm.hand], atol=1e-9)


def test_chest_low_reach_limit_higher_beyond_one():
    chest = SHOULDER + [0.30, 0.03, -0.12]  # in front of the chest, elbow bent
    near_limit = SHOULDER + [0.70, 0.03, 0.0]  # 0.70 m ahead: arm stretched, torso leaning
    beyond = SHOULDER + [1.30, 0.0, 0.0]
    c = human_reachability(np.array([chest, near_limit, beyond]), P)
    assert c[0] < 0.25
    assert c[0] < c[1] < 1.0
    assert c[2] == 1.0


def test_left_of_body_behind_back_unreachable_for_right_arm():
    assert human_reachability(SHOULDER + [-0.2, 0.9, 0.0], P)[0] == 1.0


def _only(k: int, **kw) -> HumanReachParams:
    w = [0.0, 0.0, 0.0]
    w[k] = 1.0
    return HumanReachParams(function_weights=w, **kw)


def test_f1_joint_distance_alone():
    p = _only(0)
    lo, hi = p.limits()
    q0 = np.deg2rad(p.rest_posture_deg)
    q = q0.copy()
    q[2] += np.deg2rad(30.0)  # shoulder flexion +30 deg, weight 1
    w = np.array(p.joint_weights)
    expected = np.deg2rad(30.0) ** 2 / (np.maximum(hi - q0, q0 - lo) ** 2 @ w)
    f = human_comfort(np.array([q0, q]), p)
    assert f[0, 0] == 0.0
    assert f[1, 0] == pytest.approx(expected)


def test_f2_potential_energy_alone():
    p = _only(1, rest_posture_deg=[0.0] * 6)
    L, m = segment_lengths(1.75), segment_masses(75.0)
    a = L["forearm"] + 0.5 * L["hand"]
    mu, mf = m["upper_arm"] * 9.81, (m["forearm"] + m["hand"]) * 9.81
    # Arm raised forward to horizontal: upper-arm CoM up L_u/2, forearm CoM up L_u + a/2.
    expected = ((mu * L["upper_arm"] / 2) ** 2 + (mf * (L["upper_arm"] + a / 2)) ** 2) / (
        (mu * L["upper_arm"]) ** 2 + (mf * (2 * L["upper_arm"] + a)) ** 2
    )
    q = np.deg2rad([[0, 0, 0, 0, 0, 0], [0, 0, 90, 0, 0, 0], [0, 0, 0, 0, 70, 0]])
    f = human_comfort(q, p)
    assert f[0, 1] == pytest.approx(0.0, abs=1e-12)
    assert f[1, 1] == pytest.approx(expected)
    assert f[2, 1] == pytest.approx(0.0, abs=1e-12)  # rotating the hanging arm lifts nothing


def test_f3_joint_limits_alone():
    p = _only(2)
    lo, hi = p.limits()
    mid = 0.5 * (lo + hi)
    at_limit = mid.copy()
    at_limit[5] = hi[5]  # elbow fully flexed
    halfway = mid.copy()
    halfway[5] = 0.5 * (mid[5] + hi[5])  # half way to the limit: (1 - 1/2)^2
    f = human_comfort(np.array([mid, at_limit, halfway]), p)
    np.testing.assert_allclose(f[:, 2], [0.0, 1.0 / 6.0, 0.25 / 6.0], atol=1e-12)


def test_weights_combine_as_weighted_mean():
    pts = np.array([SHOULDER + [0.30, 0.03, -0.12]])
    c, f = human_reachability(pts, P, components=True)
    assert c[0] == pytest.approx(f[0].mean())


def test_robot_reachability():
    pts = np.array([[0.5, 0.0, 0.1], [0.0, 0.0, 1.25], [0.9, 0.0, 0.3], [2.0, 0.0, 0.0]])
    c = robot_reachability(pts)
    assert c[0] < 0.3  # in front of the robot, above the table: comfortable
    assert c[0] < c[2] < 1.0  # near the stretched-arm limit (0.97 m from J2)
    assert c[3] == 1.0  # beyond reach
    assert 0.0 <= c[1] <= 1.0
