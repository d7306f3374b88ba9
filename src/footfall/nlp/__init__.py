"""Planner 1: the nonlinear program with fixed contact modes (paper §III.B).

robot + gait schedule + options -> GaitProblem -> solve -> Plan
"""

from __future__ import annotations

from footfall.errors import ParameterError
from footfall.gaits import GAITS, Gait, get_gait
from footfall.nlp.options import NlpOptions
from footfall.nlp.problem import FAMILIES, GaitProblem
from footfall.nlp.solve import DEFAULT_SOLVER, SOLVERS, SolveResult, require_success, solve
from footfall.plan import Plan
from footfall.robot import get_robot

__all__ = ["FAMILIES", "GaitProblem", "NlpOptions", "SOLVERS", "SolveResult", "plan_gait", "solve"]


def plan_gait(
    gait: Gait | str = "walk",
    *,
    robot: str | None = None,
    speed: float | None = None,
    stride: float | None = None,
    knots: int | None = None,
    friction: float | None = None,
    clearance: float | None = None,
    schedule=None,
    cost: str | None = None,
    solver: str = DEFAULT_SOLVER,
    solver_options: dict | None = None,
    compiled: bool = False,
    keep_failed: bool = False,
    options: NlpOptions | None = None,
) -> Plan:
    """Plan one cycle of a gait with the fixed-mode NLP.

    Args:
        gait: a registered gait name (see ``footfall gaits``) or a Gait.
        robot: a robot name or :class:`footfall.robot.Robot` (default: the
            one the gait is made for, :attr:`footfall.gaits.Gait.robot`).
        speed: mean forward speed [m/s]; stride: travel per cycle [m];
        knots: number of knots N; friction: mu [-]; clearance: epsilon [m].
        schedule: a custom contact schedule (compact string, file path or
            bool array [feet, N]) replacing the gait's.
        cost: "shaped" (the default of :class:`NlpOptions`) or "paper"
            (eq. 5 exactly); not together with ``options``, which hold a cost.
        options: the formulation settings (default: the gait's
            ``nlp_options`` with ``cost``).
        solver: "ipopt" (default: CasADi's, exact Hessians) or "snopt" (Drake's);
            solver_options: passed through.
        compiled: evaluate the NLP's functions as compiled C (IPOPT; needs a C
            compiler, built once per problem structure and cached on disk).
        keep_failed: return the plan of a failed solve instead of raising.

    Raises:
        ParameterError: both ``cost`` and ``options`` were given.
        SolveFailedError: the solver did not converge (unless keep_failed).
    """
    if cost is not None and options is not None:
        raise ParameterError(
            f"plan_gait got cost={cost!r} and options: the options hold the cost "
            f"({options.cost!r}); give NlpOptions(cost={cost!r}, ...) or drop options"
        )
    import numpy as np

    from footfall.gaits import parse_schedule

    g = get_gait(gait)
    changes = {}
    for key, value in (
        ("speed", speed),
        ("stride", stride),
        ("friction", friction),
        ("clearance", clearance),
    ):
        if value is not None:
            changes[key] = float(value)
    if schedule is not None:
        if isinstance(schedule, str):
            schedule = parse_schedule(schedule, g.feet)
        changes["schedule"] = np.asarray(schedule)
        changes["name"] = f"{g.name}-custom" if g.name in GAITS else g.name
    elif knots is not None:
        changes["knots"] = knots
    if changes:
        g = g.with_(**changes)
    robot = g.robot if robot is None else robot
    costs = {} if cost is None else {"cost": cost}
    opts = options or NlpOptions.for_gait(g, get_robot(robot), **costs)
    problem = GaitProblem(g, robot=robot, options=opts)
    result = problem.solve(solver=solver, solver_options=solver_options, compiled=compiled)
    return require_success(result, keep_failed=keep_failed)
