"""A human's body in SceneGraph: capsules and spheres posed from its `HumanState`, and the
collision filters that keep the plant from meeting geometry it does not know."""

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import (
    Capsule,
    CollisionFilterDeclaration,
    FramePoseVector,
    GeometryFrame,
    GeometryInstance,
    GeometrySet,
    MakePhongIllustrationProperties,
    ProximityProperties,
    Sphere,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import LeafSystem

from attn_drake.geometry import HUMAN_CAPSULES, HUMAN_RADIUS_FRACTIONS, HUMAN_SPHERES
from attn_drake.human import HumanState

SKIN_RGBA = (0.87, 0.70, 0.58, 1.0)
TROUSERS_RGBA = (0.25, 0.25, 0.3, 1.0)


# Radii as fractions of H: the capsules the spatial reasoning measures distances to.
_RADII = HUMAN_RADIUS_FRACTIONS


def _segments(state: HumanState) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """End points a, b (7, 3) of the `HUMAN_CAPSULES` and centres (3, 3) of the `HUMAN_SPHERES`."""
    h = state.height
    px, py, pz = state.pelvis.tolist()
    dx, dy = -0.05 * h * math.sin(state.yaw), 0.05 * h * math.cos(state.yaw)  # to the left hip
    sl, sr = state.shoulders["left"].tolist(), state.shoulders["right"].tolist()
    el, er = state.elbows["left"].tolist(), state.elbows["right"].tolist()
    wl, wr = state.wrists["left"].tolist(), state.wrists["right"].tolist()
    foot = 0.04 * h
    neck = (0.5 * (sl[0] + sr[0]), 0.5 * (sl[1] + sr[1]), 0.5 * (sl[2] + sr[2]))
    left_hip, right_hip = (px + dx, py + dy), (px - dx, py - dy)
    points = np.array(
        [
            (px, py, pz),
            (*left_hip, pz),
            (*right_hip, pz),
            sl,
            sr,
            el,
            er,
            neck,
            (*left_hip, foot),
            (*right_hip, foot),
            el,
            er,
            wl,
            wr,
            state.head.tolist(),
            state.hands["left"].tolist(),
            state.hands["right"].tolist(),
        ]
    )
    return points[:7], points[7:14], points[14:]


class PoseMemo:
    """The frame poses of the last state object of each human (by name), shared by the
    `HumanGeometry`s of one diagram: a still human's driver keeps its state object, so its
    poses (a pure function of that immutable state) are computed once, not every cycle."""

    def __init__(self):
        self._last: dict = {}  # human name -> (HumanState, FramePoseVector)

    def poses(self, state: HumanState, calc) -> FramePoseVector:
        """`calc(state)`, or the poses computed for this very `state` object last time."""
        last = self._last.get(state.name)
        if last is None or last[0] is not state:
            self._last[state.name] = last = (state, calc(state))
        return last[1]


class HumanGeometry(LeafSystem):
    """Capsules and spheres of one human in SceneGraph, posed from `human_state`.

    Registers a geometry source `human_<name>` with one frame `<name>/<segment>` per segment
    (trunk, head, left/right_leg, _upper_arm, _forearm, _hand; Meshcat path
    `/drake/<visualizer prefix>/<name>/<segment>`), each with illustration (skin, shirt,
    trousers) and proximity roles. Capsule lengths are those of the initial state. The poses
    are a direct function of the input (a driver's state output, which never depends on
    SceneGraph), so no algebraic loop can form; they depend on the input only, so SceneGraph's
    several reads per cycle (plant step, visualizer) compute them once.

    .. pydrake_system::

        name: HumanGeometry
        input_ports:
        - human_state
        output_ports:
        - geometry_pose
    """

    def __init__(
        self,
        scene_graph,
        initial: HumanState,
        shirt_rgba=(0.2, 0.35, 0.7, 1.0),
        memo: PoseMemo | None = None,
    ):
        """`memo`: the diagram's `PoseMemo` (default: one of its own)."""
        super().__init__()
        self._memo = memo or PoseMemo()
        self.source_id = scene_graph.RegisterSource(f"human_{initial.name}")
        self.geometry_ids = []
        h = initial.height
        a, b, _ = _segments(initial)
        lengths = np.linalg.norm(b - a, axis=1)
        shapes = [Capsule(_RADII[_kind(n)] * h, float(x)) for n, x in zip(HUMAN_CAPSULES, lengths)]
        shapes += [Sphere(_RADII[_kind(n)] * h) for n in HUMAN_SPHERES]
        self._capsules, self._spheres = [], []
        for name, shape in zip(HUMAN_CAPSULES + HUMAN_SPHERES, shapes):
            kind = _kind(name)
            frame = scene_graph.RegisterFrame(
                self.source_id, GeometryFrame(f"{initial.name}/{name}")
            )
            gi = GeometryInstance(RigidTransform(), shape, name)
            rgba = shirt_rgba if kind in ("trunk", "upper_arm") else SKIN_RGBA
            rgba = TROUSERS_RGBA if kind == "leg" else rgba
            gi.set_illustration_properties(MakePhongIllustrationProperties(list(rgba)))
            gi.set_proximity_properties(ProximityProperties())
            self.geometry_ids.append(scene_graph.RegisterGeometry(self.source_id, frame, gi))
            (self._capsules if name in HUMAN_CAPSULES else self._spheres).append(frame)
        self._input = self.DeclareAbstractInputPort("human_state", AbstractValue.Make(initial))
        self.DeclareAbstractOutputPort(
            "geometry_pose",
            lambda: AbstractValue.Make(FramePoseVector()),
            self._calc,
            prerequisites_of_calc={self.input_port_ticket(self._input.get_index())},
        )

    def _calc(self, context, output):
        human = self._input.Eval(context)
        output.set_value(self._memo.poses(human, self._frame_poses))  # one copy in C++

    def _frame_poses(self, state: HumanState) -> FramePoseVector:
        """Poses of the `HUMAN_CAPSULES` then `HUMAN_SPHERES` frames: a capsule's z along its
        segment (RotationMatrix.MakeFromOneVector), origin at its middle; a sphere's
        unrotated, at the centre."""
        a, b, centres = _segments(state)
        poses = FramePoseVector()
        for frame, axis, middle in zip(self._capsules, b - a, 0.5 * (a + b)):
            R = RotationMatrix.MakeFromOneVector(axis, 2)
            poses.set_value(frame, RigidTransform(R, middle))
        for frame, centre in zip(self._spheres, centres):
            poses.set_value(frame, RigidTransform(_IDENTITY, centre))
        return poses


def _kind(name: str) -> str:
    """Segment kind: the name without its side ("left_upper_arm" -> "upper_arm")."""
    return name.split("_", 1)[-1] if "_" in name else name


_IDENTITY = RotationMatrix()


def exclude_human_collisions(scene_graph, humans: list) -> None:
    """Filters each human's geometry (`humans`: `HumanHandle`s) against itself and every
    other geometry (the plant's, other humans'). Call once all geometry is registered (after
    the plant is finalised)."""
    all_ids = scene_graph.model_inspector().GetAllGeometryIds()
    manager = scene_graph.collision_filter_manager()
    for human in humans:
        own = set(human.geometry.geometry_ids)
        others = [g for g in all_ids if g not in own]
        declaration = CollisionFilterDeclaration().ExcludeWithin(GeometrySet(list(own)))
        if others:
            declaration.ExcludeBetween(GeometrySet(list(own)), GeometrySet(others))
        manager.Apply(declaration)
