"""A small solver-neutral mixed-integer conic program.

The crossing planner is written against this, not against a solver: variables
with bounds (continuous or binary), linear rows ``lo <= a.x <= hi`` tagged with
a constraint *family* name, and a cost made of

* linear terms,
* weighted squares of affine expressions, ``w (a.x + b)^2``, kept factored, and
* perspective terms ``w |A x + b|^2 / s`` with an affine ``s`` in [0, 1]
  (the perspective of a square; exactly the square when s = 1, forcing
  ``A x + b = 0`` when s = 0).

A backend (:mod:`footfall.miqp.solvers`) translates this into SCIP or Gurobi.
Because the program is plain data, a test can inspect a built problem without
solving it, and :meth:`Program.violations` recomputes every constraint at any
point, per family.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field

import numpy as np


class Lin:
    """An affine expression sum_i c_i x_i + const over program variables."""

    __slots__ = ("terms", "const")
    __array_ufunc__ = None  # numpy scalars defer to Lin's own operators

    def __init__(self, terms: dict[int, float] | None = None, const: float = 0.0):
        self.terms = terms if terms is not None else {}
        self.const = float(const)

    @staticmethod
    def of(x) -> Lin:
        if isinstance(x, Lin):
            return x
        return Lin({}, float(x))

    def copy(self) -> Lin:
        return Lin(dict(self.terms), self.const)

    def __add__(self, other) -> Lin:
        out = self.copy()
        if isinstance(other, Lin):
            for k, c in other.terms.items():
                out.terms[k] = out.terms.get(k, 0.0) + c
            out.const += other.const
        else:
            out.const += float(other)
        return out

    __radd__ = __add__

    def __neg__(self) -> Lin:
        return Lin({k: -c for k, c in self.terms.items()}, -self.const)

    def __sub__(self, other) -> Lin:
        return self + (-Lin.of(other))

    def __rsub__(self, other) -> Lin:
        return Lin.of(other) + (-self)

    def __mul__(self, s) -> Lin:
        if isinstance(s, Lin):
            raise TypeError("a product of two variables is not affine")
        s = float(s)
        return Lin({k: c * s for k, c in self.terms.items()}, self.const * s)

    __rmul__ = __mul__

    def __truediv__(self, s) -> Lin:
        return self * (1.0 / float(s))

    def value(self, x: np.ndarray) -> float:
        return self.const + sum(c * x[k] for k, c in self.terms.items())

    def __repr__(self) -> str:
        body = " + ".join(f"{c:g}*x{k}" for k, c in self.terms.items())
        return f"Lin({body or '0'} + {self.const:g})"


def lsum(items) -> Lin:
    """Sum of affine expressions (or numbers)."""
    out = Lin()
    for it in items:
        out = out + it
    return out


@dataclass
class Row:
    idx: np.ndarray
    coef: np.ndarray
    lo: float
    hi: float
    family: str


@dataclass
class Perspective:
    """w * |exprs|^2 / on, with `on` affine in [0, 1]."""

    exprs: list[Lin]
    on: Lin
    weight: float
    family: str
    t: int  # index of the epigraph variable


@dataclass
class Program:
    """Variables, linear rows and a structured convex quadratic cost."""

    lb: list[float] = field(default_factory=list)
    ub: list[float] = field(default_factory=list)
    binary: list[bool] = field(default_factory=list)
    priority: list[int] = field(default_factory=list)  # branching priority (higher first)
    integer: list[bool] = field(default_factory=list)  # general integers (not 0/1)
    names: list[str] = field(default_factory=list)
    blocks: dict[str, np.ndarray] = field(default_factory=dict)
    rows: list[Row] = field(default_factory=list)
    linear_cost: Lin = field(default_factory=Lin)
    squares: list[tuple[Lin, float, str]] = field(default_factory=list)
    # where each square's values lie, when the formulation knows better than
    # the variable bounds (index into `squares` -> (lo, hi)); only a hint for
    # placing tangent cuts, which are valid anywhere
    square_ranges: dict[int, tuple[float, float]] = field(default_factory=dict)
    perspectives: list[Perspective] = field(default_factory=list)

    # ------------------------------------------------------------ variables
    def var(
        self,
        name: str,
        shape=(),
        lb=-np.inf,
        ub=np.inf,
        binary: bool = False,
        priority: int = 0,
        integer: bool = False,
    ) -> np.ndarray:
        """A block of variables; returns an object array of :class:`Lin`
        (shape `shape`). `lb`, `ub` broadcast to the shape."""
        shape = tuple(np.atleast_1d(shape)) if shape != () else ()
        lbs = np.broadcast_to(np.asarray(lb, dtype=float), shape)
        ubs = np.broadcast_to(np.asarray(ub, dtype=float), shape)
        start = len(self.lb)
        count = int(np.prod(shape)) if shape else 1
        idx = np.arange(start, start + count).reshape(shape)
        for k, (lo, hi) in enumerate(zip(np.ravel(lbs), np.ravel(ubs))):
            if binary:
                lo, hi = max(0.0, lo), min(1.0, hi)
            if lo > hi:
                raise ValueError(f"variable {name}[{k}]: lower bound {lo} > upper bound {hi}")
            self.lb.append(float(lo))
            self.ub.append(float(hi))
            self.binary.append(binary)
            self.priority.append(int(priority))
            self.integer.append(bool(integer) and not binary)
            self.names.append(f"{name}[{k}]" if shape else name)
        if name in self.blocks:
            raise ValueError(f"variable block {name!r} defined twice")
        self.blocks[name] = idx
        out = np.empty(shape, dtype=object)
        for pos in np.ndindex(*shape):
            out[pos] = Lin({int(idx[pos]): 1.0})
        return out if shape else Lin({int(idx): 1.0})

    @property
    def num_vars(self) -> int:
        return len(self.lb)

    @property
    def num_binaries(self) -> int:
        return int(sum(self.binary))

    def tighten(self, v: Lin, lb: float | None = None, ub: float | None = None) -> None:
        """Tighten the bounds of a single variable."""
        (k,) = v.terms
        if lb is not None:
            self.lb[k] = max(self.lb[k], lb)
        if ub is not None:
            self.ub[k] = min(self.ub[k], ub)
        if self.binary[k]:
            self.lb[k], self.ub[k] = (
                float(np.ceil(self.lb[k] - 1e-9)),
                float(np.floor(self.ub[k] + 1e-9)),
            )
        if self.lb[k] > self.ub[k] + 1e-9:
            raise ValueError(f"bounds of {self.names[k]} became empty [{self.lb[k]}, {self.ub[k]}]")

    # ---------------------------------------------------------- constraints
    def add(self, expr, lo: float, hi: float, family: str) -> None:
        """lo <= expr <= hi, for an affine expression or an array of them."""
        if isinstance(expr, np.ndarray):
            for e in expr.ravel():
                self.add(e, lo, hi, family)
            return
        e = Lin.of(expr)
        # drop round-off coefficients (e.g. sin(0) ~ 1e-17): they only upset the LP
        scale = max((abs(c) for c in e.terms.values()), default=0.0)
        terms = {k: c for k, c in e.terms.items() if abs(c) > 1e-12 * max(scale, 1.0)}
        if not terms:
            if not (lo - 1e-9 <= e.const <= hi + 1e-9):
                raise ValueError(
                    f"constant constraint {lo} <= {e.const} <= {hi} is violated ({family})"
                )
            return
        idx = np.fromiter(terms.keys(), dtype=int, count=len(terms))
        coef = np.fromiter(terms.values(), dtype=float, count=len(terms))
        self.rows.append(Row(idx, coef, lo - e.const, hi - e.const, family))

    def eq(self, a, b, family: str) -> None:
        for e in _pairs(a, b):
            self.add(e, 0.0, 0.0, family)

    def le(self, a, b, family: str) -> None:
        """a <= b (elementwise for arrays)."""
        for e in _pairs(a, b):
            self.add(e, -np.inf, 0.0, family)

    @property
    def num_rows(self) -> int:
        return len(self.rows)

    # ----------------------------------------------------------------- cost
    def add_linear_cost(self, expr) -> None:
        self.linear_cost = self.linear_cost + expr

    def add_square(self, expr, weight: float, family: str, values=None) -> None:
        """weight * expr^2 (elementwise sum for arrays). `values` = (lo, hi):
        where expr lies at feasible points, if tighter than its variables'
        bounds say (it guides the solver's outer approximation)."""
        if weight == 0:
            return
        if isinstance(expr, np.ndarray):
            for e in expr.ravel():
                self.add_square(e, weight, family, values)
            return
        if values is not None:
            lo, hi = self.expr_bounds(Lin.of(expr))
            self.square_ranges[len(self.squares)] = (
                max(lo, float(values[0])),
                min(hi, float(values[1])),
            )
        self.squares.append((Lin.of(expr), float(weight), family))

    def square_range(self, k: int) -> tuple[float, float]:
        """(lo, hi) of square k's expression at feasible points."""
        if k in self.square_ranges:
            return self.square_ranges[k]
        return self.expr_bounds(self.squares[k][0])

    def add_perspective(self, exprs: list, on, weight: float, family: str) -> Lin:
        """weight * |exprs|^2 / on, with affine `on` in [0, 1]: the convex hull
        of {on = 1, cost = weight |exprs|^2} and {on = 0, exprs = 0}.

        Returns the epigraph variable t >= |exprs|^2 / on (the cost is
        weight * t). With weight 0 the term is a constraint only, for valid
        inequalities that bound other terms of the cost from below."""
        t = self.var(f"_t_{family}_{len(self.perspectives)}", (), 0.0, np.inf)
        (k,) = t.terms
        self.perspectives.append(
            Perspective([Lin.of(e) for e in exprs], Lin.of(on), float(weight), family, k)
        )
        return t

    # ----------------------------------------------------------- evaluation
    def cost_terms(self, x: np.ndarray) -> dict[str, float]:
        """The cost at x, by family (perspective terms evaluated as w|e|^2/on)."""
        out: dict[str, float] = defaultdict(float)
        if self.linear_cost.terms or self.linear_cost.const:
            out["linear"] += self.linear_cost.value(x)
        for e, w, fam in self.squares:
            out[fam] += w * e.value(x) ** 2
        for p in self.perspectives:
            if p.weight == 0:
                continue  # a bound, not a cost
            num = sum(e.value(x) ** 2 for e in p.exprs)
            on = p.on.value(x)
            out[p.family] += p.weight * (
                num / on if on > 1e-9 else (0.0 if num < 1e-12 else np.inf)
            )
        return dict(out)

    def cost(self, x: np.ndarray) -> float:
        return float(sum(self.cost_terms(x).values()))

    def violations(self, x: np.ndarray) -> dict[str, float]:
        """Worst violation per constraint family at x (0 when satisfied),
        including 'bounds' and 'integrality'."""
        x = np.asarray(x, dtype=float)
        out: dict[str, float] = defaultdict(float)
        lb, ub = np.asarray(self.lb), np.asarray(self.ub)
        out["bounds"] = float(max(0.0, np.max(lb - x, initial=0.0), np.max(x - ub, initial=0.0)))
        b = np.asarray(self.binary) | np.asarray(self.integer, dtype=bool)
        if b.any():
            out["integrality"] = float(np.max(np.abs(x[b] - np.round(x[b]))))
        for r in self.rows:
            val = float(r.coef @ x[r.idx])
            viol = max(r.lo - val, val - r.hi, 0.0)
            out[r.family] = max(out[r.family], viol)
        return dict(out)

    def row_values(self, family: str, x: np.ndarray) -> list[tuple[float, float, float]]:
        """(lo, a.x, hi) for every row of one family."""
        return [(r.lo, float(r.coef @ x[r.idx]), r.hi) for r in self.rows if r.family == family]

    def families(self) -> dict[str, int]:
        counts: dict[str, int] = defaultdict(int)
        for r in self.rows:
            counts[r.family] += 1
        return dict(counts)

    def size(self) -> dict[str, int]:
        return {
            "variables": self.num_vars,
            "binaries": self.num_binaries,
            "continuous": self.num_vars - self.num_binaries,
            "linear_constraints": self.num_rows,
            "cost_squares": len(self.squares),
            "perspective_cones": len(self.perspectives),
        }

    def expr_bounds(self, e: Lin) -> tuple[float, float]:
        """Interval bounds of an affine expression from the variable bounds."""
        lo = hi = e.const
        for k, c in e.terms.items():
            a, b = c * self.lb[k], c * self.ub[k]
            lo += min(a, b)
            hi += max(a, b)
        return float(lo), float(hi)

    def get(self, name: str, x: np.ndarray) -> np.ndarray:
        """Values of a variable block at x, in the block's shape."""
        return np.asarray(x)[self.blocks[name]]


def _pairs(a, b):
    a_arr, b_arr = np.asarray(a, dtype=object), np.asarray(b, dtype=object)
    a_b, b_b = np.broadcast_arrays(a_arr, b_arr)
    for u, v in zip(a_b.ravel(), b_b.ravel()):
        yield Lin.of(u) - Lin.of(v)
