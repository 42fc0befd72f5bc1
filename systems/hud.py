"""HUD: the attentional state as large text fixed on screen in Meshcat (the paper's Figure 15).

Meshcat has no text API, so the text is drawn into a PNG (PIL, in memory) and shown as the
texture of a quad: an in-memory OBJ + MTL + PNG `Mesh` set with `Meshcat.SetObject`. The quad
hangs under the browser camera (`HUD_PATH`: a child of the three.js camera object, whose node is
`.../rotated/<object>`; a child of `.../rotated` would stay behind when the camera orbits), at the
bottom of the view 10 cm in front of the lens, so it stays in view (and in front of the scene)
whatever the camera does. White text on near-black, emissive (`map_Ke`), so the scene's
lights do not grey it; about 22 px high in a 720 px high view (75° field of view).

Drawing costs a few milliseconds, so the periodic update redraws only when the text changed.
The browser loads a texture after the frame that showed its new quad and renders again only
on its next message (a black quad until then), so a new text goes into a hidden second quad
(`text0` / `text1`) that the first update `load_s` of wall time later shows (a loaded browser
can take more than one 0.1 s update to load it), and every other update `refresh`es the view
(also for a page that connected after the last draw). The wall clock only paces what the
browser is sent; the text and the recording follow simulated time. With
`only_when_watched`, it draws only while a browser is connected (`sims/run.py` calls `draw`
for the last text of a headless run). `start_recording` keeps every change of the lines with
its time, for the replay's HUD (`sims/replay.py`); like Meshcat's own recording, it lives
outside the context.

A `sink` (a plain callable, `Hud(sink=...)` or `set_sink`) gets (time, lines) at every update,
watched or not and without the texture pacing: the live page's HTML overlay
(`sims/live_page.py`) shows exactly the lines the quad shows, at simulated time. A callable and
not an output port: the page lives outside the diagram (a server thread), the lines the update
has made are handed on as they are (no second evaluation of the inputs, no runner polling the
context), and the diagram's ports stay as they are.
"""

from __future__ import annotations

import io
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from PIL import Image, ImageDraw, ImageFont
from pydrake.common import MemoryFile
from pydrake.common.value import AbstractValue
from pydrake.geometry import InMemoryMesh, Mesh, Meshcat, Rgba
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import LeafSystem

from attn_drake.assessment import Assessment, HumanAssessment
from attn_drake.behaviors import BehaviorStatus
from attn_drake.executive import ExecutiveState
from attn_drake.immutable import Immutable
from attn_drake.signals import SSM
from attn_drake.systems.views import cost_colors

HUD_PATH = "/Cameras/default/rotated/<object>/hud"  # a child of the camera: on screen
_MTL = "newmtl hud\nKa 0 0 0\nKd 0 0 0\nKe 1 1 1\nmap_Ke hud.png\nmap_Kd hud.png\n"
_FONT_PX, _LINE_PX, _MARGIN_PX, _WIDTH_PX, _COLUMN_PX = 28, 38, 14, 1180, 600
_TOP_ROWS = 5  # left: task, target, alpha, holding, S_p; right: released (header + 4)
_FOREGROUND, _BACKGROUND = (255, 255, 255), (16, 16, 16)
LEGEND = "CLOUDS", "cost 0 → 1  (show: Open Controls › costmaps)"
_BAR_PX = 240  # the legend's colour bar, after its label
_DISTANCE = 0.1  # m in front of the camera (its near plane is at 0.01 m)
_FOV_DEG = 75.0  # Meshcat's default perspective camera
_SCREEN_PX = 720  # a typical view height: text size is given for it
_TEXT_PX = 22  # on-screen glyph height in such a view
_BOTTOM = 0.02  # the quad's bottom edge above the view's, a fraction of the view's height


Columns = tuple[list[str], list[str], list[str]]  # the HUD's (left, right, bottom) lines
Sink = Callable[[float, Columns], None]  # gets (simulated time, lines) at every update


@dataclass(frozen=True)
class _Shown(Immutable):
    """Hud's state: the text drawn last, the quad that shows (0 or 1, see `buffer`) and the
    wall time (`time.monotonic`) the other quad got a newer text (None: nothing pending)."""

    text: str = ""
    front: int = 0
    sent: float | None = None


def _quad_obj(width: float, height: float) -> str:
    """A quad in the y-z plane facing +x, bottom edge centred on the origin, with UVs."""
    w = width / 2
    return (
        "mtllib hud.mtl\n"
        f"v 0 {-w} 0\nv 0 {w} 0\nv 0 {w} {height}\nv 0 {-w} {height}\n"
        "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 1 0 0\nusemtl hud\n"
        "f 1/1/1 2/2/1 3/3/1 4/4/1\n"
    )


def _font(size: int):
    try:
        return ImageFont.truetype("DejaVuSans.ttf", size)  # Debian's fonts-dejavu-core
    except OSError:
        return ImageFont.load_default(size=size)


def _number(value: float | None, unit: str = "") -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value:.2f}{unit}"


def hud_columns(
    task: ExecutiveState,
    statuses: Mapping[str, BehaviorStatus],
    alpha: float,
    holding: str | None,
    alpha_s: float | None = None,
    ssm: Sequence[float] | None = None,
    dt: float = 0.01,
    player: str | None = None,
    keys: str | None = None,
) -> Columns:
    """The HUD's (left, right, bottom) lines: task, step, target, α and α_s, what the robot
    holds, S_p and separation (`ssm` = the monitor's numbers, None: no monitor); released
    behaviours with their periods in cycles and ms (`dt` = one cycle, s); the player's own
    state and the key help (interactive)."""
    target = task.target
    if target is None:
        who = "-"
    else:
        where = target.object or target.place
        to = " ".join(p for p in (target.human, target.hand) if p)
        who = " → ".join(p for p in (where, to) if p) or "-"
    left = [
        f"TASK  {task.task}" + (f" · {task.step}" if task.step else ""),
        f"TARGET  {who}",
        f"α  {alpha:+.2f}     α_s  {'-' if alpha_s is None else f'{alpha_s:+.2f}'}",
        f"HOLDING  {holding or 'nothing'}",
    ]
    if ssm is not None:
        left.append(f"S_p  {_number(ssm[0], ' m')}     separation  {_number(ssm[1], ' m')}")
    released = [
        f"{name.upper()} {s.period} · {s.period * dt * 1000:.0f} ms"
        for name, s in statuses.items()
        if s.released
    ]
    right = ["RELEASED  (period: cycles · ms)"]
    right += ["    ".join(released[i : i + 2]) for i in range(0, len(released), 2)] or ["-"]
    bottom = [f"YOU  {player}"] if player is not None else []
    if keys:
        bottom.append(f"KEYS  {keys}")
    return left, right, bottom


def hud_text(*args, **kwargs) -> str:
    """`hud_columns` as one text: left, then right, then bottom lines."""
    return "\n".join(line for column in hud_columns(*args, **kwargs) for line in column)


def player_line(state: str, seen: HumanAssessment | None) -> str:
    """The player's line: the driver's own `state` and what the robot perceives of them."""
    if seen is None or not seen.tracked:
        return f"{state} · robot sees: not tracked"
    hand = seen.hand("right")
    held = f" · you hold {hand.holding}" if hand is not None and hand.holding else ""
    offer = "offer" if hand is not None and hand.offering else "no offer"
    return f"{state}{held} · robot sees: {offer}"


def camera_placement(rows: int) -> tuple[RigidTransform, float, float]:
    """(X_CH, width, height) of the quad in the camera frame (three.js: x right, y up, looking
    along -z): centred at the bottom of the view, `_DISTANCE` ahead, sized for `_TEXT_PX`."""
    image_h = rows * _LINE_PX + 2 * _MARGIN_PX
    view_h = 2.0 * _DISTANCE * math.tan(math.radians(_FOV_DEG) / 2)  # metres at that depth
    m_per_px = view_h / _SCREEN_PX * _TEXT_PX / _FONT_PX  # texture pixel -> metres
    height, width = image_h * m_per_px, _WIDTH_PX * m_per_px
    # quad +x (normal) -> camera +z, quad +y (width) -> camera +x, quad +z (up) -> camera +y
    R = RotationMatrix(np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]))
    return RigidTransform(R, [0.0, -view_h / 2 + _BOTTOM * view_h, -_DISTANCE]), width, height


def screen_cover(rows: int) -> float:
    """The fraction of the view's height, from its bottom edge, up to the quad's top: an
    overlay at least this high hides the quad (the live page's)."""
    view_h = 2.0 * _DISTANCE * math.tan(math.radians(_FOV_DEG) / 2)
    return _BOTTOM + camera_placement(rows)[2] / view_h


class Hud(LeafSystem):
    """Text quad in Meshcat: the executive's task, α and α_s, the released behaviours, the
    separation monitor's numbers and, in interactive mode, the player's own state.

    .. pydrake_system::

        name: Hud
        input_ports:
        - task
        - status_<behavior> (one per behaviour present)
        - alpha
        - assessment (optional, for "holding" and what the robot sees of the player)
        - progress (optional: the time scaling's τ, duration, α_s, done)
        - ssm_numbers (optional: the separation monitor's S_p, separation, limit, v₁)
        - player (optional, abstract str: the interactive driver's state)

    Under `path` (default `HUD_PATH`, fixed on screen), placed by `camera_placement`.
    ``dt``: one attentional cycle (for the periods in ms); ``player``: the interactive human's
    name and ``keys`` its key help (both shown at the bottom); ``only_when_watched``: redraw
    only while Meshcat has a connection (see the module); ``load_s``: the wall time a browser
    gets to load a new text's texture before its quad shows (the text changes at most that
    often on screen); ``sink``: gets (time, lines) at every update (see the module). ``cover``:
    the bottom fraction of the view the quad covers (`screen_cover`).
    """

    def __init__(
        self,
        meshcat: Meshcat,
        behavior_names: Sequence[str],
        path: str = HUD_PATH,
        period_s: float = 0.1,
        only_when_watched: bool = False,
        dt: float = 0.01,
        player: str | None = None,
        keys: str | None = None,
        load_s: float = 0.5,
        sink: Sink | None = None,
    ):
        super().__init__()
        self._load_s, self._sink = load_s, sink
        self._meshcat, self._path = meshcat, path
        self._only_when_watched = only_when_watched
        self._dt, self._player, self._keys = dt, player, keys
        self._rows = _TOP_ROWS + (player is not None) + bool(keys) + 1  # + the legend
        self._X_CH, width, height = camera_placement(self._rows)
        self.cover = screen_cover(self._rows)
        self._obj = MemoryFile(_quad_obj(width, height), ".obj", "hud.obj")
        self._font = _font(_FONT_PX)  # loading costs ~10 ms: once
        self._task = self.DeclareAbstractInputPort("task", AbstractValue.Make(ExecutiveState()))
        self._statuses = {
            name: self.DeclareAbstractInputPort(f"status_{name}", AbstractValue.Make(object()))
            for name in behavior_names
        }
        self._alpha = self.DeclareVectorInputPort("alpha", 1)
        self._assessment = self.DeclareAbstractInputPort(
            "assessment", AbstractValue.Make(Assessment())
        )
        self._progress = self.DeclareVectorInputPort("progress", 4)
        self._ssm = self.DeclareVectorInputPort("ssm_numbers", len(SSM))
        self._player_port = self.DeclareAbstractInputPort("player", AbstractValue.Make(""))
        self._shown = self.DeclareAbstractState(AbstractValue.Make(_Shown()))
        self._recording: list[tuple[float, Columns]] | None = None
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_s, 0.0, self._update)
        meshcat.SetTransform(path, self._X_CH)
        meshcat.SetProperty(self.buffer(1), "visible", False)

    def buffer(self, index: int) -> str:
        """The path of quad `index` (0 or 1): one shows, the other takes the next text."""
        return f"{self._path}/text{index}"

    def start_recording(self) -> list[tuple[float, Columns]]:
        """From now on, append (time, lines) to the returned list whenever the lines change
        (whether or not a browser watches); a new call starts a new list."""
        self._recording = []
        return self._recording

    def set_sink(self, sink: Sink | None) -> None:
        """From now on, call `sink(time, lines)` at every update (None: no sink)."""
        self._sink = sink

    def columns(self, context) -> Columns:
        """The (left, right, bottom) lines of the inputs now."""
        statuses = {n: p.Eval(context) for n, p in self._statuses.items() if p.HasValue(context)}
        alpha = self._alpha.Eval(context)[0] if self._alpha.HasValue(context) else 0.0
        a = self._assessment.Eval(context) if self._assessment.HasValue(context) else None
        alpha_s = self._progress.Eval(context)[2] if self._progress.HasValue(context) else None
        ssm = self._ssm.Eval(context) if self._ssm.HasValue(context) else None
        player = None
        if self._player is not None:
            state = self._player_port.Eval(context) if self._player_port.HasValue(context) else ""
            player = player_line(state or "-", a.human(self._player) if a else None)
        return hud_columns(
            self._task.Eval(context),
            statuses,
            alpha,
            a.holding if a else None,
            alpha_s=alpha_s,
            ssm=ssm,
            dt=self._dt,
            player=player,
            keys=self._keys,
        )

    def text(self, context) -> str:
        """The text of the inputs now (left, right, then bottom lines)."""
        return "\n".join(line for column in self.columns(context) for line in column)

    def draw(self, context) -> None:
        """Draw the text of the inputs now and show it (the last frame of a headless run)."""
        back = 1 - context.get_abstract_state(self._shown).get_value().front
        self._draw(self.columns(context), back)
        self._show(back)

    def _update(self, context, state) -> None:
        watched = not self._only_when_watched or self._meshcat.GetNumActiveConnections() > 0
        if not watched and self._recording is None and self._sink is None:
            return
        columns = self.columns(context)
        if self._sink is not None:
            self._sink(context.get_time(), columns)
        recording = self._recording
        if recording is not None and (not recording or recording[-1][1] != columns):
            recording.append((context.get_time(), columns))
        if not watched:
            return
        shown = context.get_abstract_state(self._shown).get_value()
        text, now = "\n".join(line for column in columns for line in column), time.monotonic()
        front, sent = shown.front, shown.sent
        if sent is not None and now - sent >= self._load_s:
            front, sent = 1 - front, None
            self._show(front)
        else:
            self.refresh()
        if sent is None and text != shown.text:
            self._draw(columns, 1 - front)
            shown, sent = _Shown(text), now
        state.get_mutable_abstract_state(self._shown).set_value(_Shown(shown.text, front, sent))

    def refresh(self) -> None:
        """Make the browser render again: a texture that loaded after its last frame shows."""
        self._meshcat.SetTransform(self._path, self._X_CH)

    def _show(self, index: int) -> None:
        self._meshcat.SetProperty(self.buffer(1 - index), "visible", False)
        self._meshcat.SetProperty(self.buffer(index), "visible", True)

    def image(self, columns) -> Image.Image:
        """The HUD picture of (left, right, bottom) lines, white on near-black, and the
        costmap colour legend."""
        left, right, bottom = columns
        size = (_WIDTH_PX, self._rows * _LINE_PX + 2 * _MARGIN_PX)
        image = Image.new("RGB", size, _BACKGROUND)
        draw = ImageDraw.Draw(image)
        for x, y0, lines in ((0, 0, left), (_COLUMN_PX, 0, right), (0, _TOP_ROWS, bottom)):
            for row, line in enumerate(lines):
                xy = (_MARGIN_PX + x, _MARGIN_PX + (y0 + row) * _LINE_PX)
                draw.text(xy, line, font=self._font, fill=_FOREGROUND)
        self._legend(draw, _MARGIN_PX + (self._rows - 1) * _LINE_PX)
        return image

    def _legend(self, draw: ImageDraw.ImageDraw, y: int) -> None:
        """The costmap clouds' colour scale (`cost_colors`, shared by every map) on row `y`."""
        label, scale = LEGEND
        draw.text((_MARGIN_PX, y), label, font=self._font, fill=_FOREGROUND)
        x0 = _MARGIN_PX + round(draw.textlength(label + "  ", font=self._font))
        colors = cost_colors(np.linspace(0.0, 1.0, _BAR_PX)).T
        for dx, color in enumerate(colors):
            draw.line(
                [(x0 + dx, y + 6), (x0 + dx, y + _FONT_PX)], fill=tuple(int(c) for c in color)
            )
        draw.text((x0 + _BAR_PX + 16, y), scale, font=self._font, fill=_FOREGROUND)

    def _draw(self, columns: Columns, index: int) -> None:
        png = io.BytesIO()
        self.image(columns).save(png, format="PNG", compress_level=1)
        supporting = {
            "hud.mtl": MemoryFile(_MTL, ".mtl", "hud.mtl"),
            "hud.png": MemoryFile(png.getvalue(), ".png", "hud.png"),
        }
        mesh = Mesh(InMemoryMesh(mesh_file=self._obj, supporting_files=supporting))
        self._meshcat.SetObject(self.buffer(index), mesh, Rgba(1, 1, 1, 1))
