"""Mixed-integer planning of contact sequence and footholds (paper section IV.B).

Given a terrain, a start and a goal, the planner chooses when each foot is on
the ground and where, with a planar centroidal model, McCormick-relaxed torque,
and one convex region per foot and knot chosen by binaries. Build and solve are
separate steps so a built program can be inspected without solving::

    >>> from footfall import miqp
    >>> crossing = miqp.build_crossing("gap", knots=10)        # doctest: +SKIP
    >>> crossing.size()["binaries"]                            # doctest: +SKIP
    120
    >>> plan = miqp.solve_crossing(crossing, node_limit=1000)  # doctest: +SKIP
    >>> plan.solver["gap"] <= 0.05                             # doctest: +SKIP
    True

or in one call, ``miqp.cross("gap", knots=10)``. A node limit gives the same
plan on any machine; a time limit [s] gives the best found in that time. See
:mod:`footfall.miqp.formulation` for the formulation (its families) and
``benchmarks/bench_miqp.py`` for measured times.
"""

from __future__ import annotations

import dataclasses
import time

from footfall.errors import SolveFailedError
from footfall.miqp.formulation import FAMILIES, FORMULATION, Crossing, build
from footfall.miqp.solvers import (
    DEFAULT_GAP,
    DEFAULT_TIME_LIMIT,
    SOLVERS,
    available_solvers,
    get_solver,
)
from footfall.miqp.task import CostWeights, CrossingTask, InfeasibleCrossingError, make_task
from footfall.plan import Plan

__all__ = [
    "DEFAULT_GAP",
    "DEFAULT_TIME_LIMIT",
    "FAMILIES",
    "FORMULATION",
    "CostWeights",
    "Crossing",
    "CrossingTask",
    "InfeasibleCrossingError",
    "SOLVERS",
    "available_solvers",
    "build_crossing",
    "cross",
    "make_task",
    "solve_crossing",
]

# task fields a user tightens; an infeasible solve names those that were set
_TIGHTENING = ("handover_knots", "max_foot_spread", "min_com_above_feet", "max_switches")


def build_crossing(terrain="gap", **settings) -> Crossing:
    """Build (not solve) the crossing program. `settings` are the fields of
    :class:`CrossingTask` (start, goal [m], knots, duration [s], partitions,
    friction, ...); bad values raise a FootfallError subclass."""
    return build(make_task(terrain, **settings))


def solve_crossing(
    crossing: Crossing,
    solver: str = "scip",
    *,
    time_limit: float | None = None,
    node_limit: int | None = None,
    gap: float = DEFAULT_GAP,
    verbose: bool = False,
    params: dict | None = None,
) -> Plan:
    """Solve a built crossing and return its plan (method "miqp").

    Args:
        solver: "scip" (default) or "gurobi".
        time_limit: wall-clock limit of the whole solve (warm start, the
            solver's model and its search) [s]; None:
            :data:`DEFAULT_TIME_LIMIT`, or none when a node limit is given.
        node_limit: stop after this many branch-and-bound nodes, or None.
            Unlike a time limit, it gives the same plan on any machine.
        gap: relative optimality gap at which to stop (0.05 = 5%).
        verbose: print the solver's log.
        params: raw solver parameters (e.g. ``{"timing/clocktype": 1}`` for
            SCIP); the limits have their own arguments.

    The search starts from a greedy walk improved by local search
    (:mod:`footfall.miqp.heuristics`), which spends part of the time limit.
    The plan's ``solver`` dict reports status, gap, bounds, solve time
    (warm start and tree search; ``search_time`` the search's own), nodes,
    the problem size, the warm start (its cost, QP solves and seconds) and
    ``first_solution_time``, the seconds until a first crossing was known. Raises
    InfeasibleCrossingError when the solver proves that no crossing exists,
    SolveFailedError when it found none within its limits.
    """
    from footfall.miqp.extract import to_plan
    from footfall.miqp.heuristics import warm_start
    from footfall.miqp.solvers import MIN_SEARCH_TIME, resolve_limits, solve

    t0 = time.perf_counter()
    time_limit, node_limit = resolve_limits(time_limit, node_limit, gap, params)
    backend = get_solver(solver)
    start = warm_start(crossing)
    # the local search spends part of the budget the user gave
    spent = time.perf_counter() - t0
    sol = solve(
        crossing.prog,
        solver=backend.name,
        time_limit=None if time_limit is None else max(time_limit - spent, MIN_SEARCH_TIME),
        node_limit=node_limit,
        gap=gap,
        verbose=verbose,
        warm_start=None if start is None else start.x,
        params=params,
    )
    search = sol.report
    first = (
        start.first_seconds
        if start is not None and start.first_seconds is not None
        else spent + search.translate_time + search.first_solution_time
    )
    report = dataclasses.replace(
        search,
        solve_time=spent + search.solve_time,
        search_time=search.solve_time,
        first_solution_time=first,
        time_limit=search.time_limit if time_limit is None else float(time_limit),
        warm_start=None if start is None else start.summary(),
    )
    status = report.status
    if sol.x is None:
        task = crossing.task
        if status == "infeasible":
            tight = [f"{name}={getattr(task, name)}" for name in _TIGHTENING if getattr(task, name)]
            tight += [
                f"{name}={getattr(task, name)}"
                for name in ("min_swing_knots", "min_stance_knots")
                if getattr(task, name) > 1
            ]
            raise InfeasibleCrossingError(
                f"the solver proved that no crossing of terrain {crossing.terrain.name!r} from "
                f"x = {task.start} to {task.goal} m exists with "
                f"{task.knots} knots over {task.total_time:.2f} s; try more "
                "knots, a longer duration, or allow flight phases"
                + (f", or loosen {', '.join(tight)}" if tight else "")
            )
        limits = " and ".join(
            text
            for text, given in (
                (f"{time_limit} s", time_limit is not None),
                (f"{node_limit} nodes", node_limit is not None),
            )
            if given
        )
        raise SolveFailedError(
            f"{backend.name} found no feasible crossing within {limits} (status "
            f"{status}); give a longer time or node limit, fewer knots, or a longer duration",
            result=sol,
        )
    return to_plan(crossing, sol.x, report)


def cross(
    terrain="gap",
    *,
    solver: str = "scip",
    time_limit: float | None = None,
    node_limit: int | None = None,
    gap: float = DEFAULT_GAP,
    verbose: bool = False,
    params: dict | None = None,
    **settings,
) -> Plan:
    """Plan a crossing of `terrain` (a registered name, a .json file or a
    :class:`~footfall.terrain.Terrain`): build, then solve. `settings` are
    :class:`CrossingTask` fields; the rest as :func:`solve_crossing`.

    Example: ``cross("gap", start=0.0, goal=0.5, knots=20, node_limit=100)``.
    """
    crossing = build_crossing(terrain, **settings)
    return solve_crossing(
        crossing,
        solver=solver,
        time_limit=time_limit,
        node_limit=node_limit,
        gap=gap,
        verbose=verbose,
        params=params,
    )
