"""`footfall compare [--tasks ...] [--out DIR]`: both planners on a set of
tasks, checked and simulated; a Markdown report with a table and a figure."""

from __future__ import annotations

import argparse
from pathlib import Path

from footfall.commands import add_miqp_limits, writable_folder
from footfall.errors import ParameterError

DESCRIPTION = """\
Solve each task with three methods and compare them with numbers measured in
this run (never from stored results):

  nlp       the fixed-mode NLP with a given schedule (a periodic gait on flat
            ground; a rest-to-rest crossing, two steps per cycle, on a terrain)
  miqp      the mixed-integer planner: it chooses contacts and footholds
  miqp+nlp  the pipeline: the MIQP's schedule refined by the NLP

Each plan is checked (footfall.checks) and simulated in Drake on its terrain.
Writes DIR/report.md (findings and a table per task and method: solve time,
success, cost, torque relaxation error, reach violation, momentum residual,
physics check, simulated survival, distance and tracking error),
DIR/report.png, DIR/results.json and every plan and simulation under
DIR/TASK/METHOD/. A task that fails is a row naming the stage that failed.

Tasks: walk-0.2, walk-0.4, walk-0.6, run, and every terrain (flat, gap, gaps,
stepping_stones, step_up, step_down); groups: all (default), quick
(walk-0.4 and gap, the MIQP stopped at its root node: a couple of minutes,
the same plans on any machine), walk, terrains.
The full set takes about a minute per task (the MIQP's time limit).
"""


def register(sub) -> None:
    p = sub.add_parser(
        "compare",
        help="compare the NLP, the MIQP and the MIQP -> NLP pipeline on a set of tasks",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--tasks",
        nargs="+",
        metavar="TASK",
        help="task or group names (default: all; see above)",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="the quick set (walk-0.4, gap) with the MIQP stopped at its root node, for CI",
    )
    p.add_argument(
        "--methods",
        nargs="+",
        choices=("nlp", "miqp", "miqp+nlp"),
        default=None,
        help="methods to run (default: all three)",
    )
    add_miqp_limits(p, per=" per task", node_default="no limit; 1 with --quick")
    p.add_argument(
        "--no-simulation", action="store_true", help="skip the Drake simulation of each plan"
    )
    p.add_argument(
        "--out",
        type=Path,
        default=Path("runs/compare"),
        metavar="DIR",
        help="output folder (default: runs/compare)",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    from footfall.comparison import GROUPS, METHODS, Settings, compare, resolve_tasks

    args.out = writable_folder(args.out)
    if args.quick:
        given = [f"--{n.replace('_', '-')}" for n in ("tasks", "node_limit") if getattr(args, n)]
        if given:
            raise ParameterError(
                f"--quick is the task set {' and '.join(GROUPS['quick'])} with the MIQP stopped "
                f"at its root node; {' and '.join(given)} would change it: drop one"
            )
    settings = Settings.quick() if args.quick else Settings()
    for name in ("time_limit", "node_limit", "knots"):
        if getattr(args, name) is not None:
            setattr(settings, name, getattr(args, name))
    settings.simulate = not args.no_simulation
    settings.validate()  # before any solve
    names = args.tasks or (["quick"] if args.quick else ["all"])
    tasks = resolve_tasks(names)  # unknown names fail here, before any solve
    methods = tuple(args.methods) if args.methods else METHODS
    print(
        f"comparing {', '.join(methods)} on {len(tasks)} task(s): "
        f"{', '.join(t.name for t in tasks)} ({settings.describe()})",
        flush=True,
    )

    def progress(line: str) -> None:
        print(line, flush=True)

    result = compare(
        [t.name for t in tasks],
        methods=methods,
        settings=settings,
        out=args.out,
        progress=progress,
    )
    print(f"done in {result.wall_time:.0f} s")
    for name in ("report.md", "report.png", "results.json"):
        print(f"wrote {args.out / name}")
    return 0
