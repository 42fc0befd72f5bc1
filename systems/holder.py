"""Holder: who holds which object, and the spatial forces that make the holding physical.

Mechanism (DESIGN.md: a weld constraint cannot be switched from a LeafSystem event): each held
object is pinned to its holder by a spatial PD wrench plus gravity feed-forward, applied
through the plant's `applied_spatial_force` input. The holding rules, the robot's
between-the-fingers grasp test and the pin wrench are the pure functions of
`attn_drake.holding` (their docstring gives the decisions); this system reads the ports, keeps
the state and converts Drake values to plain floats.

Speed (the update runs every 10 ms): ports are evaluated only when needed (poses at a closing,
for a taking hand or while something is pinned; velocities only while pinned), vectors are
plain floats, and the state is one immutable `Holdings` value (cheap for Drake to copy) plus
the wrenches; unchanged state is not written.
"""

from __future__ import annotations

import math
from dataclasses import replace

from pydrake.common.value import AbstractValue, Value
from pydrake.geometry import CalcObb, SceneGraphInspector
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialForce, SpatialVelocity
from pydrake.multibody.plant import ExternallyAppliedSpatialForce, MultibodyPlant
from pydrake.multibody.tree import Body, Frame
from pydrake.systems.framework import LeafSystem

from attn_drake.holding import (
    ROBOT,
    Bounds,
    Hold,
    HolderConfig,
    Holdings,
    Pin,
    apply,
    apply_transposed,
    bounds_of_boxes,
    matmul,
    pin_wrench,
    robot_grasp,
    transpose,
    update_holds,
)
from attn_drake.human import INTENT_TAKE, SIDES, HumanState

IDENTITY = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)


def collision_bounds(plant: MultibodyPlant, inspector: SceneGraphInspector, body: Body) -> Bounds:
    """Bounding box, in the body frame, of all of `body`'s collision geometries."""
    boxes = []
    for geometry in plant.GetCollisionGeometriesForBody(body):
        obb = CalcObb(inspector.GetShape(geometry))
        if obb is None:
            raise ValueError(f"Holder: collision geometry of {body.name()} has no bounding box")
        X_BG = inspector.GetPoseInFrame(geometry).multiply(obb.pose())
        boxes.append((X_BG.rotation().matrix(), X_BG.translation(), obb.half_width()))
    if not boxes:
        raise ValueError(f"Holder: object {body.name()} has no collision geometry")
    return bounds_of_boxes(boxes)


def _pose(X: RigidTransform) -> tuple[tuple[float, ...], tuple[float, float, float]]:
    """Row-major rotation (9) and translation (3) of a pose, as floats."""
    m = X.GetAsMatrix4().ravel().tolist()
    return (m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]), (m[3], m[7], m[11])


def _point_velocity(V: list[float], p_WA, p_WQ) -> tuple[float, float, float]:
    """Velocity of point Q moving with the frame of spatial velocity V = [w, v] at A."""
    w0, w1, w2, v0, v1, v2 = V
    r0, r1, r2 = p_WQ[0] - p_WA[0], p_WQ[1] - p_WA[1], p_WQ[2] - p_WA[2]
    return (v0 + w1 * r2 - w2 * r1, v1 + w2 * r0 - w0 * r2, v2 + w0 * r1 - w1 * r0)


def _initial_holds(names, initial, human_names) -> dict[str, Hold]:
    """Each object's `Hold` at the start from `HolderConfig.initial` (unknown objects and
    holders are errors)."""
    holds = {n: Hold() for n in names}
    for hold in initial:
        if hold.object not in holds:
            raise ValueError(f"HolderConfig.initial: unknown object {hold.object!r}")
        if hold.holder == ROBOT:
            holds[hold.object] = Hold(robot=True)
        elif hold.holder.split("/")[0] in human_names:
            holds[hold.object] = Hold(hand=hold.holder)
        else:
            raise ValueError(f"HolderConfig.initial: unknown holder {hold.holder!r}")
    return holds


class Holder(LeafSystem):
    """Holdings of graspable objects by the robot and human hands, and their pinning wrenches.

    .. pydrake_system::

        name: Holder
        input_ports:
        - body_poses
        - body_spatial_velocities
        - grip
        - human_<name>
        output_ports:
        - spatial_forces
        - held_by

    `spatial_forces` (list of ExternallyAppliedSpatialForce) goes to the plant's
    `applied_spatial_force`; `held_by` is a dict object -> "robot" | "<human>/<side>" | None.
    The robot's grasp test uses each object's collision bounds, read from `inspector` (the
    SceneGraph's model inspector); without it, the box of uniform density with the body's
    inertia (exact for the project's box objects). State: abstract `Holdings`, discrete one
    wrench (6) per object.
    """

    def __init__(
        self,
        plant: MultibodyPlant,
        object_bodies: dict[str, Body],
        tool_frame: Frame,
        human_names: list[str],
        config: HolderConfig | None = None,
        inspector: SceneGraphInspector | None = None,
    ):
        super().__init__()
        self._config = config = config or HolderConfig()
        config.validate()
        self._names = list(object_bodies)
        self._index = {n: int(b.index()) for n, b in object_bodies.items()}
        self._order = {n: k for k, n in enumerate(self._names)}
        self._palm = int(tool_frame.body().index())
        self._p_PT = tuple(tool_frame.GetFixedPoseInBodyFrame().translation().tolist())
        self._gravity = tuple(plant.gravity_field().gravity_vector().tolist())
        self._read_objects(plant, object_bodies, inspector)
        self._hand_keys = {n: {s: f"{n}/{s}" for s in SIDES} for n in human_names}
        self._declare_inputs(human_names)
        holds = _initial_holds(self._names, config.initial, human_names)
        robot_start = any(h.robot for h in holds.values())
        self._state = self.DeclareAbstractState(AbstractValue.Make(Holdings(holds, robot_start)))
        # Initially held objects start with their weight carried (the first pin acts one step late).
        wrenches = []
        for name in self._names:
            weight = -self._inertia[name][0] if holds[name].active is not None else 0.0
            wrenches += [0.0, 0.0, 0.0, *(weight * g for g in self._gravity)]
        self._wrenches = self.DeclareDiscreteState(wrenches)
        self.DeclarePeriodicUnrestrictedUpdateEvent(config.period, 0.0, self._update)
        self.DeclareAbstractOutputPort(
            "spatial_forces",
            lambda: Value[list[ExternallyAppliedSpatialForce]](),
            self._calc_forces,
            {self.discrete_state_ticket(self._wrenches)},
        )
        self.DeclareAbstractOutputPort(
            "held_by",
            lambda: AbstractValue.Make({n: None for n in self._names}),
            self._calc_held_by,
            {self.abstract_state_ticket(self._state)},
        )

    def _read_objects(self, plant, object_bodies, inspector) -> None:
        """Each object's mass properties, collision bounds (from `inspector`, else a box of its
        inertia) and its one applied force, whose body and point are set once: the output
        calculation only sets the wrench (F_Bq_W) of those it lists (the output holds
        copies)."""
        self._bounds, self._inertia, self._com, self._forces = {}, {}, {}, {}
        for name, body in object_bodies.items():
            M = body.default_spatial_inertia()
            com = M.get_com()
            I_C = M.Shift(com).CalcRotationalInertia().CopyToFullMatrix3()
            mass = body.default_mass()
            self._com[name] = com
            self._inertia[name] = (mass, tuple(com.tolist()), tuple(I_C.ravel().tolist()))
            self._bounds[name] = (
                collision_bounds(plant, inspector, body)
                if inspector is not None
                else _inertia_box(mass, com, I_C)
            )
            force = ExternallyAppliedSpatialForce()
            force.body_index, force.p_BoBq_B = body.index(), com
            self._forces[name] = force

    def _declare_inputs(self, human_names) -> None:
        self._poses = self.DeclareAbstractInputPort("body_poses", Value[list[RigidTransform]]())
        self._velocities = self.DeclareAbstractInputPort(
            "body_spatial_velocities", Value[list[SpatialVelocity]]()
        )
        self._grip = self.DeclareVectorInputPort("grip", 1)
        self._humans = [
            (
                name,
                self.DeclareAbstractInputPort(
                    f"human_{name}", AbstractValue.Make(HumanState(name=name))
                ),
            )
            for name in human_names
        ]

    def _hands(self, context) -> dict[str, tuple]:
        """Every hand, keyed "<human>/<side>": (its HumanState, side, intent)."""
        hands = {}
        for name, port in self._humans:
            human: HumanState = port.Eval(context)
            keys = self._hand_keys[name]
            for side in human.hands:
                hands[keys[side]] = (human, side, human.intents.get(side, "none"))
        return hands

    def _update(self, context, state):
        config = self._config
        previous: Holdings = context.get_abstract_state(self._state).get_value()
        grip_closed = self._grip.Eval(context)[0] > 0.5
        hands = self._hands(context)
        taking = any(intent == INTENT_TAKE for *_, intent in hands.values())
        poses = None
        grasped = None
        if grip_closed and not previous.grip_closed:
            poses = self._poses.Eval(context)
            grasped = robot_grasp(self._tool_in_objects(poses), self._bounds, config.grasp_margin)
        points = {k: (h.hands[side], intent) for k, (h, side, intent) in hands.items()}
        p_objects = None
        if taking:
            poses = poses or self._poses.Eval(context)
            p_objects = {n: poses[i].translation() for n, i in self._index.items()}
        holds = update_holds(
            previous.holds, grasped, grip_closed, points, p_objects, config.hand_reach
        )
        pinned = [
            (n, h) for n, h in holds.items() if h.robot or (h.hand is not None and h.hand in hands)
        ]
        wrenches = [0.0] * (6 * len(self._names))
        if pinned:
            poses = poses or self._poses.Eval(context)
            holds = self._pin(context, poses, holds, pinned, hands, wrenches)
        if pinned or context.get_discrete_state(self._wrenches).value().any():
            state.get_mutable_discrete_state(self._wrenches).SetFromVector(wrenches)
        if holds is not previous.holds or grip_closed != previous.grip_closed:
            state.get_mutable_abstract_state(self._state).set_value(Holdings(holds, grip_closed))

    def _tool_in_objects(self, poses) -> dict[str, tuple[float, float, float]]:
        R_WP, p_WP = _pose(poses[self._palm])
        p_WT = apply(R_WP, self._p_PT)
        p_WT = (p_WT[0] + p_WP[0], p_WT[1] + p_WP[1], p_WT[2] + p_WP[2])
        tool = {}
        for name, i in self._index.items():
            R_WO, p_WO = _pose(poses[i])
            d = (p_WT[0] - p_WO[0], p_WT[1] - p_WO[1], p_WT[2] - p_WO[2])
            tool[name] = apply_transposed(R_WO, d)
        return tool

    def _pin(self, context, poses, holds, pinned, hands, wrenches) -> dict[str, Hold]:
        """Write the pin wrench of each pinned object into `wrenches`; capture missing pins."""
        velocities = self._velocities.Eval(context)
        palm = None
        new = holds
        for name, hold in pinned:
            i = self._index[name]
            mass, com, I_C = self._inertia[name]
            R_WO, p_WO = _pose(poses[i])
            c = apply(R_WO, com)
            p_WC = (p_WO[0] + c[0], p_WO[1] + c[1], p_WO[2] + c[2])
            V_O = velocities[i].get_coeffs().tolist()
            if hold.robot:
                if palm is None:
                    palm = (*_pose(poses[self._palm]), velocities[self._palm].get_coeffs().tolist())
                R_WH, p_WH, V_H = palm
            else:
                human, side, _ = hands[hold.hand]
                R_WH, p_WH = IDENTITY, human.hands[side].tolist()
                v = human.hand_velocities.get(side)
                V_H = [0.0, 0.0, 0.0, *(v.tolist() if v is not None else (0.0, 0.0, 0.0))]
            pin = hold.pin
            if pin is None:
                pin = self._capture(hold, R_WH, p_WH, R_WO, p_WO, p_WC, c)
                new = dict(new) if new is holds else new
                new[name] = replace(hold, pin=pin)
            R_WT = matmul(R_WH, pin.R_HO)
            d = apply(R_WH, pin.p_HC)
            p_WT = (p_WH[0] + d[0], p_WH[1] + d[1], p_WH[2] + d[2])
            k = 6 * self._order[name]
            wrenches[k : k + 6] = pin_wrench(
                R_WO,
                p_WC,
                V_O[:3],
                _point_velocity(V_O, p_WO, p_WC),
                R_WT,
                p_WT,
                V_H[:3],
                _point_velocity(V_H, p_WH, p_WT),
                mass,
                I_C,
                self._gravity,
                self._config,
            )
        return new

    def _capture(self, hold: Hold, R_WH, p_WH, R_WO, p_WO, p_WC, c) -> Pin:
        """The pin of a hold that begins now: the object's pose in the holder frame, except a
        hand whose object is out of reach pulls the object's origin to the hand point."""
        if not hold.robot:
            if math.dist(p_WO, p_WH) > self._config.hand_reach:
                return Pin(matmul(transpose(R_WH), R_WO), apply_transposed(R_WH, c))
        d = (p_WC[0] - p_WH[0], p_WC[1] - p_WH[1], p_WC[2] - p_WH[2])
        return Pin(matmul(transpose(R_WH), R_WO), apply_transposed(R_WH, d))

    def _calc_forces(self, context, output):
        wrenches = context.get_discrete_state(self._wrenches).value().tolist()
        forces = []
        for name, k in self._order.items():
            wrench = wrenches[6 * k : 6 * k + 6]
            if not any(wrench):
                continue
            force = self._forces[name]
            force.F_Bq_W = SpatialForce(wrench)
            forces.append(force)
        output.set_value(forces)

    def _calc_held_by(self, context, output):
        holds = context.get_abstract_state(self._state).get_value().holds
        output.set_value({name: hold.held_by for name, hold in holds.items()})


def _inertia_box(mass: float, com, I_C) -> Bounds:
    """Box of uniform density with this mass and (axis-aligned) rotational inertia about its
    centre: I_xx = m (b² + c²) / 12 and so on, solved for the full sizes a, b, c."""
    Ixx, Iyy, Izz = I_C[0, 0], I_C[1, 1], I_C[2, 2]
    squares = (Iyy + Izz - Ixx, Ixx + Izz - Iyy, Ixx + Iyy - Izz)
    half = tuple(0.5 * math.sqrt(max(0.0, 6.0 * s / mass)) for s in squares)
    return Bounds(tuple(com.tolist()), half)
