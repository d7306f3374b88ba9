"""The same problem for the SNOPT inside Drake, to reproduce the paper.

No second copy of the constraints: each knot's and each interval's CasADi
function is translated, instruction by instruction, into Drake symbolic
expressions of that block's decision variables (with the problem's numbers
as constants), so Drake evaluates and differentiates them in C++ during the
solve. Linear rows become Drake linear constraints, the rows of the whole
cycle one sparse linear constraint, and the quadratic cost Drake's own.
"""

from __future__ import annotations

import numpy as np


def to_drake(fn, inputs: list, output: int = 0) -> np.ndarray:
    """Output `output` of the CasADi SX Function `fn` as Drake symbolic
    expressions (a dense column, row-major), with `inputs` one array per
    input of the function (Drake Variables, Expressions or numbers)."""
    import casadi as ca
    from pydrake import symbolic as sym

    unary = {
        ca.OP_NEG: lambda a: -a,
        ca.OP_SIN: sym.sin,
        ca.OP_COS: sym.cos,
        ca.OP_TAN: sym.tan,
        ca.OP_TANH: sym.tanh,
        ca.OP_SQ: lambda a: a * a,
        ca.OP_TWICE: lambda a: 2 * a,
        ca.OP_SQRT: sym.sqrt,
        ca.OP_EXP: sym.exp,
        ca.OP_LOG: sym.log,
        ca.OP_INV: lambda a: 1 / a,
        ca.OP_FABS: sym.abs,
        ca.OP_ASSIGN: lambda a: a,
    }
    binary = {
        ca.OP_ADD: lambda a, b: a + b,
        ca.OP_SUB: lambda a, b: a - b,
        ca.OP_MUL: lambda a, b: a * b,
        ca.OP_DIV: lambda a, b: a / b,
        ca.OP_POW: sym.pow,
        ca.OP_ATAN2: sym.atan2,
    }
    flat = [np.asarray(a, dtype=object).ravel() for a in inputs]
    w = [None] * fn.sz_w()
    out = np.zeros(fn.nnz_out(output), dtype=object)
    for k in range(fn.n_instructions()):
        op = fn.instruction_id(k)
        o = fn.instruction_output(k)
        i = fn.instruction_input(k)
        if op == ca.OP_INPUT:
            w[o[0]] = flat[i[0]][i[1]]
        elif op == ca.OP_OUTPUT:
            if o[0] == output:
                out[o[1]] = w[i[0]]
        elif op == ca.OP_CONST:
            w[o[0]] = float(fn.instruction_constant(k))
        elif op in unary:
            w[o[0]] = unary[op](w[i[0]])
        elif op in binary:
            w[o[0]] = binary[op](w[i[0]], w[i[1]])
        else:
            raise NotImplementedError(f"CasADi operation {op} has no Drake translation")
    if fn.sparsity_out(output).is_dense():
        return out
    dense = np.zeros(fn.numel_out(output), dtype=object)
    rows, cols = fn.sparsity_out(output).get_triplet()
    ncol = fn.size2_out(output)
    for k, (r, c) in enumerate(zip(rows, cols)):
        dense[r * ncol + c] = out[k]
    return dense


def snopt_program(problem):
    """A Drake MathematicalProgram of `problem`, and its decision variables."""
    import casadi as ca
    from pydrake.solvers import ExpressionConstraint, MathematicalProgram

    s, p, n, N = problem.structure, problem.p, problem.n, problem.N
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(n, "x")
    prog.AddBoundingBoxConstraint(problem.lbx, problem.ubx, x)
    pc = p[: s.np_cycle]
    pk = p[s.np_cycle :].reshape(N, s.np_knot)
    K, I = s.knot_rows.size, s.interval_rows.size
    knot, interval = s.knot_function, s.interval_function
    blocks = [(knot, [x[k * s.nz : (k + 1) * s.nz], pc, pk[k]], k * K, K) for k in range(N)]
    for k in range(N - 1):
        cols = s.interval_columns(k)
        z0, z1, zi = cols[: s.nz], cols[s.nz : 2 * s.nz], cols[2 * s.nz :]
        blocks.append((interval, [x[z0], x[z1], x[zi], pc], K * N + k * I, I))
    linear_rows = {fn.name(): _linear_rows(fn) for fn in (knot, interval)}
    for fn, inputs, start, size in blocks:
        rows = np.arange(start, start + size)
        lb, ub = problem.lbg[rows], problem.ubg[rows]
        bounded = np.isfinite(lb) | np.isfinite(ub)  # free rows are left out
        e = to_drake(fn, inputs)
        linear = linear_rows[fn.name()]
        for k in np.flatnonzero(bounded & linear):
            prog.AddLinearConstraint(e[k], lb[k], ub[k])
        keep = bounded & ~linear
        if keep.any():
            c = ExpressionConstraint(e[keep], lb[keep], ub[keep])
            prog.AddConstraint(c, c.vars())
    cycle = np.arange(K * N + I * (N - 1), s.num_rows)
    if cycle.size:
        C = ca.Function("cycle_rows", [s.x, s.p], [ca.jacobian(s.g[cycle.tolist()], s.x)])
        prog.AddLinearConstraint(
            C(np.zeros(n), p).sparse(), problem.lbg[cycle], problem.ubg[cycle], x
        )
    # The cost is quadratic: its Hessian, gradient and value at any point
    # with h > 0 (the rows' Hessians divide by h, even with zero multipliers).
    x0 = problem.initial_guess()
    U = s.hess_lag(x0, p, 1.0, np.zeros(s.num_rows)).full()  # the upper triangle
    Q = U + U.T - np.diag(np.diag(U))
    b = np.asarray(s.grad_f(x0, p)[1]).ravel() - Q @ x0
    c = problem.cost(x0) - b @ x0 - 0.5 * x0 @ Q @ x0
    prog.AddQuadraticCost(Q, b, c, x, is_convex=True)
    # SNOPT sees the time steps as h / (T/(N-1)), O(1) like the other variables
    # (measured on the walk: 76 -> 36 major iterations, 4.7 -> 2.2 s)
    for h in problem.vars.h:
        prog.SetVariableScaling(x[h], problem.T / (N - 1))
    return prog, x


def _linear_rows(fn) -> np.ndarray:
    """Which rows of a block function (variables..., parameters) -> (rows, ...)
    are linear in its variables (every input but the parameters)."""
    import casadi as ca

    args = [ca.SX.sym(f"a{k}", fn.sparsity_in(k)) for k in range(fn.n_in())]
    variables = ca.vertcat(*[a for a, name in zip(args, fn.name_in()) if not name.startswith("p")])
    return ~np.array(ca.which_depends(fn(*args)[0], variables, 2, True), dtype=bool)
