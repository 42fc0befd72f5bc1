"""`attn-drake plan`: plan one request in a scenario's initial scene, print it, show it.

The request is the scenario's first natural one: grasp its first object, hand the first object
over to the first human's right hand, or place it in the basket. The planner is the diagram's
own (`planner` system), so the scene, the humans and the configuration are exactly those of
`attn-drake simulate`. With Meshcat, the arm plays the trajectory once along the drawn tool
trace, and the animation is saved as `out/<scenario>/plan.html`.
"""

from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat

from attn_drake.diagrams.build import build_diagram
from attn_drake.sims.config_io import ScenarioError
from attn_drake.sims.scenario import Scenario
from attn_drake.systems.views import tool_trace
from attn_drake.tasks import (
    GIVE,
    GOAL_GRASP,
    GOAL_HANDOVER,
    GOAL_PLACE,
    PICK,
    PLACE,
    READY,
    Goal,
    PlanRequest,
)

FRAME_S = 1.0 / 30.0


def make_request(scenario: Scenario, goal: str) -> PlanRequest:
    """The request `goal` names, for the scenario's first object (and first human)."""
    if not scenario.station.objects:
        raise ScenarioError("plan: the scenario has no object to plan for")
    obj = scenario.station.objects[0].name
    if goal == "grasp":
        return PlanRequest(1, PICK, "approach", Goal(GOAL_GRASP, object=obj))
    if goal == "place":
        return PlanRequest(1, PLACE, "approach", Goal(GOAL_PLACE, object=obj, target="basket"), obj)
    if not scenario.humans:
        raise ScenarioError("plan --goal handover: the scenario has no human")
    human = scenario.humans[0].name
    return PlanRequest(
        1, GIVE, "reach", Goal(GOAL_HANDOVER, object=obj, human=human, hand="right"), obj
    )


def plan_once(scenario: Scenario, name: str, goal: str, meshcat: bool, out_dir: Path) -> int:
    viewer = Meshcat() if meshcat else None
    diagram = build_diagram(scenario, meshcat=viewer)
    context = diagram.CreateDefaultContext()
    planner = diagram.GetSubsystemByName("planner")
    humans = {
        h.name: diagram.GetSubsystemByName(f"{h.name}_driver")
        .GetOutputPort("human_state")
        .Eval(diagram.GetSubsystemByName(f"{h.name}_driver").GetMyContextFromRoot(context))
        for h in scenario.humans
    }
    q0 = np.asarray(scenario.station.initial_q)
    request = make_request(scenario, goal)
    result = planner.core.plan(request, q0, humans)
    print(f"{name}: {request.task} {request.goal.kind} -> {result.status} {result.reason}".strip())
    print(f"  planning {result.plan_time_s:.3f} s, eq.-19 cost {result.cost:.3f}")
    for key, value in result.info:
        if key != "path":
            print(f"  {key}: {value}")
    if result.status != READY:
        return 1
    trajectory = result.trajectory
    print(f"  duration {trajectory.duration:.2f} s, peak jerk {trajectory.peak_jerk():.2f} rad/s³")
    if viewer is not None:
        _animate(diagram, context, viewer, trajectory, scenario, out_dir / name / "plan.html")
    return 0


def _animate(diagram, context, meshcat, trajectory, scenario, html: Path) -> None:
    """Play the trajectory once in Meshcat (recorded) and save the recording as HTML."""
    plant = diagram.GetSubsystemByName("plant")
    visualizer = diagram.GetSubsystemByName("visualizer")
    plant_context = plant.GetMyMutableContextFromRoot(context)
    arm = plant.GetModelInstanceByName("lwr4")
    X_WB = np.eye(4)
    X_WB[:3, 3] = scenario.station.base_xyz
    meshcat.SetLine("/plan/tool_trace", tool_trace(trajectory, X_WB), 3.0)
    visualizer.StartRecording(set_transforms_while_recording=True)
    for t in np.arange(0.0, trajectory.duration + FRAME_S, FRAME_S):
        context.SetTime(float(t))
        plant.SetPositions(plant_context, arm, trajectory.value(min(t, trajectory.duration)))
        diagram.ForcedPublish(context)
    visualizer.StopRecording()
    visualizer.PublishRecording()
    html.parent.mkdir(parents=True, exist_ok=True)
    html.write_text(meshcat.StaticHtml())
    print(f"  Meshcat {meshcat.web_url()}; animation saved as {html}")
