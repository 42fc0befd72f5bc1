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


def test_contact_probe_excludes_only_handover_hands():
    """A hand held out to take touches the gripper: it counts for the whole body only; the same
    hand with no handover intent counts for both (the contacts' body, `min_body_m`)."""
    from pydrake.systems.framework import DiagramBuilder  # noqa: F401  (pydrake loaded)

    from attn_drake import safety_metrics as sm
    from attn_drake.human import HumanModel
    from attn_drake.systems.probe import ContactProbe

    q = np.array([0.0, -0.6, 0.0, 1.2, 0.0, -0.6, 0.0])  # tool in front, at (0.73, 0, 1.17)
    points, _ = lwr.fk(q)
    tool = points[lwr.TOOL] + [0.0, 0.0, 0.75]
    model = HumanModel(1.75)
    for intent, excluded in (("take", True), ("none", False)):
        pelvis = np.array([tool[0] + 0.45, tool[1] + 0.15, model.standing_pelvis_height])
        h = model.state("h", pelvis, np.pi, 0.0, 0.0,
                        {"right": tool + [0.08, 0.0, 0.0], "left": None},
                        {"right": intent, "left": "none"})  # fmt: skip
        probe = ContactProbe("h", [0.0, 0.0, 0.75])
        context = probe.CreateDefaultContext()
        probe.GetInputPort("human_state").FixValue(context, h)
        probe.GetInputPort("arm_state").FixValue(context, np.concatenate([q, np.zeros(7)]))
        row = np.asarray(probe.get_output_port().Eval(context))
        everything = np.fmin.reduce(row[: len(sm.SEGMENTS)])  # the whole body
        body = sm.human_contacts([0.0], row[None], [0.0])["min_body_m"]
        assert row[sm.CONTACT_COLUMNS.index("handover_right")] == float(excluded)
        assert np.linalg.norm(h.hands["right"] - (tool + [0.08, 0.0, 0.0])) < 1e-6
        assert everything <= 0.0  # the hand sphere overlaps the gripper capsule
        assert (body > 0.05) == excluded  # the forearm stays > 5 cm away


def test_body_distance_memo_is_the_distance_of_its_inputs(monkeypatch):
    """`DistanceMemo.body_distance` gives the capsule distance of (arm, human) whether or not
    the memo (shared by one diagram's contact probes and spatial reasoning) answers; a new
    arm or a new state object recomputes; another diagram's memo shares nothing."""
    from attn_drake.costmaps import assess
    from attn_drake.geometry import human_terms, lwr_chain_points, robot_terms, terms_distance
    from attn_drake.human import HumanModel

    model = HumanModel(1.75)
    h = model.state("memo", [1.2, 0.0, model.standing_pelvis_height], np.pi)
    terms = human_terms(h)
    calls = []
    monkeypatch.setattr(
        assess, "terms_distance", lambda *args: calls.append(1) or terms_distance(*args)
    )
    memo, computed = assess.DistanceMemo(), []

    def distance(q, human, memo=memo):
        chain = lwr_chain_points(q, p_WB=(0.0, 0.0, 0.75))
        before = len(calls)
        d = memo.body_distance(chain, human, terms)
        computed.append(len(calls) > before)
        assert d == terms_distance(robot_terms(chain), terms)
        assert memo.arm_terms(chain) is memo.arm_terms(list(chain))  # one build per chain
        return d

    q0, q1 = np.zeros(7), np.array([0.0, 0.8, 0.0, -0.6, 0.0, 0.4, 0.0])
    d0 = distance(q0, h)
    assert distance(q0, h) == d0  # answered by the memo
    # Straight up, the arm's nearest capsule (radius 0.07) is 1.2 m from the trunk axis
    # (radius 0.075 H): the trunk is nearer than the hands and the arms.
    assert d0 == pytest.approx(1.2 - 0.07 - 0.075 * 1.75)
    distance(q1, h)
    distance(q1, model.state("memo", [1.2, 0.0, model.standing_pelvis_height], np.pi))
    distance(q0, h, assess.DistanceMemo())
    # a new arm, then an equal but new state, then another memo
    assert computed == [True, False, True, True, True]


class _Clouds:
    """Records the paths of `SetObject` / `SetLine` calls and the `SetProperty` calls."""

    def __init__(self):
        self.paths, self.properties = [], []

    def SetObject(self, path, *args, **kw):
        self.paths.append(path)

    SetLine = SetObject

    def SetProperty(self, *args):
        self.properties.append(args)


def test_costmap_view_redraws_a_human_only_when_its_state_changes():
    from pydrake.systems.analysis import Simulator

    from attn_drake.costmaps.maps import load_costmaps
    from attn_drake.human import HumanModel
    from attn_drake.systems.views import CostmapView

    meshcat, model = _Clouds(), HumanModel(1.75)
    view = CostmapView(meshcat, load_costmaps(), ["a", "b"], np.eye(4), period_s=0.5)
    assert meshcat.paths == ["/costmaps/robot_reachability"]
    assert meshcat.properties == [(p, "visible", False) for p in CostmapView.paths(["a", "b"])]
    context = view.CreateDefaultContext()
    a = model.state("a", [1.5, 0.0, model.standing_pelvis_height], np.pi)
    b = model.state("b", [2.0, 1.0, model.standing_pelvis_height], np.pi)
    view.GetInputPort("human_a").FixValue(context, a)
    view.GetInputPort("human_b").FixValue(context, b)
    sim = Simulator(view, context)
    sim.AdvanceTo(1.2)  # updates at 0, 0.5, 1.0: both drawn once (still: the same objects)
    layers = ("distance", "visibility", "reachability")
    assert meshcat.paths[1:] == [f"/costmaps/{n}/{x}/0" for n in "ab" for x in layers]
    for step in (0.5, 0.0):  # moved at 1.5 s: snapshot 0 redrawn; at 2.0 s: snapshot 1
        moved = model.state("b", [2.0, step, model.standing_pelvis_height], np.pi)
        view.GetInputPort("human_b").FixValue(sim.get_mutable_context(), moved)
        sim.AdvanceTo(sim.get_context().get_time() + 0.5)
    assert meshcat.paths[7:] == [f"/costmaps/b/{x}/{k}" for k in (0, 1) for x in layers]
    # in the recording, each snapshot shows from its time until the next one
    shown = [p[:4] for p in meshcat.properties[7:] if p[0].startswith("/costmaps/b/distance")]
    assert shown == [
        ("/costmaps/b/distance/0", "visible", False, 0.0),
        ("/costmaps/b/distance/0", "visible", True, 0.0),
        ("/costmaps/b/distance/1", "visible", False, 0.0),
        ("/costmaps/b/distance/1", "visible", True, 2.0),
        ("/costmaps/b/distance/0", "visible", False, 2.0),
    ]


def test_plan_view_shows_each_plan_from_its_time_until_the_next():
    from pydrake.systems.analysis import Simulator

    from attn_drake.systems.views import PlanView
    from attn_drake.tasks import READY, PlanResult

    q1 = np.array([0.5, -0.4, 0.0, 1.2, 0.0, -0.8, 0.0])
    trajectory = time_parametrize(
        np.stack([np.zeros(7), q1]), lwr.PLAN_VELOCITY, lwr.PLAN_ACCELERATION
    )
    meshcat = _Clouds()
    view = PlanView(meshcat, np.eye(4), period_s=0.1)
    context = view.CreateDefaultContext()
    sim = Simulator(view, context)
    for request_id, status, t in ((1, READY, 0.05), (2, "failed", 0.35), (3, READY, 0.55)):
        view.get_input_port().FixValue(
            sim.get_mutable_context(), PlanResult(request_id, status, trajectory=trajectory)
        )
        sim.AdvanceTo(t)
    assert meshcat.paths == ["/plan/0", "/plan/1"]  # the failed plan draws nothing
    assert meshcat.properties == [
        ("/plan/0", "visible", False, 0.0),
        ("/plan/0", "visible", True, 0.0),
        ("/plan/1", "visible", False, 0.0),
        ("/plan/1", "visible", True, pytest.approx(0.4)),  # the update after 0.35 s
        ("/plan/0", "visible", False, pytest.approx(0.4)),
    ]
