"""`footfall cross --terrain NAME [--refine] [--simulate]`: choose contact
sequence and footholds (MIQP), then optionally make the motion exact (NLP),
check it and run it in Drake's physics: one pipeline, one set of defaults."""

from __future__ import annotations

import argparse
from pathlib import Path

from footfall.commands import add_miqp_limits, finite_float, integer, writable_folder
from footfall.errors import ParameterError
from footfall.miqp.solvers import DEFAULT_GAP, DEFAULT_TIME_LIMIT
from footfall.miqp.task import (
    DEFAULT_KNOTS,
    DEFAULT_MIN_SWING_KNOTS,
    DEFAULT_SPEED,
    MAX_DURATION,
    MAX_PARTITIONS,
    CrossingTask,
)

_DEFAULT = {k: f.default for k, f in CrossingTask.__dataclass_fields__.items()}
_DEFAULTS = (
    "Defaults (measured: the 1-knot swings of 12-16 knot plans cannot be refined):\n"
    f"{DEFAULT_KNOTS} knots, swings of at least {DEFAULT_MIN_SWING_KNOTS} knots, "
    f"a duration of distance / {DEFAULT_SPEED} m/s,\na {DEFAULT_TIME_LIMIT:g} s MIQP time "
    f"limit (none when --node-limit is given) and a {100 * DEFAULT_GAP:g}% gap.\n"
)
HELP = "plan a terrain crossing: MIQP contacts and footholds, then NLP, check, simulation"
DESCRIPTION = f"""\
Plan a crossing of a terrain with the mixed-integer planner (paper section IV.B):
it chooses when each foot is on the ground and where, with a planar centroidal
model, McCormick-relaxed torque and one region per foot and knot. Then, as asked,

  --refine    the NLP makes the motion exact on the multibody model (the MIQP's
              schedule and footholds), and the physics of the refined plan is
              recomputed with Drake (footfall.checks)
  --simulate  Drake simulates the final plan on the same terrain (one box per
              contact segment)

Prints a stage table and writes into --out DIR: miqp/plan.json (the solver
report, the torque relaxation error per interval and the reach error per knot
in "extra"), nlp/plan.json, nlp/check.json, sim/sim.json, figures and
animations (unless --no-figures / --no-animation), and pipeline.json (every
stage's outcome). The outputs of the stages that succeeded are written even
when a later stage fails; the command then names the stage and the reason and
exits 1. Bad input is a one-line error with exit status 2, before any output.

{_DEFAULTS}
Terrains: flat, gap, gaps, stepping_stones, step_up, step_down, or a JSON file
{{"name": ..., "regions": [{{"x_min": .., "x_max": .., "height": ..}}, ...]}} [m].
"""

# flags that mean something only with --refine or only with --simulate
NLP_FLAGS = (
    "foothold_mode",
    "min_com_height",
    "force_gating",
    "integration",
    "nlp_guess",
    "nlp_solver",
)
SIM_FLAGS = ("contact", "controller")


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
        "--robot",
        metavar="NAME|FILE",
        help="robot to plan for: a name (see `footfall robots`) or a robot file (.json) "
        "(default: planar_littledog)",
    )
    _miqp_arguments(p.add_argument_group("MIQP: contacts and footholds"))
    _nlp_arguments(p.add_argument_group("NLP refinement and check (with --refine)"))
    _sim_arguments(p.add_argument_group("simulation (with --simulate)"))
    p.add_argument(
        "--out",
        type=Path,
        default=Path("out/cross"),
        metavar="DIR",
        help="output folder (default: out/cross)",
    )
    p.add_argument("--no-animation", action="store_true", help="skip the HTML animations")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.set_defaults(func=run)


def _miqp_arguments(m) -> None:
    """The MIQP's flags: the crossing task and the solve's limits."""
    m.add_argument(
        "--start",
        type=finite_float,
        metavar="X",
        help="COM x at the start [m] (default: the terrain's suggestion)",
    )
    m.add_argument(
        "--goal",
        type=finite_float,
        metavar="X",
        help="COM x at the end [m] (default: the terrain's suggestion)",
    )
    m.add_argument(
        "--duration",
        type=finite_float,
        metavar="T",
        help=f"total time [s], at most {MAX_DURATION:g} (default: distance / {DEFAULT_SPEED} m/s)",
    )
    m.add_argument(
        "--partitions",
        type=integer,
        metavar="M",
        help=f"McCormick pieces per bilinear torque term, 1-{MAX_PARTITIONS} (default: "
        f"{_DEFAULT['partitions']}, the plain envelope)",
    )
    m.add_argument(
        "--friction",
        type=finite_float,
        metavar="MU",
        help=f"Coulomb friction coefficient mu [-] (default: {_DEFAULT['friction']})",
    )
    m.add_argument(
        "--flight", action="store_true", help="allow knots with both feet off the ground"
    )
    m.add_argument("--max-switches", type=integer, metavar="K", help="at most K lift-offs per foot")
    m.add_argument(
        "--min-swing",
        type=integer,
        metavar="K",
        help=f"a foot that lifts off stays off at least K knots (default: "
        f"{DEFAULT_MIN_SWING_KNOTS})",
    )
    m.add_argument(
        "--min-stance",
        type=integer,
        metavar="K",
        help=f"a foot that lands stays down at least K knots (default: "
        f"{_DEFAULT['min_stance_knots']})",
    )
    m.add_argument(
        "--max-foot-spread",
        type=finite_float,
        metavar="D",
        help="the feet at most D [m] apart in x at every knot: shorter steps; at least the "
        "standing pose's 0.202 m (default: no bound)",
    )
    m.add_argument(
        "--min-com-above-feet",
        type=finite_float,
        metavar="Z",
        help="the COM at least Z [m] above every stance foot (default: no bound)",
    )
    m.add_argument(
        "--handover",
        type=integer,
        metavar="K",
        help="a foot lifts off only after K intervals with both feet down, so that it can "
        "unload first, as rigid contact needs (default: 0, no constraint)",
    )
    m.add_argument(
        "--solver", default="scip", choices=("scip", "gurobi"), help="MIQP solver (default: scip)"
    )
    add_miqp_limits(m)
    m.add_argument(
        "--gap",
        type=finite_float,
        metavar="G",
        help=f"relative optimality gap to stop at, in [0, 1) (default: {DEFAULT_GAP:g} = "
        f"{100 * DEFAULT_GAP:g}%%)",
    )
    m.add_argument("--verbose", action="store_true", help="print the MIQP solver's log")


def _nlp_arguments(g) -> None:
    """The NLP refinement's flags (they need --refine)."""
    from footfall.nlp.options import DEFAULT_MIN_COM_HEIGHT
    from footfall.nlp.solve import DEFAULT_SOLVER, SOLVERS
    from footfall.pipeline import DEFAULT_FOOTHOLD_MODE, REFINE_MIN_COM_HEIGHT
    from footfall.plan import INTEGRATIONS

    g.add_argument(
        "--refine",
        action="store_true",
        help="refine the MIQP plan with the NLP on the exact multibody model (same schedule "
        "and footholds), then check its physics",
    )
    g.add_argument(
        "--foothold-mode",
        choices=("guess", "target"),
        help="MIQP footholds pick the NLP's terrain segments and seed its guess (guess), or "
        "are also a cost target (target); the other mode is tried if the first does not "
        f"converge (default: {DEFAULT_FOOTHOLD_MODE})",
    )
    g.add_argument(
        "--min-com-height",
        type=finite_float,
        metavar="Z",
        help=f"the NLP's lower bound on the COM height above z = 0 [m] (default: "
        f"{REFINE_MIN_COM_HEIGHT}; MIQP plans often need the body lower than the NLP's "
        f"usual {DEFAULT_MIN_COM_HEIGHT})",
    )
    g.add_argument(
        "--force-gating",
        choices=("start", "both"),
        help="when the NLP lets a foot push over an interval: stance at its start (the "
        "paper's eq. 8, default) or at both ends (what rigid contact can deliver)",
    )
    g.add_argument(
        "--integration",
        choices=list(INTEGRATIONS),
        help="how the NLP reads its knots over an interval: backward_euler (the paper's "
        "eq. 6, default) or trapezoidal (what --controller mpc follows)",
    )
    g.add_argument(
        "--nlp-guess",
        choices=("default", "reference"),
        help="where the NLP starts: its own guess (default) or the MIQP plan's trajectory "
        "(reference)",
    )
    g.add_argument(
        "--nlp-solver",
        choices=SOLVERS,
        help=f"NLP solver (default: {DEFAULT_SOLVER})",
    )


def _sim_arguments(s) -> None:
    """The simulation's flags (they need --simulate)."""
    from footfall.robot import CONTROLLERS

    s.add_argument(
        "--simulate",
        action="store_true",
        help="run the final plan (refined, else the MIQP's) in Drake's physics on the terrain",
    )
    s.add_argument(
        "--contact",
        choices=("point", "hydroelastic"),
        help="simulated contact model (default: point)",
    )
    s.add_argument(
        "--controller",
        choices=list(CONTROLLERS),
        help="tracking controller (default: the robot's, see `footfall robots`); mpc "
        "re-plans from the measured state and needs --refine --integration trapezoidal",
    )


def _given(args, names) -> list[str]:
    return ["--" + n.replace("_", "-") for n in names if getattr(args, n) is not None]


def run(args) -> int:
    """MIQP -> NLP -> check -> simulation; exit 0 if every stage that was
    asked for passed, 1 if one failed (the table says which and why)."""
    from footfall.pipeline import cross_pipeline

    stray = [] if args.refine else _given(args, NLP_FLAGS)
    if stray:
        raise ParameterError(
            f"{', '.join(stray)} only appl{'y' if len(stray) > 1 else 'ies'} with --refine; "
            "add it, or drop the flag"
        )
    stray = [] if args.simulate else _given(args, SIM_FLAGS)
    if stray:
        raise ParameterError(f"{', '.join(stray)} only applies with --simulate; add it")
    fields = {
        "robot": args.robot,
        "start": args.start,
        "goal": args.goal,
        "knots": args.knots,
        "duration": args.duration,
        "partitions": args.partitions,
        "friction": args.friction,
        "max_switches": args.max_switches,
        "min_swing_knots": args.min_swing,
        "min_stance_knots": args.min_stance,
        "handover_knots": args.handover,
        "max_foot_spread": args.max_foot_spread,
        "min_com_above_feet": args.min_com_above_feet,
    }
    settings = {key: value for key, value in fields.items() if value is not None}
    if args.flight:
        settings["flight"] = True
    nlp = {
        "foothold_mode": args.foothold_mode,
        "min_com_height": args.min_com_height,
        "force_gating": args.force_gating,
        "nlp_guess": args.nlp_guess,
        "nlp_solver": args.nlp_solver,
    }
    if args.integration is not None:
        nlp["nlp_settings"] = {"integration": args.integration}
    sim = {"contact": args.contact, "controller": args.controller}
    sim = {k: v for k, v in sim.items() if v is not None}
    limits = {"time_limit": args.time_limit, "node_limit": args.node_limit, "gap": args.gap}
    # bad values raise in cross_pipeline before it writes anything; the
    # folder check makes and removes only a probe
    out = writable_folder(args.out)
    result = cross_pipeline(
        args.terrain,
        refine=args.refine,
        simulate=args.simulate,
        miqp_settings=settings,
        miqp_solver=args.solver,
        **{k: v for k, v in limits.items() if v is not None},
        **{k: v for k, v in nlp.items() if v is not None},
        sim_options=sim or None,
        out=out,
        figures=not args.no_figures,
        animation=not args.no_animation,
        progress=lambda line: print(line, flush=True),
        verbose=args.verbose,
    )
    print()
    print(result.table())
    for stage in result.stages:
        for path in stage.files:
            print(f"wrote {path}")
    print(f"wrote {out / 'pipeline.json'}")
    return 0 if result.ok else 1
