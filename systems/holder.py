"""Who holds which object, and the spatial forces that make the holding physical.

Mechanism (DESIGN.md: a weld constraint cannot be switched from a LeafSystem event): each held
object is pinned to its holder by a spatial PD wrench plus gravity feed-forward, applied
through the plant's `applied_spatial_force` input. The target is the holder frame times the
relative pose captured when the hold began (robot: the gripper palm body; hand: the hand
point, with the object's world orientation frozen). Gains scale with the object's mass and
inertia so every object gets the same natural frequency (default 5 Hz, critically damped).
The wrench is computed at one 10 ms update from the poses of that instant and applied during
the next plant step, so it predicts both poses one period ahead; the PD acceleration is
capped (default 30 m/s², 300 rad/s²) so a snap to a distant target cannot launch the object.

Rules (decisions where the brief and the paper leave room):

- The robot grasps at the cycle the grip command goes from open to closed, the object whose
  centre is nearest the tool frame and within `grasp_tolerance`; it holds until grip opens.
- A hand with intent "take" that holds nothing grasps the nearest object within `hand_reach`
  of the hand point that no other hand holds (from the gripper or from the table).
- While the robot holds an object, a hand holding it keeps it only if its intent is "take";
  with "offer" (or "none") it lets go. So a handover succeeds only if the receiver holds
  before the giver lets go: opening the gripper before the taking hand arrives drops it.
- The robot's pin wins while both hold. `held_by` then names the hand, the party that will
  keep the object, so an executive can open the gripper when it sees the human hold it.
- Initial holds (config) capture the relative pose at the first update; a hand whose object
  starts farther than `hand_reach` away pulls it to the hand point instead.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from pydrake.common.value import AbstractValue, Value
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialForce, SpatialVelocity
from pydrake.multibody.plant import ExternallyAppliedSpatialForce, MultibodyPlant
from pydrake.multibody.tree import Body, Frame
from pydrake.systems.framework import LeafSystem
from scipy.spatial.transform import Rotation

from attn_drake.human import INTENT_TAKE, HumanState
from attn_drake.immutable import Immutable

ROBOT = "robot"


@dataclass
class HoldConfig:
    """An object held from the start: `holder` is "robot" or "<human>/<side>"."""

    object: str = "tape_box"
    holder: str = "robot"


@dataclass
class HolderConfig:
    """Grasp tolerances, pin dynamics and initial holds."""

    period: float = 0.01
    grasp_tolerance: float = 0.03  # object centre to tool frame, metres
    hand_reach: float = 0.08  # object centre to hand point, metres
    frequency: float = 5.0  # Hz, natural frequency of the pin
    damping_ratio: float = 1.0
    max_acceleration: float = 30.0  # m/s^2 cap on the PD part (rad/s^2 x 10 for rotation)
    initial: list[HoldConfig] = field(default_factory=list)

    def validate(self) -> None:
        for name in ("period", "grasp_tolerance", "hand_reach", "frequency", "max_acceleration"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"HolderConfig.{name} must be positive, got {getattr(self, name)}")
        if self.damping_ratio < 0.0:
            raise ValueError(f"HolderConfig.damping_ratio must be >= 0, got {self.damping_ratio}")
        if 2.0 * np.pi * self.frequency * self.period > 0.5:
            raise ValueError(
                f"HolderConfig.frequency {self.frequency} Hz is too stiff for the period "
                f"{self.period} s (2 pi f period must stay <= 0.5)"
            )
        objects = [h.object for h in self.initial]
        if len(set(objects)) != len(objects):
            raise ValueError(f"HolderConfig.initial holds an object twice: {objects}")


@dataclass(frozen=True)
class Hold(Immutable):
    """Holding of one object: robot grasp, hand grasp ("<human>/<side>"), pinned offset.

    `X_HO` (4x4) is the object pose in the active holder's frame, None until captured.
    """

    robot: bool = False
    hand: str | None = None
    X_HO: np.ndarray | None = None

    @property
    def active(self) -> str | None:
        return ROBOT if self.robot else self.hand

    @property
    def held_by(self) -> str | None:
        return self.hand or (ROBOT if self.robot else None)


def update_holds(
    holds: dict[str, Hold],
    grasp_started: bool,
    grip_closed: bool,
    p_tool: np.ndarray,
    p_objects: dict[str, np.ndarray],
    hands: dict[str, tuple[np.ndarray, str]],
    config: HolderConfig,
) -> dict[str, Hold]:
    """Apply the holding rules for one cycle. `hands`: "<human>/<side>" -> (point, intent).

    Offsets of holds whose active holder changed are reset to None (to be captured).
    """
    new = dict(holds)
    if not grip_closed:
        new = {o: replace(h, robot=False) for o, h in new.items()}
    elif grasp_started and p_objects:
        near = {o: np.linalg.norm(p - p_tool) for o, p in p_objects.items()}
        o = min(near, key=near.get)
        if near[o] <= config.grasp_tolerance:
            new[o] = replace(new[o], robot=True)
    holding_hands = {h.hand for h in new.values()}
    for key, (point, intent) in hands.items():
        if intent != INTENT_TAKE or key in holding_hands:
            continue
        free = {o: np.linalg.norm(p - point) for o, p in p_objects.items() if new[o].hand is None}
        if free:
            o = min(free, key=free.get)
            if free[o] <= config.hand_reach:
                new[o] = replace(new[o], hand=key)
                holding_hands.add(key)
    for o, h in new.items():
        if h.robot and h.hand is not None and hands.get(h.hand, (None, ""))[1] != INTENT_TAKE:
            new[o] = h = replace(h, hand=None)
        if h.active != holds[o].active:
            new[o] = replace(h, X_HO=None)
    return new


def pin_wrench(
    X_WO: np.ndarray,
    V_WO: np.ndarray,
    X_WT: np.ndarray,
    V_WT: np.ndarray,
    mass: float,
    I_O: np.ndarray,
    gravity: np.ndarray,
    config: HolderConfig,
) -> np.ndarray:
    """Wrench [torque, force] (world) at the object's centre that pins it to target X_WT.

    Poses are 4x4, spatial velocities [w, v] (6) of the object centre and of the target point.
    Both poses are predicted one `period` ahead (the wrench acts one step late).
    """
    dt = config.period
    omega = 2.0 * np.pi * config.frequency
    kp, kd = omega**2, 2.0 * config.damping_ratio * omega
    p_err = (X_WT[:3, 3] + V_WT[3:] * dt) - (X_WO[:3, 3] + V_WO[3:] * dt)
    accel = kp * p_err + kd * (V_WT[3:] - V_WO[3:])
    rot_err = Rotation.from_matrix(X_WT[:3, :3] @ X_WO[:3, :3].T).as_rotvec()
    rot_err -= (V_WO[:3] - V_WT[:3]) * dt
    alpha = kp * rot_err + kd * (V_WT[:3] - V_WO[:3])
    accel *= min(1.0, config.max_acceleration / max(np.linalg.norm(accel), 1e-12))
    alpha *= min(1.0, 10.0 * config.max_acceleration / max(np.linalg.norm(alpha), 1e-12))
    R = X_WO[:3, :3]
    return np.concatenate([R @ I_O @ R.T @ alpha, mass * (accel - gravity)])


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
    State: abstract dict object -> `Hold`, discrete [grip of last cycle] and one wrench (6) per
    object.
    """

    def __init__(
        self,
        plant: MultibodyPlant,
        object_bodies: dict[str, Body],
        tool_frame: Frame,
        human_names: list[str],
        config: HolderConfig | None = None,
    ):
        super().__init__()
        self._config = config = config or HolderConfig()
        config.validate()
        self._names = list(object_bodies)
        self._bodies = [object_bodies[n] for n in self._names]
        self._palm = tool_frame.body().index()
        self._p_PT = tool_frame.GetFixedPoseInBodyFrame().translation()
        self._gravity = plant.gravity_field().gravity_vector()
        self._inertia = []
        for body in self._bodies:
            M = body.default_spatial_inertia()
            com = M.get_com()
            I_cm = M.Shift(com).CalcRotationalInertia().CopyToFullMatrix3()
            self._inertia.append((body.default_mass(), com, I_cm))

        self._poses = self.DeclareAbstractInputPort("body_poses", Value[list[RigidTransform]]())
        self._velocities = self.DeclareAbstractInputPort(
            "body_spatial_velocities", Value[list[SpatialVelocity]]()
        )
        self._grip = self.DeclareVectorInputPort("grip", 1)
        self._humans = {
            name: self.DeclareAbstractInputPort(
                f"human_{name}", AbstractValue.Make(HumanState(name=name))
            )
            for name in human_names
        }
        holds = {n: Hold() for n in self._names}
        robot_start = False
        for hold in config.initial:
            if hold.object not in holds:
                raise ValueError(f"HolderConfig.initial: unknown object {hold.object!r}")
            if hold.holder == ROBOT:
                holds[hold.object] = Hold(robot=True)
                robot_start = True
            elif hold.holder.split("/")[0] in human_names:
                holds[hold.object] = Hold(hand=hold.holder)
            else:
                raise ValueError(f"HolderConfig.initial: unknown holder {hold.holder!r}")
        self._holds = self.DeclareAbstractState(AbstractValue.Make(holds))
        self._grip_state = self.DeclareDiscreteState([1.0 if robot_start else 0.0])
        # Initially held objects start with their weight carried (the first pin acts one step late).
        wrenches = np.zeros((len(self._names), 6))
        for i, name in enumerate(self._names):
            if holds[name].active is not None:
                wrenches[i, 3:] = -self._inertia[i][0] * self._gravity
        self._wrenches = self.DeclareDiscreteState(wrenches.ravel())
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
            {self.abstract_state_ticket(self._holds)},
        )

    def _hands(self, context) -> dict[str, tuple[np.ndarray, str]]:
        hands = {}
        for name, port in self._humans.items():
            human: HumanState = port.Eval(context)
            for side, point in human.hands.items():
                hands[f"{name}/{side}"] = (np.asarray(point), human.intents.get(side, "none"))
        return hands

    def _hand_velocity(self, context, key: str) -> np.ndarray:
        name, side = key.split("/")
        human: HumanState = self._humans[name].Eval(context)
        return np.asarray(human.hand_velocities.get(side, np.zeros(3)))

    def _update(self, context, state):
        poses = self._poses.Eval(context)
        velocities = self._velocities.Eval(context)
        grip_closed = self._grip.Eval(context)[0] > 0.5
        was_closed = context.get_discrete_state(self._grip_state).GetAtIndex(0) > 0.5
        X_WP = poses[self._palm]
        X_WO = {n: poses[b.index()] for n, b in zip(self._names, self._bodies)}
        hands = self._hands(context)
        holds = update_holds(
            context.get_abstract_state(self._holds).get_value(),
            grip_closed and not was_closed,
            grip_closed,
            X_WP.multiply(self._p_PT),
            {n: X.translation() for n, X in X_WO.items()},
            hands,
            self._config,
        )
        wrenches = np.zeros((len(self._names), 6))
        V_WP = velocities[self._palm]
        for i, (name, body) in enumerate(zip(self._names, self._bodies)):
            hold = holds[name]
            if hold.active is None or (hold.active != ROBOT and hold.active not in hands):
                continue
            if hold.active == ROBOT:
                X_WH = X_WP
            else:
                X_WH = RigidTransform(hands[hold.active][0])
            if hold.X_HO is None:
                X_HO = X_WH.InvertAndCompose(X_WO[name]).GetAsMatrix4()
                if hold.active != ROBOT and np.linalg.norm(X_HO[:3, 3]) > self._config.hand_reach:
                    X_HO[:3, 3] = 0.0
                holds[name] = hold = replace(hold, X_HO=X_HO)
            mass, com, I_cm = self._inertia[i]
            X_WT = X_WH.GetAsMatrix4() @ hold.X_HO
            p_com = X_WO[name].multiply(com)
            X_WC = X_WO[name].GetAsMatrix4()
            X_WC[:3, 3] = p_com
            X_WT[:3, 3] += X_WT[:3, :3] @ com
            V_WO = velocities[body.index()].Shift(p_com - X_WO[name].translation())
            if hold.active == ROBOT:
                V_WT = V_WP.Shift(X_WT[:3, 3] - X_WP.translation()).get_coeffs()
            else:
                V_WT = np.concatenate([np.zeros(3), self._hand_velocity(context, hold.active)])
            wrenches[i] = pin_wrench(
                X_WC, V_WO.get_coeffs(), X_WT, V_WT, mass, I_cm, self._gravity, self._config
            )
        state.get_mutable_abstract_state(self._holds).set_value(holds)
        state.get_mutable_discrete_state(self._grip_state).SetAtIndex(0, float(grip_closed))
        state.get_mutable_discrete_state(self._wrenches).SetFromVector(wrenches.ravel())

    def _calc_forces(self, context, output):
        wrenches = context.get_discrete_state(self._wrenches).value().reshape(-1, 6)
        forces = []
        for (_, com, _), body, wrench in zip(self._inertia, self._bodies, wrenches):
            if not wrench.any():
                continue
            force = ExternallyAppliedSpatialForce()
            force.body_index = body.index()
            force.p_BoBq_B = com
            force.F_Bq_W = SpatialForce(tau=wrench[:3], f=wrench[3:])
            forces.append(force)
        output.set_value(forces)

    def _calc_held_by(self, context, output):
        holds = context.get_abstract_state(self._holds).get_value()
        output.set_value({name: hold.held_by for name, hold in holds.items()})
