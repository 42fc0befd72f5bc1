"""The costmap set: parameters, building (cached) and the agent frames of each map.

What is gridded: all four maps are gridded, like the paper. At run time the spatial reasoning
looks up the two reachability grids (the GIK is far too slow to run per cycle) and evaluates
distance and visibility exactly: their closed forms take the human's actual head/feet/eye/gaze
(a grid holds one nominal posture) and are as fast as a lookup (sims/bench/costmaps.py). The
distance and visibility grids serve the figures and the benchmark.

Human-centric maps are built for the reference height `human.height`; a human of height H is
looked up at agent-frame points scaled by height / H (every length of the arm model is a
fraction of H, so this is exact for the model).
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from attn_drake.costmaps.exact import distance_cost, visibility_cost
from attn_drake.costmaps.grid import CostGrid, cached_values
from attn_drake.costmaps.reach import (
    HumanReachParams,
    RobotReachParams,
    human_reachability,
    robot_reachability,
)
from attn_drake.human import HEAD_HEIGHT, PELVIS_HEIGHT

# Nominal standing posture relative to the pelvis, fractions of H (the human model's).
HEAD_ABOVE_PELVIS = HEAD_HEIGHT - PELVIS_HEIGHT


@dataclass
class CostmapParams:
    """Grid spacing and boxes (agent frames, metres) and the reachability models."""

    spacing: float = 0.05
    human_box: list[float] = field(default_factory=lambda: [-0.5, -1.0, -0.6, 1.0, 0.5, 1.3])
    robot_box: list[float] = field(default_factory=lambda: [-1.1, -1.1, -0.75, 1.1, 1.1, 1.45])
    distance_box: list[float] = field(default_factory=lambda: [-2.0, -2.0, -1.0, 2.0, 2.0, 1.2])
    visibility_box: list[float] = field(default_factory=lambda: [-2.0, -2.0, -2.0, 2.0, 2.0, 1.0])
    distance_radius: float = 0.3  # R of eq. (1)
    human: HumanReachParams = field(default_factory=HumanReachParams)
    robot: RobotReachParams = field(default_factory=RobotReachParams)

    def validate(self) -> None:
        if not 0.005 <= self.spacing <= 0.5:
            raise ValueError(
                f"CostmapParams.spacing must lie in [0.005, 0.5] m, got {self.spacing}"
            )
        for name in ("human_box", "robot_box", "distance_box", "visibility_box"):
            b = np.asarray(getattr(self, name), dtype=float)
            if b.shape != (6,) or not np.all(b[3:] - b[:3] >= 2 * self.spacing):
                raise ValueError(f"CostmapParams.{name} must be [lo x y z, hi x y z], got {b}")
        if not self.distance_radius >= 0.0:
            raise ValueError(f"CostmapParams.distance_radius must be >= 0: {self.distance_radius}")
        self.human.validate()
        self.robot.validate()


@dataclass(frozen=True)
class Costmaps:
    """The four grids. Frames: human_reach and distance: pelvis (x facing); visibility: eye
    (x gaze); robot_reach: robot base. human_reach is the right arm (mirror y for the left)."""

    params: CostmapParams
    human_reach: CostGrid
    robot_reach: CostGrid
    distance: CostGrid
    visibility: CostGrid
    build_seconds: dict

    def human_reach_cost(self, p_A: np.ndarray, side: str, height: float) -> np.ndarray:
        """Reachability of pelvis-frame points p_A (N, 3) for the arm `side` of a human."""
        p = np.atleast_2d(p_A) * (self.params.human.height / height)
        if side == "left":
            p = p * np.array([1.0, -1.0, 1.0])
        return self.human_reach.lookup(p)

    def human_reach_point(self, x: float, y: float, z: float, side: str, height: float) -> float:
        """`human_reach_cost` of one pelvis-frame point, in plain float math."""
        k = self.params.human.height / height
        return self.human_reach.lookup_point((x * k, (-y if side == "left" else y) * k, z * k))


def nominal_distance(p_A: np.ndarray, params: CostmapParams) -> np.ndarray:
    """Eq. (1) in the pelvis frame for the nominal standing posture of the reference height."""
    h = params.human.height
    head = np.array([0.0, 0.0, HEAD_ABOVE_PELVIS * h])
    feet = np.array([0.0, 0.0, -PELVIS_HEIGHT * h])
    return distance_cost(p_A, head, feet, params.distance_radius)


def eye_visibility(p_A: np.ndarray) -> np.ndarray:
    """Eq. (3) rescaled, in the eye frame (x = gaze)."""
    return visibility_cost(p_A, np.zeros(3), np.array([1.0, 0.0, 0.0]))


def load_costmaps(params: CostmapParams | None = None, directory: Path | None = None) -> Costmaps:
    """All four grids, from the cache when the parameters match, else built and stored."""
    params = params or CostmapParams()
    params.validate()
    specs = {
        "human_reach": (
            params.human_box,
            asdict(params.human),
            lambda p: human_reachability(p, params.human),
            None,
        ),
        "robot_reach": (
            params.robot_box,
            asdict(params.robot),
            lambda p: robot_reachability(p, params.robot),
            None,
        ),
        "distance": (
            params.distance_box,
            {"height": params.human.height, "radius": params.distance_radius},
            lambda p: nominal_distance(p, params),
            lambda p: nominal_distance(p, params),
        ),
        "visibility": (params.visibility_box, {}, eye_visibility, eye_visibility),
    }
    grids, seconds = {}, {}
    for name, (box, key, fn, far) in specs.items():
        t0 = time.perf_counter()
        lo, hi = np.asarray(box[:3], float), np.asarray(box[3:], float)
        values, _ = cached_values(name, key, lo, hi, params.spacing, fn, directory)
        grids[name] = CostGrid(name, lo, params.spacing, values, 1.0, far)
        seconds[name] = time.perf_counter() - t0
    return Costmaps(params=params, build_seconds=seconds, **grids)
