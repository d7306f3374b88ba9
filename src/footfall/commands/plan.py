"""`footfall plan GAIT`: optimize one gait cycle and write plan, figures and animation."""

from __future__ import annotations

from pathlib import Path

from footfall.commands import DefaultsHelpFormatter, finite_float, number_in, writable_folder
from footfall.errors import FootfallError, ParameterError
from footfall.nlp.options import COSTS, DEFAULT_MIN_COM_HEIGHT
from footfall.nlp.solve import DEFAULT_SOLVER, SOLVERS
from footfall.plan import INTEGRATIONS

# Sizes past these cannot be meant (100000 knots ran for minutes at 1.6 GB);
# they are refused before any work.
KNOTS = (5, 200)
SPEED = (0.0, 3.0)  # [m/s]
STRIDE = (0.0, 1.0)  # [m]


def register(sub) -> None:
    p = sub.add_parser(
        "plan",
        help="optimize a gait with the fixed-mode NLP",
        description=(
            "Optimize one cycle of a gait with the fixed-mode NLP (paper §III.B) and write "
            "DIR/plan.json, figures (PNG) and DIR/animation.html."
        ),
        formatter_class=DefaultsHelpFormatter,
    )
    p.add_argument("gait", help="gait name (see `footfall gaits`)")
    p.add_argument(
        "--speed",
        type=number_in(*SPEED, "m/s", open_lo=True),
        help=f"mean forward speed [m/s], up to {SPEED[1]:g} (default: the gait's)",
    )
    p.add_argument(
        "--stride",
        type=number_in(*STRIDE, "m", open_lo=True),
        help=f"forward travel per cycle [m], up to {STRIDE[1]:g} (default: the gait's)",
    )
    p.add_argument(
        "--knots",
        type=number_in(*KNOTS, whole=True),
        help=f"number of knots N, {KNOTS[0]}-{KNOTS[1]} (default: the gait's; not with "
        "--schedule, whose length is the knots)",
    )
    p.add_argument(
        "--friction",
        "--mu",
        type=number_in(0.0, 10.0, open_lo=True),
        dest="friction",
        help="friction coefficient mu [-] (default: the gait's)",
    )
    p.add_argument(
        "--clearance",
        "--epsilon",
        type=number_in(0.0, 0.1, "m"),
        dest="clearance",
        help="swing-foot clearance epsilon [m] (default: the gait's)",
    )
    p.add_argument(
        "--schedule",
        help="custom contact schedule: 'front=#..##;back=##..#', or a .json/.txt file "
        f"({KNOTS[0]}-{KNOTS[1]} knots)",
    )
    p.add_argument(
        "--robot",
        help="robot to plan for: a name (see `footfall robots`) or a robot file "
        "(.json; `footfall robots --json NAME` prints one to start from); default: the "
        "robot the gait is made for, else planar_littledog",
    )
    p.add_argument(
        "--period-slack",
        type=number_in(0.0, 1.0),
        help="let the cycle last T (1 +- SLACK) instead of exactly T = stride / speed "
        "(the paper: 0.1); the plan then moves faster or slower than asked [-]",
    )
    p.add_argument(
        "--min-com-height",
        type=finite_float,
        help="lower bound on COM height [m], below the robot's longest leg (default: "
        f"{DEFAULT_MIN_COM_HEIGHT}, or the robot's or the gait's)",
    )
    p.add_argument(
        "--max-tilt",
        type=finite_float,
        help="the body's largest angle from level about each of its axes [rad], up to pi/3 "
        "(default: pi/3)",
    )
    p.add_argument(
        "--force-gating",
        choices=["start", "both"],
        help="a foot may push over an interval if in stance at its start (paper eq. 8, "
        "default) or at both ends (rigid contact: no push on a foot lifting off; the "
        "default of the rigid-* gaits)",
    )
    p.add_argument(
        "--integration",
        choices=list(INTEGRATIONS),
        help="how the knots are read over an interval: backward_euler (the paper's eq. 6, "
        "default) or trapezoidal (the COM follows each interval's force exactly, a landing "
        "foot arrives at rest; what --controller mpc follows)",
    )
    p.add_argument(
        "--cost",
        choices=COSTS,
        default="shaped",
        help="cost: 'shaped' (default) or 'paper' (eq. 5 exactly; on the 3D robot, the "
        "Underactuated course's LittleDog cost, hip roll weighted 5)",
    )
    p.add_argument(
        "--solver",
        choices=SOLVERS,
        default=DEFAULT_SOLVER,
        help="NLP solver: ipopt (CasADi, exact Hessians) or snopt (Drake's, as in the paper)",
    )
    p.add_argument(
        "--solver-option",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="solver option, repeatable, e.g. 'max_iter=500' (IPOPT) or "
        "'Major iterations limit=500' (SNOPT)",
    )
    p.add_argument(
        "--compiled",
        action="store_true",
        help="evaluate the NLP's functions as compiled C (IPOPT): about twice as fast a "
        "solve, after a build of a few seconds once per problem structure (cached on disk); "
        "needs a C compiler",
    )
    p.add_argument(
        "--keep-failed",
        action="store_true",
        help="save the plan even if the solver fails (the command still exits 1)",
    )
    p.add_argument("--out", type=Path, help="output folder (default: runs/GAIT)")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--no-animation", action="store_true", help="skip the HTML animation")
    p.add_argument(
        "--strides",
        type=number_in(1, 100, whole=True),
        default=3,
        help="gait cycles shown in the animation, 1-100 (the simulation runs its own, see "
        "`footfall simulate --strides`)",
    )
    p.add_argument(
        "--simulate",
        action="store_true",
        help="also run the plan in Drake's physics (see `footfall simulate`)",
    )
    p.set_defaults(func=run)


def read_schedule(text: str, feet):
    """The --schedule string or file as a bool array [feet, N], refused when
    its size cannot be meant."""
    from footfall.gaits import parse_schedule

    schedule = parse_schedule(text, feet)
    n = schedule.shape[1]
    if not KNOTS[0] <= n <= KNOTS[1]:
        raise ParameterError(
            f"--schedule has {n} knots; give {KNOTS[0]}-{KNOTS[1]} (one entry per knot and foot)"
        )
    return schedule


def parse_options(items: list[str]) -> dict:
    out = {}
    for item in items:
        if "=" not in item:
            raise ParameterError(f"--solver-option takes KEY=VALUE, got {item!r}")
        k, v = item.split("=", 1)
        out[k.strip()] = v.strip()
    return out


def run(args) -> int:
    import footfall
    from footfall.errors import SolveFailedError
    from footfall.nlp import NlpOptions

    gait = footfall.get_gait(args.gait)
    schedule = None
    if args.schedule is not None:
        if args.knots is not None:
            raise ParameterError(
                "--knots and --schedule both set the knots (a schedule has one entry per "
                "knot); give one of them"
            )
        schedule = read_schedule(args.schedule, gait.feet)
    out = writable_folder(args.out or Path("runs") / gait.name)
    # the NLP options given on the command line; the others keep their defaults
    given = ("min_com_height", "force_gating", "period_slack", "integration", "max_tilt")
    kwargs = {name: getattr(args, name) for name in given if getattr(args, name) is not None}
    robot = footfall.get_robot(gait.robot if args.robot is None else args.robot)
    options = NlpOptions.for_gait(gait, robot, cost=args.cost, **kwargs)
    try:
        plan = footfall.plan(
            gait,
            speed=args.speed,
            stride=args.stride,
            knots=args.knots,
            friction=args.friction,
            clearance=args.clearance,
            schedule=schedule,
            robot=robot,
            solver=args.solver,
            solver_options=parse_options(args.solver_option),
            compiled=args.compiled,
            keep_failed=args.keep_failed,
            options=options,
        )
    except SolveFailedError as e:
        raise FootfallError(str(e)) from None
    print(plan.summary())
    report = plan.check()
    print(
        f"physics check (Drake, from the plan): {'pass' if report.ok else 'FAIL'}, "
        f"worst residual {report.max_violation:.2e}"
    )
    for check in report.warnings():
        print(f"  note, {check.name}: {check.detail}")
    write_outputs(
        plan,
        out,
        figures=not args.no_figures,
        animation=not args.no_animation,
        strides=args.strides,
    )
    if args.simulate:
        from footfall.commands.simulate import simulate_and_report

        result = simulate_and_report(plan, out / "sim")
        if result.fell and any(c.name == "liftoff_impulse" for c in report.warnings()):
            print(
                "hint: this plan lets a foot push while it lifts off (the liftoff_impulse note "
                "above), which rigid contact cannot deliver; the gaits planned for rigid contact "
                "(amble, shuffle: `footfall plan shuffle --simulate`) are the ones the simulation "
                "follows"
            )
    return 0 if plan.succeeded else 1


def write_outputs(plan, out: Path, figures: bool = True, animation: bool = True, strides: int = 3):
    out.mkdir(parents=True, exist_ok=True)
    path = plan.save(out / "plan.json")
    print(f"wrote {path}")
    if figures:
        from footfall.viz import plot_snapshot, save_figures

        for f in save_figures(plan, out) + [plot_snapshot(plan, out / "snapshot.png")]:
            print(f"wrote {f}")
    if animation:
        from footfall.viz import save_animation

        print(f"wrote {save_animation(plan, out / 'animation.html', strides=strides)}")
