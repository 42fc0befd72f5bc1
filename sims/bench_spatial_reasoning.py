"""Benchmark the SpatialReasoning update: 1 human, 3 objects (target <= 150 us per update).

Run: python -m attn_drake.sims.bench_spatial_reasoning
Prints the mean time per 10 ms simulator step of the system alone (its periodic update: ports
read, assessment computed and stored) and of the pure `assess` call alone, wall and CPU time
(the machine may be shared), with the best of 10 blocks, and the ratio.
"""

from __future__ import annotations

import os
import time

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import SpatialInertia
from pydrake.systems.analysis import Simulator

from attn_drake.costmaps.assess import PlaceTarget, Scene, SpatialReasoningParams, assess
from attn_drake.costmaps.maps import load_costmaps
from attn_drake.human import HumanModel
from attn_drake.systems.spatial_reasoning import SpatialReasoning

OBJECTS = {"tape_box": [0.6, 0.1, 0.8], "cup": [0.7, 0.3, 0.8], "bottle": [0.5, -0.1, 0.8]}


def main(n: int = 2000) -> dict:
    maps = load_costmaps()
    plant = MultibodyPlant(0.0)
    for name in OBJECTS:
        plant.AddRigidBody(name, SpatialInertia.SolidBoxWithMass(0.2, 0.1, 0.1, 0.1))
    plant.Finalize()
    X_WB = RigidTransform([0.0, 0.0, 0.75])
    system = SpatialReasoning(plant, ["alice"], list(OBJECTS), PlaceTarget(), X_WB, maps)
    human = HumanModel().state("alice", np.array([1.6, 0.1, 0.95]), yaw=np.pi)
    context = system.CreateDefaultContext()
    q = np.deg2rad([10, 30, 0, -60, 0, 60, 0] + [0] * 7)
    system.GetInputPort("arm_state").FixValue(context, q)
    poses = [RigidTransform()] + [RigidTransform(p) for p in OBJECTS.values()]
    system.GetInputPort("body_poses").FixValue(context, poses)
    system.GetInputPort("held_by").FixValue(context, AbstractValue.Make({"tape_box": None}))
    system.GetInputPort("human_alice").FixValue(context, AbstractValue.Make(human))
    simulator = Simulator(system, context)
    simulator.AdvanceTo(0.0)

    def system_block(k: int) -> None:  # k periodic updates, nothing else in the diagram
        simulator.AdvanceTo(context.get_time() + 0.01 * k)

    scene = Scene(maps, np.eye(3), np.array([0, 0, 0.75]), PlaceTarget(), SpatialReasoningParams())
    objs = {k: np.array(v) for k, v in OBJECTS.items()}
    prev = [assess(scene, 0.0, q[:7], [human], objs, {})]

    def pure_block(k: int) -> None:
        for _ in range(k):
            t = prev[0].time + 0.01
            prev[0] = assess(scene, t, q[:7], [human], objs, {}, None, prev[0])

    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    out = {}
    for name, block in (("SpatialReasoning step", system_block), ("pure assess()", pure_block)):
        wall, cpu = _time(block, n)
        out[name] = cpu
        print(
            f"{name:22s} (1 human, 3 objects): mean {wall.mean():6.1f} us wall, "
            f"{cpu.mean():6.1f} us CPU; best block {cpu.min():6.1f} us CPU"
        )
    ratio = out["SpatialReasoning step"].mean() / out["pure assess()"].mean()
    print(f"system / pure (CPU mean): {ratio:.2f}")
    return {k: float(v.mean()) for k, v in out.items()}


def _time(block, n: int, blocks: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """Per-call wall and CPU microseconds of `blocks` runs of block(n // blocks)."""
    k = n // blocks
    wall, cpu = np.empty(blocks), np.empty(blocks)
    for b in range(blocks):
        t0, c0 = time.perf_counter(), time.process_time()
        block(k)
        wall[b], cpu[b] = time.perf_counter() - t0, time.process_time() - c0
    return 1e6 * wall / k, 1e6 * cpu / k


if __name__ == "__main__":
    main()
