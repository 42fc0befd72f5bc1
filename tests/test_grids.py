"""Costmap grids: interpolation error, far values, frames, and the on-disk cache."""

import numpy as np
import pytest

from attn_drake.costmaps.exact import distance_cost
from attn_drake.costmaps.grid import CostGrid, cached_values, grid_points
from attn_drake.costmaps.maps import CostmapParams, eye_visibility, load_costmaps
from attn_drake.costmaps.reach import HumanReachParams, human_reachability

HEAD, FEET = np.array([0.0, 0.0, 0.7]), np.array([0.0, 0.0, -0.95])


def dist(p):
    return distance_cost(p, HEAD, FEET)


def test_grid_matches_exact_within_interpolation_error(tmp_path):
    h = 0.05
    lo, hi = np.array([-1.0, -1.0, -1.0]), np.array([1.0, 1.0, 1.0])
    values, cached = cached_values("d", {}, lo, hi, h, dist, tmp_path)
    assert not cached
    grid = CostGrid("d", lo, h, values, far_function=dist)
    pts, _ = grid_points(lo, hi, h)
    np.testing.assert_allclose(grid.lookup(pts), dist(pts), atol=1e-3)  # exact at samples
    q = np.random.default_rng(1).uniform(-1.0, 1.0, (5000, 3))
    # A 1-Lipschitz function interpolated trilinearly errs by at most half a cell diagonal.
    assert np.max(np.abs(grid.lookup(q) - dist(q))) <= np.sqrt(3) * h / 2
    outside = np.array([[3.0, 0.0, 0.0], [0.0, 0.0, 4.0]])
    np.testing.assert_allclose(grid.lookup(outside), dist(outside))  # far: exact


def test_linear_function_is_reproduced_and_world_frame(tmp_path):
    lo = np.zeros(3)
    values, _ = cached_values(
        "lin", {}, lo, [1, 1, 1], 0.25, lambda p: p @ [1.0, 2.0, 3.0], tmp_path
    )
    grid = CostGrid("lin", lo, 0.25, values, far_value=1.0)
    assert grid.lookup([[0.3, 0.6, 0.1]])[0] == pytest.approx(0.3 + 1.2 + 0.3, abs=1e-5)
    assert grid.lookup([[1.5, 0.5, 0.5]])[0] == 1.0  # outside: far constant
    # Agent frame turned 90 deg about z and moved to (5, 0, 0): world (5, 0.3, 0) is agent x 0.3.
    R = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    v = grid.lookup_world(np.array([[5.0, 0.3, 0.0]]), R, np.array([5.0, 0.0, 0.0]))
    assert v[0] == pytest.approx(0.3, abs=1e-5)


def test_corrupt_and_stale_cache_rebuilt(tmp_path):
    calls = []

    def fn(p):
        calls.append(len(p))
        return p[:, 0]

    args = ([0, 0, 0], [1, 1, 1], 0.5, fn, tmp_path)
    v1, c1 = cached_values("m", {"a": 1}, *args)
    v2, c2 = cached_values("m", {"a": 1}, *args)
    assert (c1, c2, len(calls)) == (False, True, 1)
    (path,) = tmp_path.glob("m-*.npz")
    path.write_bytes(b"not a zip file")
    v3, c3 = cached_values("m", {"a": 1}, *args)
    assert not c3 and len(calls) == 2
    np.testing.assert_array_equal(v3, v1)
    _, c4 = cached_values("m", {"a": 2}, *args)  # parameters changed: a new build
    assert not c4 and len(calls) == 3


def test_human_reach_grid_matches_gik(tmp_path):
    params = CostmapParams(
        spacing=0.1,
        human_box=[0.0, -0.5, 0.0, 0.6, 0.1, 0.6],
        robot_box=[0.2, -0.2, -0.1, 0.6, 0.2, 0.3],
        distance_box=[-1, -1, -1, 1, 1, 1],
        visibility_box=[-1, -1, -1, 1, 1, 1],
        human=HumanReachParams(iterations=30),
    )
    maps = load_costmaps(params, tmp_path)
    # At the grid's sample points the lookup returns the GIK cost itself.
    pts = np.array([[0.3, -0.2, 0.3], [0.4, -0.3, 0.4]])
    exact = human_reachability(pts, params.human)
    np.testing.assert_allclose(maps.human_reach_cost(pts, "right", 1.75), exact, atol=1e-4)
    # The left arm mirrors the right; a human 10% taller scales the points.
    np.testing.assert_allclose(maps.human_reach_cost(pts * [1, -1, 1], "left", 1.75), exact, 1e-4)
    np.testing.assert_allclose(maps.human_reach_cost(pts * 1.1, "right", 1.925), exact, 1e-4)
    assert maps.human_reach_cost(np.array([[3.0, 0.0, 0.0]]), "right", 1.75)[0] == 1.0
    assert maps.robot_reach.lookup([[3.0, 0.0, 0.0]])[0] == 1.0
    assert maps.visibility.lookup([[0.0, 5.0, 0.0]])[0] == pytest.approx(0.5)  # far: exact
    assert eye_visibility(np.array([[1.0, 0.0, 0.0]]))[0] == 0.0
    again = load_costmaps(params, tmp_path)
    np.testing.assert_array_equal(again.human_reach.values, maps.human_reach.values)


def test_params_validate():
    with pytest.raises(ValueError, match="spacing"):
        CostmapParams(spacing=0.0).validate()
    with pytest.raises(ValueError, match="human_box"):
        CostmapParams(human_box=[0, 0, 0, 0, 0, 0]).validate()
    with pytest.raises(ValueError, match="tolerance"):
        HumanReachParams(tolerance=-1.0).validate()


def test_cli_build_report_and_plots(tmp_path, monkeypatch):
    from attn_drake.sims.costmaps_cli import build_costmaps, plot_costmaps

    monkeypatch.setenv("ATTN_DRAKE_CACHE", str(tmp_path / "cache"))
    params = CostmapParams(
        spacing=0.25,
        human_box=[0.0, -0.5, 0.0, 0.5, 0.0, 0.5],
        robot_box=[0.0, -0.5, 0.0, 0.5, 0.5, 0.5],
        human=HumanReachParams(iterations=5),
    )
    report = build_costmaps(None, params)
    assert report["cache_dir"] == str(tmp_path / "cache")
    # (0.5 / 0.25 + 1) samples per axis; distance box 4 x 4 x 2.2 m -> 17 x 17 x 9.
    assert report["shapes"]["human_reach"] == (3, 3, 3)
    assert report["shapes"]["distance"] == (17, 17, 9)
    assert len(list((tmp_path / "cache").glob("*.npz"))) == 4
    paths = plot_costmaps(tmp_path / "png", params)
    assert [p.name for p in paths] == [
        "fig2a_distance.png",
        "fig2b_visibility.png",
        "fig3b_reachability.png",
        "robot_reachability.png",
    ]
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in paths)
