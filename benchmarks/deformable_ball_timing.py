"""Cost and sag of the deformable (FEM) ball under a rigid load.

    python benchmarks/deformable_ball_timing.py [--radius M] [--mass KG]
        [--load KG] [--modulus PA] [--hint M ...] [--duration S]
        [--approximation lagged|sap|similar] [--allow-fine]

The ball (drake_ballbot/world/balls/deformable.py) rests on the box ground with
a rigid box of `--load` kg (0.3 x 0.3 x 0.1 m, standing in for the robot)
placed on its top; the load lands for 0.1 s, then the rest of
`--duration` is timed. For each resolution hint it prints the vertex
count, the real-time factor (wall, and CPU time of this process, which
another job on the machine does not slow), the ms of CPU per plant step,
the centre's sag R - z_c as DeformableBallState reports it, the lowest
node's depth into the ground (the contact's own penetration) and the
sag Hertz's formula gives for that load and modulus (modulus_for_sag's
inverse). Asserts nothing. `--allow-fine` lifts the 400-vertex guard to
time the 833-vertex mesh (0.1 m on the 0.325 m ball). Other jobs on the
machine slow even the CPU-time figure (shared caches): it prints the load
average first.
"""

import argparse
import os
import time

import numpy as np
from pydrake.geometry import AddContactMaterial, Box, ProximityProperties
from pydrake.math import RigidTransform
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    CoulombFriction,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_ballbot.world.balls import deformable as db
from drake_ballbot.world.balls.deformable_state import DeformableBallState

LOAD_SIZE = (0.3, 0.3, 0.1)   # m
SETTLE = 0.1                  # s, not timed


def build(args, hint):
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(
        time_step=args.time_step,
        discrete_contact_approximation=args.approximation), builder)
    db.add_box_ground(plant, 1.0)
    R = args.radius
    ball = db.add_deformable_ball(plant, R, args.mass, args.modulus, 0.45,
                                  hint, 1.0, [0.0, 0.0, R])
    load = plant.AddRigidBody("load", SpatialInertia.SolidBoxWithMass(
        args.load, *LOAD_SIZE))
    props = ProximityProperties()
    AddContactMaterial(dissipation=5.0, point_stiffness=1e6,
                       friction=CoulombFriction(1.0, 1.0), properties=props)
    db.add_deformable_contact_properties(props, 0.05)
    plant.RegisterCollisionGeometry(load, RigidTransform(), Box(*LOAD_SIZE),
                                    "load", props)
    plant.Finalize()
    state = builder.AddSystem(DeformableBallState(
        ball.geometry_id, ball.reference_positions, ball.vertex_masses,
        args.time_step))
    builder.Connect(plant.get_deformable_body_configuration_output_port(),
                    state.get_input_port(0))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant.SetFreeBodyPose(plant.GetMyMutableContextFromRoot(context), load,
                          RigidTransform([0, 0, 2 * R + LOAD_SIZE[2] / 2]))
    return diagram, context, plant, ball, state


def measure(args, hint):
    diagram, context, plant, ball, state = build(args, hint)
    simulator = Simulator(diagram, context)
    simulator.Initialize()
    simulator.AdvanceTo(SETTLE)
    wall, cpu = time.perf_counter(), time.process_time()
    simulator.AdvanceTo(args.duration)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    timed = args.duration - SETTLE
    x = state.get_output_port(0).Eval(state.GetMyContextFromRoot(context))
    nodes = plant.deformable_model().GetPositions(
        plant.GetMyContextFromRoot(context), ball.body_id)
    force = 9.81 * (args.mass + args.load)
    hertz = db.hertz_sag(force, args.radius, args.modulus)
    print(f"hint {hint:g} m: {ball.num_vertices} vertices, real-time "
          f"factor {timed / wall:.3f} wall, {timed / cpu:.3f} CPU "
          f"({1e3 * cpu * args.time_step / timed:.1f} ms CPU per step); "
          f"sag {1e3 * (args.radius - x[6]):.1f} mm (lowest node "
          f"{1e3 * nodes[2].min():.1f} mm, |v| {np.linalg.norm(x[10:]):.4f}"
          f" m/s), Hertz {1e3 * hertz:.1f} mm at {force:.1f} N",
          flush=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--radius", type=float, default=0.325)
    parser.add_argument("--mass", type=float, default=1.0)
    parser.add_argument("--load", type=float, default=9.0)
    parser.add_argument("--modulus", type=float, default=1e5)
    parser.add_argument("--hint", type=float, nargs="+",
                        default=[0.26, 0.1625])
    parser.add_argument("--duration", type=float, default=0.6)
    parser.add_argument("--time-step", type=float, default=1e-3)
    parser.add_argument("--approximation", default="lagged")
    parser.add_argument("--allow-fine", action="store_true")
    args = parser.parse_args()
    if args.allow_fine:
        db.MAX_VERTICES = 10_000
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    for hint in args.hint:
        measure(args, hint)


if __name__ == "__main__":
    main()
