"""The paper (Figure 5) and full views of the diagram, computed from its own wiring."""

from __future__ import annotations

import re

import pytest
from pydrake.geometry import Meshcat
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Gain, PassThrough, VectorLogSink

from attn_drake.diagrams.build import build_diagram
from attn_drake.sims.cli import main
from attn_drake.sims.diagram_view import assign_groups, diagram_dot, paper_graph, render
from attn_drake.sims.scenario import load_scenario

PAPER_NODES = {
    "spatial_reasoning",
    *(f"behavior_{b}" for b in ("search", "track", "avoid", "pick", "place", "give", "receive")),
    "executive",
    "planner",
    "time_scaling",
    "separation_monitor",
    "station",
}


@pytest.fixture(scope="module")
def meshcat():
    return Meshcat()


@pytest.fixture(scope="module")
def two_humans(meshcat):
    _, scenario = load_scenario("two_humans", [])
    return build_diagram(scenario, meshcat=meshcat)


def test_paper_view_has_the_figure_5_blocks_and_nothing_else(two_humans):
    graph = paper_graph(two_humans)
    assert set(graph.nodes) == PAPER_NODES | {"human_alice", "human_dave"}
    assert len(graph.nodes) <= 20
    station = set(graph.nodes["station"].members)
    assert {"plant", "scene_graph", "gripper", "holder", "tool_position"} <= station
    assert {"gravity_compensation", "gravity_to_actuation"} <= station  # wired only to it
    assert graph.nodes["human_alice"].members == ["alice_driver", "alice_tracker", "alice_geometry"]
    members = {m for node in graph.nodes.values() for m in node.members}
    hidden = {s.get_name() for s in two_humans.GetSystems()} - members
    assert any(h.startswith("log.") for h in hidden) and "hud" in hidden
    assert all(
        h.startswith(("log.", "probe.")) or h in ("hud", "visualizer", "plan_view", "costmap_view")
        for h in hidden
    )


def test_paper_view_edges_are_labelled_by_the_signal(two_humans):
    edges = paper_graph(two_humans).edges
    assert edges[("spatial_reasoning", "behavior_give")] == ["assessment"]
    assert edges[("behavior_give", "executive")] == ["status"]
    assert edges[("behavior_avoid", "separation_monitor")] == ["status"]  # AVOID's bypass
    assert edges[("executive", "time_scaling")] == ["alpha"]
    assert edges[("planner", "time_scaling")] == ["plan"]
    assert edges[("separation_monitor", "time_scaling")] == ["alpha_limit"]
    assert edges[("time_scaling", "station")] == ["desired_state"]
    assert edges[("human_alice", "spatial_reasoning")] == ["perceived_human"]
    assert edges[("station", "human_alice")] == ["tool_position"]  # a FramePosition's name
    assert not any(a == b for a, b in edges)


def test_paper_view_follows_the_wiring_of_an_ablation():
    _, scenario = load_scenario(
        "pick_place",
        ["behaviors.enabled=[search, track, pick, place, give, receive]", "safety.ssm=false"],
    )
    graph = paper_graph(build_diagram(scenario))
    assert "behavior_avoid" not in graph.nodes and "separation_monitor" not in graph.nodes
    assert "behavior_pick" in graph.nodes and not any("human" in n for n in graph.nodes)


def test_fold_rules_on_a_small_diagram():
    """Named rules, the station-only component rule (plant -> helper_a -> helper_b),
    and an unknown system kept as a node."""
    builder = DiagramBuilder()
    plant = builder.AddNamedSystem("plant", Gain(1.0, 1))
    helper_a = builder.AddNamedSystem("helper_a", Gain(1.0, 1))
    helper_b = builder.AddNamedSystem("helper_b", PassThrough(1))
    source = builder.AddNamedSystem("executive", ConstantVectorSource([1.0]))
    novel = builder.AddNamedSystem("novel_filter", Gain(2.0, 1))
    log = builder.AddNamedSystem("log.novel", VectorLogSink(1))
    builder.Connect(plant.get_output_port(), helper_a.get_input_port())
    builder.Connect(helper_a.get_output_port(), helper_b.get_input_port())
    builder.Connect(source.get_output_port(), novel.get_input_port())
    builder.Connect(novel.get_output_port(), plant.get_input_port())
    builder.Connect(novel.get_output_port(), log.get_input_port())
    diagram = builder.Build()
    groups = assign_groups(diagram)
    assert groups == {
        "plant": "station",
        "helper_a": "station",
        "helper_b": "station",
        "executive": "executive",
        "novel_filter": "novel_filter",
        "log.novel": None,
    }
    graph = paper_graph(diagram)
    assert graph.edges == {
        ("executive", "novel_filter"): ["executive"],
        ("novel_filter", "station"): ["novel_filter"],  # generic port: the system's name
    }
    assert '"novel_filter"' in diagram_dot(diagram, "paper")


def test_cli_writes_the_paper_view_by_default_and_the_full_view_on_request(tmp_path):
    paper, full = tmp_path / "paper.svg", tmp_path / "full.svg"
    assert main(["diagram", "pick_give", "--out", str(paper)]) == 0
    assert main(["diagram", "pick_give", "--view", "full", "--out", str(full)]) == 0
    paper_text, full_text = paper.read_text(), full.read_text()
    titles = set(re.findall(r"<title>([^<&]+)</title>", paper_text))
    assert PAPER_NODES | {"human_alice"} <= titles
    assert "log." not in paper_text and "probe." not in paper_text
    assert "log.ssm" in full_text and "probe.contact.alice" in full_text
    assert "lwr4_desired_state" in full_text  # the plant's ports, unfolded


def test_render_falls_back_to_dot_source(tmp_path, monkeypatch, capsys):
    bad = render("digraph { a -> }", tmp_path / "bad.svg")  # dot fails on the syntax error
    assert bad.suffix == ".dot" and bad.read_text().startswith("digraph")
    assert "failed" in capsys.readouterr().err
    monkeypatch.setenv("PATH", str(tmp_path))  # no Graphviz on the PATH
    missing = render("digraph { a -> b }", tmp_path / "missing.svg")
    assert missing == tmp_path / "missing.dot" and "not found" in capsys.readouterr().err
    with pytest.raises(ValueError, match="unknown diagram view"):
        diagram_dot(None, "figure5")
