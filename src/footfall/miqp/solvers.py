"""Mixed-integer solver backends for a :class:`~footfall.miqp.program.Program`.

* ``scip`` (default): SCIP through ``pyscipopt`` (``pip install pyscipopt``).
  SCIP wants a linear objective, so every square of the cost gets its own
  epigraph ``t_k >= w e_k^2`` plus static tangent cuts ``t_k >= w (2 a e_k -
  a^2)``, and each perspective term ``|e|^2 / s`` becomes ``t_k >= e_k^2``
  plus linear perspective cuts ``t_k >= 2 a e_k - a^2 s``. SCIP separates the
  cones themselves only at integral LP solutions, so what the node LPs know
  of the cost is these cuts: :data:`PERSPECTIVE_CUTS` per perspective term,
  up to :data:`SQUARE_TANGENTS` per square, as few as keep each square's outer
  approximation within :data:`TANGENT_TOLERANCE` (the counts that closed the
  gap furthest, lab/notebook.md). The model runs in a child process so a
  solver crash cannot kill the caller.
* ``gurobi`` (optional): when ``gurobipy`` imports and its license can hold the
  model (the pip license is limited to toy sizes).

Every solve stops at a relative gap and at a time limit [s], a node limit,
or both; the report says what was reached: status, gap, bounds, time, nodes
and the problem size.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from footfall.errors import (
    ParameterError,
    SolveFailedError,
    SolverUnavailableError,
    UnknownNameError,
)
from footfall.miqp.program import Program

# [s]: at 20 knots the MIQP rarely proves a 5% gap within a minute, and the NLP
# refines its 20 s plans on every terrain (lab/notebook.md, 2026-12-20)
DEFAULT_TIME_LIMIT = 20.0
DEFAULT_GAP = 0.05  # relative optimality gap to stop at
MAX_TIME_LIMIT = 86400.0  # [s]
MAX_NODE_LIMIT = 10**9
PERSPECTIVE_CUTS = 33  # linear perspective cuts per perspective term
SQUARE_TANGENTS = 9  # most tangent cuts per square of the cost
TANGENT_TOLERANCE = 3e-4  # outer-approximation error the tangents of a square aim for
# raw parameters that the limits' own arguments set
_LIMIT_PARAMS = {
    "limits/time": "time_limit",
    "limits/nodes": "node_limit",
    "limits/gap": "gap",
    "TimeLimit": "time_limit",
    "NodeLimit": "node_limit",
    "MIPGap": "gap",
}


def resolve_limits(
    time_limit: float | None, node_limit: int | None, gap: float, params: dict | None = None
) -> tuple[float | None, int | None]:
    """The solve's (time limit [s], node limit), validated.

    No time limit given means :data:`DEFAULT_TIME_LIMIT`, unless a node limit
    is given: then the node limit alone stops the solve, so that the result
    does not depend on the machine's speed. Limits that cannot be meant raise
    ParameterError naming the range.
    """
    from numbers import Integral, Real

    if time_limit is None and node_limit is None:
        time_limit = DEFAULT_TIME_LIMIT
    if time_limit is not None and not (
        isinstance(time_limit, Real)
        and not isinstance(time_limit, bool)
        and math.isfinite(time_limit)
        and 0 < time_limit <= MAX_TIME_LIMIT
    ):
        raise ParameterError(
            f"the MIQP time limit must be in (0, {MAX_TIME_LIMIT:.0f}] s, got {time_limit!r}"
        )
    if node_limit is not None and not (
        isinstance(node_limit, Integral)
        and not isinstance(node_limit, bool)
        and 1 <= node_limit <= MAX_NODE_LIMIT
    ):
        raise ParameterError(
            f"the MIQP node limit must be an integer in [1, {MAX_NODE_LIMIT}], got {node_limit!r}"
        )
    if not (isinstance(gap, Real) and not isinstance(gap, bool) and 0 <= gap < 1):
        raise ParameterError(f"the MIQP gap must be in [0, 1) (0.05 = 5%), got {gap!r}")
    if params is not None and not isinstance(params, dict):
        raise ParameterError(f"solver params must be a dict, got {type(params).__name__}")
    for key in params or {}:
        if key in _LIMIT_PARAMS:
            raise ParameterError(
                f"give the {_LIMIT_PARAMS[key]} as its own argument, not as the solver "
                f"parameter {key!r}"
            )
    return time_limit, node_limit


@dataclass
class SearchReport:
    """What a crossing's solve reported.

    Attributes:
        solver: the backend's name ("scip", "gurobi").
        status: the solver's status word ("optimal", "gaplimit", "timelimit",
            "nodelimit", "infeasible", ...).
        success: a plan was found; optimal: proven within the gap limit.
        gap: relative gap between the best plan and the bound (inf: no plan).
        primal_bound: the best plan's cost; dual_bound: the proven lower
            bound; root_dual_bound: the bound after the root node (nan where
            the backend does not say) [-].
        solve_time: the whole solve, warm start and tree search [s];
            search_time: the tree search alone [s]; translate_time: building
            the solver's model [s].
        first_solution_time: seconds until a first plan was known (inf: none).
        nodes, iterations, solutions: branch-and-bound nodes, LP iterations,
            plans found.
        time_limit [s], node_limit, gap_limit: the limits asked for.
        variables, constraints: the solver's own model size (0 where unknown).
        warm_start: the warm start's cost, greedy cost, exactness, QP solves
            and seconds (:class:`footfall.miqp.heuristics.WarmStart`), or None.
    """

    solver: str
    status: str
    success: bool
    optimal: bool
    gap: float
    primal_bound: float
    dual_bound: float
    solve_time: float
    translate_time: float
    nodes: int
    iterations: int
    solutions: int
    time_limit: float | None
    node_limit: int | None
    gap_limit: float
    root_dual_bound: float = math.nan
    first_solution_time: float = math.inf
    search_time: float = math.nan
    variables: int = 0
    constraints: int = 0
    warm_start: dict[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        """The plan file's ``solver`` entries."""
        return dataclasses.asdict(self)


@dataclass
class Solution:
    """What a backend returns: the best point found (None if none) and its report."""

    x: np.ndarray | None
    report: SearchReport

    @property
    def feasible(self) -> bool:
        return self.x is not None


def tangent_points(lo: float, hi: float, count: int) -> np.ndarray:
    """Points in [lo, hi] at which to linearise a square: denser near zero,
    where the cost's values mostly are (quadratic spacing away from 0)."""
    if count <= 0 or not hi > lo:
        return np.zeros(0)
    if lo >= 0 or hi <= 0:
        near, far = (lo, hi) if lo >= 0 else (hi, lo)
        s = np.linspace(0.0, 1.0, count) ** 2
        return near + (far - near) * s
    k = max(count // 2, 1)
    s = np.linspace(0.0, 1.0, k + 1)[1:] ** 2
    return np.concatenate([lo * s[::-1], [0.0], hi * s])


def tangent_count(lo: float, hi: float, weight: float, most: int, tolerance: float) -> int:
    """How many tangents of w e^2 over e in [lo, hi] (placed by
    :func:`tangent_points`) keep the linear outer approximation within about
    `tolerance` of the square near e = 0, where the values mostly are, and a
    few times that at the far ends of the range (a grid of spacing d
    under-estimates by w d^2 / 4 at worst); between 3 and `most`. Small terms
    (e.g. the swing-speed cost) need few rows; 0 if the range is unbounded."""
    if most <= 0 or not (math.isfinite(lo) and math.isfinite(hi)) or not hi > lo:
        return 0
    need = (hi - lo) * math.sqrt(max(weight, 0.0) / (4.0 * tolerance))
    return int(min(most, max(3, math.ceil(need) + 1)))


class Backend:
    name = "?"
    install_hint = ""

    def available(self) -> tuple[bool, str]:
        raise NotImplementedError

    def solve(self, prog: Program, **options) -> Solution:
        raise NotImplementedError


class ScipBackend(Backend):
    name = "scip"
    install_hint = "pip install pyscipopt   (or: pip install 'footfall[miqp]')"

    def available(self) -> tuple[bool, str]:
        if importlib.util.find_spec("pyscipopt") is None:
            return False, "pyscipopt is not installed"
        return True, ""

    def solve(self, prog: Program, isolate: bool = True, **options) -> Solution:
        """Solve with SCIP. Options: time_limit [s] or None, node_limit or
        None, gap, verbose, warm_start (x with NaN for unknowns), params (raw
        SCIP parameters).

        With `isolate` (default) SCIP runs in a child process, so that a crash
        inside the solver library cannot take the caller down with it."""
        if options.get("time_limit") is not None:
            # the limit covers this whole call: the child process, the model's
            # translation and the search
            options = {**options, "deadline": time.time() + float(options["time_limit"])}
        if not isolate:
            return _scip_solve(prog, **options)
        return _run_isolated(prog, options)


def _run_isolated(prog: Program, options: dict) -> Solution:
    """Run _scip_solve in a fresh interpreter (``python -m
    footfall.miqp._worker IN OUT``); the program goes in and the solution comes
    back as pickles in a temporary directory."""
    import pickle
    import subprocess
    import sys
    import tempfile
    from pathlib import Path

    limit = options.get("time_limit")
    limit = MAX_TIME_LIMIT if limit is None else float(limit)
    with tempfile.TemporaryDirectory(prefix="footfall-scip-") as tmp:
        inp, out = Path(tmp) / "in.pkl", Path(tmp) / "out.pkl"
        inp.write_bytes(pickle.dumps((prog, options)))
        cmd = [sys.executable, "-m", "footfall.miqp._worker", str(inp), str(out)]
        proc = subprocess.Popen(cmd)
        try:
            code = proc.wait(timeout=limit * 1.5 + 60.0)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
            code = "timeout"
        except BaseException:
            proc.kill()
            proc.wait()
            raise
        if code == 0 and out.exists():
            kind, payload = pickle.loads(out.read_bytes())
        elif code == "timeout":
            # a solver that corrupts its heap can hang instead of aborting
            wait = limit * 1.5 + 60.0
            kind = "error"
            payload = (
                f"the SCIP process had not returned after {wait:.0f} s (its time limit: "
                f"{limit:.0f} s) and was killed: a hang, usually after a crash message on stderr"
            )
        else:
            kind, payload = "error", f"the SCIP process ended with exit code {code}"
    if kind == "ok":
        return payload
    if kind == "exception":
        raise payload
    raise SolveFailedError(
        f"SCIP failed: {payload}. That is a crash in the solver, not an answer about the "
        "problem; try again with another time limit or gap (or isolate=False to debug)"
    )


def _worker_main(argv: list[str]) -> int:
    import pickle
    from pathlib import Path

    inp, out = Path(argv[0]), Path(argv[1])
    prog, options = pickle.loads(inp.read_bytes())
    try:
        result = ("ok", _scip_solve(prog, **options))
    except BaseException as e:  # noqa: BLE001 - everything goes back to the parent
        result = ("exception", e)
    try:
        data = pickle.dumps(result)
    except Exception as e:  # noqa: BLE001 - an exception that does not pickle
        data = pickle.dumps(("error", f"{type(result[1]).__name__}: {result[1]} ({e})"))
    out.write_bytes(data)
    return 0


#: the least time [s] a search gets when the model's translation used up its limit
MIN_SEARCH_TIME = 0.1

_DIVING_HEURISTICS = (
    "actconsdiving",
    "adaptivediving",
    "coefdiving",
    "conflictdiving",
    "distributiondiving",
    "farkasdiving",
    "fracdiving",
    "guideddiving",
    "linesearchdiving",
    "nlpdiving",
    "objpscostdiving",
    "pscostdiving",
    "rootsoldiving",
    "veclendiving",
)


def _scip_solve(
    prog: Program,
    time_limit: float | None = None,
    node_limit: int | None = None,
    gap: float = DEFAULT_GAP,
    verbose: bool = False,
    warm_start: np.ndarray | None = None,
    params: dict[str, Any] | None = None,
    deadline: float | None = None,
) -> Solution:
    import pyscipopt as scip
    from pyscipopt.scip import Term

    t0 = time.perf_counter()
    if deadline is None and time_limit is not None:
        deadline = time.time() + float(time_limit)
    model = scip.Model("footfall-crossing")
    if not verbose:
        model.hideOutput()
    xs = []
    for k in range(prog.num_vars):
        lb = prog.lb[k] if math.isfinite(prog.lb[k]) else None
        ub = prog.ub[k] if math.isfinite(prog.ub[k]) else None
        vtype = "B" if prog.binary[k] else "I" if prog.integer[k] else "C"
        xs.append(model.addVar(f"x{k}", vtype=vtype, lb=lb, ub=ub))
    terms = [Term(v) for v in xs]
    for k, pr in enumerate(prog.priority):
        if (prog.binary[k] or prog.integer[k]) and pr:
            model.chgVarBranchPriority(xs[k], pr)

    def lin(idx, coef, const=0.0):
        d = {terms[i]: float(c) for i, c in zip(idx, coef)}
        if const:
            d[Term()] = float(const)
        return scip.Expr(d)

    def lin_of(e):
        return lin(list(e.terms), list(e.terms.values()), e.const)

    for r in prog.rows:
        e = lin(r.idx, r.coef)
        lo = r.lo if math.isfinite(r.lo) else None
        hi = r.hi if math.isfinite(r.hi) else None
        if lo is not None and hi is not None and abs(hi - lo) <= 1e-12:
            model.addCons(e == lo)
        elif lo is not None and hi is not None:
            model.addCons(lo <= (e <= hi))
        elif hi is not None:
            model.addCons(e <= hi)
        elif lo is not None:
            model.addCons(e >= lo)
    objective = lin_of(prog.linear_cost)
    # one epigraph per square, t_k >= w e_k^2, plus static tangent cuts: the
    # node LPs see the cost (a single cone would be cut only at integral LP
    # solutions, leaving the node bounds blind to these terms)
    for k, (e, w, _) in enumerate(prog.squares):
        tk = model.addVar(f"ts{k}", lb=0.0)
        ek = lin_of(e)
        model.addCons(w * ek * ek <= tk)
        lo, hi = prog.square_range(k)
        count = tangent_count(lo, hi, w, SQUARE_TANGENTS, TANGENT_TOLERANCE)
        if count:
            for a in tangent_points(lo, hi, count):
                model.addCons(w * (2 * a * ek - a * a) <= tk)
        objective = objective + tk
    for p in prog.perspectives:
        t = xs[p.t]
        on = lin_of(p.on)
        # t >= sum_k t_k, t_k >= e_k^2 (convex, exact when on = 1), plus the
        # perspective cuts t_k >= 2 a e_k - a^2 on (tangents of the perspective
        # at e_k = a on), which are linear: the LP sees the perspective
        # relaxation without a rotated cone
        parts = []
        for e in p.exprs:
            tk = model.addVar(lb=0.0)
            ek = lin_of(e)
            model.addCons(ek * ek <= tk)
            lo, hi = prog.expr_bounds(e)
            if math.isfinite(lo) and math.isfinite(hi) and hi > lo:
                for a in tangent_points(lo, hi, PERSPECTIVE_CUTS):
                    model.addCons(2 * a * ek - a * a * on <= tk)
            parts.append(tk)
        model.addCons(scip.quicksum(parts) <= t)
        objective = objective + p.weight * t
    model.setObjective(objective, "minimize")
    if node_limit is not None:
        model.setParam("limits/nodes", int(node_limit))
    model.setParam("limits/gap", float(gap))
    # the MPEC heuristic targets nonconvex complementarity problems; here it
    # only costs time
    model.setParam("heuristics/mpec/freq", -1)
    # SCIP 10's diving heuristics crashed the process ("free(): invalid
    # pointer", reproducibly, gap terrain N = 20) on this model; LNS heuristics
    # (RINS, ALNS) and completesol find the incumbents instead
    for heuristic in _DIVING_HEURISTICS:
        model.setParam(f"heuristics/{heuristic}/freq", -1)
    # separate the cost's cones only at LP solutions that are integral (an
    # LP/NLP branch-and-bound): cutting them at every node made each node's
    # LP several times more expensive and did not pay back in bound
    model.setParam("constraints/nonlinear/sepafreq", -1)
    for key, value in (params or {}).items():
        model.setParam(key, value)
    if warm_start is not None:
        # a partial solution (NaN = unknown, e.g. only the binaries): SCIP's
        # completesol heuristic fixes the known values and solves for the rest
        model.setParam("heuristics/completesol/maxunknownrate", 1.0)
        sol = model.createPartialSol()
        for k, v in enumerate(warm_start):
            if math.isfinite(v):
                model.setSolVal(sol, xs[k], float(v))
        model.addSol(sol)
    translate_time = time.perf_counter() - t0
    if deadline is not None:
        model.setParam("limits/time", max(deadline - time.time(), MIN_SEARCH_TIME))
    model.optimize()
    status = model.getStatus()
    nsols = model.getNSols()
    x = None
    if nsols > 0:
        best = model.getBestSol()
        x = np.array([model.getSolVal(best, v) for v in xs])
    primal = model.getPrimalbound() if nsols > 0 else math.inf
    # the time [s] of the earliest stored solution: how long a user waits for any plan
    first = min((model.getSolTime(sol) for sol in model.getSols()), default=math.inf)
    dual = model.getDualbound()
    report = SearchReport(
        solver="scip",
        status=status,
        success=x is not None,
        optimal=status in ("optimal", "gaplimit"),
        gap=float(model.getGap()) if nsols > 0 else math.inf,
        primal_bound=float(primal),
        dual_bound=float(dual),
        solve_time=float(model.getSolvingTime()),
        translate_time=translate_time,
        nodes=int(model.getNTotalNodes()),
        iterations=int(model.getNLPIterations()),
        solutions=int(nsols),
        time_limit=None if time_limit is None else float(time_limit),
        node_limit=node_limit,
        gap_limit=float(gap),
        root_dual_bound=float(model.getDualboundRoot()),
        first_solution_time=float(first),
        variables=int(model.getNVars()),
        constraints=int(model.getNConss()),
    )
    return Solution(x, report)


class GurobiBackend(Backend):
    name = "gurobi"
    install_hint = "pip install gurobipy, plus a Gurobi license (the pip license is size-limited)"

    def available(self) -> tuple[bool, str]:
        if importlib.util.find_spec("gurobipy") is None:
            return False, "gurobipy is not installed"
        try:
            import gurobipy as gp

            env = gp.Env(empty=True)
            env.setParam("OutputFlag", 0)
            env.start()
            env.dispose()
        except Exception as e:  # noqa: BLE001 - any license/start failure means unusable
            return False, f"gurobipy cannot start ({e})"
        return True, ""

    def solve(
        self,
        prog: Program,
        time_limit: float | None = None,
        node_limit: int | None = None,
        gap: float = DEFAULT_GAP,
        verbose: bool = False,
        warm_start: np.ndarray | None = None,
        params: dict[str, Any] | None = None,
    ) -> Solution:
        import gurobipy as gp

        t0 = time.perf_counter()
        try:
            model = gp.Model("footfall-crossing")
            model.Params.OutputFlag = 1 if verbose else 0
            xs = model.addVars(
                prog.num_vars,
                lb=[lb if math.isfinite(lb) else -gp.GRB.INFINITY for lb in prog.lb],
                ub=[ub if math.isfinite(ub) else gp.GRB.INFINITY for ub in prog.ub],
                vtype=[
                    gp.GRB.BINARY if b else gp.GRB.INTEGER if i else gp.GRB.CONTINUOUS
                    for b, i in zip(prog.binary, prog.integer)
                ],
            )

            def lin(e):
                return gp.LinExpr(list(e.terms.values()), [xs[k] for k in e.terms]) + e.const

            for r in prog.rows:
                e = gp.LinExpr(r.coef.tolist(), [xs[int(k)] for k in r.idx])
                if math.isfinite(r.lo) and math.isfinite(r.hi) and abs(r.hi - r.lo) <= 1e-12:
                    model.addLConstr(e, gp.GRB.EQUAL, r.lo)
                else:
                    if math.isfinite(r.hi):
                        model.addLConstr(e, gp.GRB.LESS_EQUAL, r.hi)
                    if math.isfinite(r.lo):
                        model.addLConstr(e, gp.GRB.GREATER_EQUAL, r.lo)
            obj = gp.QuadExpr(lin(prog.linear_cost))
            for e, w, _ in prog.squares:
                le = lin(e)
                obj += w * le * le
            for p in prog.perspectives:
                num = gp.QuadExpr()
                for e in p.exprs:
                    le = lin(e)
                    num += le * le
                model.addQConstr(num <= xs[p.t] * lin(p.on))
                obj += p.weight * xs[p.t]
            model.setObjective(obj, gp.GRB.MINIMIZE)
            if time_limit is not None:
                model.Params.TimeLimit = float(time_limit)
            if node_limit is not None:
                model.Params.NodeLimit = float(node_limit)
            model.Params.MIPGap = float(gap)
            for key, value in (params or {}).items():
                model.setParam(key, value)
            if warm_start is not None:
                for k, v in enumerate(warm_start):
                    if math.isfinite(v):  # NaN: unknown in a partial start
                        xs[k].Start = float(v)
            translate_time = time.perf_counter() - t0
            model.optimize()
        except gp.GurobiError as e:
            raise SolverUnavailableError(
                f"Gurobi could not solve this model ({e}); the pip license is limited to small "
                "models. Use solver='scip', or install a full Gurobi license."
            ) from None
        codes = {
            gp.GRB.OPTIMAL: "optimal",
            gp.GRB.TIME_LIMIT: "timelimit",
            gp.GRB.INFEASIBLE: "infeasible",
            gp.GRB.INF_OR_UNBD: "infeasible",
            gp.GRB.INTERRUPTED: "userinterrupt",
            gp.GRB.NODE_LIMIT: "nodelimit",
        }
        status = codes.get(model.Status, f"gurobi status {model.Status}")
        x = np.array([xs[k].X for k in range(prog.num_vars)]) if model.SolCount > 0 else None
        report = SearchReport(
            solver="gurobi",
            status=status,
            success=x is not None,
            optimal=model.Status == gp.GRB.OPTIMAL,
            gap=float(model.MIPGap) if x is not None else math.inf,
            primal_bound=float(model.ObjVal) if x is not None else math.inf,
            dual_bound=float(model.ObjBound),
            solve_time=float(model.Runtime),
            translate_time=translate_time,
            nodes=int(model.NodeCount),
            iterations=int(model.IterCount),
            solutions=int(model.SolCount),
            time_limit=None if time_limit is None else float(time_limit),
            node_limit=node_limit,
            gap_limit=float(gap),
            variables=int(model.NumVars),
            constraints=int(model.NumConstrs),
        )
        return Solution(x, report)


SOLVERS: dict[str, Backend] = {b.name: b for b in (ScipBackend(), GurobiBackend())}


def available_solvers() -> list[str]:
    return [name for name, b in SOLVERS.items() if b.available()[0]]


def get_solver(name: str) -> Backend:
    """A usable backend by name; raises SolverUnavailableError saying how to get it."""
    try:
        backend = SOLVERS[name]
    except KeyError:
        raise UnknownNameError("solver", name, list(SOLVERS)) from None
    ok, why = backend.available()
    if not ok:
        others = [n for n in available_solvers() if n != name]
        raise SolverUnavailableError(
            f"solver {name!r} is not available: {why}. Install it with: {backend.install_hint}"
            + (f"; available here: {', '.join(others)}" if others else "")
        )
    return backend


def solve(
    prog: Program,
    solver: str = "scip",
    *,
    time_limit: float | None = None,
    node_limit: int | None = None,
    gap: float = DEFAULT_GAP,
    params: dict | None = None,
    **options,
) -> Solution:
    """Solve `prog` with a backend; the limits as :func:`resolve_limits`,
    `options` the backend's (verbose, warm_start, isolate for SCIP)."""
    time_limit, node_limit = resolve_limits(time_limit, node_limit, gap, params)
    return get_solver(solver).solve(
        prog, time_limit=time_limit, node_limit=node_limit, gap=gap, params=params, **options
    )
