"""The gripper's finger motion, Drake-free: its parameters and one rate-limited step of a finger
opening; `systems/gripper.py` moves the fingers with it every 10 ms."""

from dataclasses import dataclass


@dataclass
class GripperConfig:
    """Finger motion: fully open width (m), finger speed (m/s), update period (s)."""

    open_width: float = 0.10
    speed: float = 0.10
    period: float = 0.01

    def validate(self) -> None:
        if not 0.0 < self.open_width <= 0.10:
            raise ValueError(
                f"GripperConfig.open_width must lie in (0, 0.1], got {self.open_width}"
            )
        if not self.speed > 0.0:
            raise ValueError(f"GripperConfig.speed must be positive, got {self.speed}")
        if not self.period > 0.0:
            raise ValueError(f"GripperConfig.period must be positive, got {self.period}")


def step_opening(q: float, grip: float, config: GripperConfig) -> tuple[float, float]:
    """One rate-limited step of a finger opening `q`; returns (new q, finger velocity)."""
    target = 0.0 if grip > 0.5 else config.open_width / 2.0
    max_step = config.speed * config.period
    new_q = q + min(max(target - q, -max_step), max_step)
    return new_q, (new_q - q) / config.period
