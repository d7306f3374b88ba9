"""Benchmark of the mixed-integer crossing planner: time, gap, relaxation error.

Prints one row per solve: problem size, solver status, the optimality gap
reached, solve time, nodes, the root gap, the torque relaxation error
|tau_relaxed - tau_true| [N m] (max and mean over intervals) and the reach
error [mm]. With ``--baseline`` (the default) every case is solved twice, with
the current formulation ("new") and with the previous one ("base":
``strengthen=False``, the cost as one second-order cone, 9 perspective cuts),
in the same run, and a "vs base" column gives the ratio of their times to the
gap, or their gaps when the time limit stopped them.

    python benchmarks/bench_miqp.py                          # N sweep and M sweep
    python benchmarks/bench_miqp.py --sweep n --knots 8 12 16 20 --time-limit 120
    python benchmarks/bench_miqp.py --sweep m --partitions 1 2 4 8 --knots 10
    python benchmarks/bench_miqp.py --sweep h --knots 20 --durations 1.2 1.67 2.2
    python benchmarks/bench_miqp.py --sweep terrains --knots 12 --no-baseline

Runs are sequential (the machine is shared); each has its own time limit.
SCIP is deterministic for a given problem, but its time limit is wall-clock:
on a loaded machine the same solve gets fewer nodes (compare the node counts).

Measured here on 2026-12-13 (2 cores shared with two other jobs, SCIP 10 via
pyscipopt 6.3, default weights, hull regions; gap = the relative gap reached,
"time" = SCIP's clock, 60 s limit):

* N sweep, gap, M = 1, CPU clock: N = 8 optimal in 4.9 s, 10 to 0.26% in 7.5
  s, 12 optimal in 18.8 s, 16 stopped at 4.0%. The 1% target of the tests
  (flat and gap at N = 8) is reached in seconds.
* M sweep, gap, N = 8: M = 1, 2, 4, 8 optimal in 6.0, 9.5, 22.6 and 57 s
  (0.78%); the worst torque relaxation error falls with M: 3.23, 1.55, 0.92,
  0.47 N m (mean 1.54, 0.79, 0.48, 0.40).
* N = 20 on every terrain, wall clock, "new" against "base": flat 2.4% vs
  3.7%, gap 14.4% vs 8.6%, gaps 18.3% vs 8.3%, stepping_stones 30.0% vs
  9.5%, step_up 11.5% vs 10.1%, step_down 11.7% vs 11.5%. At N = 20 the
  current formulation's bound is higher, but in 60 s it finds worse
  incumbents (a third of the nodes: its node LPs carry more cuts). On the gap
  with the CPU clock, the dual / primal bounds were: new 5.677 / 6.509, base
  5.631 / 6.117, strengthen with the one-cone cost 5.632 / 6.087, no
  strengthening with the separable cost 5.732 / 6.101 (6.4%). None reaches 1%.
* N = 20 with ``--handover 1`` (a foot lifts off only after an interval of
  double support), CPU clock: gap to 0.41% in 45.7 s, gaps to 0.22% in 37.5
  s, flat 1.4% and step_up 3.5% at the limit, step_down 11.5%,
  stepping_stones no feasible crossing found in 60 s. The hand-over rule
  removes most schedules; those it keeps are the ones rigid contact can
  follow (see :mod:`footfall.gaits`, the amble).
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

from footfall import miqp
from footfall.errors import FootfallError

#: The previous formulation, for the baseline rows.
BASELINE = {
    "settings": {"strengthen": False},
    "solver": {"cost_form": "soc", "perspective_cuts": 9},
}
CURRENT: dict[str, dict] = {"settings": {}, "solver": {}}

HEADER = (
    f"{'terrain':>15} {'N':>3} {'M':>2} {'h s':>5} {'form':>4} {'vars':>5} {'bins':>4} "
    f"{'rows':>5} {'status':>9} {'gap%':>6} {'time s':>6} {'nodes':>6} {'root%':>6} "
    f"{'tau max':>7} {'mean':>5} {'reach':>5}  vs base"
)


def run_one(
    terrain: str,
    knots: int,
    partitions: int,
    time_limit: float,
    gap: float,
    formulation: dict,
    **settings,
) -> dict:
    """Build and solve one case; a dict of the numbers to print."""
    t0 = time.perf_counter()
    cr = miqp.build_crossing(
        terrain, knots=knots, partitions=partitions, **settings, **formulation["settings"]
    )
    size = cr.size()
    row = dict(terrain=terrain, N=knots, M=partitions, h=cr.h, gap_limit=gap, **size)
    try:
        plan = miqp.solve_crossing(cr, time_limit=time_limit, gap=gap, **formulation["solver"])
    except FootfallError as e:
        row.update(
            status=type(e).__name__,
            gap=math.nan,
            solve_time=time.perf_counter() - t0,
            nodes=0,
            root=math.nan,
            tau_max=math.nan,
            tau_mean=math.nan,
            reach=math.nan,
            reached=False,
            note=str(e)[:60],
        )
        return row
    s, e = plan.solver, plan.extra
    tau = np.asarray(e["torque_relaxation_error"])
    root = (s["primal_bound"] - s["root_dual_bound"]) / max(abs(s["root_dual_bound"]), 1e-12)
    row.update(
        status=s["status"],
        gap=s["gap"],
        solve_time=s["solve_time"],
        nodes=s["nodes"],
        root=root,
        tau_max=float(tau.max()),
        tau_mean=float(tau.mean()),
        reach=1000 * e["reach_error_max"],
        reached=bool(s["gap"] <= gap + 1e-9),
        note=plan.gait["schedule"],
    )
    return row


def compare(new: dict, base: dict | None) -> str:
    """How the new formulation did against the baseline on the same case."""
    if base is None:
        return ""
    if new["reached"] and base["reached"]:
        ratio = base["solve_time"] / max(new["solve_time"], 1e-3)
        return f"{ratio:.1f}x faster" if ratio >= 1 else f"{1 / ratio:.1f}x slower"
    if new["reached"]:
        return f">{base['solve_time'] / max(new['solve_time'], 1e-3):.1f}x faster (base stopped)"
    if base["reached"]:
        return f"{new['solve_time'] / max(base['solve_time'], 1e-3):.1f}x slower (new stopped)"
    return f"gap {100 * base['gap']:.1f}% -> {100 * new['gap']:.1f}% at the limit"


def print_row(r: dict, form: str, versus: str = "") -> None:
    print(
        f"{r['terrain']:>15} {r['N']:>3} {r['M']:>2} {r['h']:>5.3f} {form:>4} "
        f"{r['variables']:>5} {r['unfixed_binaries']:>4} {r['linear_constraints']:>5} "
        f"{r['status'][:9]:>9} {100 * r['gap']:>6.2f} {r['solve_time']:>6.1f} {r['nodes']:>6} "
        f"{100 * r['root']:>6.1f} {r['tau_max']:>7.3f} {r['tau_mean']:>5.2f} {r['reach']:>5.1f}  "
        f"{versus}",
        flush=True,
    )


def run_case(args, terrain: str, knots: int, partitions: int, **settings) -> None:
    if args.handover:
        settings = {"handover_knots": args.handover, **settings}
    new = run_one(terrain, knots, partitions, args.time_limit, args.gap, CURRENT, **settings)
    base = None
    if args.baseline:
        base = run_one(terrain, knots, partitions, args.time_limit, args.gap, BASELINE, **settings)
    print_row(new, "new", compare(new, base))
    if base is not None:
        print_row(base, "base")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--sweep", choices=("all", "m", "n", "h", "regions", "terrains"), default="all")
    p.add_argument("--terrain", default="gap")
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
    p.add_argument("--time-limit", type=float, default=60.0, help="per solve [s]")
    p.add_argument("--gap", type=float, default=0.01, help="relative gap tolerance (0.01 = 1%%)")
    p.add_argument(
        "--baseline",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="also solve every case with the previous formulation (default: on)",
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
    if args.clock == "cpu":
        for form in (CURRENT, BASELINE):
            form["solver"] = {**form["solver"], "params": {"timing/clocktype": 1}}

    print(
        f"# footfall MIQP benchmark: SCIP, time limit {args.time_limit:.0f} s ({args.clock} "
        f"clock) per solve, gap tolerance {100 * args.gap:.1f}%"
        + (f", hand-overs of {args.handover} interval(s)" if args.handover else "")
    )
    print(
        "# bins = binaries left after the bounds fix unreachable regions; root% = (incumbent "
        "- root bound) / root bound; tau = |tau_relaxed - tau_true| [N m]; reach [mm]"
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
    if args.sweep == "regions":
        n = (args.knots or [10])[0]
        for reg in ("hull", "bigm"):
            print(f"# regions: {reg}")
            run_case(args, args.terrain, n, 1, region_formulation=reg)
    if args.sweep == "terrains":
        for name in ("flat", "gap", "gaps", "stepping_stones", "step_up", "step_down"):
            for n in args.knots or [12]:
                run_case(args, name, n, 1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
