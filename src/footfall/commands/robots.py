"""`footfall robots`: list the registered robots."""

from __future__ import annotations


def register(sub) -> None:
    p = sub.add_parser(
        "robots",
        help="list the robots with their joints and feet",
        description="List the registered robots: mass [kg], actuated joints with their "
        "effort [N m] and speed [rad/s] limits, feet, and the gaits made for each.",
    )
    p.add_argument(
        "--json",
        metavar="NAME",
        help="print robot NAME as a robot file instead: edit it (URDF, feet, options) and "
        "pass it as --robot FILE.json",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    from footfall.gaits import GAITS
    from footfall.robot import ROBOTS, get_robot

    if args.json:
        import json

        print(json.dumps(get_robot(args.json).to_dict(), indent=2))
        return 0
    for robot in ROBOTS.values():
        lim = robot.limits()
        joints = [
            f"{name} ({lim['effort_upper'][k]:g} N m, {lim['v_upper'][i]:g} rad/s)"
            for k, (name, i) in enumerate(robot.actuated_joints)
        ]
        feet = ", ".join(
            f"{f.name} ({'rolling ' if f.rolling else ''}{1000 * f.radius:g} mm sphere)"
            for f in robot.feet
        )
        gaits = ", ".join(g.name for g in GAITS.values() if g.suits(robot.name))
        print(f"{robot.name}: {robot.description}")
        print(f"    mass {robot.mass:.3f} kg; URDF {robot.urdf_path}")
        print(f"    joints: {', '.join(joints)}")
        print(f"    feet: {feet}")
        print(f"    gaits: {gaits}")
        print(f"    simulated with: the {robot.controller} controller (`footfall simulate`)")
    return 0
