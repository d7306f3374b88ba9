"""`footfall show PLAN.json`: redraw a plan's figures and animation from its file."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from footfall.commands import number_in, writable_folder
from footfall.errors import FootfallError

HELP = "draw figures and an HTML animation of a plan file"
DESCRIPTION = """\
Redraw the figures of a plan file into a folder:
  modes.png     contact schedule, one row per foot, knot index on x
  joints.png    hip angles [rad] and rates [rad/s] with the URDF limits
  body.png      COM height [m], body pitch [rad], COM x [m] and speed [m/s]
  forces.png    contact forces per foot [N], Fx against the friction bounds +-mu*Fz
  feet.png      foot heights [m] with the clearance epsilon, foot x [m]
  snapshot.png  side-view filmstrip of the robot at a few knots
  animation.html  self-contained 3D replay (Drake Meshcat); opens offline in a browser
"""


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "show",
        help=HELP,
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("plan", metavar="PLAN.json", type=Path, help="a plan file (footfall plan)")
    p.add_argument(
        "--out",
        metavar="DIR",
        type=Path,
        default=None,
        help="folder for the outputs (default: the plan file's folder)",
    )
    p.add_argument(
        "--strides",
        metavar="K",
        type=number_in(1, 100, whole=True),
        default=3,
        help="cycles of a periodic plan to animate, 1-100, each shifted forward by one "
        "stride [m] (default: 3)",
    )
    p.add_argument(
        "--fps",
        metavar="HZ",
        type=number_in(0.0, 240.0, "frames per second", open_lo=True),
        default=30.0,
        help="animation frame rate [1/s] (default: 30)",
    )
    p.add_argument(
        "--no-animation", action="store_true", help="write the PNG figures only, not animation.html"
    )
    p.add_argument(
        "--no-forces",
        action="store_true",
        help="leave the contact-force arrows out of the animation",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from footfall.plan import Plan

    plan = Plan.load(args.plan)  # PlanFileError (a clear message, exit 2) before any output
    out = writable_folder(args.out if args.out is not None else args.plan.resolve().parent)

    from footfall import viz
    from footfall.viz.figures import check_drawable

    check_drawable(plan)  # refuse a plan the viewers cannot draw before writing anything
    print(plan.summary())
    started = time.perf_counter()
    try:
        written = viz.save_figures(plan, out)
        written.append(viz.plot_snapshot(plan, out / "snapshot.png"))
        figures_time = time.perf_counter() - started
        anim_time = None
        if not args.no_animation:
            t0 = time.perf_counter()
            written.append(
                viz.save_animation(
                    plan,
                    out / "animation.html",
                    strides=args.strides,
                    show_forces=not args.no_forces,
                    fps=args.fps,
                )
            )
            anim_time = time.perf_counter() - t0
    except OSError as e:
        raise FootfallError(
            f"cannot write into {out} ({e}); check the folder and its "
            "permissions, or pick another with --out"
        ) from None
    print(f"wrote {len(written)} files to {out}:")
    for p in written:
        print(f"  {p.name:<15} {p.stat().st_size / 1024:8.0f} kB")
    line = f"figures {figures_time:.1f} s"
    if anim_time is not None:
        line += f", animation {anim_time:.1f} s (open {out / 'animation.html'} in a browser)"
    print(line)
    return 0
