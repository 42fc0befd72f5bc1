"""`attn-drake plan`: the request made from the state at T, and plans from a simulated state."""

import pytest
from pydrake.geometry import Meshcat

from attn_drake.assessment import Assessment, HandAssessment, HumanAssessment, ObjectAssessment
from attn_drake.sims.cli import main
from attn_drake.sims.plan_once import NoRequest, make_request, plan_once
from attn_drake.sims.scenario import load_scenario
from attn_drake.tasks import GIVE, GOAL_HANDOVER, GOAL_PLACE, PICK, PLACE, RECEIVE


def _human(name, offering=False, holding=None, c_reach=0.5):
    hands = (
        HandAssessment("left"),
        HandAssessment("right", offering=offering, holding=holding, c_reach_ht=c_reach),
    )
    return HumanAssessment(name, tracked=True, hands=hands)


OBJECTS = (ObjectAssessment("tape_box", placed=True), ObjectAssessment("cube"))


def test_grasp_takes_the_first_free_object():
    request = make_request("grasp", Assessment(objects=OBJECTS))
    assert (request.task, request.goal.object) == (PICK, "cube")
    held = (ObjectAssessment("tape_box", placed=True), ObjectAssessment("cube", held_by="robot"))
    with pytest.raises(NoRequest, match="no object"):
        make_request("grasp", Assessment(objects=held))


def test_place_needs_a_held_object_outside_pick():
    with pytest.raises(NoRequest, match="holds no object"):
        make_request("place", Assessment(objects=OBJECTS))
    with pytest.raises(NoRequest, match="still picking"):
        make_request("place", Assessment(holding="cube"), PICK)
    request = make_request("place", Assessment(holding="cube"), PLACE)
    assert (request.task, request.goal.kind, request.goal.target) == (PLACE, GOAL_PLACE, "basket")
    assert request.holding == "cube"


def test_handover_targets_the_offered_hand():
    humans = (_human("bob"), _human("alice", offering=True, c_reach=0.6), _human("carl", True))
    request = make_request("handover", Assessment(humans=humans, holding="cube"))
    goal = request.goal
    assert (request.task, goal.kind, goal.object, goal.human, goal.hand) == (
        GIVE,
        GOAL_HANDOVER,
        "cube",
        "carl",
        "right",
    )  # fmt: skip  (carl's hand has the lower reachability cost)
    giver = (_human("bob", offering=True, holding="bottle"),)
    request = make_request("handover", Assessment(humans=giver))
    assert (request.task, request.goal.object, request.goal.human) == (RECEIVE, "bottle", "bob")
    assert request.holding is None
    with pytest.raises(NoRequest, match="no hand is offered"):
        make_request("handover", Assessment(humans=(_human("bob"),), holding="cube"))
    with pytest.raises(NoRequest, match="no empty hand"):
        make_request("handover", Assessment(humans=giver, holding="cube"))


# handover_demo, headless (README: PLACE of the tape box 13.5-29 s, GIVE of the cube to alice
# from 45.8 s, her right hand held out until she holds it).
def test_plan_place_at_20_s_in_handover_demo(capsys):
    assert main(["plan", "handover_demo", "--goal", "place", "--at", "20", "--no-meshcat"]) == 0
    out = capsys.readouterr().out
    assert "at t = 20.00 s: PLACE place -> ready" in out and "target: tape_box" in out


def test_plan_handover_at_50_s_in_handover_demo(capsys):
    args = ["plan", "handover_demo", "--goal", "handover", "--at", "50", "--no-meshcat"]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "at t = 50.00 s: GIVE handover -> ready" in out
    assert "target: cube alice right" in out and "transfer_point" in out


def test_plan_at_a_time_without_the_goal_is_a_clear_error(capsys):
    assert main(["plan", "pick_place", "--goal", "place", "--at", "0", "--no-meshcat"]) == 2
    assert "holds no object to place at t = 0 s" in capsys.readouterr().err


def test_plan_shows_and_saves_the_animation_without_waiting(tmp_path, capsys):
    name, scenario = load_scenario("pick_place", [])
    assert plan_once(scenario, name, "grasp", True, tmp_path, at=None, wait=False) == 0
    out = capsys.readouterr().out
    assert "Meshcat is live at http" in out and "PICK grasp -> ready" in out
    html = (tmp_path / name / "plan.html").read_text()
    assert len(html) > len(Meshcat().StaticHtml()) + 100_000  # the scene and its animation
