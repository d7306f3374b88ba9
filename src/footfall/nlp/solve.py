"""Solving a GaitProblem, and turning the result into a Plan.

One formulation, two solvers:

* ``ipopt`` (default): CasADi's IPOPT with MUMPS and CasADi's exact Hessian of
  the Lagrangian. Built once per problem structure and reused.
* ``snopt``: the same rows and cost handed to the SNOPT inside Drake: the
  linear rows as one sparse linear constraint, the nonlinear rows as one
  constraint whose values and sparse Jacobian CasADi evaluates, and the
  (quadratic) cost as Drake's native quadratic cost. To reproduce the paper,
  which used SNOPT.
"""

from __future__ import annotations

import os
import re
import tempfile
import time
from dataclasses import asdict, dataclass, field

import numpy as np

from footfall.errors import (
    ParameterError,
    SolveFailedError,
    SolverUnavailableError,
    UnknownNameError,
)
from footfall.plan import FootTrajectory, Plan

SOLVERS = ("ipopt", "snopt")
DEFAULT_SOLVER = SOLVERS[0]  # CasADi IPOPT with exact Hessians

#: IPOPT settings that suit this problem; user options override them.
IPOPT_DEFAULTS = {
    "tol": 1e-6,
    "constr_viol_tol": 1e-7,
    "max_iter": 3000,
    # measured on the 8 shipped gaits: 450 iterations in all, against 548 monotone
    "mu_strategy": "adaptive",
    "print_level": 0,
    "sb": "yes",
}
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


@dataclass
class SolveReport:
    """What a solver said about one solve.

    Attributes:
        solver: "ipopt" or "snopt".
        status: the solver's own status words.
        success: True if it converged to a (locally optimal) feasible point.
        iterations: iterations (IPOPT) or major iterations (SNOPT).
        build_time: time to build the problem [s] (milliseconds when its
            structure was cached).
        solve_time: wall time of the solve [s].
        cost: objective at the solution [-].
        max_violation: worst constraint violation, in the problem's scaled units.
        violations: the same per constraint family.
        num_variables, num_constraints: the problem's size (rows, not bounds).
        cached: the problem's structure came from the process cache.
        warm_start: the solve started from given multipliers too.
        compiled: the NLP's functions were evaluated as compiled C.
        options: the solver options used.
    """

    solver: str
    status: str
    success: bool
    iterations: int | None
    build_time: float
    solve_time: float
    cost: float
    max_violation: float
    violations: dict[str, float]
    num_variables: int
    num_constraints: int
    cached: bool = False
    warm_start: bool = False
    compiled: bool = False
    options: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return asdict(self)


class SolveResult:
    """What a solve returned: the decision vector, the multipliers and a report."""

    def __init__(self, problem, x, report: SolveReport, lam_g=None, lam_x=None):
        self.problem = problem
        self.x = np.asarray(x, dtype=float)
        self.report = report
        self.lam_g, self.lam_x = lam_g, lam_x

    @property
    def success(self) -> bool:
        return bool(self.report.success)

    def to_plan(self) -> Plan:
        return to_plan(self.problem, self.x, self.report)


def _coerce(value):
    if isinstance(value, str):
        for cast in (int, float):
            try:
                return cast(value)
            except ValueError:
                pass
    return value


def _settings(name: str, solver_options: dict | None) -> dict:
    settings = dict(IPOPT_DEFAULTS if name == "ipopt" else SNOPT_DEFAULTS)
    for key, value in (solver_options or {}).items():
        settings[key] = _coerce(value)
    return settings


def solve(
    problem,
    solver: str = DEFAULT_SOLVER,
    solver_options: dict | None = None,
    guess=None,
    duals=None,
    compiled: bool = False,
) -> SolveResult:
    """Solve `problem`; never raises for a failed solve (see ``SolveResult.success``).

    Args:
        guess: the starting point (default: :meth:`GaitProblem.initial_guess`).
        duals: (lam_g, lam_x) multipliers to warm-start IPOPT from, e.g. a
            previous SolveResult's; ignored by SNOPT.
        compiled: evaluate the cost, the rows and their derivatives as
            compiled C (:mod:`footfall.nlp.compiled`: built once per structure
            with the machine's C compiler and cached on disk); IPOPT only.
    """
    name = str(solver).lower()
    if name not in SOLVERS:
        raise UnknownNameError("solver", name, list(SOLVERS))
    x0 = problem.initial_guess() if guess is None else np.asarray(guess, dtype=float)
    if x0.shape != (problem.n,):
        raise ParameterError(f"initial guess has {x0.size} entries; the problem has {problem.n}")
    if compiled and name != "ipopt":
        raise ParameterError("compiled derivatives are for IPOPT; SNOPT evaluates its own")
    settings = _settings(name, solver_options)
    if name == "ipopt":
        out = _solve_ipopt(problem, x0, settings, duals, compiled)
    else:
        out = _solve_snopt(problem, x0, settings)
    x, status, success, iterations, solve_time, lam_g, lam_x = out
    violations = problem.violations(x)
    report = SolveReport(
        solver=name,
        status=status,
        success=success,
        iterations=iterations,
        build_time=problem.build_time,
        solve_time=solve_time,
        cost=problem.cost(x),
        max_violation=max(violations.values()),
        violations=violations,
        num_variables=problem.n,
        num_constraints=problem.num_rows,
        cached=problem.cached,
        warm_start=duals is not None and name == "ipopt",
        compiled=compiled,
        options={k: v for k, v in settings.items() if k not in ("print_level", "sb")},
    )
    return SolveResult(problem, x, report, lam_g, lam_x)


def _ipopt_solver(problem, settings: dict, compiled: bool = False):
    """The CasADi IPOPT solver of the problem's structure for these settings (cached)."""
    import casadi as ca

    s = problem.structure
    key = ("ipopt", compiled, repr(sorted(settings.items())))
    if key not in s.solvers:
        # MUMPS's KKT systems are too small for threaded BLAS: the OpenBLAS that
        # CasADi's IPOPT plugin loads here would spin a second core for no gain
        # (lab/notebook.md); a user's own setting is kept.
        os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
        from footfall.nlp.compiled import DERIVATIVES, functions

        opts = {"ipopt": dict(settings), "print_time": False, "error_on_fail": False}
        if compiled:
            c = functions(s)
            f, g = c["f"](s.x, s.p), c["g"](s.x, s.p)
            opts.update({name: c[name] for name in DERIVATIVES})
            # compiled f and g have no derivatives of their own, and CasADi's
            # multipliers of p, the one thing it would need them for, go unused
            opts.update(no_nlp_grad=True, calc_lam_p=False)
        else:
            f, g = s.f, s.g
            opts.update({name: getattr(s, name) for name in DERIVATIVES})
        nlp = {"x": s.x, "p": s.p, "f": f, "g": g}
        try:
            s.solvers[key] = ca.nlpsol("footfall", "ipopt", nlp, opts)
        except RuntimeError as e:
            raise ParameterError(
                f"IPOPT refused a solver option ({_first_line(e)}); options are named as in "
                f"IPOPT's manual, e.g. {EXAMPLE_OPTION['ipopt']!r}"
            ) from None
    return s.solvers[key]


def _first_line(e: Exception) -> str:
    lines = [line.strip() for line in str(e).splitlines() if line.strip()]
    return lines[-1] if lines else type(e).__name__


def _solve_ipopt(problem, x0, settings, duals, compiled):
    solver = _ipopt_solver(problem, settings, compiled)
    args = dict(
        x0=x0, p=problem.p, lbx=problem.lbx, ubx=problem.ubx, lbg=problem.lbg, ubg=problem.ubg
    )
    if duals is not None:
        # warm start: IPOPT's own multipliers, with its barrier started small
        lam_g, lam_x = duals
        args.update(lam_g0=lam_g, lam_x0=lam_x)
        solver = _ipopt_solver(
            problem,
            {
                **settings,
                "warm_start_init_point": "yes",
                "warm_start_bound_push": 1e-9,
                "warm_start_mult_bound_push": 1e-9,
                "mu_init": 1e-6,
            },
            compiled,
        )
    t0 = time.perf_counter()
    out = solver(**args)
    solve_time = time.perf_counter() - t0
    stats = solver.stats()
    status = str(stats.get("return_status", "?"))
    success = bool(stats.get("success", False))
    return (
        np.asarray(out["x"]).ravel(),
        f"IPOPT {status}",
        success,
        int(stats.get("iter_count", 0)),
        solve_time,
        np.asarray(out["lam_g"]).ravel(),
        np.asarray(out["lam_x"]).ravel(),
    )


def _solve_snopt(problem, x0, settings):
    from pydrake.solvers import CommonSolverOption, SnoptSolver, SolverOptions

    solver = SnoptSolver()
    if not (solver.available() and solver.enabled()):
        raise SolverUnavailableError(
            "snopt is not available in this Drake build; `pip install drake` "
            "(the PyPI wheel) includes it"
        )
    from footfall.nlp.snopt import snopt_program

    prog, x = snopt_program(problem)
    opts = SolverOptions()
    log = tempfile.NamedTemporaryFile(prefix="footfall-snopt-", suffix=".out", delete=False)
    log.close()
    opts.SetOption(CommonSolverOption.kPrintFileName, log.name)
    for key, value in settings.items():
        try:
            opts.SetOption(solver.solver_id(), key, value)
        except Exception as e:  # pydrake raises TypeError / RuntimeError on bad types
            raise ParameterError(f"solver option {key}={value!r} was refused: {e}") from None
    t0 = time.perf_counter()
    try:
        result = solver.Solve(prog, x0, opts)
    except RuntimeError as e:
        # SNOPT takes the options only when it starts; a bad one surfaces here
        if "Error setting" not in str(e):
            raise
        raise ParameterError(
            f"SNOPT refused a solver option ({e}); options are named as in the solver's "
            f"manual, e.g. {EXAMPLE_OPTION['snopt']!r}"
        ) from None
    finally:
        solve_time = time.perf_counter() - t0
    iterations = _snopt_iterations(log.name)
    try:
        os.unlink(log.name)
    except OSError:
        pass
    info = result.get_solver_details().info
    status = f"SNOPT info {info} ({result.get_solution_result().name})"
    return (
        result.GetSolution(x),
        status,
        bool(result.is_success()),
        iterations,
        solve_time,
        None,
        None,
    )


def _snopt_iterations(path: str) -> int | None:
    """Major iterations from SNOPT's print file (None if it has none)."""
    try:
        text = open(path, errors="replace").read()
    except OSError:
        return None
    found = re.findall(r"No\. of major iterations\s+(\d+)", text)
    return int(found[-1]) if found else None


def to_plan(problem, x, report: SolveReport) -> Plan:
    """The solution as a :class:`Plan` (3D world vectors, forces in newtons)."""
    val = problem.values(x)
    N, robot = problem.N, problem.robot
    mg = problem.mass * problem.g

    axes = list(problem.structure.axes)

    def xz3(a):
        """World 3-vectors from the plan's axes (a planar robot's x, z)."""
        a = np.asarray(a)
        out = np.zeros(a.shape[:-1] + (3,))
        out[..., axes] = a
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
            radius=f.radius,
            rolling=f.rolling,
        )
        for i, f in enumerate(robot.feet)
    ]
    H = np.zeros((N, 3))
    H[:, list(problem.structure.rot_axes)] = val["H"]
    o = problem.options
    gait = problem.gait.to_dict()
    gait["options"] = asdict(o)  # every option, so a re-plan can rebuild it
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
        solver=report.to_dict(),
        integration=o.integration,
    )


def require_success(result: SolveResult, keep_failed: bool = False) -> Plan:
    """The plan of a successful solve; a failed one raises unless `keep_failed`."""
    plan = result.to_plan()
    if result.success or keep_failed:
        return plan
    r = result.report
    raise SolveFailedError(
        f"{r.solver} did not converge: {r.status}, max constraint violation "
        f"{r.max_violation:.2e} after {r.solve_time:.2f} s. Try another --solver, "
        "more --knots, a lower --speed, or keep the attempt with --keep-failed",
        result=result,
    )
