"""The workcell's description (Drake-free): layout, graspable objects, obstacle boxes, the
initial arm configuration, the plant's config (Drake's `MultibodyPlantConfig`, mirrored in
`attn_drake/sim_config.py`) and the PD gains. `systems/station.py` builds it.

Graspable bodies have their frame at the geometric centre; `ObjectConfig.xyz` is that centre
(tape box on the table: z = 0.75 + 0.05). Obstacles are boxes welded to the world.
"""

from dataclasses import dataclass, field
from importlib import resources

import numpy as np

from attn_drake import lwr
from attn_drake.sim_config import MultibodyPlantConfig

TABLE_TOP_Z = 0.75


def models_dir() -> str:
    """Folder of the SDFormat models (the one holding `package.xml`)."""
    return str(resources.files("attn_drake.models"))


def _check_len(name: str, value: list, n: int) -> None:
    if len(value) != n:
        raise ValueError(f"{name} needs {n} values, got {value!r}")


@dataclass
class ObjectConfig:
    """A graspable object: model file in `models/`, centre position (world) and yaw."""

    name: str = "tape_box"
    model: str = "tape_box.sdf"
    xyz: list[float] = field(default_factory=lambda: [0.60, 0.10, TABLE_TOP_Z + 0.05])
    yaw: float = 0.0

    def validate(self) -> None:
        if not self.name:
            raise ValueError(f"ObjectConfig.name must be non-empty, got {self.name!r}")
        if not self.model.endswith((".sdf", ".urdf")):
            raise ValueError(f"ObjectConfig.model must be an .sdf/.urdf file, got {self.model!r}")
        _check_len("ObjectConfig.xyz", self.xyz, 3)


@dataclass
class ObstacleConfig:
    """A box obstacle welded to the world: full size (m), centre position and yaw."""

    name: str = "obstacle"
    size: list[float] = field(default_factory=lambda: [0.10, 0.10, 0.20])
    xyz: list[float] = field(default_factory=lambda: [0.75, -0.10, TABLE_TOP_Z + 0.10])
    yaw: float = 0.0

    def validate(self) -> None:
        _check_len("ObstacleConfig.size", self.size, 3)
        _check_len("ObstacleConfig.xyz", self.xyz, 3)
        if min(self.size) <= 0.0:
            raise ValueError(f"ObstacleConfig.size must be positive, got {self.size!r}")


def _default_plant() -> MultibodyPlantConfig:
    """SAP at the diagram's 10 ms step, hydroelastic with point-contact fallback."""
    return MultibodyPlantConfig(time_step=0.01, discrete_contact_approximation="sap")


def _default_objects() -> list[ObjectConfig]:
    return [
        ObjectConfig("tape_box", "tape_box.sdf", [0.60, 0.10, TABLE_TOP_Z + 0.05]),
        ObjectConfig("cube", "cube.sdf", [0.70, 0.30, TABLE_TOP_Z + 0.025]),
        ObjectConfig("bottle", "bottle.sdf", [0.50, 0.30, TABLE_TOP_Z + 0.075]),
    ]


@dataclass
class StationConfig:
    """Workcell layout, initial arm configuration, plant config and PD gains."""

    base_xyz: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.75])
    table_xyz: list[float] = field(default_factory=lambda: [0.70, 0.0, 0.0])
    basket_xyz: list[float] = field(default_factory=lambda: [0.55, -0.40, TABLE_TOP_Z])
    basket_yaw: float = 0.0
    objects: list[ObjectConfig] = field(default_factory=_default_objects)
    obstacles: list[ObstacleConfig] = field(default_factory=list)
    initial_q: list[float] = field(default_factory=lambda: [0.0, -0.5, 0.0, 1.3, 0.0, -1.3, 0.0])
    initial_gripper_width: float = 0.10
    plant_config: MultibodyPlantConfig = field(default_factory=_default_plant)
    arm_kp: list[float] = field(
        default_factory=lambda: [2000.0, 2000.0, 1000.0, 1000.0, 400.0, 300.0, 100.0]
    )
    # overdamped shoulder and elbow: a stopped path stops the arm (ssm.SETTLE_RATIO)
    arm_kd: list[float] = field(
        default_factory=lambda: [1000.0, 1000.0, 500.0, 500.0, 20.0, 10.0, 4.0]
    )
    gripper_kp: float = 50.0
    gripper_kd: float = 2.0
    gravity_compensation: bool = True

    def validate(self) -> None:
        for name in ("base_xyz", "table_xyz", "basket_xyz"):
            _check_len(f"StationConfig.{name}", getattr(self, name), 3)
        for name in ("initial_q", "arm_kp", "arm_kd"):
            _check_len(f"StationConfig.{name}", getattr(self, name), lwr.NUM_JOINTS)
        if not lwr.within_limits(np.array(self.initial_q)):
            raise ValueError(f"StationConfig.initial_q outside the joint limits: {self.initial_q}")
        if not 0.0 <= self.initial_gripper_width <= 0.10:
            raise ValueError(
                f"StationConfig.initial_gripper_width must lie in [0, 0.1], "
                f"got {self.initial_gripper_width}"
            )
        if min(self.arm_kp) <= 0.0 or min(self.arm_kd) < 0.0:
            raise ValueError(f"StationConfig.arm_kp/arm_kd must be positive: {self.arm_kp}")
        names = [o.name for o in self.objects] + [o.name for o in self.obstacles]
        if len(set(names)) != len(names):
            raise ValueError(f"StationConfig.objects/obstacles names must be unique: {names}")
        for item in [self.plant_config, *self.objects, *self.obstacles]:
            item.validate()
