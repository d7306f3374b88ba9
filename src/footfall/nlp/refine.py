"""Refine any plan with the NLP: keep its contact schedule and footholds,
make its motion exact on the full multibody model.

This is how the two planners join: the MIQP chooses modes and footholds
(with relaxed dynamics), the NLP makes the motion exact, the simulation
checks it.
"""

from __future__ import annotations

import numpy as np

from footfall.errors import ParameterError, ScheduleError
from footfall.gaits import Gait
from footfall.nlp.options import NlpOptions
from footfall.nlp.problem import GaitProblem
from footfall.nlp.solve import DEFAULT_SOLVER
from footfall.plan import Plan

#: Where :func:`refine` starts the solver (besides a Plan).
GUESSES = ("default", "reference")


def problem_from_plan(
    reference: Plan, *, foothold_mode: str = "guess", options: NlpOptions | None = None
) -> GaitProblem:
    """A GaitProblem with the reference plan's schedule, footholds, timing,
    terrain, start and goal.

    foothold_mode: "guess" uses the reference footholds to pick each stance
    phase's terrain segment and to seed the guess; "target" also adds a cost
    pulling the footholds to them.
    """

    robot = reference.robot_model()
    names = [f.name for f in reference.feet]
    if sorted(names) != sorted(robot.foot_names):
        raise ScheduleError(f"plan feet {names} do not match robot feet {robot.foot_names}")
    feet = [reference.foot(name) for name in robot.foot_names]
    schedule = np.array([f.in_stance for f in feet], dtype=bool)
    stride = float(reference.com[-1, 0] - reference.com[0, 0])
    if stride <= 0:
        raise ParameterError(
            f"the reference plan does not move forward (COM travel {stride:.3f} m)"
        )
    gait = Gait(
        name=f"{reference.gait.get('name', reference.method)}-refined",
        schedule=schedule,
        feet=tuple(robot.foot_names),
        speed=stride / reference.duration,
        stride=stride,
        friction=reference.friction,
        clearance=reference.clearance,
        periodic=reference.periodic,
        mirrored=reference.mirrored,
    )
    footholds = np.where(schedule, np.array([f.position[:, 0] for f in feet]), np.nan)
    return GaitProblem(
        gait,
        robot=robot,
        options=options,
        terrain=reference.terrain,
        footholds=footholds,
        foothold_mode=foothold_mode,
        start_x=float(reference.com[0, 0]),
    )


def refine(
    reference: Plan,
    *,
    foothold_mode: str = "guess",
    solver: str = DEFAULT_SOLVER,
    solver_options: dict | None = None,
    options: NlpOptions | None = None,
    keep_failed: bool = False,
    guess: str | Plan = "default",
) -> Plan:
    """Re-plan `reference` with the NLP (same schedule, footholds and terrain).

    guess: where the solver starts: "default" (:func:`footfall.nlp.guess.initial_guess`:
    the body at constant speed, the feet on arcs), "reference" (the
    reference plan's own trajectory, see :func:`footfall.nlp.guess.guess_from_plan`)
    or a Plan (e.g. a solution on a coarser grid) covering the same task.

    Raises SolveFailedError if the NLP does not converge (unless keep_failed).
    """
    from footfall.nlp.guess import guess_from_plan
    from footfall.nlp.solve import require_success

    problem = problem_from_plan(reference, foothold_mode=foothold_mode, options=options)
    if isinstance(guess, Plan):
        x0 = guess_from_plan(problem, guess)
    elif guess == "reference":
        x0 = guess_from_plan(problem, reference)
    elif guess == "default":
        x0 = None
    else:
        raise ParameterError(f"guess must be one of {', '.join(GUESSES)} or a Plan, got {guess!r}")
    result = problem.solve(solver=solver, solver_options=solver_options, guess=x0)
    plan = require_success(result, keep_failed=keep_failed)
    plan.extra["refined_from"] = {
        "method": reference.method,
        "gait": reference.gait.get("name"),
        "foothold_mode": foothold_mode,
    }
    return plan
