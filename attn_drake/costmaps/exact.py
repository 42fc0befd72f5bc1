"""The closed-form costmaps of the paper: distance (eqs. 1-2) and visibility (eq. 3).

Readings (see DESIGN.md):
- Eq. (2): the wedge is the norm of the cross product and rho's sign is flipped as printed, so
  d_s is the ordinary distance from p to the head-feet segment. Eq. (1) then takes the smaller
  of d_s and the distance to the head sphere of radius R (clamped at 0).
- Eq. (3) as printed ranges over [0.5, (pi + 1) / 2]; we use its affine rescaling to [0, 1],
  acos(g_hat . d_hat) / pi: 0 straight ahead, 0.5 at 90 degrees, 1 behind. A point at the eye
  itself costs 0.

Both functions take points (N, 3) or (3,) and return (N,) or a float.
"""

from __future__ import annotations

import numpy as np


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from points p (..., 3) to the segment a-b (broadcasting over a, b)."""
    ab = b - a
    ap = p - a
    denom = np.einsum("...i,...i->...", ab, ab)
    t = np.einsum("...i,...i->...", ap, ab) / np.where(denom > 0.0, denom, 1.0)
    t = np.clip(t, 0.0, 1.0)
    closest = a + t[..., None] * ab
    return np.linalg.norm(p - closest, axis=-1)


def distance_cost(p, head, feet, radius: float = 0.3):
    """c_dist(h, p) of eq. (1), metres: min(d_s, max(0, |p1 - p| - R)), p1 = head, p2 = feet."""
    p = np.asarray(p, dtype=float)
    head = np.asarray(head, dtype=float)
    d_s = point_segment_distance(p, head, np.asarray(feet, dtype=float))
    d_head = np.maximum(0.0, np.linalg.norm(p - head, axis=-1) - radius)
    out = np.minimum(d_s, d_head)
    return float(out) if out.ndim == 0 else out


def visibility_cost(p, eye, gaze):
    """c_visib(h, p) of eq. (3) rescaled to [0, 1]: acos(g_hat . d_hat) / pi."""
    d = np.asarray(p, dtype=float) - np.asarray(eye, dtype=float)
    g = np.asarray(gaze, dtype=float)
    g = g / np.linalg.norm(g)
    n = np.linalg.norm(d, axis=-1)
    cos = (d @ g) / np.where(n > 0.0, n, 1.0)
    out = np.where(n > 0.0, np.arccos(np.clip(cos, -1.0, 1.0)) / np.pi, 0.0)
    return float(out) if out.ndim == 0 else out
