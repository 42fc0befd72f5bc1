"""HumanModel: anthropometry, gaze, 2-link arm IK with hand-worked numbers (H = 1.75 m)."""

import numpy as np
import pytest

from attn_drake.human import ARM_RANGES_DEG, SIDES, HumanModel

H = 1.75
PELVIS = np.array([0.0, 0.0, 0.543 * H])  # 0.95025
# Shoulder: up (0.818 - 0.543) H = 0.48125 from the pelvis, 0.1295 H = 0.226625 to the side.
RIGHT_SHOULDER = np.array([0.0, -0.226625, 1.4315])


@pytest.fixture
def model():
    return HumanModel(height=H, body_mass=75.0)


def test_arm_lengths(model):
    # Winter: upper arm 0.186 H = 0.3255; forearm 0.146 H = 0.2555 plus half hand 0.054 H.
    assert model.upper_arm == pytest.approx(0.3255)
    assert model.forearm == pytest.approx(0.2555 + 0.0945)
    assert model.reach == pytest.approx(0.6755)
    assert model.masses["upper_arm"] == pytest.approx(2.1)


def test_trunk_and_head_points(model):
    s = model.state("h", PELVIS, yaw=0.0)
    np.testing.assert_allclose(s.shoulders["right"], RIGHT_SHOULDER)
    np.testing.assert_allclose(s.shoulders["left"], RIGHT_SHOULDER * [1, -1, 1])
    np.testing.assert_allclose(s.head, [0.0, 0.0, 0.935 * H])
    np.testing.assert_allclose(s.eye, [0.04 * H, 0.0, 0.935 * H])  # 7 cm ahead, z 1.636
    np.testing.assert_allclose(s.feet, [0.0, 0.0, 0.0])
    assert s.intents == {"left": "none", "right": "none"}


def test_yaw_rotates_body(model):
    s = model.state("h", [2.0, 0.0, PELVIS[2]], yaw=np.pi)  # facing -x, toward the robot
    np.testing.assert_allclose(s.gaze, [-1.0, 0.0, 0.0], atol=1e-12)
    # Facing -x, the right shoulder is on +y.
    np.testing.assert_allclose(s.shoulders["right"], [2.0, 0.226625, 1.4315], atol=1e-12)


def test_gaze_from_head_angles_and_limits(model):
    s = model.state("h", PELVIS, yaw=0.0, head_yaw=np.pi / 2, head_pitch=np.radians(30))
    np.testing.assert_allclose(s.gaze, [0.0, np.cos(np.radians(30)), -0.5], atol=1e-12)
    # Head yaw beyond the 120 deg limit is clamped.
    s = model.state("h", PELVIS, yaw=0.0, head_yaw=np.pi)
    np.testing.assert_allclose(s.gaze, [-0.5, np.sin(np.radians(120)), 0.0], atol=1e-12)


def test_look_at(model):
    head = model.head_center(PELVIS)
    hy, hp = model.look_at(PELVIS, 0.0, head + [1.0, 1.0, -np.sqrt(2.0)])
    assert hy == pytest.approx(np.pi / 4)
    assert hp == pytest.approx(np.pi / 4)  # 45 deg down


def test_full_reach_straight_ahead(model):
    a = model.arm(PELVIS, 0.0, "right", RIGHT_SHOULDER + [0.6755, 0, 0])
    np.testing.assert_allclose(a.elbow, RIGHT_SHOULDER + [0.3255, 0, 0], atol=1e-9)
    np.testing.assert_allclose(a.wrist, RIGHT_SHOULDER + [0.581, 0, 0], atol=1e-9)
    assert np.degrees(a.flexion) == pytest.approx(90.0)
    assert a.elbow_flexion == pytest.approx(0.0, abs=1e-6)


def test_out_of_reach_target_is_clamped_to_the_sphere(model):
    a = model.arm(PELVIS, 0.0, "right", RIGHT_SHOULDER + [2.0, 0, 0])
    np.testing.assert_allclose(a.hand, RIGHT_SHOULDER + [0.6755, 0, 0], atol=1e-9)


def test_bent_pose_elbow_down_and_outward(model):
    # Target 0.4 m ahead of the shoulder. Elbow circle: centre at a = (l1² - l2² + d²)/(2d)
    # = (0.10595 - 0.1225 + 0.16)/0.8 = 0.179313 along the arm, radius sqrt(l1² - a²)
    # = 0.271664, in the direction (-z + outward/2)/|.| = (0, -0.4472, -0.8944).
    a = model.arm(PELVIS, 0.0, "right", RIGHT_SHOULDER + [0.4, 0, 0])
    np.testing.assert_allclose(a.hand, RIGHT_SHOULDER + [0.4, 0, 0], atol=1e-12)
    np.testing.assert_allclose(
        a.elbow, RIGHT_SHOULDER + [0.179313, -0.121492, -0.242984], atol=1e-5
    )
    # cos(elbow flexion) = (d² - l1² - l2²)/(2 l1 l2) = -0.06845/0.22785 -> 107.48 deg.
    assert np.degrees(a.elbow_flexion) == pytest.approx(107.48, abs=0.01)


def test_rest_arm_hangs(model):
    for side in SIDES:
        a = model.arm(PELVIS, 0.0, side, None)
        assert a.hand[2] < a.elbow[2] < a.shoulder[2]
        # Hanging: 0.6755 m of arm, 8 deg abducted, elbow 15 deg bent -> hand ~0.67 m below.
        assert a.shoulder[2] - a.hand[2] == pytest.approx(0.657, abs=0.01)


@pytest.mark.parametrize("side", SIDES)
def test_ranges_respected_and_angles_consistent(model, side):
    lo = np.radians([r[0] for r in ARM_RANGES_DEG.values()])
    hi = np.radians([r[1] for r in ARM_RANGES_DEG.values()])
    rng = np.random.default_rng(1)
    for target in rng.uniform([-0.6, -0.9, 0.6], [0.9, 0.9, 2.2], size=(200, 3)):
        a = model.arm(PELVIS, 0.3, side, target)
        angles = np.array([a.flexion, a.abduction, a.rotation, a.elbow_flexion])
        assert np.all(angles >= lo - 1e-9) and np.all(angles <= hi + 1e-9)
        b = model._forward(a.shoulder, 0.3, side, *angles)
        np.testing.assert_allclose(b.hand, a.hand, atol=1e-9)
        assert np.linalg.norm(a.elbow - a.shoulder) == pytest.approx(model.upper_arm)
        assert np.linalg.norm(a.hand - a.elbow) == pytest.approx(model.forearm)


def test_overhead_target_limited_by_flexion(model):
    a = model.arm(PELVIS, 0.0, "right", RIGHT_SHOULDER + [0.0, 0.0, 0.6])
    assert np.degrees(a.flexion) <= 90.0 + 1e-9
    assert a.hand[2] <= RIGHT_SHOULDER[2] + model.reach + 1e-9


def test_invalid_height():
    with pytest.raises(ValueError, match="height"):
        HumanModel(height=0.0)


def test_state_is_shared_on_deepcopy(model):
    import copy

    s = model.state("h", PELVIS)
    assert copy.deepcopy(s) is s  # a value: Drake's abstract-state copies stay cheap


def test_left_arm_mirrors_the_right(model):
    left_shoulder = RIGHT_SHOULDER * [1, -1, 1]
    a = model.arm(PELVIS, 0.0, "left", left_shoulder + [0.4, 0, 0])
    np.testing.assert_allclose(
        a.elbow, left_shoulder + [0.179313, 0.121492, -0.242984], atol=1e-5
    )  # elbow outward is +y on the left


def test_velocities_from_the_previous_state(model):
    # Pelvis 1 cm along +x in 10 ms: 1 m/s; the held-out hand moves with it.
    a = model.state("h", PELVIS, hand_targets={"right": RIGHT_SHOULDER + [0.4, 0, 0]})
    b = model.state(
        "h",
        PELVIS + [0.01, 0, 0],
        hand_targets={"right": RIGHT_SHOULDER + [0.41, 0, 0]},
        previous=a,
        dt=0.01,
    )
    np.testing.assert_allclose(b.velocity, [1.0, 0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(b.hand_velocities["right"], [1.0, 0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(b.hand_velocities["left"], [1.0, 0.0, 0.0], atol=1e-9)


def test_memoised_arm_equals_a_fresh_solve(model):
    near, far = RIGHT_SHOULDER + [0.4, 0, 0], RIGHT_SHOULDER + [0.3, -0.2, -0.1]
    first = model.arm(PELVIS, 0.0, "right", near)
    model.arm(PELVIS, 0.0, "right", far)
    again = model.arm(PELVIS, 0.0, "right", near)
    np.testing.assert_array_equal(again.elbow, first.elbow)
    # A turned trunk is solved for itself, not served the memoised arm.
    turned = HumanModel(H).arm(PELVIS, 0.3, "right", near)
    np.testing.assert_allclose(model.arm(PELVIS, 0.3, "right", near).elbow, turned.elbow)
    # States never share arrays, so a consumer's in-place change cannot leak into the next one.
    s1 = model.state("h", PELVIS, hand_targets={"right": near})
    s2 = model.state("h", PELVIS, hand_targets={"right": near})
    assert s1.hands["right"] is not s2.hands["right"]
