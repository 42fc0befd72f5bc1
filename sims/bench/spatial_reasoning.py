"""Benchmark the SpatialReasoning update: 1 human, 3 objects (target <= 150 us per update).

Run: python -m attn_drake.sims.bench.spatial_reasoning
Prints the mean time per 10 ms simulator step of the system alone (its periodic update: ports
read, assessment computed and stored) and of the pure `assess` call alone, wall and CPU time
(the machine may be shared), with the best of 10 blocks, and the ratio, for three inputs:
- still: the same arm configuration and human state object every cycle (everything memoised);
- arm moves: a new arm configuration and a new but equal human state every cycle (what a
  still human's driver sends while the robot moves: the human's own part is memoised);
- both move: new arm configuration and new human posture every cycle (nothing memoised).
"""

from __future__ import annotations

import dataclasses
import os

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector

from attn_drake.costmaps.assess import PlaceTarget, Scene, SpatialReasoningParams, assess
from attn_drake.costmaps.maps import load_costmaps
from attn_drake.human import HumanModel
from attn_drake.sims.bench.timing import measure
from attn_drake.systems.spatial_reasoning import SpatialReasoning

OBJECTS = {"tape_box": [0.6, 0.1, 0.8], "cup": [0.7, 0.3, 0.8], "bottle": [0.5, -0.1, 0.8]}


def _inputs(case: str, k: int = 2) -> tuple[list[np.ndarray], list]:
    """k arm configurations (14: q and v) and k human states, cycled through by the blocks."""
    model = HumanModel()
    q0 = [10, 30, 0, -60, 0, 60, 0]
    qs = [np.deg2rad([a + (i if case != "still" else 0) for a in q0] + [0] * 7) for i in range(k)]
    human = model.state("alice", np.array([1.6, 0.1, 0.95]), yaw=np.pi)
    if case == "still":
        return qs, [human] * k
    if case == "arm moves":
        return qs, [dataclasses.replace(human) for _ in range(k)]
    pelvises = [np.array([1.6, 0.1 + 0.01 * i, 0.95]) for i in range(k)]
    return qs, [model.state("alice", p, yaw=np.pi) for p in pelvises]


def main(n: int = 2000) -> dict:
    maps = load_costmaps()
    plant = MultibodyPlant(0.0)
    for name in OBJECTS:
        plant.AddRigidBody(name, SpatialInertia.SolidBoxWithMass(0.2, 0.1, 0.1, 0.1))
    plant.Finalize()
    X_WB = RigidTransform([0.0, 0.0, 0.75])
    system = SpatialReasoning(plant, ["alice"], list(OBJECTS), PlaceTarget(), X_WB, maps)
    scene = Scene(maps, np.eye(3), np.array([0, 0, 0.75]), PlaceTarget(), SpatialReasoningParams())
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    out = {}
    for case in ("still", "arm moves", "both move"):
        out.update(_case(system, scene, case, n))
    return out


def _case(system: SpatialReasoning, scene: Scene, case: str, n: int) -> dict:
    """Print and return the mean CPU us per update of the system and of `assess` for a case."""
    context = system.CreateDefaultContext()
    poses = [RigidTransform()] + [RigidTransform(p) for p in OBJECTS.values()]
    system.GetInputPort("body_poses").FixValue(context, poses)
    system.GetInputPort("held_by").FixValue(context, AbstractValue.Make({"tape_box": None}))
    qs, humans = _inputs(case)
    qs = [BasicVector(q) for q in qs]
    arm = system.GetInputPort("arm_state").FixValue(context, qs[0])
    human = system.GetInputPort("human_alice").FixValue(context, AbstractValue.Make(humans[0]))
    simulator = Simulator(system, context)
    simulator.AdvanceTo(0.0)

    def system_block(k: int) -> None:  # k periodic updates, nothing else in the diagram
        for i in range(k):
            arm.GetMutableData().set_value(qs[i & 1])
            human.GetMutableData().set_value(humans[i & 1])
            simulator.AdvanceTo(context.get_time() + 0.01)

    objs = {k: np.array(v) for k, v in OBJECTS.items()}
    prev = [assess(scene, 0.0, qs[0].value()[:7], [humans[0]], objs, {})]

    def pure_block(k: int) -> None:
        for i in range(k):
            t = prev[0].time + 0.01
            q = qs[i & 1].value()[:7]
            prev[0] = assess(scene, t, q, [humans[i & 1]], objs, {}, None, prev[0])

    out = {}
    for name, block in (("SpatialReasoning step", system_block), ("pure assess()", pure_block)):
        wall, cpu = _time(block, n)
        out[f"{case}: {name}"] = float(cpu.mean())
        print(
            f"{case:9s} {name:22s}: mean {wall.mean():6.1f} us wall, "
            f"{cpu.mean():6.1f} us CPU; best block {cpu.min():6.1f} us CPU"
        )
    ratio = out[f"{case}: SpatialReasoning step"] / out[f"{case}: pure assess()"]
    print(f"{case:9s} system / pure (CPU mean): {ratio:.2f}")
    return out


def _time(block, n: int, blocks: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """Per-call wall and CPU microseconds of `blocks` runs of block(n // blocks)."""
    k = n // blocks
    wall, cpu = np.empty(blocks), np.empty(blocks)
    for b in range(blocks):
        t = measure(lambda: block(k))
        wall[b], cpu[b] = t.wall_s, t.cpu_s
    return 1e6 * wall / k, 1e6 * cpu / k


if __name__ == "__main__":
    main()
