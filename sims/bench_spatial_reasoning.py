"""Benchmark the SpatialReasoning update: 1 human, 3 objects (target <= 150 us per update).

Run: python -m attn_drake.sims.bench_spatial_reasoning
Prints the mean time per 10 ms simulator step of the system alone (its periodic update: ports
read, assessment computed and stored), of the pure `assess` call alone, and the ratio.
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
    t0, c0 = time.perf_counter(), time.process_time()
    simulator.AdvanceTo(0.01 * n)  # n periodic updates, nothing else in the diagram
    t_system, c_system = (time.perf_counter() - t0) / n, (time.process_time() - c0) / n
    scene = Scene(maps, np.eye(3), np.array([0, 0, 0.75]), PlaceTarget(), SpatialReasoningParams())
    objs = {k: np.array(v) for k, v in OBJECTS.items()}
    prev = None
    t0, c0 = time.perf_counter(), time.process_time()
    for i in range(n):
        prev = assess(scene, 0.01 * (i + 1), q[:7], [human], objs, {}, None, prev)
    t_pure, c_pure = (time.perf_counter() - t0) / n, (time.process_time() - c0) / n
    load = os.getloadavg()[0]
    print(f"load average {load:.1f} on {os.cpu_count()} cores (wall figures include waiting)")
    print(
        f"SpatialReasoning step (1 human, 3 objects): {1e6 * t_system:7.1f} us wall, "
        f"{1e6 * c_system:7.1f} us CPU"
    )
    print(
        f"pure assess():                               {1e6 * t_pure:7.1f} us wall, "
        f"{1e6 * c_pure:7.1f} us CPU"
    )
    print(f"system / pure (CPU): {c_system / c_pure:.2f}")
    return {"system_us": 1e6 * c_system, "assess_us": 1e6 * c_pure}


if __name__ == "__main__":
    main()
