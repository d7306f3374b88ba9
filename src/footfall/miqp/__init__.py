"""Mixed-integer planning of contact sequence and footholds (paper section IV.B).

Given a terrain, a start and a goal, the planner chooses when each foot is on
the ground and where, with a planar centroidal model, McCormick-relaxed torque,
and one convex region per foot and knot chosen by binaries. Build and solve are
separate steps so a built program can be inspected without solving::

    >>> from footfall import miqp
    >>> crossing = miqp.build_crossing("gap", knots=10)        # doctest: +SKIP
    >>> crossing.size()["binaries"]                            # doctest: +SKIP
    60
    >>> plan = miqp.solve_crossing(crossing, time_limit=60)     # doctest: +SKIP
    >>> plan.solver["gap"] <= 0.01                             # doctest: +SKIP
    True

or in one call, ``miqp.cross("gap", knots=10)`` (about 10 s to a 1% gap here;
the time grows steeply with the knots: N = 20 stops at several percent after
a minute). See :mod:`footfall.miqp.formulation` for the formulation and
``benchmarks/bench_miqp.py`` for measured times.
"""

from __future__ import annotations

from footfall.errors import SolveFailedError
from footfall.miqp.formulation import (
    CostWeights,
    Crossing,
    CrossingTask,
    InfeasibleCrossingError,
    build,
    make_task,
)
from footfall.miqp.solvers import SOLVERS, available_solvers, get_solver
from footfall.plan import Plan

__all__ = [
    "CostWeights",
    "Crossing",
    "CrossingTask",
    "InfeasibleCrossingError",
    "SOLVERS",
    "available_solvers",
    "build_crossing",
    "cross",
    "solve_crossing",
]


def build_crossing(terrain="gap", **settings) -> Crossing:
    """Build (not solve) the crossing program. `settings` are the fields of
    :class:`CrossingTask` (start, goal [m], knots, duration [s], partitions,
    friction, ...); bad values raise a FootfallError subclass."""
    return build(make_task(terrain, **settings))


def solve_crossing(
    crossing: Crossing,
    solver: str = "scip",
    time_limit: float = 60.0,
    gap: float = 0.01,
    verbose: bool = False,
    **solver_options,
) -> Plan:
    """Solve a built crossing and return its plan (method "miqp").

    Args:
        solver: "scip" (default) or "gurobi".
        time_limit: wall-clock limit of the solve [s].
        gap: relative optimality gap at which to stop (0.01 = 1%).
        verbose: print the solver's log.

    The plan's ``solver`` dict reports status, gap, bounds, solve time, nodes
    and the problem size. Raises InfeasibleCrossingError when the solver
    proves that no crossing exists, SolveFailedError when it found none in
    the time limit.
    """
    from footfall.miqp.extract import to_plan
    from footfall.miqp.heuristics import warm_start
    from footfall.miqp.solvers import solve

    if not time_limit > 0:
        from footfall.errors import ParameterError

        raise ParameterError(f"time_limit must be positive [s], got {time_limit}")
    if not 0 <= gap < 1:
        from footfall.errors import ParameterError

        raise ParameterError(f"gap must be in [0, 1) (0.01 = 1%), got {gap}")
    backend = get_solver(solver)
    start = solver_options.pop("warm_start", "auto")
    if isinstance(start, str) and start == "auto":
        start = warm_start(crossing)
    sol = solve(
        crossing.prog,
        solver=backend.name,
        time_limit=time_limit,
        gap=gap,
        verbose=verbose,
        warm_start=start,
        **solver_options,
    )
    status = sol.report.get("status")
    if sol.x is None:
        if status == "infeasible":
            task = crossing.task
            tight = [
                f"{name}={getattr(task, name)}"
                for name in ("handover_knots", "max_foot_spread", "min_com_height", "max_switches")
                if getattr(task, name)
            ]
            tight += [
                f"{name}={getattr(task, name)}"
                for name in ("min_swing_knots", "min_stance_knots")
                if getattr(task, name) > 1
            ]
            raise InfeasibleCrossingError(
                f"the solver proved that no crossing of terrain {crossing.terrain.name!r} from "
                f"x = {crossing.task.start} to {crossing.task.goal} m exists with "
                f"{crossing.task.knots} knots over {crossing.task.total_time:.2f} s; try more "
                "knots, a longer duration, or allow flight phases"
                + (f", or loosen {', '.join(tight)}" if tight else "")
            )
        raise SolveFailedError(
            f"{backend.name} found no feasible crossing within {time_limit} s (status "
            f"{status}); give a longer time_limit, fewer knots, or a longer duration",
            result=sol,
        )
    return to_plan(crossing, sol.x, sol.report)


def cross(
    terrain="gap",
    *,
    solver: str = "scip",
    time_limit: float = 60.0,
    gap: float = 0.01,
    verbose: bool = False,
    solver_options: dict | None = None,
    **settings,
) -> Plan:
    """Plan a crossing of `terrain` (a registered name, a .json file or a
    :class:`~footfall.terrain.Terrain`): build, then solve.

    Example: ``cross("gap", start=0.0, goal=0.5, knots=20, partitions=2)``.
    """
    crossing = build_crossing(terrain, **settings)
    return solve_crossing(
        crossing,
        solver=solver,
        time_limit=time_limit,
        gap=gap,
        verbose=verbose,
        **(solver_options or {}),
    )
