"""The HUD: its text for fixed inputs, the drawing (size, contrast) and when it redraws."""

import math

import numpy as np
import pytest
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import Simulator

from attn_drake.assessment import Assessment, HandAssessment, HumanAssessment
from attn_drake.behaviors import BehaviorStatus
from attn_drake.diagrams.build import build_diagram
from attn_drake.executive import ExecutiveState, Target
from attn_drake.sims.scenario import load_scenario
from attn_drake.systems.hud import (
    _FONT_PX,
    _FOV_DEG,
    _LINE_PX,
    _MARGIN_PX,
    _SCREEN_PX,
    HUD_PATH,
    Hud,
    camera_placement,
    hud_columns,
    hud_text,
)
from attn_drake.systems.human_drivers import KEY_HELP
from attn_drake.systems.views import cost_colors

GIVE_TASK = ExecutiveState(task="GIVE", step="reach", target=Target("alice", "right", "cube"))
STATUSES = {
    "give": BehaviorStatus("give", period=4, released=True),
    "track": BehaviorStatus("track", period=2, released=True),
    "avoid": BehaviorStatus("avoid", period=1, released=True),
    "pick": BehaviorStatus("pick", period=9, released=False),
}


def test_hud_columns_for_a_give():
    left, right, bottom = hud_columns(
        GIVE_TASK, STATUSES, 0.62, "cube", alpha_s=0.551, ssm=[0.853, 1.204, 1.0, 0.3]
    )
    assert left == [
        "TASK  GIVE · reach",
        "TARGET  cube → alice right",
        "α  +0.62     α_s  +0.55",
        "HOLDING  cube",
        "S_p  0.85 m     separation  1.20 m",
    ]
    assert right == [
        "RELEASED  (period: cycles · ms)",
        "GIVE 4 · 40 ms    TRACK 2 · 20 ms",
        "AVOID 1 · 10 ms",
    ]
    assert bottom == []


def test_hud_without_monitor_nobody_and_nothing_released():
    left, right, _ = hud_columns(ExecutiveState(), {}, 0.0, None, ssm=None)
    assert left == ["TASK  IDLE", "TARGET  -", "α  +0.00     α_s  -", "HOLDING  nothing"]
    assert right[1:] == ["-"]
    left, _, _ = hud_columns(ExecutiveState(), {}, 0.0, None, ssm=[math.nan] * 4)
    assert left[-1] == "S_p  -     separation  -"  # no human in the poster
    # periods in ms follow the cycle: 5 cycles of 20 ms
    status = {"pick": BehaviorStatus("pick", period=5, released=True)}
    assert hud_columns(ExecutiveState(), status, 0.0, None, dt=0.02)[1][1] == "PICK 5 · 100 ms"


def _fixed_hud(player=None, keys=None, meshcat=None, **kwargs):
    meshcat = meshcat or Meshcat()
    hud = Hud(meshcat, list(STATUSES), period_s=0.1, player=player, keys=keys, **kwargs)
    context = hud.CreateDefaultContext()
    hud.GetInputPort("task").FixValue(context, GIVE_TASK)
    for name, status in STATUSES.items():
        hud.GetInputPort(f"status_{name}").FixValue(context, status)
    hud.GetInputPort("alpha").FixValue(context, [0.5])
    hud.GetInputPort("progress").FixValue(context, [1.0, 4.0, 0.25, 0.0])
    hud.GetInputPort("ssm_numbers").FixValue(context, [0.9, 1.5, 1.0, 0.2, 0.0])
    hand = HandAssessment("right", holding="cube", offering=True)
    you = HumanAssessment("you", tracked=True, hands=(HandAssessment("left"), hand))
    hud.GetInputPort("assessment").FixValue(context, Assessment(humans=(you,), holding=None))
    hud.GetInputPort("player").FixValue(context, "hand out (ask) · gaze: robot")
    return meshcat, hud, context


def test_hud_system_text_has_every_field():
    _, hud, context = _fixed_hud(player="you", keys=KEY_HELP)
    text = hud.text(context).splitlines()
    assert "α  +0.50     α_s  +0.25" in text
    assert "S_p  0.90 m     separation  1.50 m" in text
    assert "GIVE 4 · 40 ms    TRACK 2 · 20 ms" in text
    assert "YOU  hand out (ask) · gaze: robot · you hold cube · robot sees: offer" in text
    assert f"KEYS  {KEY_HELP}" in text
    assert (
        text
        == hud_text(
            GIVE_TASK,
            STATUSES,
            0.5,
            None,
            alpha_s=0.25,
            ssm=[0.9, 1.5, 1.0, 0.2],
            player="hand out (ask) · gaze: robot · you hold cube · robot sees: offer",
            keys=KEY_HELP,
        ).splitlines()
    )


def test_hud_image_is_large_white_on_near_black_and_fits_the_view():
    _, hud, context = _fixed_hud(player="you", keys=KEY_HELP)
    image = np.asarray(hud.image(hud.columns(context)))
    assert image.max() == 255 and np.median(image) <= 20  # white text on near-black
    X_CH, width, height = camera_placement(8)  # 5 top rows, you, keys, the legend
    view_h = 2 * abs(X_CH.translation()[2]) * math.tan(math.radians(_FOV_DEG) / 2)
    screen_per_texture = height / image.shape[0] / (view_h / _SCREEN_PX)
    assert _FONT_PX * screen_per_texture >= 20  # font size in px of a 720 px high view
    assert height < 0.4 * view_h and width < 1.33 * view_h  # fits a 4:3 view, bottom band
    assert (image[:, -8:] < 128).all()  # no line runs off the right edge
    # the last row: the costmap legend, green (cost 0) to red (cost 1) as the clouds
    bar = image[-_MARGIN_PX - _LINE_PX // 2]
    coloured = bar[(bar.max(axis=1) > 200) & (np.ptp(bar, axis=1) > 150)]
    assert len(coloured) >= 200
    assert coloured[0].tolist() == cost_colors(np.array([0.0]))[:, 0].tolist()
    assert coloured[-1].tolist() == cost_colors(np.array([1.0]))[:, 0].tolist()


class _Calls:
    """A Meshcat stand-in that records what the HUD sends (nobody watching)."""

    def __init__(self):
        self.calls = []

    def SetTransform(self, path, X):
        self.calls.append(("transform", path))

    def SetProperty(self, path, name, value, *time):
        self.calls.append((name, path, value))

    def SetObject(self, path, *args, **kwargs):
        self.calls.append(("object", path))

    def GetNumActiveConnections(self):
        return 0


def _drawn(meshcat) -> list[str]:
    return [call[1] for call in meshcat.calls if call[0] == "object"]


def test_hud_hangs_under_the_camera_and_redraws_only_on_change():
    meshcat, hud, context = _fixed_hud(meshcat=_Calls(), load_s=0.0)
    assert ("transform", HUD_PATH) in meshcat.calls and HUD_PATH.startswith("/Cameras/default/")
    simulator = Simulator(hud, context)
    simulator.AdvanceTo(0.55)  # six updates, the same text: drawn once, into quad 1
    assert _drawn(meshcat) == [hud.buffer(1)]
    hud.GetInputPort("alpha").FixValue(simulator.get_context(), [0.3])
    simulator.AdvanceTo(0.65)
    assert _drawn(meshcat) == [hud.buffer(1), hud.buffer(0)]  # into the hidden quad
    assert "α  +0.30" in simulator.get_context().get_abstract_state(0).get_value().text


def test_hud_shows_a_new_text_one_update_after_drawing_it_and_refreshes_otherwise():
    # A texture loads after the frame that shows its quad: a black quad in a browser that
    # renders only on messages. So a new text goes into the hidden quad, shown next update.
    meshcat = _Calls()
    hud = Hud(meshcat, [], period_s=0.1, load_s=0.0)
    context = hud.CreateDefaultContext()
    hud.GetInputPort("task").FixValue(context, GIVE_TASK)
    hud.GetInputPort("alpha").FixValue(context, [0.5])
    q0, q1 = hud.buffer(0), hud.buffer(1)
    simulator = Simulator(hud, context)
    updates = []

    def advance(t):
        meshcat.calls.clear()
        simulator.AdvanceTo(t)
        updates.append(list(meshcat.calls))

    advance(0.05)
    hud.GetInputPort("alpha").FixValue(simulator.get_mutable_context(), [0.2])
    advance(0.15)
    advance(0.25)
    advance(0.35)
    assert updates == [
        [("transform", HUD_PATH), ("object", q1)],  # drawn, hidden
        [("visible", q0, False), ("visible", q1, True), ("object", q0)],  # shown; next drawn
        [("visible", q1, False), ("visible", q0, True)],
        [("transform", HUD_PATH)],  # a refresh: the browser renders the loaded texture
    ]


def test_hud_gives_the_browser_load_s_of_wall_time_before_showing_a_new_text(monkeypatch):
    from attn_drake.systems import hud as hud_module

    clock = iter([0.0, 0.5, 1.0, 1.1])  # the wall time at each update
    monkeypatch.setattr(hud_module.time, "monotonic", lambda: next(clock))
    meshcat = _Calls()
    hud = Hud(meshcat, [], period_s=0.1, load_s=1.0)
    context = hud.CreateDefaultContext()
    hud.GetInputPort("task").FixValue(context, GIVE_TASK)
    hud.GetInputPort("alpha").FixValue(context, [0.5])
    simulator = Simulator(hud, context)
    simulator.AdvanceTo(0.05)
    hud.GetInputPort("alpha").FixValue(simulator.get_mutable_context(), [0.2])
    meshcat.calls.clear()
    simulator.AdvanceTo(0.25)  # 0.5 s: still loading, the new text waits; 1.0 s: shown
    q0, q1 = hud.buffer(0), hud.buffer(1)
    assert meshcat.calls == [
        ("transform", HUD_PATH),
        ("visible", q0, False),
        ("visible", q1, True),
        ("object", q0),  # now the waiting text
    ]


def test_hud_records_each_change_with_its_time_unwatched():
    meshcat, hud, context = _fixed_hud(only_when_watched=True, meshcat=_Calls())
    states = hud.start_recording()
    simulator = Simulator(hud, context)
    simulator.AdvanceTo(0.25)
    hud.GetInputPort("alpha").FixValue(simulator.get_mutable_context(), [0.3])
    simulator.AdvanceTo(0.45)
    assert [t for t, _ in states] == pytest.approx([0.0, 0.3])
    assert "α  +0.50     α_s  +0.25" in states[0][1][0]
    assert "α  +0.30     α_s  +0.25" in states[1][1][0]
    assert _drawn(meshcat) == []


def test_hud_only_when_watched_draws_on_request():
    meshcat, hud, context = _fixed_hud(only_when_watched=True, meshcat=_Calls())
    Simulator(hud, context).AdvanceTo(0.55)  # nobody connected: nothing drawn
    assert _drawn(meshcat) == []
    meshcat.calls.clear()
    hud.draw(context)  # the last frame of a headless recording: drawn and shown
    assert meshcat.calls[-3:] == [
        ("object", hud.buffer(1)),
        ("visible", hud.buffer(0), False),
        ("visible", hud.buffer(1), True),
    ]


def test_diagram_feeds_the_hud_alpha_s_the_monitor_and_the_player():
    _, scenario = load_scenario("interactive", [])
    meshcat = Meshcat()
    diagram = build_diagram(scenario, meshcat)
    context = diagram.CreateDefaultContext()
    hud = diagram.GetSubsystemByName("hud")
    text = hud.text(hud.GetMyContextFromRoot(context))
    assert "α_s  +0.00" in text and "S_p  " in text and "separation" in text
    assert "YOU  hand down · gaze: robot" in text and "KEYS  H hand out" in text


def _get(url: str) -> tuple[str, str]:
    import urllib.request

    with urllib.request.urlopen(url, timeout=10) as response:
        return response.headers["Content-Type"], response.read().decode()


def test_live_page_serves_the_lines_the_hud_sink_received_and_the_overlay_page():
    import json

    from attn_drake.sims.live_page import FRAME_ID, HUD_ID, start_live_page

    meshcat = Meshcat()
    page = start_live_page(meshcat, replay="out/x/replay.html")
    try:
        received = []
        _, hud, context = _fixed_hud(
            meshcat=meshcat, sink=lambda t, lines: (received.append(t), page.update(t, lines))
        )
        page.cover = hud.cover
        Simulator(hud, context).AdvanceTo(0.25)  # updates at 0, 0.1, 0.2
        assert received == pytest.approx([0.0, 0.1, 0.2])
        kind, body = _get(page.url + "/hud.json")
        state = json.loads(body)
        assert kind.startswith("application/json")
        assert state["lines"] == [list(c) for c in hud.columns(context)]  # the quad's lines
        assert state["time"] == pytest.approx(0.2) and state["over"] is False
        assert state["replay"] == "out/x/replay.html" and 0.2 < state["cover"] < 0.5
        kind, body = _get(page.url + "/")
        assert kind.startswith("text/html")
        assert f'<div id="{HUD_ID}"' in body
        assert f'<iframe id="{FRAME_ID}" src="{meshcat.web_url()}"' in body
        assert "http" not in body.replace(meshcat.web_url(), "")  # no other address (no CDN)
        page.finish(0.3, hud.columns(context), "done")
        assert json.loads(_get(page.url + "/hud.json")[1])["over"] is True
    finally:
        page.close()
    assert int(page.url.rsplit(":", 1)[1]) > meshcat.port()  # near Meshcat's, after it


def test_live_page_without_a_free_port_is_a_one_line_error():
    import socket

    from attn_drake.sims.live_page import LivePageError, start_live_page

    meshcat = Meshcat()
    taken = socket.socket()
    try:  # the page's one port to try, taken (already, by another process, is as good)
        taken.bind(("", meshcat.port() + 1))
        taken.listen()
    except OSError:
        pass
    try:
        with pytest.raises(LivePageError, match=r"^no free port from \d+ to \d+ \(.*\)$"):
            start_live_page(meshcat, tries=1)
    finally:
        taken.close()


def test_hud_cover_is_above_the_quads_top_edge():
    from attn_drake.systems.hud import screen_cover

    X_CH, _, height = camera_placement(6)
    view_h = 2 * abs(X_CH.translation()[2]) * math.tan(math.radians(_FOV_DEG) / 2)
    top = X_CH.translation()[1] + height + view_h / 2  # from the view's bottom edge
    assert screen_cover(6) == pytest.approx(top / view_h)
    assert screen_cover(8) > screen_cover(6)


def test_run_without_a_live_page_port_prints_one_error_line_and_the_plain_view(
    monkeypatch, capsys, tmp_path
):
    from attn_drake.sims import run
    from attn_drake.sims.live_page import LivePageError

    def no_port(*args, **kwargs):
        raise LivePageError("no free port from 7001 to 7100 ([Errno 98] Address already in use)")

    monkeypatch.setattr(run, "start_live_page", no_port)
    meshcat = Meshcat()
    assert run._live_view(meshcat, tmp_path) is None  # the run goes on, plain Meshcat
    out, err = capsys.readouterr()
    assert err.count("\n") == 1 and err.startswith("attn-drake: error: the live view page")
    assert f"live view (plain Meshcat, no overlay) at {meshcat.web_url()}" in out
