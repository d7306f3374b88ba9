"""Which perturbations each gait survives in simulation.

For each gait, runs the plan for K strides (default 5) under: no
perturbation; forward and backward pushes of increasing size (an impulse on
the body at the middle of the second stride); friction from 0.5x to 1.5x the
plan's; and a mass error of -10% and +10% (the controller keeps the URDF's
masses). Prints one table row per gait and perturbation: survived or fell
(when, why), distance and mean speed against the plan. A synthetic
double-support sway (no stepping) is included as a reference row set.

    python benchmarks/perturbation_table.py [--robot planar_littledog]
        [--gaits ds-walk-0.1 ds-walk-0.2 amble shuffle walk run]
        [--strides 5] [--contact point|hydroelastic] [--controller lqr|pd|mpc]
        [--no-sway] [--knots N] [--integration backward_euler|trapezoidal]

The controller is the robot's (``Robot.controller``) unless given. With
``--controller mpc`` two more rows: a 5 ms actuation delay and sensor noise
(:class:`footfall.sim.SensorNoise`); the other controllers take neither.

Gaits: any name of the gait registry (walk, run, rigid-walk, rigid-run,
bound, pronk, amble, shuffle), or ds-walk-0.1 / ds-walk-0.2: walks with
double support at both hand-overs planned with force_gating="both" (0.1 m/s with a 0.05 m
stride, 0.2 m/s with 0.1 m), the plans rigid contact can deliver.

The table is what the README's perturbation numbers come from (issue 17).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

import footfall
import footfall.sim as fs
from footfall.nlp import NlpOptions
from footfall.plan import INTEGRATIONS

PUSHES = (0.25, 0.5, 1.0, -0.25, -0.5, -1.0)  # [N s]
FRICTIONS = (0.5, 0.75, 1.25, 1.5)  # x the plan's mu
MASS_ERRORS = (-0.1, 0.1)
DELAY = 0.005  # [s]


def perturbations(period: float, controller: str | None):
    t_push = 1.5 * period if period > 0 else 0.5
    yield "none", {}
    for j in PUSHES:
        yield f"push {j:+.2f} N s at {t_push:.2f} s", {"push": (t_push, j)}
    for f in FRICTIONS:
        yield f"friction x{f:.2f}", {"friction_scale": f}
    for e in MASS_ERRORS:
        yield f"mass {e:+.0%}", {"mass_error": e}
    if controller == "mpc":  # the others take neither (footfall.sim.simulate)
        yield f"actuation delay {1000 * DELAY:.0f} ms", {"actuation_delay": DELAY}
        yield "sensor noise", {"sensor_noise": fs.SensorNoise()}


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--robot", default="planar_littledog", help="robot name or robot file")
    ap.add_argument(
        "--gaits",
        nargs="+",
        default=["ds-walk-0.1", "ds-walk-0.2", "amble", "shuffle", "walk", "run"],
    )
    ap.add_argument("--strides", type=int, default=5)
    ap.add_argument("--contact", choices=["point", "hydroelastic"], default="point")
    ap.add_argument("--controller", choices=list(fs.CONTROLLERS), help="default: the robot's")
    ap.add_argument("--no-sway", action="store_true", help="skip the double-support reference rows")
    ap.add_argument("--knots", type=int, default=None, help="plan the gaits with this many knots")
    ap.add_argument(
        "--integration",
        choices=list(INTEGRATIONS),
        help="plan the gaits with this integration (default: the robot's; the mpc "
        "controller needs trapezoidal)",
    )
    args = ap.parse_args()

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from test_sim import double_support_plan, rigid_contact_walk

    plans = []
    if not args.no_sway:
        plans.append(
            ("sway", double_support_plan(lambda s: 0.02 * np.sin(2 * np.pi * s), 1.0, True))
        )
    robot = footfall.get_robot(args.robot)
    for g in args.gaits:
        if g.startswith("ds-walk-"):
            speed = float(g.split("-")[-1])
            plan = rigid_contact_walk(speed, speed / 2)
        else:
            extra = {}
            if args.integration is not None:
                gait = footfall.get_gait(g)
                extra["options"] = NlpOptions.for_gait(gait, robot, integration=args.integration)
            plan = footfall.plan(g, robot=robot, knots=args.knots, **extra)
        plans.append((g, plan))
    controller = args.controller or f"{robot.controller} (the robot's)"
    print(f"{robot.name}, controller {controller}, {args.contact} contact, {args.strides} strides")
    print(
        f"{'gait':<11} {'perturbation':<28} {'result':<44} {'distance [m]':>13} {'speed [m/s]':>12}"
    )
    summary = {}
    for name, plan in plans:
        base_fell = None
        for label, opts in perturbations(plan.duration, args.controller):
            t0 = time.perf_counter()
            r = fs.simulate(
                plan,
                strides=args.strides,
                contact=args.contact,
                controller=args.controller,
                **opts,
            )
            m = r.metrics
            if m.fell:
                result = f"FELL at {m.fall_time:.2f} s ({m.fall_reason[:26]})"
            elif not m.finished:
                result = f"up, but stopped at {m.sim_time:.2f} of {m.planned_time:.2f} s"
            elif m.planned_distance > 0.01 and not m.followed:  # the sway goes nowhere
                result = f"up, but only {m.distance / m.planned_distance:.0%} of the distance"
            else:
                result = "survived"
            if label == "none":
                base_fell = m.fell
            elif (
                base_fell
                and "push" in label
                and m.fall_time is not None
                and m.fall_time < opts["push"][0]
            ):
                result = "fell before the push"
            summary.setdefault(name, []).append((label, result == "survived"))
            print(
                f"{name:<11} {label:<28} {result:<44} "
                f"{m.distance:>6.3f}/{m.planned_distance:<6.3f} "
                f"{m.mean_speed:>5.2f}/{m.planned_speed:<5.2f}  "
                f"({time.perf_counter() - t0:.1f} s)",
                flush=True,
            )
    print()
    for name, rows in summary.items():
        ok = [label for label, up in rows if up]
        print(
            f"{name}: survived (up, finished, >= 80% of the distance) {len(ok)}/{len(rows)}: "
            f"{', '.join(ok) if ok else 'none'}"
        )


if __name__ == "__main__":
    main()
