"""Probe: does a plan's own motion put the robot's body or shanks into the ground?

Replays the plan kinematically (the simulator's reference: positions through
the knots, every millisecond) in the simulator's world, with its collision
geometry (body box, shank capsules) and the terrain's boxes, and reports per
geometry the deepest penetration found and when. The NLP keeps the URDF's
collision spheres off a smoothed terrain profile at the knots only; this
measures what that misses (between knots, step edges, capsule vs spheres).

    python lab/plan_clearance.py PLAN.json | GAIT [--robot sagittal_littledog]
"""

from __future__ import annotations

import argparse

import numpy as np

import footfall
from footfall.plan import Plan
from footfall.sim.plant import build_world
from footfall.sim.reference import make_reference


def penetrations(plan: Plan, dt: float = 1e-3) -> dict[str, tuple[float, float]]:
    """Per robot geometry that touches the ground: (deepest penetration [m], time [s])."""
    from pydrake.systems.framework import DiagramBuilder

    builder = DiagramBuilder()
    world = build_world(footfall.get_robot(plan.robot), plan.terrain, builder=builder)
    diagram = builder.Build()
    root = diagram.CreateDefaultContext()
    plant, scene = world.plant, world.scene_graph
    plant_context = plant.GetMyContextFromRoot(root)
    scene_context = scene.GetMyContextFromRoot(root)
    inspector = scene.model_inspector()
    ref = make_reference(plan, 1)
    worst: dict[str, tuple[float, float]] = {}
    for t in np.arange(ref.t[0], ref.t[-1], dt):
        q, _, _ = ref.state(float(t))
        plant.SetPositions(plant_context, world.robot_instance, q)
        query = scene.get_query_output_port().Eval(scene_context)
        for pair in query.ComputePointPairPenetration():
            for g in (pair.id_A, pair.id_B):
                if g in world.body_geometries:
                    name = inspector.GetName(g)
                    if name not in worst or pair.depth > worst[name][0]:
                        worst[name] = (float(pair.depth), float(t))
    return worst


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("plan", help="a plan file, or a gait name to plan")
    ap.add_argument("--robot", default="sagittal_littledog")
    args = ap.parse_args()
    if args.plan.endswith(".json"):
        plan = Plan.load(args.plan)
    else:
        plan = footfall.plan(args.plan, robot=args.robot)
    found = penetrations(plan)
    if not found:
        print("no robot geometry but the feet touches the ground along the plan")
    for name, (depth, t) in found.items():
        knot = int(np.argmin(np.abs(plan.t - t)))
        print(f"{name:40s} {1000 * depth:6.1f} mm deep at t = {t:.3f} s (knot {knot})")


if __name__ == "__main__":
    main()
