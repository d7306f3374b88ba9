"""The crossing program with its contact schedule fixed: a convex QP.

Fixing the region binaries of :mod:`footfall.miqp.formulation` leaves a
convex quadratic program: the region, McCormick and friction rows become
linear in the continuous variables, and each effort perspective
|lambda|^2 / contact is either |lambda|^2 (stance) or lambda = 0 (swing). Its
optimum is the best crossing with that schedule, so a schedule's cost can be
measured in milliseconds, which is what the local search of
:mod:`footfall.miqp.heuristics` needs. Before each solve the fixed variables
are substituted, rows left with one free variable become its bounds, and rows
left with none are checked: a schedule that breaks a timing, ordering or
hand-over row is refused without calling the solver.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from footfall.miqp.formulation import Crossing

#: A schedule: per foot (rows, in :attr:`Crossing.feet` order) and knot, the
#: index of the contact region the foot stands on, or -1 in swing.
Schedule = np.ndarray

_TOL = 1e-9


@dataclass
class Completion:
    """A schedule's best crossing.

    Attributes:
        cost: the program's cost at x [-].
        x: a value of every program variable.
        exact: every binary is fixed, so x is a feasible point of the MIQP;
            False when some (free boxes, McCormick pieces) were relaxed and
            the cost is a lower estimate.
    """

    cost: float
    x: np.ndarray
    exact: bool


class ScheduleQP:
    """The program of a built crossing, ready to be solved for any schedule."""

    def __init__(self, cr: Crossing):
        prog = cr.prog
        self.crossing = cr
        n = prog.num_vars
        self.lb = np.asarray(prog.lb, dtype=float)
        self.ub = np.asarray(prog.ub, dtype=float)
        rows, cols, vals = [], [], []
        for r, row in enumerate(prog.rows):
            rows.extend([r] * len(row.idx))
            cols.extend(row.idx)
            vals.extend(row.coef)
        self.A = sp.csr_matrix((vals, (rows, cols)), shape=(len(prog.rows), n))
        self.lo = np.array([row.lo for row in prog.rows])
        self.hi = np.array([row.hi for row in prog.rows])
        # the cost 1/2 x'Qx + q'x + c0, each perspective taken as its stance form
        exprs = [(e, w) for e, w, _ in prog.squares]
        exprs += [(e, p.weight) for p in prog.perspectives for e in p.exprs]
        rows, cols, vals = [], [], []
        for k, (e, _) in enumerate(exprs):
            rows.extend([k] * len(e.terms))
            cols.extend(e.terms)
            vals.extend(e.terms.values())
        E = sp.csr_matrix((vals, (rows, cols)), shape=(len(exprs), n))
        w = np.array([w for _, w in exprs])
        c = np.array([e.const for e, _ in exprs])
        self.Q = (2 * E.T @ sp.diags(w) @ E).tocsc()
        self.q = 2 * E.T @ (w * c)
        for k, coef in prog.linear_cost.terms.items():
            self.q[k] += coef
        self.c0 = float(w @ c**2 + prog.linear_cost.const)
        self.zc = np.vectorize(_index, otypes=[int])(cr.v["zc"])
        self.zf = np.vectorize(_index, otypes=[int])(cr.v["zf"])
        fixed = np.zeros(n, dtype=bool)
        fixed[self.zc.ravel()] = True
        fixed[self.zf.ravel()] = True
        # binaries a schedule leaves open (McCormick pieces)
        self.open_binaries = bool(np.any(np.asarray(prog.binary) & ~fixed))
        # a foot in swing carries no force: the perspective's off state
        self._off = [(p.on, p.exprs) for p in prog.perspectives]
        #: QP solves run
        self.evaluations = 0
        #: schedules that needed a QP, solved now or answered from memory
        self.priced = 0
        # a schedule's answer, and whether it needed a QP: local searches from
        # several starts meet on the same schedules
        self._memo: dict[bytes, tuple[Completion | None, bool]] = {}

    # ------------------------------------------------------------ bounds
    def binaries(
        self, schedule: Schedule, boxes: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """The program's variables a schedule fixes, and their values: every
        contact-region binary, and the free-box binaries of a foot in stance
        (all 0) or in swing when there is one box or `boxes` (per foot and
        knot, -1 in stance) names it; other free boxes stay open."""
        schedule = np.asarray(schedule, dtype=int)
        nf, nc, N = self.zc.shape
        nq = self.zf.shape[1]
        zc = schedule[:, None, :] == np.arange(nc)[None, :, None]
        swing = schedule < 0
        if nq == 1:
            zf = swing[:, None, :]
        elif boxes is not None:
            zf = swing[:, None, :] & (np.asarray(boxes)[:, None, :] == np.arange(nq)[None, :, None])
        else:
            zf = np.zeros((nf, nq, N), dtype=bool)
        known = np.broadcast_to((~swing | (nq == 1) | (boxes is not None))[:, None, :], zf.shape)
        idx = np.r_[self.zc.ravel(), self.zf[known]]
        values = np.r_[zc.ravel(), np.broadcast_to(zf, known.shape)[known]].astype(float)
        return idx, values

    def bounds(
        self, schedule: Schedule, boxes: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, list] | None:
        """Variable bounds with the schedule's binaries fixed (:meth:`binaries`),
        and the affine expressions that must vanish; None if the schedule puts
        a foot where it cannot be."""
        lb, ub = self.lb.copy(), self.ub.copy()
        idx, values = self.binaries(schedule, boxes)
        if np.any(values > ub[idx] + _TOL) or np.any(values < lb[idx] - _TOL):
            return None
        lb[idx] = ub[idx] = values
        zero = []
        for on, exprs in self._off:
            if on.value(lb) > 0.5:
                continue
            for e in exprs:
                if len(e.terms) == 1:
                    ((k, coef),) = e.terms.items()
                    value = -e.const / coef
                    if not lb[k] - _TOL <= value <= ub[k] + _TOL:
                        return None
                    lb[k] = ub[k] = value
                else:
                    zero.append(e)
        return lb, ub, zero

    # ------------------------------------------------------------- solve
    def solve(self, schedule: Schedule, boxes: np.ndarray | None = None) -> Completion | None:
        """The schedule's best crossing, or None if it has none. A schedule
        asked again is answered from memory (counted in :attr:`priced`, not
        in :attr:`evaluations`)."""
        key = np.asarray(schedule, dtype=np.int64).tobytes()
        if boxes is not None:
            key += b"|" + np.asarray(boxes, dtype=np.int64).tobytes()
        if key not in self._memo:
            self._memo[key] = self._solve(schedule, boxes)
        done, solved = self._memo[key]
        self.priced += solved
        return done

    def _solve(self, schedule: Schedule, boxes) -> tuple[Completion | None, bool]:
        """(the schedule's best crossing or None, whether a QP was solved)."""
        fixed = self.bounds(schedule, boxes)
        if fixed is None:
            return None, False
        lb, ub, zero = fixed
        A, lo, hi = self.A, self.lo, self.hi
        if zero:
            extra = sp.vstack(
                [sp.csr_matrix(_dense_row(e, A.shape[1])) for e in zero], format="csr"
            )
            A = sp.vstack([A, extra], format="csr")
            consts = np.array([-e.const for e in zero])
            lo, hi = np.r_[lo, consts], np.r_[hi, consts]
        reduced = _reduce(A, lo, hi, lb, ub)
        if reduced is None:
            return None, False
        lb, ub, keep = reduced
        x = self._qp(A[keep], lo[keep], hi[keep], lb, ub)
        self.evaluations += 1
        if x is None:
            return None, True
        exact = not self.open_binaries and (boxes is not None or self.zf.shape[1] == 1)
        return Completion(self.crossing.prog.cost(x), x, exact), True

    def _qp(self, A, lo, hi, lb, ub) -> np.ndarray | None:
        from pydrake.solvers import ClarabelSolver, MathematicalProgram

        free = ub - lb > _TOL
        x = np.where(free, 0.0, lb)
        if not free.any():
            return x
        shift = A[:, ~free] @ lb[~free]
        Af = A[:, free]
        used = np.diff(Af.indptr) > 0
        mp = MathematicalProgram()
        y = mp.NewContinuousVariables(int(free.sum()), "y")
        mp.AddBoundingBoxConstraint(lb[free], ub[free], y)
        if used.any():
            mp.AddLinearConstraint(Af[used], (lo - shift)[used], (hi - shift)[used], y)
        Qf = self.Q[free][:, free]
        qf = self.q[free] + self.Q[free][:, ~free] @ lb[~free]
        mp.AddQuadraticCost(Qf.toarray(), qf, y, is_convex=True)
        result = ClarabelSolver().Solve(mp)
        if not result.is_success():
            return None
        x[free] = result.GetSolution(y)
        return np.clip(x, self.lb, self.ub)


def _index(v) -> int:
    (k,) = v.terms
    return int(k)


def _dense_row(e, n: int) -> np.ndarray:
    row = np.zeros((1, n))
    for k, coef in e.terms.items():
        row[0, k] = coef
    return row


def _reduce(A, lo, hi, lb, ub, passes: int = 6):
    """Bounds implied by the rows that fixed variables leave with one free
    variable, repeated while they fix more; the rows still to solve (a
    mask); None if a row with no free variable left is broken."""
    lb, ub = lb.copy(), ub.copy()
    coo = A.tocoo()
    rows, cols, vals = coo.row, coo.col, coo.data
    keep = np.ones(A.shape[0], dtype=bool)
    for _ in range(passes):
        free = ub - lb > _TOL
        shift = A @ np.where(free, 0.0, lb)
        rlo, rhi = lo - shift, hi - shift
        count = np.bincount(rows, weights=free[cols], minlength=A.shape[0])
        scale = np.maximum(1.0, np.abs(shift))
        done = keep & (count == 0)
        if np.any(done & ((rlo > 1e-7 * scale) | (rhi < -1e-7 * scale))):
            return None
        keep &= ~done
        single = keep & (count == 1)
        if not single.any():
            break
        # the one free entry of each such row: its bounds become the variable's
        e = single[rows] & free[cols]
        r, k, a = rows[e], cols[e], vals[e]
        low = np.where(a > 0, rlo[r], rhi[r]) / a
        high = np.where(a > 0, rhi[r], rlo[r]) / a
        np.maximum.at(lb, k, low)
        np.minimum.at(ub, k, high)
        if np.any(lb > ub + 1e-7 * np.maximum(1.0, np.abs(lb))):
            return None
        ub = np.maximum(ub, lb)
        keep &= ~single
    return lb, ub, keep
