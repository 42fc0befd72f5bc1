"""Regular 3-D costmap grids in an agent's frame, trilinear lookup, and an on-disk cache.

Agent frames: human-centric maps use the pelvis origin with x = facing (yaw) and z up; the
visibility map uses the eye origin with x = gaze; robot-centric maps use the robot base frame.
Query points (world frame) are moved into the agent frame, then interpolated trilinearly.
Points outside the grid get the map's far value: a constant (reachability: 1) or, for maps
whose closed form is cheap (distance, visibility), the exact function in the agent frame.

Cache: `<ATTN_DRAKE_CACHE or ~/.cache/attn_drake>/<name>-<hash>.npz`, the hash taken over the
map name, a format version and the builder's parameters. A file whose stored key differs, whose
shape does not match the parameters or which cannot be read is rebuilt, never used.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

FORMAT_VERSION = 1


@dataclass(frozen=True)
class CostGrid:
    """Values (nx, ny, nz) sampled at lower + spacing * (i, j, k), agent frame.

    Lookups run in float32 on a per-cell table of the 8 corner values, in chunks that stay in
    the CPU cache (measured: ~4x the throughput of the direct 8-gather in float64).
    """

    name: str
    lower: np.ndarray
    spacing: float
    values: np.ndarray
    far_value: float = 1.0
    far_function: Callable[[np.ndarray], np.ndarray] | None = None

    def __post_init__(self) -> None:
        v = np.asarray(self.values, dtype=float)
        n = np.array(v.shape)
        if v.ndim != 3 or np.any(n < 2) or not self.spacing > 0:
            raise ValueError(f"CostGrid {self.name}: bad shape {v.shape} or spacing {self.spacing}")
        corners = [
            v[dx : n[0] - 1 + dx, dy : n[1] - 1 + dy, dz : n[2] - 1 + dz]
            for dx in (0, 1)
            for dy in (0, 1)
            for dz in (0, 1)
        ]
        cells = n - 1
        object.__setattr__(
            self, "_corners", np.stack(corners, -1).reshape(-1, 8).astype(np.float32)
        )
        object.__setattr__(self, "_cells", cells.astype(np.float32))
        object.__setattr__(self, "_cells_list", [int(c) for c in cells])
        object.__setattr__(self, "_lower_list", [float(v) for v in self.lower])
        object.__setattr__(self, "_strides", np.array([cells[1] * cells[2], cells[2], 1], np.int32))

    @property
    def upper(self) -> np.ndarray:
        return self.lower + self.spacing * (np.array(self.values.shape) - 1)

    def lookup(self, p: np.ndarray, chunk: int = 8192) -> np.ndarray:
        """Trilinear interpolation at agent-frame points p (N, 3); outside -> far value."""
        p = np.atleast_2d(np.asarray(p, dtype=float))
        if len(p) <= 8:  # per-cycle queries: plain floats beat ~25 numpy calls
            return np.array([self.lookup_point(x) for x in p.tolist()])
        out = np.empty(len(p))
        for s in range(0, len(p), chunk):
            out[s : s + chunk] = self._lookup_chunk(p[s : s + chunk])
        return out

    def lookup_point(self, x) -> float:
        """`lookup` of one agent-frame point (3 floats), in plain float math."""
        inv, (nx, ny, nz), (lx, ly, lz) = 1.0 / self.spacing, self._cells_list, self._lower_list
        u, v, w = (x[0] - lx) * inv, (x[1] - ly) * inv, (x[2] - lz) * inv
        if not (0.0 <= u <= nx and 0.0 <= v <= ny and 0.0 <= w <= nz):
            if self.far_function is None:
                return self.far_value
            return float(self.far_function(np.array([x]))[0])
        i, j, k = min(int(u), nx - 1), min(int(v), ny - 1), min(int(w), nz - 1)
        u, v, w = u - i, v - j, w - k
        c000, c001, c010, c011, c100, c101, c110, c111 = self._corners[
            (i * ny + j) * nz + k
        ].tolist()
        c00, c01 = c000 + (c100 - c000) * u, c001 + (c101 - c001) * u
        c10, c11 = c010 + (c110 - c010) * u, c011 + (c111 - c011) * u
        c0, c1 = c00 + (c10 - c00) * v, c01 + (c11 - c01) * v
        return c0 + (c1 - c0) * w

    def _lookup_chunk(self, p: np.ndarray) -> np.ndarray:
        u = ((p - self.lower) * (1.0 / self.spacing)).astype(np.float32)
        # Usually every point is inside: two reductions decide that; rows only when not.
        all_inside = u.min() >= 0.0 and bool(np.all(u.max(axis=0) <= self._cells))
        inside = None if all_inside else np.all((u >= 0.0) & (u <= self._cells), axis=1)
        np.clip(u, 0.0, self._cells - 1e-3, out=u)
        i = u.astype(np.int32)
        t = u - i
        sx, sy, _ = self._strides
        idx = i[:, 0] * sx + i[:, 1] * sy + i[:, 2]
        c = np.take(self._corners, idx, axis=0).reshape(-1, 2, 4)  # corner order (dx, dy, dz)
        c = (c[:, 0] + (c[:, 1] - c[:, 0]) * t[:, 0, None]).reshape(-1, 2, 2)
        c = c[:, 0] + (c[:, 1] - c[:, 0]) * t[:, 1, None]
        out = (c[:, 0] + (c[:, 1] - c[:, 0]) * t[:, 2]).astype(float)
        if inside is not None:
            if self.far_function is None:
                out[~inside] = self.far_value
            else:
                out[~inside] = self.far_function(p[~inside])
        return out

    def lookup_world(self, p_W: np.ndarray, R_WA: np.ndarray, p_WA: np.ndarray) -> np.ndarray:
        """Lookup at world points p_W (N, 3) for the agent frame pose (R_WA, p_WA)."""
        return self.lookup((np.atleast_2d(p_W) - p_WA) @ R_WA)


def grid_points(lower, upper, spacing: float) -> tuple[np.ndarray, tuple[int, int, int]]:
    """The sample points (N, 3), C order, and the grid shape for a box and spacing."""
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    n = np.floor((upper - lower) / spacing + 1e-9).astype(int) + 1
    axes = [lower[k] + spacing * np.arange(n[k]) for k in range(3)]
    mesh = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    return mesh.reshape(-1, 3), tuple(int(x) for x in n)


def cache_dir() -> Path:
    return Path(os.environ.get("ATTN_DRAKE_CACHE", Path.home() / ".cache" / "attn_drake"))


def cache_key(name: str, params: dict) -> str:
    text = json.dumps({"name": name, "version": FORMAT_VERSION, "params": params}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def cached_values(
    name: str,
    params: dict,
    lower,
    upper,
    spacing: float,
    fn: Callable[[np.ndarray], np.ndarray],
    directory: Path | None = None,
) -> tuple[np.ndarray, bool]:
    """The grid values of `fn` over the box, from the cache or built (and stored).

    `params` (JSON-able) must hold everything `fn` depends on. Returns (values, was_cached).
    """
    full = {**params, "lower": list(map(float, lower)), "upper": list(map(float, upper))}
    full["spacing"] = float(spacing)
    key = cache_key(name, full)
    path = (directory or cache_dir()) / f"{name}-{key}.npz"
    pts, shape = grid_points(lower, upper, spacing)
    try:
        with np.load(path, allow_pickle=False) as f:
            values, stored = f["values"], str(f["key"])
        if stored == key and values.shape == shape and np.all(np.isfinite(values)):
            return values, True
    except (OSError, ValueError, KeyError, EOFError):
        pass  # missing or unreadable: rebuild below
    values = np.asarray(fn(pts), dtype=float).reshape(shape)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.npz")
    np.savez(tmp, values=values, key=np.array(key))
    os.replace(tmp, path)
    return values, False
