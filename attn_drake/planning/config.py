"""The planner's configuration, Drake-free: `PlannerConfig`, its `algorithm` union (`!TRRT {}`
or `!RRTConnect {}`) and the collision and grasp settings it holds, loaded from the scenario
by `yaml_load_typed` (a YAML tag is the class name). The decisions behind the fields are in
`attn_drake.systems.planning.human_aware`'s docstring; `systems/collision.py` and
`systems/grasping.py` use `CollisionConfig` and `GraspConfig`."""

from __future__ import annotations

from dataclasses import dataclass, field

from attn_drake.planning.smoothing import CRITERIA
from attn_drake.planning.trrt import TRRTConfig
from attn_drake.transfer import TransferConfig


@dataclass
class CollisionConfig:
    """Clearances (metres) and the edge check resolution (radians)."""

    human_clearance: float = 0.10
    hand_clearance: float = 0.0  # arm and fingers to an exempt (handover) hand, metres
    # ... and more to the rest of its forearm beyond AVOID's envelope: AVOID's contact stop
    # (attention.avoid.contact_distance 0.05 m) plus 2 cm of tracker noise
    forearm_clearance: float = 0.07
    edge_step: float = 0.03
    fine_edge_step: float = 0.0075  # rad, the final path's edges and retries (planner)
    env_padding: float = 0.0
    finger_opening: float = 0.045  # each finger, metres (max 0.05)

    def validate(self) -> None:
        for name in ("human_clearance", "hand_clearance", "forearm_clearance", "env_padding"):
            if getattr(self, name) < 0.0:
                raise ValueError(f"CollisionConfig.{name} must be >= 0, got {getattr(self, name)}")
        for name in ("edge_step", "fine_edge_step"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"CollisionConfig.{name} must be > 0, got {getattr(self, name)}")
        if not 0.0 <= self.finger_opening <= 0.05:
            raise ValueError(
                f"CollisionConfig.finger_opening must lie in [0, 0.05], got {self.finger_opening}"
            )


@dataclass
class GraspConfig:
    """Grasp candidates and their ranking (`systems/grasping.py`); angles in degrees."""

    top_yaws_deg: list[float] = field(default_factory=lambda: [0.0, 45.0, 90.0, 135.0])
    side_angles_deg: list[float] = field(
        default_factory=lambda: [180.0, 135.0, 225.0, 90.0, 270.0, 45.0, 315.0, 0.0]
    )
    height_offsets: list[float] = field(default_factory=lambda: [0.0, 0.03])  # metres
    pregrasp_distance: float = 0.10  # metres back along the approach
    approach_steps: int = 4  # IK points (the grasp included) on a straightened approach
    max_width: float = 0.08  # widest object section between the open fingers, metres
    top_preference: float = 0.0
    side_preference: float = 0.3
    joint_weight: float = 1.0  # per radian of |q_pre - q_now|
    position_tolerance: float = 0.002  # metres
    angle_tolerance: float = 0.02  # radians
    max_side_angle_deg: float = 100.0  # side approach vs the base-to-object direction
    handover_cone_deg: float = 30.0
    hand_offsets: list[float] = field(default_factory=lambda: [0.05, 0.04, 0.06, 0.03, 0.07])
    hand_side_weight: float = 1.0  # RECEIVE: grasps towards the holding hand pay this
    hand_height_offsets: list[float] = field(  # RECEIVE, metres
        default_factory=lambda: [0.025, -0.025, 0.06, -0.06]
    )
    centre_weight: float = 5.0  # RECEIVE: per metre of the tool from the object's centre
    place_clearance: float = 0.05  # object bottom above the target top, metres
    place_yaws_deg: list[float] = field(default_factory=lambda: [0.0, 90.0, 180.0, 270.0])
    ik_seeds: int = 2  # initial guesses per IK: q_ref, then the fixed seeds

    def validate(self) -> None:
        if not self.top_yaws_deg and not self.side_angles_deg:
            raise ValueError("GraspConfig.top_yaws_deg and side_angles_deg are both empty")
        for name in ("pregrasp_distance", "max_width", "position_tolerance", "angle_tolerance"):
            value = getattr(self, name)
            if not value > 0.0:
                raise ValueError(f"GraspConfig.{name} must be > 0, got {value}")
        for name in ("ik_seeds", "approach_steps"):
            if getattr(self, name) < 1:
                raise ValueError(f"GraspConfig.{name} must be >= 1, got {getattr(self, name)}")
        if not self.hand_offsets or min(self.hand_offsets) < 0.0:
            raise ValueError(f"GraspConfig.hand_offsets must be >= 0, got {self.hand_offsets}")
        if self.joint_weight < 0.0:
            raise ValueError(f"GraspConfig.joint_weight must be >= 0, got {self.joint_weight}")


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
    # metres: a held object (and the palm) from the workcell, less where the start is nearer
    transfer_clearance: float = 0.01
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
        if not self.transfer_clearance >= 0.0:
            raise ValueError(
                f"PlannerConfig.transfer_clearance must be >= 0, got {self.transfer_clearance}"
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
