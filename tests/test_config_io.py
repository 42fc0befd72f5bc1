"""Scenario loading and overrides: typed, and every user mistake is a ScenarioError."""

from dataclasses import dataclass, field

import pytest

from attn_drake.sims.config_io import ScenarioError, apply_override, dump_typed, load_typed


@dataclass
class Leaf:
    x: float = 1.0
    name: str = "a"


@dataclass
class Root:
    leaf: Leaf = field(default_factory=Leaf)
    items: list[Leaf] = field(default_factory=lambda: [Leaf(), Leaf(x=2.0)])
    count: int = 3


def test_load_file(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("leaf: {x: 2.5}\ncount: 4\n")
    root = load_typed(Root, path)
    assert root.leaf.x == 2.5 and root.count == 4 and root.leaf.name == "a"


@pytest.mark.parametrize(
    "text, words",
    [
        ("leaf: {z: 2}\n", ["z", "unknown"]),
        ("count: hello\n", ["hello"]),
        ("count: 2.5\n", ["count"]),
        ("leaf: [1, 2\n", ["s.yaml"]),
    ],
)
def test_bad_file_names_file_and_field(tmp_path, text, words):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError) as info:
        load_typed(Root, path)
    message = str(info.value)
    assert str(path) in message
    for word in words:
        assert word in message


def test_missing_file(tmp_path):
    with pytest.raises(ScenarioError, match="no such scenario file"):
        load_typed(Root, tmp_path / "nope.yaml")


def test_override_nested_and_list_element():
    root = Root()
    new = apply_override(root, "leaf.x=7")
    new = apply_override(new, "items.1.name=b")
    assert new.leaf.x == 7.0 and new.items[1].name == "b" and new.items[1].x == 2.0
    assert root.leaf.x == 1.0 and root.items[1].name == "a", "the original is untouched"


@pytest.mark.parametrize(
    "assignment, words",
    [
        ("leaf.y=1", ["unknown field 'y'", "x, name"]),
        ("count=abc", ["count"]),
        ("items.5.x=1", ["index"]),
        ("noequals", ["path.to.field=value"]),
        ("count.deeper=1", ["no fields"]),
    ],
)
def test_bad_override(assignment, words):
    with pytest.raises(ScenarioError) as info:
        apply_override(Root(), assignment)
    for word in words:
        assert word in str(info.value)


def test_line_of_the_field_and_duplicate_keys(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("count: 1\nitems:\n- {x: 1}\n- {x: one}\n")
    with pytest.raises(ScenarioError, match=r"s.yaml:4: items.1.x: expected a number, got 'one'"):
        load_typed(Root, path)
    path.write_text("count: 1\nleaf: {x: 1, x: 2}\n")
    with pytest.raises(ScenarioError, match=r"s.yaml:2: leaf.x: given twice"):
        load_typed(Root, path)


def test_finite_and_validate_tree_name_the_path():
    from attn_drake.diagrams.scenario import FieldError
    from attn_drake.sims.config_io import check_finite, validate_tree

    @dataclass
    class Checked:
        v: float = 1.0

        def validate(self):
            if self.v < 0:
                raise ValueError(f"Checked.v: must be >= 0, got {self.v}")

    @dataclass
    class Tree:
        items: list[Checked] = field(default_factory=lambda: [Checked(), Checked(-1.0)])

    with pytest.raises(FieldError, match=r"^items.1.v: must be >= 0"):
        validate_tree(Tree())
    with pytest.raises(FieldError, match=r"^items.0.v: must be a finite number"):
        check_finite(Tree([Checked(float("nan"))]))


def test_planner_algorithm_is_a_tag_and_the_old_string_names_it(tmp_path):
    """`planner.algorithm` picks the planner by YAML tag; a file or an override in the old
    string form fails naming the tag to write; a dumped scenario loads back the same."""
    from attn_drake.diagrams.scenario import Scenario
    from attn_drake.planning.config import TRRT, RRTConnect
    from attn_drake.sims.scenario import load_scenario

    path = tmp_path / "s.yaml"
    path.write_text("planner:\n  algorithm: rrtconnect\n")
    with pytest.raises(ScenarioError, match=r"s\.yaml:2: planner\.algorithm: .*`!RRTConnect \{\}`"):
        load_scenario(str(path))
    path.write_text("planner:\n  algorithm: !RRTConnect {}\n")
    _, scenario = load_scenario(str(path))
    assert isinstance(scenario.planner.algorithm, RRTConnect)
    assert isinstance(Scenario().planner.algorithm, TRRT)
    with pytest.raises(ScenarioError, match=r"--set planner\.algorithm=trrt: .*`!TRRT \{\}`"):
        load_scenario(str(path), ["planner.algorithm=trrt"])
    _, back = load_scenario(str(path), ["planner.algorithm=!TRRT {}"])
    assert isinstance(back.planner.algorithm, TRRT)
    dumped = tmp_path / "dumped.yaml"
    dumped.write_text(dump_typed(scenario))
    assert isinstance(load_scenario(str(dumped))[1].planner.algorithm, RRTConnect)


def test_loading_leaves_the_config_classes_as_their_modules_wrote_them(tmp_path):
    """Postponed annotations (strings) stay strings: the loader resolves them on twins of the
    classes, and what it returns is made of the real classes, equal to a direct build."""
    import dataclasses

    from attn_drake.diagrams.scenario import Scenario
    from attn_drake.planning.config import CollisionConfig, PlannerConfig, RRTConnect
    from attn_drake.sims.scenario import load_scenario

    path = tmp_path / "s.yaml"
    path.write_text("planner:\n  algorithm: !RRTConnect {}\n  collision: {edge_step: 0.02}\n")
    _, scenario = load_scenario(str(path), ["planner.time_limit_s=3"])
    types = {f.name: f.type for f in dataclasses.fields(PlannerConfig)}
    assert types["algorithm"] == "TRRT | RRTConnect" and types["time_limit_s"] == "float"
    assert [f.type for f in dataclasses.fields(CollisionConfig)][0] == "float"
    planner = scenario.planner
    assert type(planner) is PlannerConfig and type(planner.collision) is CollisionConfig
    expected = PlannerConfig(algorithm=RRTConnect(), time_limit_s=3.0)
    expected.collision.edge_step = 0.02
    assert planner == expected
    assert dataclasses.replace(scenario, planner=expected) == scenario
    assert load_scenario(str(path))[1] != Scenario()


def test_scenario_tags_load_the_core_config_classes(tmp_path):
    """The YAML tags are class names: a scenario with every driver variant, obstacles, gripper
    and holder loads into the Drake-free classes of `attn_drake/`, and its dump loads back the
    same."""
    from attn_drake.gripper import GripperConfig
    from attn_drake.holding import HoldConfig
    from attn_drake.human_config import HumanConfig, InteractiveDriver, ScriptedDriver
    from attn_drake.mocap_driver import MocapDriver
    from attn_drake.participants import ParticipantDriver
    from attn_drake.sims.scenario import load_scenario
    from attn_drake.station import ObstacleConfig

    path = tmp_path / "s.yaml"
    path.write_text(
        "station:\n  obstacles:\n  - {name: wall, xyz: [0.8, -0.3, 0.85]}\n"
        "gripper: {speed: 0.2}\n"
        "holder:\n  initial:\n  - {object: cube, holder: robot}\n"
        "humans:\n"
        "- {name: a, driver: !ScriptedDriver {noise_std: 0.01}}\n"
        "- {name: b, driver: !MocapDriver {person: giver, role: giver}}\n"
        "- {name: c, driver: !InteractiveDriver {step: 0.5}}\n"
        "- {name: d, driver: !ParticipantDriver {}}\n"
    )
    _, scenario = load_scenario(str(path))
    kinds = [type(h.driver) for h in scenario.humans]
    assert kinds == [ScriptedDriver, MocapDriver, InteractiveDriver, ParticipantDriver]
    assert all(type(h) is HumanConfig for h in scenario.humans)
    assert scenario.humans[1].driver.role == "giver" and scenario.humans[2].driver.step == 0.5
    assert type(scenario.station.obstacles[0]) is ObstacleConfig
    assert type(scenario.gripper) is GripperConfig and scenario.gripper.speed == 0.2
    assert type(scenario.holder.initial[0]) is HoldConfig
    dumped = tmp_path / "dumped.yaml"
    dumped.write_text(dump_typed(scenario))
    assert load_scenario(str(dumped))[1] == scenario
