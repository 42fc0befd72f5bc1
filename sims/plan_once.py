"""`attn-drake plan`: plan one request from a scenario's state at time T, print it, show it.

The scenario is first simulated (headless, as fast as it goes) to T, so that a place can be
planned while the robot holds an object and a handover while a hand is held out. The request
is then made from the state at T:

- grasp: the first object that nobody holds and that is not in the basket;
- place: the object the robot holds, into the basket;
- handover: a hand the spatial reasoning reports as offered (`HandAssessment.offering`):
  GIVE the robot's object to an empty offered hand, else RECEIVE the object an offered hand
  holds; of several, the hand with the lowest reachability cost c_reach(h, t).

Without `at`, the run goes on (in 0.1 s steps) until such a request exists: grasp at t = 0,
place once the robot carries an object outside PICK, handover at the first offered hand.
The planner is the diagram's own (`planner` system), fed exactly as its update feeds it
(arm state, perceived humans, who holds what, object poses, grasps), so the plan is the one
`attn-drake simulate` would make at T. With Meshcat, the arm plays the trajectory once (the
held object carried along) beside the drawn tool trace, the animation is saved as
`out/<scenario>/plan.html` and, with `wait`, the view is served until Ctrl-C.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.multibody.tree import BodyIndex

from attn_drake.assessment import Assessment
from attn_drake.diagrams.build import build_diagram, make_simulator
from attn_drake.diagrams.scenario import Scenario
from attn_drake.sims.config_io import ScenarioError
from attn_drake.systems.views import tool_trace
from attn_drake.tasks import (
    GIVE,
    GOAL_GRASP,
    GOAL_HANDOVER,
    GOAL_PLACE,
    PICK,
    PLACE,
    READY,
    RECEIVE,
    Goal,
    PlanRequest,
)

FRAME_S = 1.0 / 30.0
STEP_S = 0.1  # simulated seconds between checks for a request (without --at)


class NoRequest(Exception):
    """The state at T allows no request for the goal (the message says why)."""


def make_request(goal: str, assessment: Assessment, executive_task: str = "") -> PlanRequest:
    """The request `goal` names in the situation `assessment` (module docstring); raises
    `NoRequest` if there is none. `executive_task`: the executive's task (a place is asked
    only outside PICK, when the object has been lifted)."""
    if goal == "grasp":
        free = [o.name for o in assessment.objects if o.held_by is None and not o.placed]
        if not free:
            raise NoRequest("no object lies free to grasp")
        return PlanRequest(1, PICK, "approach", Goal(GOAL_GRASP, object=free[0]))
    held = assessment.holding
    if goal == "place":
        if held is None:
            raise NoRequest("the robot holds no object to place")
        if executive_task == PICK:
            raise NoRequest(f"the robot is still picking {held} (PICK)")
        return PlanRequest(
            1, PLACE, "approach", Goal(GOAL_PLACE, object=held, target="basket"), held
        )
    offered = [
        (hand.c_reach_ht if hand.c_reach_ht is not None else np.inf, human.name, hand)
        for human in assessment.humans
        if human.tracked
        for hand in human.hands
        if hand.offering
    ]
    if not offered:
        raise NoRequest("no hand is offered to the robot")
    offered.sort(key=lambda entry: (entry[0], entry[1]))
    if held is not None:
        empty = [(name, hand) for _, name, hand in offered if hand.holding is None]
        if not empty:
            raise NoRequest(f"the robot holds {held} but no empty hand is offered")
        name, hand = empty[0]
        goal_ = Goal(GOAL_HANDOVER, object=held, human=name, hand=hand.name)
        return PlanRequest(1, GIVE, "reach", goal_, held)
    holding = [(name, hand) for _, name, hand in offered if hand.holding is not None]
    if not holding:
        raise NoRequest("the robot holds nothing and no offered hand holds an object")
    name, hand = holding[0]
    goal_ = Goal(GOAL_HANDOVER, object=hand.holding, human=name, hand=hand.name)
    return PlanRequest(1, RECEIVE, "reach", goal_)


def plan_once(
    scenario: Scenario,
    name: str,
    goal: str,
    meshcat: bool,
    out_dir: Path,
    at: float | None = None,
    wait: bool = False,
) -> int:
    """Simulate to `at` (None: until the goal's request exists), plan it and show it; with
    `wait`, serve Meshcat until Ctrl-C. Returns 0 if the plan is READY, else 1."""
    if not scenario.station.objects:
        raise ScenarioError("plan: the scenario has no object to plan for")
    if goal == "handover" and not scenario.humans:
        raise ScenarioError("plan --goal handover: the scenario has no human")
    viewer = Meshcat() if meshcat else None
    if viewer is not None:
        print(f"attn-drake: Meshcat is live at {viewer.web_url()}", flush=True)
    diagram = build_diagram(scenario, meshcat=viewer)
    simulator = make_simulator(diagram, scenario, realtime=0.0)  # as fast as it goes
    simulator.Initialize()
    context = simulator.get_context()
    t, request = _advance(diagram, simulator, goal, at, scenario.duration)
    planner = diagram.GetSubsystemByName("planner")
    q, humans, held, held_by = planner.observe(planner.GetMyContextFromRoot(context))
    result = planner.core.plan(request, q, humans, held, held_by)
    target = " ".join(x for x in (request.goal.object, request.goal.human, request.goal.hand) if x)
    status = f"{request.task} {request.goal.kind} -> {result.status} {result.reason}".strip()
    print(f"{name} at t = {t:.2f} s: {status}")
    print(f"  target: {target}")
    print(f"  planning {result.plan_time_s:.3f} s, eq.-19 cost {result.cost:.3f}")
    for key, value in result.info:
        if key != "path":
            print(f"  {key}: {value}")
    if result.status != READY:
        return 1
    trajectory = result.trajectory
    print(f"  duration {trajectory.duration:.2f} s, peak jerk {trajectory.peak_jerk():.2f} rad/s³")
    if viewer is not None:
        hud = diagram.GetSubsystemByName("hud")
        hud.draw(hud.GetMyContextFromRoot(context))
        carried = request.holding or held
        _animate(diagram, context, viewer, trajectory, scenario, carried, planner)
        html = out_dir / name / "plan.html"
        html.parent.mkdir(parents=True, exist_ok=True)
        html.write_text(viewer.StaticHtml())
        print(f"  animation saved as {html}")
        if wait:
            from attn_drake.sims.run import serve_until_interrupted

            serve_until_interrupted(viewer)
    return 0


def _advance(diagram, simulator, goal: str, at: float | None, duration: float):
    """Simulate to `at` and make the request there, or (at None) until a request exists."""
    context = simulator.get_context()
    spatial = diagram.GetSubsystemByName("spatial_reasoning")
    executive = diagram.GetSubsystemByName("executive")

    def request_now() -> PlanRequest:
        assessment = spatial.GetOutputPort("assessment").Eval(spatial.GetMyContextFromRoot(context))
        task = executive.GetOutputPort("task").Eval(executive.GetMyContextFromRoot(context)).task
        return make_request(goal, assessment, task)

    if at is not None:
        if at > 0.0:
            simulator.AdvanceTo(at)
        try:
            return at, request_now()
        except NoRequest as why:
            raise ScenarioError(f"plan --goal {goal} --at {at:g}: {why} at t = {at:g} s") from None
    t = 0.0
    while True:
        try:
            return t, request_now()
        except NoRequest as why:
            if t >= duration - 1e-9:
                raise ScenarioError(
                    f"plan --goal {goal}: {why} at any time of the scenario (to {duration:g} s)"
                ) from None
        t = min(t + STEP_S, duration)
        simulator.AdvanceTo(t)


def _animate(diagram, context, meshcat, trajectory, scenario, carried, planner) -> None:
    """Play the trajectory once in Meshcat (recorded, from t = 0 of the recording), the
    carried object moving with the tool."""
    plant = diagram.GetSubsystemByName("plant")
    visualizer = diagram.GetSubsystemByName("visualizer")
    plant_context = plant.GetMyMutableContextFromRoot(context)
    arm = plant.GetModelInstanceByName("lwr4")
    body = grasp = None
    if carried is not None and carried in planner.object_bodies:
        body = plant.get_body(BodyIndex(planner.object_bodies[carried]))
        grasp = planner.core.grasps.get(carried)
    X_WB = np.eye(4)
    X_WB[:3, 3] = scenario.station.base_xyz
    meshcat.SetLine("/plan/tool_trace", tool_trace(trajectory, X_WB), 3.0)
    visualizer.StartRecording(set_transforms_while_recording=True)
    for t in np.arange(0.0, trajectory.duration + FRAME_S, FRAME_S):
        q = trajectory.value(min(t, trajectory.duration))
        context.SetTime(float(t))
        plant.SetPositions(plant_context, arm, q)
        if body is not None and grasp is not None:
            plant.SetFreeBodyPose(plant_context, body, planner.core.scene.X_W_tool(q) @ grasp)
        diagram.ForcedPublish(context)
    visualizer.StopRecording()
    visualizer.PublishRecording()
