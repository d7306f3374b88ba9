"""Benchmark of the mixed-integer crossing planner: time, gap, relaxation error.

Prints one row per solve: problem size, solver status, the optimality gap
reached, solve time, nodes, the root gap, the torque relaxation error
|tau_relaxed - tau_true| [N m] (max and mean over intervals) and the reach
error [mm].

    python benchmarks/bench_miqp.py                          # N sweep and M sweep
    python benchmarks/bench_miqp.py --sweep n --knots 8 12 16 20 --time-limit 120
    python benchmarks/bench_miqp.py --sweep m --partitions 1 2 4 8 --knots 10
    python benchmarks/bench_miqp.py --sweep h --knots 20 --durations 1.2 1.67 2.2
    python benchmarks/bench_miqp.py --sweep terrains --knots 12
    python benchmarks/bench_miqp.py --sweep terrains --knots 20 --node-limit 1
    python benchmarks/bench_miqp.py --sweep target --time-limit 30 --robot sagittal_littledog

Runs are sequential (the machine is shared); each has its own limit. SCIP is
deterministic for a given problem, but a time limit is wall-clock: on a loaded
machine the same solve gets fewer nodes (compare the node counts). With
``--node-limit`` the rows are the same on any machine, so they can be compared
with the ones recorded in lab/notebook.md (the formulations measured before,
and the numbers of this one); only the times move.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

from footfall import miqp
from footfall.errors import FootfallError
from footfall.miqp.task import DEFAULT_MIN_SWING_KNOTS

HEADER = (
    f"{'terrain':>15} {'N':>3} {'M':>2} {'h s':>5} {'form':>4} {'vars':>5} {'bins':>4} "
    f"{'rows':>5} {'status':>9} {'gap%':>6} {'time s':>6} {'1st s':>5} {'nodes':>6} "
    f"{'root%':>6} {'ws%':>5} "
    f"{'tau max':>7} {'mean':>5} {'reach':>5}  schedule"
)


def run_one(
    terrain: str,
    knots: int,
    partitions: int,
    limits: dict,
    **settings,
) -> dict:
    """Build and solve one case; a dict of the numbers to print. `limits`:
    the solve's time_limit, node_limit, gap and params."""
    t0 = time.perf_counter()
    gap = limits["gap"]
    cr = miqp.build_crossing(terrain, knots=knots, partitions=partitions, **settings)
    built = time.perf_counter() - t0
    size = cr.size()
    row = dict(terrain=terrain, N=knots, M=partitions, h=cr.h, gap_limit=gap, **size)
    try:
        plan = miqp.solve_crossing(cr, **limits)
    except FootfallError as e:
        row.update(
            status=type(e).__name__,
            gap=math.nan,
            solve_time=time.perf_counter() - t0,
            first=math.nan,
            nodes=0,
            root=math.nan,
            search=math.nan,
            tau_max=math.nan,
            tau_mean=math.nan,
            reach=math.nan,
            reached=False,
            note=str(e)[:60],
        )
        return row
    s, e = plan.solver, plan.extra
    ws = s.get("warm_start")
    tau = np.asarray(e["torque_relaxation_error"])
    root = (s["primal_bound"] - s["root_dual_bound"]) / max(abs(s["root_dual_bound"]), 1e-12)
    row.update(
        status=s["status"],
        gap=s["gap"],
        solve_time=s["solve_time"],
        first=built + s.get("first_solution_time", math.nan),
        nodes=s["nodes"],
        root=root,
        # what the tree search took off the warm start's cost
        search=(ws["cost"] / s["primal_bound"] - 1.0) if ws else math.nan,
        tau_max=float(tau.max()),
        tau_mean=float(tau.mean()),
        reach=1000 * e["reach_error_max"],
        reached=bool(s["gap"] <= gap + 1e-9),
        note=plan.gait["schedule"],
    )
    return row


def print_row(r: dict) -> None:
    print(
        f"{r['terrain']:>15} {r['N']:>3} {r['M']:>2} {r['h']:>5.3f} "
        f"{r['variables']:>5} {r['unfixed_binaries']:>4} {r['linear_constraints']:>5} "
        f"{r['status'][:9]:>9} {100 * r['gap']:>6.2f} {r['solve_time']:>6.1f} {r['first']:>5.1f} "
        f"{r['nodes']:>6} {100 * r['root']:>6.1f} {100 * r['search']:>5.1f} "
        f"{r['tau_max']:>7.3f} {r['tau_mean']:>5.2f} {r['reach']:>5.1f}  "
        f"{r['note']}",
        flush=True,
    )


def run_case(args, terrain: str, knots: int, partitions: int, **settings) -> None:
    settings = {"robot": args.robot, "min_swing_knots": args.min_swing, **settings}
    if args.handover:
        settings = {"handover_knots": args.handover, **settings}
    limits = {
        "time_limit": args.time_limit,
        "node_limit": args.node_limit,
        "gap": args.gap,
        "params": {"timing/clocktype": 1} if args.clock == "cpu" else None,
    }
    print_row(run_one(terrain, knots, partitions, limits, **settings))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--sweep", choices=("all", "m", "n", "h", "terrains", "target"), default="all")
    p.add_argument("--terrain", default="gap")
    p.add_argument("--robot", default="planar_littledog", help="robot registry name")
    p.add_argument(
        "--knots",
        type=int,
        nargs="+",
        default=None,
        help="N values (N sweep) or the single N of the M and h sweeps",
    )
    p.add_argument("--partitions", type=int, nargs="+", default=[1, 2, 4, 8])
    p.add_argument(
        "--durations",
        type=float,
        nargs="+",
        default=[1.2, 1.67, 2.2, 2.8],
        help="crossing durations of the h sweep [s]",
    )
    p.add_argument(
        "--time-limit",
        type=float,
        default=None,
        help="per solve [s] (default: 60, or none with --node-limit)",
    )
    p.add_argument(
        "--node-limit",
        type=int,
        default=None,
        help="branch-and-bound nodes per solve: rows that repeat on any machine",
    )
    p.add_argument("--gap", type=float, default=0.01, help="relative gap tolerance (0.01 = 1%%)")
    p.add_argument(
        "--min-swing",
        type=int,
        default=DEFAULT_MIN_SWING_KNOTS,
        metavar="K",
        help="CrossingTask.min_swing_knots (default: the planner's, %(default)s; the node-limit "
        "numbers in lab/notebook.md use 1)",
    )
    p.add_argument(
        "--handover",
        type=int,
        default=0,
        metavar="K",
        help="solve with hand-overs of K double-support intervals before every lift-off "
        "(CrossingTask.handover_knots; default 0: none)",
    )
    p.add_argument(
        "--clock",
        choices=("wall", "cpu"),
        default="wall",
        help="what the time limit and the times measure: wall-clock, or SCIP's CPU time, "
        "which another job on the machine does not inflate (default: wall)",
    )
    args = p.parse_args(argv)
    if args.node_limit is not None:
        limit = f"node limit {args.node_limit}" + (
            f", time limit {args.time_limit:.0f} s" if args.time_limit else ""
        )
    else:
        limit = f"time limit {args.time_limit or miqp.DEFAULT_TIME_LIMIT:.0f} s"
    print(
        f"# footfall MIQP benchmark: SCIP, {limit} ({args.clock} clock) per solve, gap "
        f"tolerance {100 * args.gap:.1f}%, {args.robot}, swings >= {args.min_swing} knots"
        + (f", hand-overs of {args.handover} interval(s)" if args.handover else "")
    )
    print(
        "# bins = binaries left after the bounds fix unreachable regions; root% = (incumbent "
        "- root bound) / root bound; 1st s = build + time to the first plan; ws% = warm start's "
        "cost / final cost - 1 (what the tree search gained); tau = |tau_relaxed "
        "- tau_true| [N m]; reach [mm]"
    )
    print(HEADER)
    if args.sweep in ("all", "n"):
        for n in args.knots or [8, 10, 12, 16, 20]:
            run_case(args, args.terrain, n, 1)
    if args.sweep in ("all", "m"):
        n = (args.knots or [10])[0]
        for m in args.partitions:
            run_case(args, args.terrain, n, m)
    if args.sweep == "h":
        n = (args.knots or [20])[0]
        for d in args.durations:
            run_case(args, args.terrain, n, 1, duration=d)
    if args.sweep in ("terrains", "target"):
        # target: issue 21's case, N = 20 on every terrain with the limits given
        for name in ("flat", "gap", "gaps", "stepping_stones", "step_up", "step_down"):
            for n in args.knots or [12 if args.sweep == "terrains" else 20]:
                run_case(args, name, n, 1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
