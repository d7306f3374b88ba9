"""Probe: the base wrench a plan needs from outside when it is replayed with
its own contact forces (dynamic consistency between knots).

Along the backward-Euler reading of the plan (velocity linear between the knot
velocities, acceleration their difference quotient, position the cubic Hermite
through the knots), inverse dynamics with the planned forces applied at the
feet's contact points leaves a residual on the unactuated base rows [N, N m];
the actuated rows are the joint torques the plan needs [N m].

    python lab/replay_residual.py --robot sagittal_littledog --gait walk [--knots 41]
"""

from __future__ import annotations

import argparse

import numpy as np


def replay(plan, robot, samples_per_interval: int = 10):
    from pydrake.multibody.tree import JacobianWrtVariable
    from pydrake.trajectories import PiecewisePolynomial

    plant = robot.make_plant()
    ctx = plant.CreateDefaultContext()
    B = plant.MakeActuationMatrix()
    unact = np.flatnonzero(np.abs(B).sum(axis=1) == 0)
    act = np.flatnonzero(np.abs(B).sum(axis=1) > 0)
    pp = PiecewisePolynomial.CubicHermite(plan.t, plan.q.T, plan.v.T)
    frames = [plant.GetFrameByName(f.frame) for f in plan.feet]
    res, tau = [], []
    for n in range(plan.knots - 1):
        h = plan.t[n + 1] - plan.t[n]
        a = (plan.v[n + 1] - plan.v[n]) / h
        for s in np.linspace(0.0, 1.0, samples_per_interval, endpoint=False)[1:] if False else np.linspace(0.0, 1.0, samples_per_interval + 1)[1:]:
            t = plan.t[n] + s * h
            q = pp.value(t).ravel()
            v = (1 - s) * plan.v[n] + s * plan.v[n + 1]
            plant.SetPositions(ctx, q)
            plant.SetVelocities(ctx, v)
            f = plant.CalcMassMatrix(ctx) @ a + plant.CalcBiasTerm(ctx) - plant.CalcGravityGeneralizedForces(ctx)
            for foot, frame in zip(plan.feet, frames):
                F = foot.force[n]
                if not F.any():
                    continue
                p = np.asarray(foot.point, dtype=float)
                if foot.rolling:  # the material point of the sphere that touches now
                    R = frame.CalcPoseInWorld(ctx).rotation().matrix()
                    p = p + R.T @ np.array([0.0, 0.0, -foot.radius])
                J = plant.CalcJacobianTranslationalVelocity(
                    ctx, JacobianWrtVariable.kV, frame, p, plant.world_frame(), plant.world_frame()
                )
                f -= J.T @ F
            res.append(f[unact])
            tau.append(f[act])
    return np.array(res), np.array(tau)


def main():
    import footfall
    from footfall.robot import get_robot

    ap = argparse.ArgumentParser()
    ap.add_argument("--robot", default="sagittal_littledog")
    ap.add_argument("--gait", default="walk")
    ap.add_argument("--knots", type=int)
    args = ap.parse_args()
    robot = get_robot(args.robot)
    plan = footfall.plan(args.gait, robot=args.robot, knots=args.knots)
    res, tau = replay(plan, robot)
    mg = plan.mass * 9.81
    force = np.linalg.norm(res[:, :2], axis=1)
    print(f"{args.robot} {args.gait} N={plan.knots}: base residual force RMS {np.sqrt(np.mean(force**2)):.2f} N "
          f"({np.sqrt(np.mean(force**2)) / mg:.3f} mg), max {force.max():.2f} N; moment RMS "
          f"{np.sqrt(np.mean(res[:, 2] ** 2)):.3f} N m; joint torque max {np.abs(tau).max(axis=0).round(2)} N m")


if __name__ == "__main__":
    main()
