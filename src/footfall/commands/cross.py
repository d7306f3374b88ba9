"""`footfall cross --terrain NAME [--refine] [--simulate]`: choose contact
sequence and footholds (MIQP), then optionally make the motion exact (NLP)
and run it in Drake's physics."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from footfall.commands import writable_folder
from footfall.errors import FootfallError, ParameterError
from footfall.pipeline import DEFAULT_FOOTHOLD_MODE, FOOTHOLD_MODES, NLP_GUESSES

HELP = "plan a terrain crossing with the mixed-integer planner (contacts and footholds)"
DESCRIPTION = """\
Plan a crossing of a terrain with the mixed-integer planner (paper section IV.B):
the planner chooses when each foot is on the ground and where, with a planar
centroidal model, McCormick-relaxed torque and one region per foot and knot.

Without --refine/--simulate, writes into --out DIR:
  plan.json       the plan (method "miqp"), with the solver report (status, gap,
                  time, nodes, problem size), the torque relaxation error per
                  interval and the reach error per knot in "extra"
  crossing.png    terrain, footholds, COM path; relaxation and reach errors
  modes.png, joints.png, body.png, forces.png, feet.png   (footfall.viz)
  animation.html  3D replay (unless --no-animation)

With --refine and/or --simulate, runs the pipeline
  miqp -> nlp (the MIQP's schedule and footholds on the exact multibody model)
       -> check (physics recomputed with Drake from the plan)
       -> sim (Drake simulation on the same terrain: one box per segment)
prints a stage table and writes DIR/miqp/plan.json, DIR/nlp/plan.json,
DIR/nlp/check.json, DIR/sim/sim.json (+ sim_tracking.png, sim.html) and
DIR/pipeline.json (every stage's outcome). The outputs of the stages that
succeeded are written even when a later stage fails; the command then names
the stage and the reason and exits 1. Pipeline defaults: 20 knots, swings of
at least 2 knots, a 60 s MIQP time limit and a 5% gap.

Terrains: flat, gap, gaps, stepping_stones, step_up, step_down, or a JSON file
{"name": ..., "regions": [{"x_min": .., "x_max": .., "height": ..}, ...]} [m].
"""


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "cross",
        help=HELP,
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--terrain",
        default="gap",
        metavar="NAME|FILE",
        help="registered terrain or terrain JSON file (default: gap)",
    )
    p.add_argument(
        "--start",
        type=float,
        default=None,
        metavar="X",
        help="COM x at the start [m] (default: the terrain's suggestion)",
    )
    p.add_argument(
        "--goal",
        type=float,
        default=None,
        metavar="X",
        help="COM x at the end [m] (default: the terrain's suggestion)",
    )
    p.add_argument(
        "--knots",
        type=int,
        default=None,
        metavar="N",
        help="knots N (default: 10, or 20 with --refine/--simulate; the MIQP's solve time "
        "grows steeply with N)",
    )
    p.add_argument(
        "--duration",
        type=float,
        default=None,
        metavar="T",
        help="total time [s] (default: distance / 0.3 m/s)",
    )
    p.add_argument(
        "--partitions",
        type=int,
        default=1,
        metavar="M",
        help="McCormick pieces per bilinear torque term (default: 1, the plain envelope)",
    )
    p.add_argument(
        "--friction",
        type=float,
        default=1.0,
        metavar="MU",
        help="Coulomb friction coefficient (default: 1.0)",
    )
    p.add_argument(
        "--flight", action="store_true", help="allow knots with both feet off the ground"
    )
    p.add_argument(
        "--max-switches", type=int, default=None, metavar="K", help="at most K lift-offs per foot"
    )
    p.add_argument(
        "--min-swing",
        type=int,
        default=None,
        metavar="K",
        help="a foot that lifts off stays off at least K knots (default: 1, or 2 with "
        "--refine/--simulate)",
    )
    p.add_argument(
        "--min-stance",
        type=int,
        default=1,
        metavar="K",
        help="a foot that lands stays down at least K knots (default: 1)",
    )
    p.add_argument(
        "--max-foot-spread",
        type=float,
        default=None,
        metavar="D",
        help="the feet at most D [m] apart in x at every knot: shorter steps; at least the "
        "standing pose's 0.202 m (default: no bound)",
    )
    p.add_argument(
        "--handover",
        type=int,
        default=0,
        metavar="K",
        help="a foot lifts off only after K intervals with both feet down, so that it can "
        "unload first, as rigid contact needs (default: 0, no constraint)",
    )
    p.add_argument(
        "--solver", default="scip", choices=("scip", "gurobi"), help="MIQP solver (default: scip)"
    )
    p.add_argument(
        "--time-limit",
        type=float,
        default=None,
        metavar="S",
        help="MIQP solver time limit [s] (default: 120, or 60 with --refine/--simulate)",
    )
    p.add_argument(
        "--gap",
        type=float,
        default=None,
        metavar="G",
        help="relative optimality gap to stop at (default: 0.01 = 1%%, or 0.05 with "
        "--refine/--simulate)",
    )
    p.add_argument(
        "--node-limit",
        type=int,
        default=None,
        metavar="K",
        help="stop the MIQP after K branch-and-bound nodes (SCIP; default: no limit). "
        "Unlike a time limit, it gives the same plan on any machine",
    )
    p.add_argument(
        "--out",
        type=Path,
        default=Path("out/cross"),
        metavar="DIR",
        help="output folder (default: out/cross)",
    )
    p.add_argument("--no-animation", action="store_true", help="skip animation.html")
    p.add_argument("--no-figures", action="store_true", help="write plan.json only")
    p.add_argument("--verbose", action="store_true", help="print the solver log")
    g = p.add_argument_group("pipeline (MIQP -> NLP -> check -> simulation)")
    g.add_argument(
        "--refine",
        action="store_true",
        help="refine the MIQP plan with the NLP on the exact multibody model (same schedule "
        "and footholds), then check its physics",
    )
    g.add_argument(
        "--simulate",
        action="store_true",
        help="run the final plan in Drake's physics on the same terrain",
    )
    g.add_argument(
        "--foothold-mode",
        choices=FOOTHOLD_MODES,
        default=DEFAULT_FOOTHOLD_MODE,
        help="MIQP footholds pick the NLP's terrain segments and seed its guess (guess), or "
        "are also a cost target (target); the other mode is tried if the first does not "
        f"converge (default: {DEFAULT_FOOTHOLD_MODE}: the same success measured, a lower "
        "worst-case time)",
    )
    g.add_argument(
        "--min-com-height",
        type=float,
        default=None,
        metavar="Z",
        help="the NLP's lower bound on the COM height [m] (default: 0.06; the MIQP has no "
        "such bound and its plans often need the body lower than the NLP's usual 0.07)",
    )
    g.add_argument(
        "--force-gating",
        choices=("start", "both"),
        default="start",
        help="when the NLP lets a foot push over an interval: stance at its start (the "
        "paper's eq. 8, default) or at both ends (what rigid contact can deliver)",
    )
    g.add_argument(
        "--nlp-guess",
        choices=NLP_GUESSES,
        default="default",
        help="where the NLP starts: its own guess (default) or the MIQP plan's trajectory "
        "(reference; measured 2-5x fewer iterations on 5 terrains, same success)",
    )
    g.add_argument(
        "--nlp-solver",
        choices=("snopt", "ipopt"),
        default="snopt",
        help="NLP solver (default: snopt)",
    )
    g.add_argument(
        "--contact",
        choices=("point", "hydroelastic"),
        default="point",
        help="simulated contact model (default: point)",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    from footfall import miqp

    args.out = writable_folder(args.out)
    if args.refine or args.simulate:
        return run_pipeline(args)
    stray = [
        flag
        for flag, used in (
            ("--foothold-mode", args.foothold_mode != DEFAULT_FOOTHOLD_MODE),
            ("--min-com-height", args.min_com_height is not None),
            ("--force-gating", args.force_gating != "start"),
            ("--nlp-solver", args.nlp_solver != "snopt"),
            ("--nlp-guess", args.nlp_guess != "default"),
            ("--contact", args.contact != "point"),
        )
        if used
    ]
    if stray:
        raise ParameterError(
            f"{', '.join(stray)} only appl{'y' if len(stray) > 1 else 'ies'} with --refine "
            "or --simulate; add one of those"
        )
    _defaults(args, knots=10, min_swing=1, time_limit=120.0, gap=0.01)
    crossing = miqp.build_crossing(
        args.terrain,
        start=args.start,
        goal=args.goal,
        knots=args.knots,
        duration=args.duration,
        partitions=args.partitions,
        friction=args.friction,
        flight=args.flight,
        max_switches=args.max_switches,
        min_swing_knots=args.min_swing,
        min_stance_knots=args.min_stance,
        handover_knots=args.handover,
        max_foot_spread=args.max_foot_spread,
    )
    size = crossing.size()
    task = crossing.task
    print(
        f"crossing {crossing.terrain.name!r} from x = {task.start:.3f} to {task.goal:.3f} m: "
        f"{task.knots} knots, h = {crossing.h:.3f} s, M = {task.partitions}; "
        f"{size['variables']} variables ({size['binaries']} binary), "
        f"{size['linear_constraints']} linear constraints"
    )
    sys.stdout.flush()
    plan = miqp.solve_crossing(
        crossing,
        solver=args.solver,
        time_limit=args.time_limit,
        gap=args.gap,
        verbose=args.verbose,
        **_node_limit(args),
    )
    out: Path = args.out
    path = plan.save(out / "plan.json")
    s = plan.solver
    print(
        f"{s['solver']}: {s['status']}, gap {100 * s['gap']:.2f}% "
        f"(bounds {s['dual_bound']:.4g} .. {s['primal_bound']:.4g}), "
        f"{s['solve_time']:.1f} s, {s['nodes']} nodes"
    )
    print(plan.summary().split("\n", 2)[-1])
    e = plan.extra
    print(
        f"torque relaxation error max {e['torque_relaxation_error_max']:.3f} N m; "
        f"reach error max {1000 * e['reach_error_max']:.1f} mm"
        + (
            f" ({len(e['out_of_reach'])} foot-knots more than 1 mm off their leg's arc)"
            if e["out_of_reach"]
            else ""
        )
    )
    if not s.get("optimal"):
        print(
            f"note: the gap limit {100 * args.gap:.2f}% was not reached in the time limit; "
            "the plan is the best found"
        )
    print(f"wrote {path}")
    if not args.no_figures:
        from footfall.miqp.figures import plot_crossing

        print(f"wrote {plot_crossing(plan, out / 'crossing.png')}")
        try:
            from footfall import viz
        except ImportError:
            viz = None
        if viz is not None:
            t0 = time.perf_counter()
            try:
                for p in viz.save_figures(plan, out):
                    print(f"wrote {p}")
                if not args.no_animation:
                    print(
                        f"wrote {viz.save_animation(plan, out / 'animation.html')} "
                        f"({time.perf_counter() - t0:.1f} s)"
                    )
            except FootfallError as err:
                print(f"figures not drawn: {err}", file=sys.stderr)
    return 0


def _node_limit(args) -> dict:
    """The MIQP solve's extra options for --node-limit."""
    if args.node_limit is None:
        return {}
    if args.node_limit < 1:
        raise ParameterError(f"--node-limit must be at least 1, got {args.node_limit}")
    return {"node_limit": int(args.node_limit)}


def _defaults(args, **values) -> None:
    for key, value in values.items():
        if getattr(args, key) is None:
            setattr(args, key, value)


def run_pipeline(args) -> int:
    """MIQP -> NLP -> check -> simulation; exit 0 if every stage passed, 1 if
    one failed (the table says which and why)."""
    from footfall.pipeline import (
        DEFAULT_GAP,
        DEFAULT_KNOTS,
        DEFAULT_MIN_SWING_KNOTS,
        DEFAULT_TIME_LIMIT,
        PIPELINE_MIN_COM_HEIGHT,
        cross_pipeline,
    )

    _defaults(
        args,
        knots=DEFAULT_KNOTS,
        min_swing=DEFAULT_MIN_SWING_KNOTS,
        time_limit=DEFAULT_TIME_LIMIT,
        gap=DEFAULT_GAP,
    )
    if args.knots < 4:
        raise ParameterError(f"--knots must be at least 4, got {args.knots}")
    settings = {
        "start": args.start,
        "goal": args.goal,
        "duration": args.duration,
        "partitions": args.partitions,
        "friction": args.friction,
        "flight": args.flight,
        "max_switches": args.max_switches,
        "min_stance_knots": args.min_stance,
        "handover_knots": args.handover,
        "max_foot_spread": args.max_foot_spread,
    }

    def progress(line: str) -> None:
        print(line, flush=True)

    result = cross_pipeline(
        args.terrain,
        refine=args.refine,
        simulate=args.simulate,
        knots=args.knots,
        min_swing_knots=args.min_swing,
        time_limit=args.time_limit,
        gap=args.gap,
        foothold_mode=args.foothold_mode,
        min_com_height=(
            PIPELINE_MIN_COM_HEIGHT if args.min_com_height is None else args.min_com_height
        ),
        force_gating=args.force_gating,
        nlp_guess=args.nlp_guess,
        miqp_settings=settings,
        miqp_solver=args.solver,
        miqp_options=_node_limit(args) or None,
        nlp_solver=args.nlp_solver,
        sim_options={"contact": args.contact},
        out=args.out,
        figures=not args.no_figures,
        animation=not args.no_animation,
        progress=progress,
        verbose=args.verbose,
    )
    print()
    print(result.table())
    for stage in result.stages:
        for path in stage.files:
            print(f"wrote {path}")
    if result.out is not None:
        print(f"wrote {result.out / 'pipeline.json'}")
    return 0 if result.ok else 1
