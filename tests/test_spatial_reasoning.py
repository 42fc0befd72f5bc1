"""SpatialReasoning: a scripted scene against independently computed values."""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import SpatialInertia
from pydrake.systems.analysis import Simulator

from attn_drake import lwr
from attn_drake.assessment import (
    Assessment,
    HandAssessment,
    HumanAssessment,
    ObjectAssessment,
    space_of,
)
from attn_drake.costmaps.assess import PlaceTarget, Scene, SpatialReasoningParams, assess
from attn_drake.costmaps.exact import visibility_cost
from attn_drake.costmaps.maps import CostmapParams, load_costmaps
from attn_drake.costmaps.reach import HumanReachParams
from attn_drake.geometry import (
    arm_unseen_distance,
    capsule_distance,
    human_capsules,
    human_terms,
    lwr_chain_points,
    robot_capsules,
    segment_segment_distance,
)
from attn_drake.human import HumanModel, HumanState
from attn_drake.sensor_view import SensorView
from attn_drake.systems.spatial_reasoning import SpatialReasoning

BASE = np.array([0.0, 0.0, 0.75])
OBJECTS = {"tape_box": [0.6, 0.1, 0.80], "cup": [0.55, -0.40, 0.80], "far_box": [3.0, 0, 0.8]}


@pytest.fixture(scope="module")
def maps(tmp_path_factory):
    params = CostmapParams(
        spacing=0.1,
        human_box=[-0.2, -0.6, -0.3, 0.8, 0.2, 0.8],
        robot_box=[0.2, -0.6, -0.2, 0.8, 0.4, 0.5],
        distance_box=[-1, -1, -1, 1, 1, 1],
        visibility_box=[-1, -1, -1, 1, 1, 1],
        human=HumanReachParams(iterations=25),
    )
    return load_costmaps(params, tmp_path_factory.mktemp("cache"))


def _plant():
    plant = MultibodyPlant(0.0)
    for name in OBJECTS:
        plant.AddRigidBody(name, SpatialInertia.SolidBoxWithMass(0.2, 0.1, 0.1, 0.1))
    plant.Finalize()
    return plant


def _human(**kw) -> HumanState:
    """Alice at x = 1.5 facing the robot (-x), right hand held out toward it."""
    fields = dict(
        name="alice",
        pelvis=np.array([1.5, 0.0, 0.95]),
        yaw=math.pi,
        head=np.array([1.5, 0.0, 1.64]),
        eye=np.array([1.43, 0.0, 1.64]),
        gaze=np.array([-1.0, 0.0, 0.0]),
        feet=np.array([1.5, 0.0, 0.0]),
        shoulders={"left": np.array([1.5, -0.23, 1.43]), "right": np.array([1.5, 0.23, 1.43])},
        elbows={"left": np.array([1.5, -0.25, 1.10]), "right": np.array([1.2, 0.1, 1.3])},
        wrists={"left": np.array([1.5, -0.25, 0.85]), "right": np.array([0.95, 0.0, 1.3])},
        hands={"left": np.array([1.5, -0.25, 0.80]), "right": np.array([0.40, 0.0, 1.3])},
        hand_velocities={"left": np.zeros(3), "right": np.array([0.3, 0.4, 0.0])},
    )
    fields.update(kw)
    return HumanState(**fields)


def _run(maps, human, poses=OBJECTS, held=None, grip=None, t=0.015, sim=None):
    plant = _plant()
    system = SpatialReasoning(
        plant,
        ["alice"],
        list(OBJECTS),
        PlaceTarget(),
        RigidTransform(BASE),
        maps,
        SpatialReasoningParams(),
    )
    context = system.CreateDefaultContext()
    q = np.zeros(14)
    system.GetInputPort("arm_state").FixValue(context, q)
    X = [RigidTransform()] + [RigidTransform(p) for p in poses.values()]
    system.GetInputPort("body_poses").FixValue(context, X)
    system.GetInputPort("held_by").FixValue(context, AbstractValue.Make(held or {}))
    system.GetInputPort("human_alice").FixValue(context, AbstractValue.Make(human))
    if grip is not None:
        system.GetInputPort("grip").FixValue(context, [grip])
    simulator = Simulator(system, context)
    simulator.AdvanceTo(t)
    return system, simulator


def _assessment(system, simulator):
    return system.GetOutputPort("assessment").Eval(simulator.get_context())


def test_scripted_scene_matches_exact_values(maps):
    held = {"tape_box": "alice/right", "cup": None, "far_box": None}
    a = _assessment(*_run(maps, _human(), held=held))
    tool = np.array([0.0, 0.0, 0.75 + 1.178 + 0.10])  # q = 0: straight up
    h = a.human("alice")
    assert h.tracked and h.space == "interaction"
    assert h.c_dist_rp == pytest.approx(1.5)  # horizontal pelvis-base distance
    # Closest pair: right hand sphere (0.40, 0, 1.3), r = 0.025 H, to the vertical arm.
    assert h.c_dist_hr == pytest.approx(0.40 - 0.07 - 0.025 * 1.75)
    # Tool seen from the eye: d = (-1.43, 0, 0.388); angle to gaze (-1, 0, 0) = atan(0.388/1.43).
    assert h.c_visib_hr == pytest.approx(math.atan2(0.388, 1.43) / math.pi)
    right = h.hand("right")
    assert right.c_dist_rt == pytest.approx(np.linalg.norm(tool - [0.40, 0.0, 1.3]))
    assert right.speed == pytest.approx(0.5)
    # 1.1 m in front of the shoulder, facing the robot, but moving at 0.5 m/s: a new offer
    # needs a still hand (offer model)
    assert right.holding == "tape_box" and not right.offering
    left = h.hand("left")
    assert not left.offering and left.holding is None and left.speed == 0.0
    # Reachability of the hand where it is: right arm, pelvis frame (facing -x: x -> -x, y -> -y)
    p_a = np.array([[1.5 - 0.40, 0.0, 1.3 - 0.95]])
    assert right.c_reach_ht == pytest.approx(maps.human_reach_cost(p_a, "right", 1.75)[0])
    assert right.c_reach_ht == 1.0  # 1.1 m from the pelvis: out of the arm's reach
    p_l = np.array([[0.0, 0.25, 0.80 - 0.95]])
    assert left.c_reach_ht == pytest.approx(maps.human_reach_cost(p_l, "left", 1.75)[0])
    assert left.c_reach_ht < 0.5
    box = a.object("tape_box")
    assert box.d_go == pytest.approx(np.linalg.norm(tool - OBJECTS["tape_box"]))
    assert box.held_by == "alice/right" and not box.placed and box.velocity == (0.0, 0.0, 0.0)
    assert box.c_reach_ro == pytest.approx(maps.robot_reach.lookup([[0.6, 0.1, 0.05]])[0])
    assert box.c_reach_ro < 0.5
    assert a.object("cup").placed  # in the basket, below its rim
    assert a.object("far_box").c_reach_ro == 1.0
    target = np.array([0.55, -0.40, 0.75 + 0.12 + 0.10])
    assert a.d_gt == pytest.approx(np.linalg.norm(tool - target))
    assert a.c_reach_rt == pytest.approx(maps.robot_reach.lookup([target - BASE])[0])
    assert a.tool_position == pytest.approx(tuple(tool))
    assert a.holding is None and not a.gripper_closed


def test_robot_holding_grip_and_velocity(maps):
    system, sim = _run(maps, _human(), held={"tape_box": "robot"}, t=0.005)
    moved = dict(OBJECTS, tape_box=[0.6, 0.2, 0.80])
    X = [RigidTransform()] + [RigidTransform(p) for p in moved.values()]
    system.GetInputPort("body_poses").FixValue(sim.get_mutable_context(), X)
    sim.AdvanceTo(0.015)  # updates at 0 and 0.01: 0.1 m in 0.01 s
    a = _assessment(system, sim)
    assert a.holding == "tape_box" and a.gripper_closed
    assert a.object("tape_box").velocity == pytest.approx((0.0, 10.0, 0.0))
    system, sim = _run(maps, _human(), held={"tape_box": "robot"}, grip=0.0)
    assert not _assessment(system, sim).gripper_closed  # the command says open


def test_untracked_or_nan_human_gives_none(maps):
    a = _assessment(*_run(maps, _human(tracked=False)))
    h = a.human("alice")
    assert not h.tracked and h.c_dist_rp is None and h.c_dist_hr is None and h.space is None
    assert h.hands == ()
    a = _assessment(*_run(maps, _human(pelvis=np.array([np.nan, 0.0, 0.95]))))
    assert a.human("alice").c_dist_rp is None and a.human("alice").c_visib_hr is None
    nan_hand = _human(hands={"left": np.array([np.nan] * 3), "right": np.array([0.4, 0, 1.3])})
    nan_eye = dict(eye=np.array([np.nan, 0.0, 1.6]))
    h = _assessment(*_run(maps, _human(**nan_eye, hands=nan_hand.hands))).human("alice")
    assert h.c_visib_hr is None and h.c_dist_rp == pytest.approx(1.5)
    left = h.hand("left")
    assert left.position is None and left.c_dist_rt is None and left.c_reach_ht is None
    assert h.hand("right").c_dist_rt is not None
    far = _human(pelvis=np.array([20.0, 0.0, 0.95]))  # out of the workspace
    assert _assessment(*_run(maps, far)).human("alice").c_dist_rp is None


def test_output_depends_on_state_only(maps):
    system, _ = _run(maps, _human())
    for i in range(system.num_input_ports()):
        for j in range(system.num_output_ports()):
            assert not system.HasDirectFeedthrough(i, j)


def test_human_numbers_are_the_logged_figures(maps):
    system, sim = _run(maps, _human())
    h = _assessment(system, sim).human("alice")
    numbers = system.GetOutputPort("human_numbers_alice").Eval(sim.get_context())
    # The right hand (0.40, 0, 1.3) is the one nearest the tool; it moves at 0.5 m/s.
    right = h.hand("right")
    assert list(numbers) == [h.c_dist_rp, h.c_dist_hr, h.c_visib_hr, right.c_dist_rt, 0.5]
    assert numbers[0] == pytest.approx(1.5)
    system, sim = _run(maps, _human(tracked=False))
    numbers = system.GetOutputPort("human_numbers_alice").Eval(sim.get_context())
    assert np.all(np.isnan(numbers))


def test_params_validate():
    with pytest.raises(ValueError, match="period"):
        SpatialReasoningParams(period=0.0).validate()
    with pytest.raises(ValueError, match="workspace_z"):
        SpatialReasoningParams(workspace_z=[1.0, 0.0]).validate()
    with pytest.raises(ValueError, match="half_size"):
        PlaceTarget(half_size=[0.1, -0.1]).validate()
    target = PlaceTarget()
    assert target.point() == pytest.approx([0.55, -0.40, 0.75 + 0.12 + 0.10])
    assert target.contains((0.6, -0.35, 0.80)) and not target.contains((0.6, -0.35, 0.95))
    assert not target.contains((0.75, -0.40, 0.80))  # outside the footprint


def _reference(scene, t, q, humans, objects, held_by, grip, previous):
    """The poster computed independently of `assess`'s fast paths: batched `lwr.fk`, the
    broadcast segment distance over the capsules of the HumanGeometry shapes, array lookups."""
    R, p_WB, maps, params = scene.R_WB, scene.p_WB, scene.costmaps, scene.params
    chain = np.vstack([np.zeros(3), lwr.fk(q[None])[0][0]]) @ R.T + p_WB
    tool, ends = chain[-1], chain[[0, 2, 4, 6, 8, 9]]
    robot = (ends[:-1], ends[1:], np.array([0.07] * 4 + [0.05]))

    def known(p):
        if p is None or not np.all(np.isfinite(p)):
            return None
        ok = np.hypot(*(p[:2] - p_WB[:2])) <= params.workspace_radius
        return (
            tuple(map(float, p))
            if ok and params.workspace_z[0] <= p[2] <= params.workspace_z[1]
            else None
        )

    def body(h):
        H, f = h.height, np.array([math.cos(h.yaw), math.sin(h.yaw), 0.0])
        hip, foot = 0.05 * H * np.array([-f[1], f[0], 0.0]), h.feet[2] + 0.04 * H
        segs = [(h.head, h.head, 0.062)]
        segs += [(p, [p[0], p[1], foot], 0.035) for p in (h.pelvis + hip, h.pelvis - hip)]
        if "left" in h.shoulders and "right" in h.shoulders:
            segs.append((h.pelvis, (h.shoulders["left"] + h.shoulders["right"]) / 2, 0.075))
        for side in ("left", "right"):
            arm = [h.shoulders.get(side), h.elbows.get(side), h.wrists.get(side)]
            segs += [
                (a, b, r)
                for a, b, r in zip(arm, arm[1:], (0.028, 0.022))
                if b is not None and a is not None
            ]
            segs += [(h.hands[side], h.hands[side], 0.025)] if side in h.hands else []
        segs = [s for s in segs if np.all(np.isfinite(s[0])) and np.all(np.isfinite(s[1]))]
        return [np.array([s[k] for s in segs], float) for k in range(2)] + [
            H * np.array([s[2] for s in segs])
        ]

    def human(h):
        pelvis = known(h.pelvis) if h.tracked else None
        if pelvis is None:
            return HumanAssessment(name=h.name)
        a, b, r = body(h)
        d = segment_segment_distance(robot[0][:, None], robot[1][:, None], a[None], b[None])
        eye, g = known(h.eye), h.gaze
        f = np.array([math.cos(h.yaw), math.sin(h.yaw)])
        to_base = (p_WB[:2] - pelvis[:2]) / np.linalg.norm(p_WB[:2] - pelvis[:2])
        facing = f @ to_base >= math.cos(math.radians(params.offer.face_deg)) - 1e-12
        looking = False
        if eye is not None:
            rays = chain[1:] - eye
            cos = rays @ g / (np.linalg.norm(rays, axis=1) * np.linalg.norm(g))
            looking = bool(np.any(cos >= math.cos(math.radians(params.offer.look_deg)) - 1e-12))
        prev = previous.human(h.name) if previous is not None else None
        hands = []
        for side in ("left", "right"):
            p = known(h.hands.get(side))
            if p is None:
                hands.append(HandAssessment(name=side))
                continue
            rel = np.subtract(p, pelvis)
            local = [f @ rel[:2], f[0] * rel[1] - f[1] * rel[0], rel[2]]
            sh = known(h.shoulders.get(side))
            head = known(h.head)
            was = prev is not None and prev.tracked and prev.hand(side).offering
            o = params.offer
            out = False
            if sh is not None and head is not None:
                rise = (p[2] - pelvis[2]) / (head[2] - pelvis[2])
                forward = f @ np.subtract(p, sh)[:2]
                if was:
                    out = forward > o.reach - o.release_margin and rise > o.min_rise - o.rise_margin
                else:
                    out = forward > o.reach and rise > o.min_rise
            v = np.asarray(h.hand_velocities[side], float)
            speed = float(np.linalg.norm(v))
            was = prev is not None and prev.tracked and prev.hand(side).offering
            start = looking and speed <= params.offer.still_speed
            to_tool = (tool - p) / np.linalg.norm(tool - p)
            hands.append(HandAssessment(
                name=side, position=p, c_dist_rt=float(np.linalg.norm(tool - p)),
                c_reach_ht=float(maps.human_reach_cost(np.array([local]), side, h.height)[0]),
                speed=speed, holding=holders.get(f"{h.name}/{side}"),
                offering=bool(out and facing and (was or start)),
                approach_speed=float(v @ to_tool),
            ))  # fmt: skip
        dist = float(np.hypot(pelvis[0] - p_WB[0], pelvis[1] - p_WB[1]))
        return HumanAssessment(
            name=h.name, tracked=True, c_dist_rp=dist, space=space_of(dist), hands=tuple(hands),
            c_dist_hr=max(0.0, float(np.min(d - robot[2][:, None] - r[None]))) if len(r) else None,
            c_visib_hr=None if eye is None else float(visibility_cost(tool, eye, g)),
            body_terms=human_terms(h),  # the perceived body, as given to the monitor
        )  # fmt: skip

    holders = {v: k for k, v in held_by.items() if v is not None}
    target = scene.target.point()
    pts = np.array(list(objects.values()) + [target])
    reach = maps.robot_reach.lookup((pts - p_WB) @ R)
    objs = []
    for (name, p), c in zip(objects.items(), reach):
        old = previous.object(name) if previous is not None else None
        v = (np.subtract(p, old.position) / (t - previous.time)) if old else np.zeros(3)
        objs.append(ObjectAssessment(
            name=name, position=tuple(map(float, p)), velocity=tuple(map(float, v)),
            d_go=float(np.linalg.norm(tool - p)), c_reach_ro=float(c), held_by=held_by.get(name),
            placed=scene.target.contains(p),
        ))  # fmt: skip

    def fail_safe(h):
        fresh, N = human(h), params.reacquire_cycles
        prev = previous.human(h.name) if previous is not None else None

        def lost(seen, good):
            rp = max(0.0, seen[1] - 2.0 * (t - seen[0]))
            hr = max(0.0, seen[2] - 2.0 * (t - seen[0]))
            return HumanAssessment(
                name=h.name, c_dist_rp=rp, c_dist_hr=hr, space=space_of(rp),
                lost_s=t - seen[0], good_cycles=good, seen=seen,
            )  # fmt: skip

        if fresh.tracked:
            seen = (t, fresh.c_dist_rp, fresh.c_dist_hr)
            good = N if prev is None else min(prev.good_cycles + 1, N)
            return (
                dataclasses.replace(fresh, good_cycles=good, seen=seen)
                if good >= N
                else lost(seen, good)
            )
        if prev is None or prev.seen is None or prev.seen[1] > 5.0 or h.exited:
            return fresh
        return lost(prev.seen, 0)

    holding = next((n for n in objects if held_by.get(n) == "robot"), None)
    return Assessment(
        time=t, humans=tuple(fail_safe(h) for h in humans), objects=tuple(objs), holding=holding,
        gripper_closed=holding is not None if grip is None else grip > 0.5,
        d_gt=float(np.linalg.norm(tool - target)), c_reach_rt=float(reach[-1]),
        tool_position=tuple(map(float, tool)),
    )  # fmt: skip


def _same(x, y, path="assessment"):
    """Equal values: floats to 1e-9, everything else exactly, recursing into dataclasses."""
    if dataclasses.is_dataclass(x):
        assert type(x) is type(y), path
        for f in dataclasses.fields(x):
            _same(getattr(x, f.name), getattr(y, f.name), f"{path}.{f.name}")
    elif isinstance(x, tuple):
        assert isinstance(y, tuple) and len(x) == len(y), path
        for i, (a, b) in enumerate(zip(x, y)):
            _same(a, b, f"{path}[{i}]")
    elif isinstance(x, np.ndarray):
        assert isinstance(y, np.ndarray) and np.array_equal(x, y), path
    elif isinstance(x, float) and not isinstance(y, bool):
        assert isinstance(y, float) and abs(x - y) <= 1e-9, f"{path}: {x} != {y}"
    else:
        assert x == y and type(x) is type(y), f"{path}: {x!r} != {y!r}"


def _copied(h: HumanState) -> HumanState:
    """An equal state with every array copied."""

    def copy(v):
        if isinstance(v, dict):
            return {k: copy(p) for k, p in v.items()}
        return v.copy() if isinstance(v, np.ndarray) else v

    return dataclasses.replace(
        h, **{f.name: copy(getattr(h, f.name)) for f in dataclasses.fields(h)}
    )  # noqa: E501


def _random_human(rng, model, name):
    pelvis = np.array([rng.uniform(0.3, 3.0), rng.uniform(-1.5, 1.5), 0.95])
    targets = {
        s: rng.uniform([0.3, -0.6, 0.7], [1.6, 0.6, 1.6])
        for s in ("left", "right")
        if rng.random() < 0.7
    }
    h = model.state(
        name, pelvis, yaw=rng.uniform(-np.pi, np.pi), head_yaw=rng.uniform(-1, 1),
        head_pitch=rng.uniform(-0.5, 0.5), hand_targets=targets,
        hand_velocities={"left": rng.normal(size=3), "right": rng.normal(size=3)},
    )  # fmt: skip
    k = rng.integers(8)
    if k == 0:
        return dataclasses.replace(h, tracked=False)
    if k == 1:
        return dataclasses.replace(h, pelvis=np.array([9.0, 0.0, 0.95]))  # out of the workspace
    if k == 2:
        return dataclasses.replace(h, hands={"left": np.full(3, np.nan), "right": h.hands["right"]})
    if k == 3:
        return dataclasses.replace(
            h, eye=np.array([np.nan, 0.0, 1.6]), elbows={"right": h.elbows["right"]}
        )
    return h


def test_assess_equals_reference_on_random_scenes(maps):
    """`assess` (plain-float chain, one-product capsule distance, per-human memo) equals the
    reference computation, also when a human's input object is reused across cycles."""
    rng, model = np.random.default_rng(7), HumanModel()
    for _ in range(40):
        yaw = rng.uniform(-0.5, 0.5)
        R = np.array(
            [[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]]
        )
        scene = Scene(
            maps, R, BASE + rng.uniform(-0.1, 0.1, 3), PlaceTarget(), SpatialReasoningParams()
        )
        humans = [_random_human(rng, model, n) for n in ("alice", "bob")]
        previous, t = None, 0.0
        for cycle in range(5):
            t += 0.01
            if cycle != 2:  # cycle 2: same humans and arm, the holders change
                q = rng.uniform(-lwr.POSITION_LIMITS, lwr.POSITION_LIMITS)
            if cycle == 3:  # equal humans, new objects (as a still human's driver sends)
                humans = [_copied(h) for h in humans]
            if cycle == 4:  # the humans move
                humans = [_random_human(rng, model, n) for n in ("alice", "bob")]
            if cycle < 2:  # then the objects stay put
                objects = {n: rng.uniform([0.3, -0.6, 0.7], [1, 0.6, 0.9]) for n in ("box", "cup")}
            held = {
                "box": str(rng.choice(["robot", "alice/right", "bob/left", "none"])),
                "cup": None,
            }
            held = {k: (None if v == "none" else v) for k, v in held.items()}
            grip = None if cycle % 2 else float(rng.integers(2))
            objects = {n: p.copy() for n, p in objects.items()}
            a = assess(scene, t, q, humans, objects, held, grip, previous)
            _same(a, _reference(scene, t, q, humans, objects, held, grip, previous))
            previous = a


def _scene(maps, **params):
    return Scene(maps, np.eye(3), BASE, PlaceTarget(), SpatialReasoningParams(**params))


def test_scene_has_no_attribute_but_its_fields(maps):
    """Every attribute of a `Scene` is a declared field; the derived ones (and the memo) are
    no arguments and take no part in `repr` or `==`; the frozen scene rejects writes."""
    scene = _scene(maps, workspace_radius=2.0)
    names = [f.name for f in dataclasses.fields(Scene)]
    assert sorted(vars(scene)) == sorted(names)
    derived = [f.name for f in dataclasses.fields(Scene) if not f.init]
    assert derived == ["workspace", "_R_WB", "_p_WB", "_target", "_target_reach", "_memo"]
    assert not any(f.repr or f.compare for f in dataclasses.fields(Scene) if not f.init)
    assert scene.workspace == (0.0, 0.0, 4.0, -0.5, 3.0)
    assert scene._target == tuple(PlaceTarget().point()) and scene._memo == {}
    assert scene._target_reach == scene.robot_reach(scene._target)
    assert dataclasses.replace(scene).workspace == scene.workspace
    with pytest.raises(dataclasses.FrozenInstanceError):
        scene.workspace = (0.0,) * 5


def test_lost_human_stays_at_shrinking_distances_until_reacquired(maps):
    """Fail-safe perception: alice (pelvis 1.5 m) is seen at t = 0.01, lost from t = 0.02:
    her distances shrink by 2 m/s since 0.01 (at 0.51: 1.5 - 2 * 0.5 = 0.5); seen again at
    0.52, she counts as tracked only from the 10th good cycle (0.61)."""
    scene, q = _scene(maps), np.zeros(7)
    seen, lost = _human(), _human(tracked=False)
    objects = {n: np.array(p) for n, p in OBJECTS.items()}
    previous, entries = None, {}
    for k in range(1, 62):
        t = round(0.01 * k, 2)
        h = seen if k == 1 or k >= 52 else lost
        previous = assess(scene, t, q, [h], objects, {}, None, previous)
        entries[t] = previous.human("alice")
    first = entries[0.01]
    assert first.tracked and first.good_cycles == 10  # seen from the start: trusted
    d_hr = first.c_dist_hr
    at = entries[0.51]
    assert not at.tracked and at.hands == () and at.c_visib_hr is None
    assert at.c_dist_rp == pytest.approx(0.5) and at.lost_s == pytest.approx(0.5)
    assert at.c_dist_hr == pytest.approx(max(0.0, d_hr - 1.0))
    assert not entries[0.60].tracked and entries[0.60].good_cycles == 9
    assert entries[0.60].c_dist_rp == pytest.approx(1.5)  # the fresh sighting, not grown
    assert entries[0.61].tracked and entries[0.61].good_cycles == 10


def test_a_hand_that_just_handed_over_is_spent_until_withdrawn(maps):
    """Alice offers the tape box (right hand 1.1 m out, still, facing and looking); the robot
    takes it: her empty hand, still held out, is spent, not an offer to take it back; once
    withdrawn (at her side) it is no longer spent, and held out again it offers (empty)."""
    scene, q = _scene(maps), np.zeros(7)
    objects = {n: np.array(p) for n, p in OBJECTS.items()}
    still = {"left": np.zeros(3), "right": np.zeros(3)}
    out = _human(hand_velocities=still)
    side = _human(hand_velocities=still, hands={**out.hands, "right": np.array([1.45, 0.3, 0.9])},
                  wrists={**out.wrists, "right": np.array([1.47, 0.28, 0.95])})  # fmt: skip
    steps = [
        (out, {"tape_box": "alice/right"}),  # offers the box it holds
        (out, {"tape_box": "robot"}),  # the robot took it: spent, no offer
        (out, {"tape_box": "robot"}),  # still held out: still spent
        (side, {"tape_box": "robot"}),  # withdrawn: no longer spent
        (out, {"tape_box": "robot"}),  # held out again, empty: an offer (to take)
    ]
    a, seen = None, []
    for k, (h, held) in enumerate(steps, start=1):
        a = assess(scene, 0.01 * k, q, [h], objects, held, None, a)
        hand = a.human("alice").hand("right")
        seen.append((hand.holding, hand.offering, hand.spent))
    assert seen == [("tape_box", True, False), (None, False, True), (None, False, True),
                    (None, False, False), (None, True, False)]  # fmt: skip


def test_nan_human_counts_as_lost_and_far_lost_human_is_forgotten(maps):
    scene, q, objects = _scene(maps), np.zeros(7), {}
    a = assess(scene, 0.01, q, [_human()], objects, {}, None, None)
    nan = _human(pelvis=np.array([np.nan, 0.0, 0.95]))
    a = assess(scene, 0.02, q, [nan], objects, {}, None, a)
    h = a.human("alice")
    assert not h.tracked and h.c_dist_rp == pytest.approx(1.5 - 0.02)
    far = _human(pelvis=np.array([5.5, 0.0, 0.95]), head=np.array([5.5, 0.0, 1.64]))
    a = assess(scene, 0.01, q, [far], objects, {}, None, None)
    a = assess(scene, 0.02, q, [_human(tracked=False)], objects, {}, None, a)
    assert a.human("alice").c_dist_rp is None  # last seen beyond 5 m: forgotten
    # lost at 1.5 m with the track marked exited (it left through the far edge of the
    # sensor's range): forgotten too; a plain loss there stays at 1.5 - 2 * 0.01 m
    a = assess(scene, 0.01, q, [_human()], objects, {}, None, None)
    exited = dataclasses.replace(_human(tracked=False), exited=True)
    assert assess(scene, 0.02, q, [exited], objects, {}, None, a).human("alice").c_dist_rp is None
    kept = assess(scene, 0.02, q, [_human(tracked=False)], objects, {}, None, a).human("alice")
    assert kept.c_dist_rp == pytest.approx(1.5 - 0.02)


def test_handover_exempt_distance_leaves_out_only_the_hand_and_the_gripper(maps):
    """The exempt pair is the handover hand's envelope and the arm's wrist and gripper. The
    right hand (0.40, 0, 1.3), nearest the vertical arm, is beside its upper arm (J2-J4), not
    the gripper: the exempt distance is the whole body's, 0.40 - 0.07 - 0.025 x 1.75, and so
    is the hand's distance to the arm; moving at (0.3, 0.4, 0) m/s it recedes from the axis
    by hypot(0.403, 0.004) - 0.40 in 10 ms (0.302 m/s). A hand 0.12 m beside the tool point
    (2.028 m high, q = 0) moving at it at 0.3 m/s: 0.12 - 0.05 - 0.04375 = 0.02625 m from
    the gripper (the body's and the hand's distance, approaching at 0.3 m/s), and the exempt
    distance is the hand's to J4-J6, whose end J6 is 0.178 m below the tool:
    sqrt(0.12^2 + 0.178^2) - 0.07 - 0.04375."""
    scene, q = _scene(maps), np.zeros(7)
    h = _human()
    a = assess(scene, 0.01, q, [h], {}, {}, None, None, handover=("alice", "right"))
    entry = a.human("alice")
    d = 0.40 - 0.07 - 0.025 * 1.75
    assert entry.c_dist_hr == pytest.approx(d)
    assert entry.c_dist_hr_exempt == pytest.approx(d)
    assert entry.c_dist_hand_arm == pytest.approx(d)
    assert entry.hand_arm_approach == pytest.approx(-(math.hypot(0.403, 0.004) - 0.40) / 0.01)
    assert a.handover == ("alice", "right")
    other = assess(scene, 0.01, q, [h], {}, {}, None, None, handover=("bob", "right"))
    assert other.human("alice").c_dist_hr_exempt is None
    assert other.human("alice").c_dist_hand_arm is None

    at_tool = _human(
        elbows={**h.elbows, "right": np.array([0.45, 0.0, 2.028])},
        wrists={**h.wrists, "right": np.array([0.20, 0.0, 2.028])},
        hands={**h.hands, "right": np.array([0.12, 0.0, 2.028])},
        hand_velocities={"left": np.zeros(3), "right": np.array([-0.3, 0.0, 0.0])},
    )
    scene = _scene(maps)
    entry = assess(scene, 0.01, q, [at_tool], {}, {}, None, None, handover=("alice", "right"))
    entry = entry.human("alice")
    assert entry.c_dist_hr == pytest.approx(0.02625)
    assert entry.c_dist_hand_arm == pytest.approx(0.02625)
    assert entry.hand_arm_approach == pytest.approx(0.3)
    to_forearm = math.hypot(0.12, 0.178) - 0.07 - 0.04375
    assert entry.c_dist_hr_exempt == pytest.approx(to_forearm)  # 0.1009
    # the rest of the body (without the envelope) is farther from the whole arm
    e, w = at_tool.elbows["right"], at_tool.wrists["right"]
    cut = e + (w - e) * (np.linalg.norm(w - e) - 0.10) / np.linalg.norm(w - e)
    rest = dataclasses.replace(
        at_tool, hands={"left": at_tool.hands["left"]}, wrists={**at_tool.wrists, "right": cut}
    )
    chain = np.asarray(lwr_chain_points(q, np.eye(3), BASE))
    assert capsule_distance(robot_capsules(chain), human_capsules(rest)) > to_forearm


def test_a_human_known_nowhere_counts_in_the_space_a_limited_view_does_not_see(maps):
    """A tracker looking +x from (-1, 0, 1) with +-45 deg: the space it does not see is
    sin 45 = 0.7071 from the base's vertical line (0.6821 with half of its 5 cm sampling off)
    and 0.6271 from the upright arm (q = 0; less its 0.07 m links and half of a 2 cm
    sampling). Alice, never seen, counts there, untracked; so she does when forgotten (her
    track left through the range's edge). Without a limited view she is in no distance."""
    view = SensorView(xyz=[-1.0, 0.0, 1.0], horizontal_half_angle_deg=45.0)
    scene, q = dataclasses.replace(_scene(maps), views={"alice": view}), np.zeros(7)
    unseen = assess(scene, 0.01, q, [_human(tracked=False)], {}, {}, None, None).human("alice")
    assert not unseen.tracked and unseen.hands == () and unseen.lost_s is None
    assert unseen.c_dist_rp == pytest.approx(0.70711 - 0.025, abs=1e-5)
    assert unseen.c_dist_hr == pytest.approx(0.70711 - 0.08, abs=1e-5)
    # the arm moved: the distances are of the new chain, not the memo's of the last one
    q2 = np.array([0.0, 0.8, 0.0, 0.0, 0.0, 0.0, 0.0])
    moved = assess(scene, 0.02, q2, [_human(tracked=False)], {}, {}, None, None).human("alice")
    chain2 = lwr_chain_points(q2, np.eye(3), BASE)
    assert moved.c_dist_hr == arm_unseen_distance(chain2, view) != unseen.c_dist_hr
    plain = assess(_scene(maps), 0.01, q, [_human(tracked=False)], {}, {}, None, None)
    assert plain.human("alice").c_dist_rp is None
    a = assess(scene, 0.01, q, [_human()], {}, {}, None, None)
    exited = dataclasses.replace(_human(tracked=False), exited=True)
    forgotten = assess(scene, 0.02, q, [exited], {}, {}, None, a).human("alice")
    assert forgotten.c_dist_rp == pytest.approx(unseen.c_dist_rp)
    lost = assess(scene, 0.02, q, [_human(tracked=False)], {}, {}, None, a).human("alice")
    assert lost.c_dist_rp == pytest.approx(1.5 - 0.02)  # a plain loss: the fail-safe growth
