"""Probe: side-view stick figures of a simulation at a few times, beside the plan.

    python lab/sim_frames.py --robot sagittal_littledog --gait walk --controller pd \
        --out /tmp/frames.png
"""

from __future__ import annotations

import argparse

import numpy as np


def links(robot, q, plant, ctx):
    """World (x, z) of each body's origin and of the foot centres."""
    plant.SetPositions(ctx, q)
    out = {}
    for name in ["body"] + [f.frame for f in robot.feet]:
        out[name] = plant.GetBodyByName(name).EvalPoseInWorld(ctx).translation()[[0, 2]]
    for f in robot.feet:
        X = plant.GetBodyByName(f.frame).EvalPoseInWorld(ctx)
        out[f.name + "_foot"] = X.multiply(np.asarray(f.centre))[[0, 2]]
        out[f.name + "_knee"] = X.translation()[[0, 2]]
        hip = plant.GetJointByName(f.hip_joint)
        out[f.name + "_hip"] = hip.child_body().EvalPoseInWorld(ctx).translation()[[0, 2]]
    return out


def draw(ax, robot, pts, colour, alpha=1.0):
    for f in robot.feet:
        xs = [pts[f.name + "_hip"][0], pts[f.name + "_knee"][0], pts[f.name + "_foot"][0]]
        zs = [pts[f.name + "_hip"][1], pts[f.name + "_knee"][1], pts[f.name + "_foot"][1]]
        ax.plot(xs, zs, "-o", color=colour, alpha=alpha, ms=3)
    hips = [pts[f.name + "_hip"] for f in robot.feet]
    ax.plot([h[0] for h in hips], [h[1] for h in hips], "-", color=colour, lw=4, alpha=alpha)


def main():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import footfall
    from footfall.sim import simulate

    ap = argparse.ArgumentParser()
    ap.add_argument("--robot", default="sagittal_littledog")
    ap.add_argument("--gait", default="walk")
    ap.add_argument("--controller", default="pd")
    ap.add_argument("--strides", type=int, default=2)
    ap.add_argument("--frames", type=int, default=12)
    ap.add_argument("--contact", default="point")
    ap.add_argument("--out", default="/tmp/frames.png")
    args = ap.parse_args()
    plan = footfall.plan(args.gait, robot=args.robot)
    res = simulate(plan, strides=args.strides, controller=args.controller, contact=args.contact)
    print(res.summary())
    robot = plan.robot_model()
    plant = robot.make_plant()
    ctx = plant.CreateDefaultContext()
    from footfall.sim.reference import make_reference

    ref = make_reference(plan, strides=args.strides)
    t_end = res.log.t[-1]
    times = np.linspace(0, t_end, args.frames)
    cols = (args.frames + 1) // 2
    fig, axes = plt.subplots(2, cols, figsize=(3.2 * cols, 6), sharey=True)
    for ax, t in zip(axes.ravel(), times):
        k = int(np.searchsorted(res.log.t, t))
        k = min(k, len(res.log.t) - 1)
        draw(ax, robot, links(robot, ref.positions(t), plant, ctx), "tab:green", 0.5)
        draw(ax, robot, links(robot, res.log.q[k], plant, ctx), "k")
        ax.axhline(0, color="brown")
        x0 = res.log.q[k, 0]
        ax.set_xlim(x0 - 0.2, x0 + 0.2)
        ax.set_ylim(-0.01, 0.22)
        ax.set_aspect("equal")
        ax.set_title(f"t={t:.3f}", fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out, dpi=80)
    print("wrote", args.out)


if __name__ == "__main__":
    main()
