"""The planner's configuration: `PlannerConfig` and its `algorithm` union (`!TRRT {}` or
`!RRTConnect {}`), loaded from the scenario by `yaml_load_typed`. The decisions behind the
fields are in `attn_drake.systems.planning.human_aware`'s docstring."""

from __future__ import annotations

from dataclasses import dataclass, field

from attn_drake.planning.smoothing import CRITERIA
from attn_drake.planning.trrt import TRRTConfig
from attn_drake.systems.collision import CollisionConfig
from attn_drake.systems.grasping import GraspConfig
from attn_drake.transfer import TransferConfig

LATENCIES = ("instant", "measured")
OUT_OF_REACH = ("fail", "transfer_point")


@dataclass
class TRRT:
    """`algorithm: !TRRT {}` (default): T-RRT on the eq.-(19) cost, tuned by `PlannerConfig.trrt`;
    its paths are smoothed by that cost."""


@dataclass
class RRTConnect:
    """`algorithm: !RRTConnect {}`: OMPL's RRTConnect, collision only (the baseline); its
    paths are smoothed by length."""


ALGORITHMS = (TRRT, RRTConnect)


@dataclass
class PlannerConfig:
    algorithm: TRRT | RRTConnect = field(default_factory=TRRT)
    latency: str = "instant"
    time_limit_s: float = 2.0  # path search
    smoothing_time_s: float = 1.0  # a cap only: the iteration counts bound smoothing
    shortcut_iterations: int = 30
    perturb_iterations: int = 30
    smoothing_criterion: str = "integral"  # T-RRT's smoothing: "integral" (eq. 19) or "work"
    direct_excess_work: float = 0.02  # "work": a free straight edge above this is searched
    seed: int = 0
    weights: list[float] = field(default_factory=lambda: [1.0, 1.0])  # distance, visibility
    reach_weight: float = 0.5  # human reachability, GIVE / RECEIVE only
    distance_range: float = 1.0  # metres at which the distance cost reaches 0
    distance_power: float = 1.0  # exponent of the distance cost (steeper near the body)
    interaction_distance: float = 3.0  # metres, c_dist(r, p) of the interaction area
    step: float = 0.2  # rad, tree extension step
    check_dt: float = 0.04  # s; at the fastest bound (0.785 rad/s) ≤ 0.031 rad apart
    handover_tries: int = 30
    in_hand_distance: float = 0.10  # object centre to hand point: in the hand, metres
    handover_zone: float = 0.15  # a hand this close to the tool at the start is exempt, m
    hand_out_of_reach: str = "fail"  # GIVE to a hand out of reach: "fail" or "transfer_point"
    attempts: int = 3  # new searches (other seeds) when the timed polyline still collides
    replan: bool = False  # online replanning around people (module docstring)
    replan_period_s: float = 0.05  # how often the rest of the running trajectory is checked
    replan_still_speed: float = 0.15  # m/s: a person moving faster is not replanned around yet
    trrt: TRRTConfig = field(default_factory=TRRTConfig)
    collision: CollisionConfig = field(default_factory=CollisionConfig)
    grasp: GraspConfig = field(default_factory=GraspConfig)
    transfer: TransferConfig = field(default_factory=TransferConfig)

    def validate(self) -> None:
        if not isinstance(self.algorithm, ALGORITHMS):
            tags = " or ".join(f"!{a.__name__} {{}}" for a in ALGORITHMS)
            raise ValueError(f"PlannerConfig.algorithm must be {tags}, got {self.algorithm!r}")
        if self.latency not in LATENCIES:
            raise ValueError(
                f"PlannerConfig.latency must be one of {LATENCIES}, got {self.latency!r}"
            )
        if self.hand_out_of_reach not in OUT_OF_REACH:
            raise ValueError(
                f"PlannerConfig.hand_out_of_reach must be one of {OUT_OF_REACH}, "
                f"got {self.hand_out_of_reach!r}"
            )
        if self.smoothing_criterion not in CRITERIA:
            raise ValueError(
                f"PlannerConfig.smoothing_criterion must be one of {CRITERIA}, "
                f"got {self.smoothing_criterion!r}"
            )
        if not self.direct_excess_work >= 0.0:
            raise ValueError(
                f"PlannerConfig.direct_excess_work must be >= 0, got {self.direct_excess_work}"
            )
        names = ("time_limit_s", "distance_range", "step", "check_dt", "interaction_distance")
        for name in (*names, "replan_period_s", "replan_still_speed"):
            value = getattr(self, name)
            if not value > 0.0:
                raise ValueError(f"PlannerConfig.{name} must be > 0, got {value}")
        if len(self.weights) != 2 or min(self.weights) < 0.0 or self.reach_weight < 0.0:
            raise ValueError(f"PlannerConfig.weights must be 2 non-negative, got {self.weights}")
        self.trrt.validate()
        self.collision.validate()
        self.grasp.validate()
        self.transfer.validate()
