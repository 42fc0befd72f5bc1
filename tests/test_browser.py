"""Meshcat in a real browser (Debian chromium through Playwright) and the offline replay."""

import shutil

import pytest
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import Simulator

from attn_drake.diagrams.build import build_diagram
from attn_drake.sims.scenario import Scenario

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
ARGS = [
    "--no-sandbox",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-quic",
]
SCENE_PATHS = """() => {
  const out = [];
  const walk = (node, path) => {
    for (const [name, child] of Object.entries(node.children || {})) {
      out.push(path + "/" + name);
      walk(child, path + "/" + name);
    }
  };
  walk(viewer.scene_tree, "");
  return out;
}"""

pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def browser():
    if not shutil.which("chromium"):
        pytest.skip("Debian chromium is not installed (tests/run.sh installs it as root)")
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS, headless=True)
        yield browser
        browser.close()


@pytest.fixture(scope="module")
def meshcat_run():
    meshcat = Meshcat()
    diagram = build_diagram(Scenario(), meshcat=meshcat)
    simulator = Simulator(diagram)
    visualizer = diagram.GetSubsystemByName("visualizer")
    visualizer.StartRecording(set_transforms_while_recording=False)
    simulator.AdvanceTo(0.2)
    visualizer.StopRecording()
    visualizer.PublishRecording()
    return meshcat


def _scene_paths(page, must_contain: str, timeout_s: float = 20.0) -> list[str]:
    page.wait_for_function("() => typeof viewer !== 'undefined'", timeout=timeout_s * 1000)
    page.wait_for_function(
        f"() => ({SCENE_PATHS})().some(p => p.includes({must_contain!r}))",
        timeout=timeout_s * 1000,
    )
    return page.evaluate(SCENE_PATHS)


def test_live_page_shows_arm_and_table(browser, meshcat_run):
    page = browser.new_page()
    page.goto(meshcat_run.web_url())
    paths = _scene_paths(page, "lwr_link_7")
    assert any(p.endswith("/visualizer/lwr4/lwr_link_1") for p in paths), paths[:20]
    assert any(p.endswith("/visualizer/table") for p in paths)
    page.close()


def test_replay_loads_offline_without_requests(browser, meshcat_run, tmp_path):
    replay = tmp_path / "replay.html"
    replay.write_text(meshcat_run.StaticHtml())
    context = browser.new_context(offline=True)
    requests = []
    context.on("request", lambda r: requests.append(r.url))
    page = context.new_page()
    page.goto(replay.as_uri())
    paths = _scene_paths(page, "lwr_link_7")
    assert any(p.endswith("/visualizer/table") for p in paths)
    assert [u for u in requests if not u.startswith("file:") and not u.startswith("data:")] == []
    context.close()
