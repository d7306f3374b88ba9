"""Solving a GaitProblem and turning the result into a Plan."""

from __future__ import annotations

import os
import re
import tempfile
import time

import numpy as np

from footfall.errors import (
    ParameterError,
    SolveFailedError,
    SolverUnavailableError,
    UnknownNameError,
)
from footfall.plan import FootTrajectory, Plan

SOLVERS = ("snopt", "ipopt")

#: SNOPT settings that suit this problem; user options override them.
SNOPT_DEFAULTS = {
    "Major feasibility tolerance": 1e-7,
    "Major optimality tolerance": 1e-5,
    "Minor feasibility tolerance": 1e-6,
    "Major iterations limit": 2000,
    "Iterations limit": 100000,
    "Scale option": 0,
}
#: what a solver option looks like, for error messages
EXAMPLE_OPTION = {"snopt": "Major iterations limit=500", "ipopt": "max_iter=500"}
IPOPT_DEFAULTS = {
    "tol": 1e-6,
    "constr_viol_tol": 1e-6,
    "max_iter": 3000,
    "print_level": 0,
    "mu_strategy": "adaptive",
}


def make_solver(name: str):
    from pydrake.solvers import IpoptSolver, SnoptSolver

    name = name.lower()
    if name not in SOLVERS:
        raise UnknownNameError("solver", name, list(SOLVERS))
    solver = SnoptSolver() if name == "snopt" else IpoptSolver()
    if not (solver.available() and solver.enabled()):
        raise SolverUnavailableError(
            f"{name} is not available in this Drake build; `pip install drake` "
            "(the PyPI wheel) includes SNOPT and IPOPT"
        )
    return solver


def _coerce(value):
    if isinstance(value, str):
        for cast in (int, float):
            try:
                return cast(value)
            except ValueError:
                pass
    return value


class SolveResult:
    """What a solve returned: the decision vector and a report."""

    def __init__(self, problem, x, report: dict):
        self.problem = problem
        self.x = x
        self.report = report

    @property
    def success(self) -> bool:
        return bool(self.report["success"])

    def to_plan(self) -> Plan:
        return to_plan(self.problem, self.x, self.report)


def solve(
    problem, solver: str = "snopt", solver_options: dict | None = None, guess=None
) -> SolveResult:
    """Solve `problem`; never raises for a failed solve (see ``SolveResult.success``)."""
    from pydrake.solvers import CommonSolverOption, SolverOptions

    s = make_solver(solver)
    name = solver.lower()
    opts = SolverOptions()
    settings = dict(SNOPT_DEFAULTS if name == "snopt" else IPOPT_DEFAULTS)
    for key, value in (solver_options or {}).items():
        settings[key] = _coerce(value)
    log = tempfile.NamedTemporaryFile(prefix=f"footfall-{name}-", suffix=".out", delete=False)
    log.close()
    opts.SetOption(CommonSolverOption.kPrintFileName, log.name)
    for key, value in settings.items():
        try:
            opts.SetOption(s.solver_id(), key, value)
        except Exception as e:  # pydrake raises TypeError / RuntimeError on bad types
            raise ParameterError(f"solver option {key}={value!r} was refused: {e}") from None
    x0 = problem.initial_guess() if guess is None else np.asarray(guess, dtype=float)
    if x0.shape != (problem.prog.num_vars(),):
        raise ParameterError(
            f"initial guess has {x0.size} entries; the problem has {problem.prog.num_vars()}"
        )
    for ev in problem._kin_evaluators:
        ev.calls = 0
    prog = problem.prog
    # only SNOPT takes Drake's variable scaling (IPOPT would warn that it ignores it)
    scaling = prog.GetVariableScaling() if name != "snopt" else {}
    if scaling:
        prog.ClearVariableScaling()
    t0 = time.perf_counter()
    try:
        result = s.Solve(prog, x0, opts)
    except RuntimeError as e:
        # SNOPT takes the options only when it starts; an unknown name or a
        # bad value surfaces here
        if "Error setting" not in str(e):
            raise
        raise ParameterError(
            f"{name.upper()} refused a solver option ({e}); options are named as in the "
            f"solver's manual, e.g. {EXAMPLE_OPTION[name]!r}"
        ) from None
    finally:
        solve_time = time.perf_counter() - t0
        if scaling:  # put it back for the next SNOPT solve
            variables = prog.decision_variables()
            for index, factor in scaling.items():
                prog.SetVariableScaling(variables[index], factor)
    x = result.GetSolution()
    log_figures = _log_figures(name, log.name)
    try:
        os.unlink(log.name)
    except OSError:
        pass
    violations = problem.violations(x)
    worst = max(violations.values())
    details = result.get_solver_details()
    status = f"SNOPT info {details.info}" if name == "snopt" else f"IPOPT status {details.status}"
    report = {
        "solver": name,
        "status": f"{status} ({result.get_solution_result().name})",
        "success": bool(result.is_success()),
        "iterations": log_figures.get("iterations"),
        # SNOPT only: minor iterations, and with solver option "Timing level" >= 1
        # the time spent evaluating the problem's functions [s]; the rest of
        # solve_time is the solver's own work
        "minor_iterations": log_figures.get("minor_iterations"),
        "function_time": log_figures.get("function_time"),
        # gradient evaluations, counted by the Python kinematics (None when
        # Drake evaluates symbolic rows itself)
        "evaluations": (
            int(sum(ev.calls for ev in problem._kin_evaluators) / max(problem.N, 1))
            if problem._kin_evaluators
            else None
        ),
        "build_time": problem.build_time,
        "solve_time": solve_time,
        "cost": problem.cost(x),
        "max_violation": worst,
        "violations": violations,
        "options": {k: v for k, v in settings.items() if k not in ("Print file", "output_file")},
        "num_variables": problem.prog.num_vars(),
        "num_constraints": sum(len(b) for k, b in problem.bindings.items() if k != "cost"),
    }
    return SolveResult(problem, x, report)


def _log_figures(name: str, path: str) -> dict:
    """Iteration counts (and SNOPT's function time, when it timed them) from
    the solver's print file; missing figures are left out."""
    try:
        text = open(path, errors="replace").read()
    except OSError:
        return {}

    def last(pattern: str, cast):
        found = re.findall(pattern, text)
        return cast(found[-1]) if found else None

    if name != "snopt":
        out = {"iterations": last(r"Number of Iterations\.*:\s*(\d+)", int)}
    else:
        out = {
            "iterations": last(r"No\. of major iterations\s+(\d+)", int),
            "minor_iterations": last(r"No\. of iterations\s+(\d+)", int),
        }
        times = [
            last(rf"Time for {what}\s+([0-9.]+) seconds", float)
            for what in ("constraint functions", "objective function")
        ]
        if all(t is not None for t in times):
            out["function_time"] = sum(times)
    return {k: v for k, v in out.items() if v is not None}


def to_plan(problem, x, report: dict) -> Plan:
    """The solution as a :class:`Plan` (3D world vectors, forces in newtons)."""
    val = problem.values(x)
    N, robot = problem.N, problem.robot
    mg = problem.mass * problem.g

    def xz3(a):
        a = np.asarray(a)
        out = np.zeros(a.shape[:-1] + (3,))
        out[..., 0], out[..., 2] = a[..., 0], a[..., 1]
        return out

    t = np.concatenate([[0.0], np.cumsum(val["h"])])
    feet = [
        FootTrajectory(
            name=f.name,
            frame=f.frame,
            point=np.array(f.point, dtype=float),
            in_stance=problem.stance[i].copy(),
            position=xz3(val["r"][i]),
            force=xz3(val["f"][i]) * mg,
        )
        for i, f in enumerate(robot.feet)
    ]
    H = np.zeros((N, 3))
    H[:, 1] = val["H"]
    gait = problem.gait.to_dict()
    gait["options"] = {
        "cost": problem.options.cost,
        "min_com_height": problem.options.min_com_height,
        "body_clearance": problem.options.body_clearance,
        "max_force": problem.options.max_force,
        "force_gating": problem.options.force_gating,
        "touchdown_speed": problem.options.touchdown_speed,
        "step_bounds": list(problem.options.step_bounds),
        "duration_bounds": list(problem.options.duration_bounds),
        "weights": dict(problem.options.weights),
    }
    return Plan.for_robot(
        robot,
        t=t,
        q=val["q"],
        v=val["v"],
        feet=feet,
        com=xz3(val["com"]),
        com_velocity=xz3(val["comdot"]),
        angular_momentum=H,
        mass=problem.mass,
        friction=problem.gait.friction,
        clearance=problem.gait.clearance,
        periodic=problem.gait.periodic,
        method="nlp",
        terrain=dict(problem.terrain),
        gait=gait,
        solver=dict(report),
    )


def require_success(result: SolveResult, keep_failed: bool = False) -> Plan:
    """The plan of a successful solve; a failed one raises unless `keep_failed`."""
    plan = result.to_plan()
    if result.success or keep_failed:
        return plan
    r = result.report
    raise SolveFailedError(
        f"{r['solver']} did not converge: {r['status']}, max constraint violation "
        f"{r['max_violation']:.2e} after {r['solve_time']:.2f} s. Try another --solver, "
        "more --knots, a lower --speed, or keep the attempt with --keep-failed",
        result=result,
    )
