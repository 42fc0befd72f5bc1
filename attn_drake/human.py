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
    the paper's eq. 1, `head` its p1). Per-side dicts are keyed by `SIDES`. Who holds which object is
    the Holder's business, not the driver's. `tracked` False means the
    sensor lost the human: every other field is then meaningless and must not be used.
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
