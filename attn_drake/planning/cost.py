"""Configuration cost of eq. (19): cost(h, q) = Σ_i Σ_j w_j c_j(h, FK(q, g_i)).

The points of interest g_i (e.g. elbow, wrist, tool) are placed by forward kinematics and
looked up in each workspace costmap c_j (distance, visibility, reachability of Section 2.1,
already bound to the human posture h); the weighted sum over points and costmaps is the cost.
Everything is batched: one FK call and one call per costmap for N configurations.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np


class ConfigCost:
    """Callable (N, n) -> (N,) cost of configurations, eq. (19)."""

    def __init__(
        self,
        points_of_interest: Callable[[np.ndarray], np.ndarray],
        costmaps: Sequence[Callable[[np.ndarray], np.ndarray]],
        weights: Sequence[float],
    ):
        if len(costmaps) != len(weights):
            raise ValueError(f"{len(costmaps)} costmaps but {len(weights)} weights")
        if any(w < 0.0 for w in weights):
            raise ValueError(f"costmap weights must be >= 0, got {list(weights)}")
        self.points_of_interest = points_of_interest
        self.costmaps = list(costmaps)
        self.weights = np.asarray(weights, dtype=float)

    def __call__(self, q_batch: np.ndarray) -> np.ndarray:
        q = np.atleast_2d(np.asarray(q_batch, dtype=float))
        pts = np.asarray(self.points_of_interest(q), dtype=float)  # (N, P, 3)
        n, p = pts.shape[:2]
        flat = pts.reshape(n * p, 3)
        total = np.zeros(n * p)
        for w, cmap in zip(self.weights, self.costmaps):
            if w != 0.0:
                total += w * np.asarray(cmap(flat), dtype=float)
        return total.reshape(n, p).sum(axis=1)
