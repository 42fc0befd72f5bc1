"""The human-aware planner on Drake's kinematics and collision checking (IK goals, a
SceneGraph planning scene): its configuration and its core, which `systems/planner.py`'s
LeafSystem adapts to ports."""

from attn_drake.systems.planning.config import TRRT, PlannerConfig, RRTConnect
from attn_drake.systems.planning.human_aware import HumanAwarePlanner

__all__ = ["TRRT", "HumanAwarePlanner", "PlannerConfig", "RRTConnect"]
