"""The kinematic human: posture value type (and, below, the model that computes it).

World frame, z up, metres. `HumanState` is what a human driver outputs each cycle and what
the tracker, the spatial reasoning, the planner and the holder read.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

SIDES = ("left", "right")
# Hand intents: what the hand is doing with respect to objects.
INTENT_NONE, INTENT_OFFER, INTENT_TAKE = "none", "offer", "take"


@dataclass(frozen=True)
class HumanState:
    """One human's posture at one instant.

    `gaze` is a unit vector from `eye`. `feet` is the floor point under the pelvis (the p2 of
    the paper's eq. 1, `head` its p1). Per-side dicts are keyed by `SIDES`. Who holds
    which object is the Holder's business, not the driver's. `tracked` False means the sensor
    lost the human: every other field is then meaningless and must not be used.
    """

    name: str
    tracked: bool = True
    pelvis: np.ndarray = field(default_factory=lambda: np.zeros(3))
    yaw: float = 0.0  # facing direction, radians about z (0 faces +x)
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))  # pelvis, m/s
    head: np.ndarray = field(default_factory=lambda: np.zeros(3))
    eye: np.ndarray = field(default_factory=lambda: np.zeros(3))
    gaze: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0]))
    feet: np.ndarray = field(default_factory=lambda: np.zeros(3))
    shoulders: dict = field(default_factory=dict)
    elbows: dict = field(default_factory=dict)
    wrists: dict = field(default_factory=dict)
    hands: dict = field(default_factory=dict)
    hand_velocities: dict = field(default_factory=dict)
    intents: dict = field(default_factory=dict)  # side -> INTENT_*
    height: float = 1.75


# Winter's anthropometric fractions: segment lengths of the height H, masses of the body mass.
LENGTH_FRACTIONS = {
    "upper_arm": 0.186,
    "forearm": 0.146,
    "hand": 0.108,
    "trunk": 0.520,
    "head": 0.130,
}
MASS_FRACTIONS = {"upper_arm": 0.028, "forearm": 0.016, "hand": 0.006}
# Joint ranges of the arm model, degrees (shoulder flexion, abduction, rotation; elbow flexion).
ARM_RANGES_DEG = {
    "shoulder_flexion": (-100.0, 90.0),
    "shoulder_abduction": (-30.0, 30.0),
    "shoulder_rotation": (-90.0, 120.0),
    "elbow_flexion": (0.0, 140.0),
}


def segment_lengths(height: float) -> dict[str, float]:
    """Segment lengths (metres) of a human of the given height, from Winter's fractions."""
    if not height > 0.0:
        raise ValueError(f"human height must be positive, got {height}")
    return {name: fraction * height for name, fraction in LENGTH_FRACTIONS.items()}


def segment_masses(body_mass: float) -> dict[str, float]:
    """Segment masses (kg) from the body mass, from Winter's fractions."""
    if not body_mass > 0.0:
        raise ValueError(f"human body mass must be positive, got {body_mass}")
    return {name: fraction * body_mass for name, fraction in MASS_FRACTIONS.items()}
