"""HUD: the attentional state as text in Meshcat (like the paper's Figure 15).

Meshcat has no text API, so the text is drawn into a PNG (PIL, in memory) and shown as the
texture of a quad: an in-memory OBJ + MTL + PNG `Mesh` set with `Meshcat.SetObject`. Drawing
costs a few milliseconds, so the periodic update redraws only when the text changed; the last
drawn text is the system's state. (The browser loads the texture asynchronously and shows it at
its next render, which any scene update triggers.)

With `only_when_watched`, it also draws only while a browser is connected: a recording keeps
the scene's objects as they are at its end (only transforms are animated), so a headless run
needs the last text alone, which `draw` puts up (`sims/run.py` calls it before writing the
replay). Connecting later shows the text from the next change on.
"""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence

from PIL import Image, ImageDraw, ImageFont
from pydrake.common import MemoryFile
from pydrake.common.value import AbstractValue
from pydrake.geometry import InMemoryMesh, Mesh, Meshcat, Rgba
from pydrake.math import RigidTransform
from pydrake.systems.framework import LeafSystem

from attn_drake.assessment import Assessment
from attn_drake.behaviors import BehaviorStatus
from attn_drake.executive import ExecutiveState

_MTL = "newmtl hud\nKa 1 1 1\nKd 1 1 1\nmap_Kd hud.png\n"
_PIXELS = (512, 256)  # grayscale: a redraw (text, PNG, SetObject) costs ~4 ms CPU


def _quad_obj(width: float, height: float) -> str:
    """A quad in the y-z plane facing +x, bottom edge centred on the origin, with UVs."""
    w = width / 2
    return (
        "mtllib hud.mtl\n"
        f"v 0 {-w} 0\nv 0 {w} 0\nv 0 {w} {height}\nv 0 {-w} {height}\n"
        "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 1 0 0\nusemtl hud\n"
        "f 1/1/1 2/2/1 3/3/1 4/4/1\n"
    )


def hud_text(
    task: ExecutiveState,
    statuses: Mapping[str, BehaviorStatus],
    alpha: float,
    holding: str | None,
) -> str:
    """The HUD lines: task and target, alpha, holding, released behaviours with their periods
    (three to a line)."""
    target = task.target
    if target is None:
        who = "-"
    else:
        parts = (target.object or target.place, target.human, target.hand)
        who = " ".join(p for p in parts if p)
    step = f" ({task.step})" if task.step else ""
    held = holding or "nothing"
    released = [f"{name.upper()} {s.period}" for name, s in statuses.items() if s.released]
    rows = ["  ".join(released[i : i + 3]) for i in range(0, len(released), 3)] or ["-"]
    return "\n".join(
        [f"task  {task.task}{step}", f"target  {who}", f"alpha  {alpha:+.2f}   holding  {held}"]
        + [f"released  {rows[0]}"]
        + [f"  {row}" for row in rows[1:]]
    )


class Hud(LeafSystem):
    """Text quad in Meshcat showing the executive's task, alpha and the released behaviours.

    .. pydrake_system::

        name: Hud
        input_ports:
        - task
        - status_<behavior> (one per behaviour present)
        - alpha
        - assessment (optional, for "holding")

    The quad (``width`` x ``height`` metres, facing +x) is placed at ``X_WH`` under ``path``;
    ``only_when_watched``: redraw only while Meshcat has a connection (see the module).
    """

    def __init__(
        self,
        meshcat: Meshcat,
        behavior_names: Sequence[str],
        path: str = "/hud",
        X_WH: RigidTransform | None = None,
        width: float = 1.0,
        height: float = 0.5,
        period_s: float = 0.1,
        only_when_watched: bool = False,
    ):
        super().__init__()
        self._meshcat, self._path = meshcat, path
        self._only_when_watched = only_when_watched
        self._obj = MemoryFile(_quad_obj(width, height), ".obj", "hud.obj")
        self._font = ImageFont.load_default(size=22)  # loading costs ~10 ms: once
        self._task = self.DeclareAbstractInputPort("task", AbstractValue.Make(ExecutiveState()))
        self._statuses = {
            name: self.DeclareAbstractInputPort(f"status_{name}", AbstractValue.Make(object()))
            for name in behavior_names
        }
        self._alpha = self.DeclareVectorInputPort("alpha", 1)
        self._assessment = self.DeclareAbstractInputPort(
            "assessment", AbstractValue.Make(Assessment())
        )
        self._text = self.DeclareAbstractState(AbstractValue.Make(""))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_s, 0.0, self._update)
        meshcat.SetTransform(path, X_WH or RigidTransform([-0.8, 0.0, 1.3]))

    def text(self, context) -> str:
        """The text of the inputs now."""
        statuses = {n: p.Eval(context) for n, p in self._statuses.items() if p.HasValue(context)}
        alpha = self._alpha.Eval(context)[0] if self._alpha.HasValue(context) else 0.0
        holding = (
            self._assessment.Eval(context).holding if self._assessment.HasValue(context) else None
        )
        return hud_text(self._task.Eval(context), statuses, alpha, holding)

    def draw(self, context) -> None:
        """Draw the text of the inputs now (e.g. the last frame of a headless recording)."""
        self._draw(self.text(context))

    def _update(self, context, state) -> None:
        if self._only_when_watched and not self._meshcat.GetNumActiveConnections():
            return
        text = self.text(context)
        if text == context.get_abstract_state(self._text).get_value():
            return
        self._draw(text)
        state.get_mutable_abstract_state(self._text).set_value(text)

    def _draw(self, text: str) -> None:
        image = Image.new("L", _PIXELS, 240)
        ImageDraw.Draw(image).multiline_text((12, 10), text, font=self._font, fill=20, spacing=8)
        png = io.BytesIO()
        image.save(png, format="PNG", compress_level=1)
        supporting = {
            "hud.mtl": MemoryFile(_MTL, ".mtl", "hud.mtl"),
            "hud.png": MemoryFile(png.getvalue(), ".png", "hud.png"),
        }
        mesh = Mesh(InMemoryMesh(mesh_file=self._obj, supporting_files=supporting))
        self._meshcat.SetObject(f"{self._path}/text", mesh, Rgba(1, 1, 1, 1))
