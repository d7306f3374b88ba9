"""`footfall gaits`: list the registered gaits and their parameters."""

from __future__ import annotations


def register(sub) -> None:
    p = sub.add_parser(
        "gaits",
        help="list the gaits with their parameters",
        description="List the registered gaits: schedule, speed [m/s], stride [m], "
        "period [s], knots, friction mu, clearance [m], and the robots each suits.",
    )
    p.add_argument("--robot", help="only the gaits made for this robot (see `footfall robots`)")
    p.set_defaults(func=run)


def run(args) -> int:
    from footfall.gaits import GAITS
    from footfall.robot import get_robot

    robot = get_robot(args.robot).name if args.robot else None
    head = f"{'speed':>9} {'stride':>8} {'period':>8} {'knots':>5} {'mu':>4} {'eps':>7}"
    print(f"{'gait':<10} {head}")
    for g in GAITS.values():
        if robot is not None and not g.suits(robot):
            continue
        print(
            f"{g.name:<10} {g.speed:>5.2f} m/s {g.stride:>6.3f} m {g.period:>6.3f} s "
            f"{g.knots:>5} {g.friction:>4.1f} {g.clearance:>5.3f} m   {g.description}"
        )
        for foot, row in zip(g.feet, g.schedule):
            print(f"{'':>12}{foot:>6}: " + "".join("#" if s else "." for s in row))
        print(f"{'':>12}robots: {', '.join(g.robots) if g.robots else 'any'}")
        if g.mirrored:
            print(f"{'':>12}half a stride: the other half is its mirror image (left and right)")
        if g.nlp_options:
            opts = ", ".join(f"{k}={v}" for k, v in g.nlp_options.items())
            print(f"{'':>12}options: {opts}")
    print(
        "\nschedules: '#' = stance, '.' = swing; pass your own with "
        "`footfall plan GAIT --schedule 'front=...;back=...'`"
    )
    return 0
