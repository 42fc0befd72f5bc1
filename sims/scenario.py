"""Scenarios: a dataclass tree loaded from `sims/scenarios/NAME.yaml` plus `--set` overrides.

A scenario says everything a run needs: the workcell, the humans and their drivers, the
attentional parameters and ablation switches, the planner and controller settings, how long
to run, and the success criteria checked at the end.
"""

from dataclasses import dataclass, field
from pathlib import Path

from attn_drake.behaviors import BEHAVIORS
from attn_drake.costmaps.assess import SpatialReasoningParams
from attn_drake.params import AttentionParams
from attn_drake.sims.config_io import ScenarioError, apply_override, load_typed
from attn_drake.ssm import SafetyConfig
from attn_drake.systems.gripper import GripperConfig
from attn_drake.systems.holder import HolderConfig
from attn_drake.systems.human import HumanConfig
from attn_drake.systems.planner import PlannerConfig
from attn_drake.systems.station import StationConfig
from attn_drake.time_scaling import TimeScalingConfig

SCENARIO_DIR = Path(__file__).resolve().parent / "scenarios"
DEFAULT_SCENARIO = "handover_demo"


@dataclass
class BehaviorSetup:
    """Ablation switches: which behaviours exist and which use a fixed-period clock.

    `fixed_period` maps a behaviour name to its constant period in cycles (1 = the
    non-attentional baseline that senses every cycle); `fixed_period_all` applies to every
    behaviour not named there.
    """

    enabled: list[str] = field(default_factory=lambda: list(BEHAVIORS))
    fixed_period: dict[str, int] = field(default_factory=dict)
    fixed_period_all: int | None = None

    def validate(self, p_max: int) -> None:
        unknown = sorted(set(self.enabled) - set(BEHAVIORS))
        if unknown:
            raise ValueError(f"behaviors.enabled: unknown {unknown}; known {BEHAVIORS}")
        for name, period in self.fixed_period.items():
            if name not in BEHAVIORS:
                raise ValueError(f"behaviors.fixed_period: unknown behaviour {name!r}")
            if not 1 <= period <= p_max:
                raise ValueError(f"behaviors.fixed_period.{name} must lie in [1, {p_max}]")
        if self.fixed_period_all is not None and not 1 <= self.fixed_period_all <= p_max:
            raise ValueError(f"behaviors.fixed_period_all must lie in [1, {p_max}]")

    def period_of(self, name: str) -> int | None:
        """The fixed period of behaviour `name`, or None for the attentional clock."""
        return self.fixed_period.get(name, self.fixed_period_all)


@dataclass
class Criteria:
    """What a successful run shows at its end (checked by `attn-drake simulate`)."""

    in_basket: list[str] = field(default_factory=list)  # objects inside the basket
    in_gripper: list[str] = field(default_factory=list)  # objects held by the robot
    in_hand: dict[str, str] = field(default_factory=dict)  # object -> "<human>/<side>"
    phases: list[str] = field(default_factory=list)  # successful tasks, in this order
    max_contacts: int = 0  # robot-human geometry contacts allowed
    min_separation_m: float | None = None  # closest robot-human distance allowed
    released: list[str] = field(default_factory=list)  # behaviours released at some time
    backed_off: bool = False  # the arm moved backwards along its path (alpha < 0) at some time
    avoid_stopped: bool = False  # AVOID, released, demanded a stop (alpha_avoid = 0) at some time


@dataclass
class Scenario:
    description: str = ""
    duration: float = 10.0
    time_step: float = 0.01  # the cycle of every attentional system (paper: 10 ms)
    random_seed: int = 0
    stop_when_done: bool = True  # end early once every criterion is met
    station: StationConfig = field(default_factory=StationConfig)
    humans: list[HumanConfig] = field(default_factory=list)
    attention: AttentionParams = field(default_factory=AttentionParams)
    behaviors: BehaviorSetup = field(default_factory=BehaviorSetup)
    spatial: SpatialReasoningParams = field(default_factory=SpatialReasoningParams)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    time_scaling: TimeScalingConfig = field(default_factory=TimeScalingConfig)
    gripper: GripperConfig = field(default_factory=GripperConfig)
    holder: HolderConfig = field(default_factory=HolderConfig)
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    criteria: Criteria = field(default_factory=Criteria)

    def validate(self) -> None:
        if not self.duration > 0.0:
            raise ValueError(f"duration must be positive, got {self.duration}")
        if not 0.0 < self.time_step <= 0.1:
            raise ValueError(f"time_step must lie in (0, 0.1] s, got {self.time_step}")
        self.station.validate()
        self.attention.validate()
        self.behaviors.validate(self.attention.p_max)
        names = [h.name for h in self.humans]
        if len(set(names)) != len(names):
            raise ValueError(f"humans: names must be unique, got {names}")
        items = (*self.humans, self.spatial, self.planner, self.time_scaling, self.gripper)
        for item in (*items, self.safety):
            item.validate()
        self.holder.validate()
        unknown = sorted(set(self.criteria.released) - set(BEHAVIORS))
        if unknown:
            raise ValueError(f"criteria.released: unknown behaviours {unknown}")
        objects = {o.name for o in self.station.objects}
        for name in [*self.criteria.in_basket, *self.criteria.in_gripper, *self.criteria.in_hand]:
            if name not in objects:
                raise ValueError(
                    f"criteria: unknown object {name!r}; objects are {sorted(objects)}"
                )


def scenario_path(name_or_path: str) -> tuple[str, Path]:
    """Resolve a scenario name (shipped) or a YAML path to (name, path)."""
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml"):
        return path.stem, path
    return name_or_path, SCENARIO_DIR / f"{name_or_path}.yaml"


def load_scenario(name_or_path: str, overrides: list[str] = ()) -> tuple[str, Scenario]:
    """Load, override and validate a scenario; user mistakes raise ScenarioError."""
    name, path = scenario_path(name_or_path)
    if not path.is_file():
        known = ", ".join(n for n, _ in list_scenarios())
        raise ScenarioError(f"{path}: no such scenario file (shipped scenarios: {known})")
    scenario = load_typed(Scenario, path)
    for assignment in overrides:
        scenario = apply_override(scenario, assignment)
    try:
        scenario.validate()
    except ValueError as error:
        raise ScenarioError(f"{path}: {error}") from None
    return name, scenario


def list_scenarios() -> list[tuple[str, str]]:
    """(name, one-line description) of every shipped scenario."""
    rows = []
    for path in sorted(SCENARIO_DIR.glob("*.yaml")):
        description = ""
        for line in path.read_text().splitlines():
            if line.startswith("description:"):
                description = line.split(":", 1)[1].strip().strip("\"'")
                break
        rows.append((path.stem, description))
    return rows
