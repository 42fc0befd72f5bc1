"""Prebuild the costmap grids and plot them like the paper's Figures 2(a), 2(b) and 3(b).

`attn-drake costmaps build|plot` call `build_costmaps` and `plot_costmaps`.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from attn_drake.costmaps.grid import cache_dir
from attn_drake.costmaps.maps import CostmapParams, load_costmaps
from attn_drake.costmaps.reach import human_arm_points


def build_costmaps(out: Path | None = None, params: CostmapParams | None = None) -> dict:
    """Build (or load from the cache in `out`, default `cache_dir()`) all grids; print times."""
    directory = Path(out) if out is not None else cache_dir()
    t0 = time.perf_counter()
    maps = load_costmaps(params, directory)
    report = {
        "cache_dir": str(directory),
        "seconds": dict(maps.build_seconds),
        "shapes": {n: getattr(maps, n).values.shape for n in maps.build_seconds},
        "total_seconds": time.perf_counter() - t0,
    }
    for name, s in report["seconds"].items():
        print(f"{name:12s} {str(report['shapes'][name]):16s} {s:8.2f} s")
    print(f"total {report['total_seconds']:.2f} s, cache {directory}")
    return report


def _slice(ax, grid, axes: tuple[int, int], fixed: float, title: str, label: str, cmap: str):
    """Draw the grid's plane through coordinate `fixed` of the third axis."""
    i, j = axes
    k = 3 - i - j
    lo, h = grid.lower, grid.spacing
    n = grid.values.shape
    u = lo[i] + h * np.arange(n[i])
    v = lo[j] + h * np.arange(n[j])
    U, V = np.meshgrid(u, v, indexing="ij")
    p = np.zeros(U.shape + (3,))
    p[..., i], p[..., j], p[..., k] = U, V, fixed
    values = grid.lookup(p.reshape(-1, 3)).reshape(U.shape)
    mesh = ax.pcolormesh(U, V, values, cmap=cmap, shading="auto")
    ax.set_aspect("equal")
    ax.set_title(title)
    ax.set_xlabel("xyz"[i] + " (m)")
    ax.set_ylabel("xyz"[j] + " (m)")
    ax.figure.colorbar(mesh, ax=ax, label=label)


def plot_costmaps(out_dir: Path, params: CostmapParams | None = None) -> list[Path]:
    """PNG slices: distance (Fig. 2a), field of view (Fig. 2b), reachability (Fig. 3b), robot."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    maps = load_costmaps(params)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    shoulder = human_arm_points(np.zeros((1, 6)), maps.params.human)[0, 0]
    figures = [
        (
            "fig2a_distance.png",
            [
                (maps.distance, (0, 1), shoulder[2], "horizontal, shoulder height"),
                (maps.distance, (0, 2), 0.0, "vertical, through the body"),
            ],
            "c_dist (m)",
            "viridis",
        ),
        (
            "fig2b_visibility.png",
            [
                (maps.visibility, (0, 1), 0.0, "horizontal, eye height"),
                (maps.visibility, (0, 2), 0.0, "vertical, through the gaze"),
            ],
            "c_visib",
            "magma",
        ),
        (
            "fig3b_reachability.png",
            [
                (maps.human_reach, (0, 1), shoulder[2], "horizontal, shoulder height"),
                (maps.human_reach, (0, 2), shoulder[1], "vertical, through the right shoulder"),
            ],
            "c_reach (right arm)",
            "RdYlGn_r",
        ),
        (
            "robot_reachability.png",
            [
                (maps.robot_reach, (0, 1), 0.05, "horizontal, 5 cm above the table"),
                (maps.robot_reach, (0, 2), 0.0, "vertical, y = 0"),
            ],
            "c_reach (LWR)",
            "RdYlGn_r",
        ),
    ]
    paths = []
    for name, panels, label, cmap in figures:
        fig, axs = plt.subplots(1, 2, figsize=(11, 4.5))
        for ax, (grid, axes, fixed, title) in zip(axs, panels):
            _slice(ax, grid, axes, fixed, title, label, cmap)
        fig.tight_layout()
        path = out_dir / name
        fig.savefig(path, dpi=100)
        plt.close(fig)
        paths.append(path)
    return paths
