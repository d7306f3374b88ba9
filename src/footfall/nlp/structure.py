"""The symbolic side of the fixed-mode NLP: one structure per robot, knot count,
terrain shape and set of optional families.

Every constraint row and cost term of the NLP belongs to one knot, one
interval (two consecutive knots) or the whole cycle. So the structure is two
small CasADi functions, one per knot and one per interval, written once in SX
and mapped over the knots, plus a few rows of the whole cycle (MX). The
contact schedule does not enter: a swing foot's force is a variable fixed at
zero by its bounds, and rows that apply only in stance (no slip, the friction
cone, touchdown speed) are left unbounded where they do not apply. So one
structure serves every schedule, speed, stride, friction and terrain height;
:class:`footfall.nlp.problem.GaitProblem` only sets numbers.

Layout of the decision vector x: the knot variables, one column per knot
``[q, v, com, comdot, H, r_1 .. r_F]``, then the interval variables, one column
per interval ``[h, Hdot, f_1 .. f_F]`` (both column-major). Layout of the rows
g: the knot rows (one column per knot), the interval rows, the cycle rows.
Each is a list of named *segments* (:attr:`Structure.knot_rows` etc.), and a
segment belongs to one constraint family.
"""

from __future__ import annotations

import hashlib
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from footfall.nlp.costs import WEIGHT_NAMES, interval_cost, knot_cost
from footfall.nlp.model import RobotFunctions, cache_dir, load_functions, save_functions
from footfall.plan import lever_origin

H_SCALE = 0.01  # [kg m^2/s] unit of the angular-momentum variables
SAVE_AFTER = 1.0  # [s] derivatives slower than this to build are kept on disk
TRACK_RATE_WEIGHT = 0.01  # [s^2] the velocities' share of the tracking cost (set_tracking)


@dataclass(frozen=True)
class Spec:
    """What decides a structure.

    Attributes:
        N: knots.
        periodic: the cycle repeats (periodicity rows).
        profile: (edges, steps, width) of the smooth terrain profile [m], or
            None on flat ground (no terrain-clearance rows).
        touchdown: touchdown-speed rows.
        hdot_scale: unit of Hdot [N m].
        integration: "backward_euler" or "trapezoidal" (see
            :data:`footfall.nlp.options.INTEGRATIONS`).
        mirrored: the periodicity rows tie knot N-1 to knot 0 mirrored left
            to right (:meth:`footfall.nlp.model.RobotFunctions.mirror`).
    """

    N: int
    periodic: bool
    profile: tuple | None
    touchdown: bool
    hdot_scale: float
    integration: str = "backward_euler"
    mirrored: bool = False


class _Columns:
    """Named row segments of one column (knot, interval or cycle) of g."""

    def __init__(self):
        self.segments: dict[str, tuple[str, slice]] = {}
        self.size = 0

    def add(self, key: str, family: str, rows: int) -> None:
        self.segments[key] = (family, slice(self.size, self.size + rows))
        self.size += rows


class Structure:
    """The NLP's symbols: x, parameters p, rows g(x, p), cost f(x, p).

    Attributes:
        nz, ni: variables per knot and per interval.
        knot_rows, interval_rows, cycle_rows: the row segments.
        solvers: solvers built on this structure, made on first use.
        compiled: f, g, grad_f, jac_g and hess_lag as compiled C, once loaded.
    """

    def __init__(self, model: RobotFunctions, robot, spec: Spec):
        import casadi as ca

        self.model, self.robot, self.spec = model, robot, spec
        N, nq, nv, nf = spec.N, model.nq, model.nv, len(robot.feet)
        base = model.base
        #: the world axes of the plan's points, of its angular momentum, and
        #: where world z is in `axes` (a planar robot's: (x, z), y, 1)
        self.axes, self.rot_axes, self.up = base.axes, base.rot_axes, base.up
        d, a = len(self.axes), len(self.rot_axes)
        self.nq, self.nv, self.nf, self.d, self.a = nq, nv, nf, d, a
        # knot column: q, v, com, comdot, H, r; interval column: h, Hdot, f
        self.knot_layout = _offsets(
            [("q", nq), ("v", nv), ("com", d), ("comdot", d), ("H", a), ("r", nf * d)]
        )
        self.interval_layout = _offsets([("h", 1), ("Hdot", a), ("f", nf * d)])
        self.nz = sum(s.stop - s.start for s in self.knot_layout.values())
        self.ni = sum(s.stop - s.start for s in self.interval_layout.values())
        self.n = self.nz * N + self.ni * (N - 1)
        # parameters: the cycle's, then one column per knot
        self.param_layout = _offsets(
            [
                ("friction", 1),
                ("touchdown_speed", 1),
                ("weights", len(WEIGHT_NAMES)),
                ("q_nominal", nq),
                ("h_nominal", 1),
            ]
        )
        self.np_cycle = sum(s.stop - s.start for s in self.param_layout.values())
        # per knot: foothold targets, and a reference state to stay near (re-planning)
        self.knot_param_layout = _offsets(
            [
                ("target_x", nf),
                ("target_weight", nf),
                ("track_q", nq),
                ("track_v", nv),
                ("track_weight", nq),
            ]
        )
        self.np_knot = sum(s.stop - s.start for s in self.knot_param_layout.values())

        self.knot_rows, self.interval_rows, self.cycle_rows = _Columns(), _Columns(), _Columns()
        knot = self._knot_function()
        interval = self._interval_function()
        #: (z, pc, pk) -> (rows, cost) of one knot; (z_n, z_n+1, zi_n, pc) -> (rows,
        #: cost) of one interval
        self.knot_function, self.interval_function = knot, interval
        C, D = self._cycle_matrices()

        x = ca.MX.sym("x", self.n)
        p = ca.MX.sym("p", self.np_cycle + self.np_knot * N)
        Zk = ca.reshape(x[: self.nz * N], self.nz, N)
        Zi = ca.reshape(x[self.nz * N :], self.ni, N - 1)
        pc = p[: self.np_cycle]
        PC, PI = ca.repmat(pc, 1, N), ca.repmat(pc, 1, N - 1)
        Pk = ca.reshape(p[self.np_cycle :], self.np_knot, N)
        gk, fk = knot.map(N)(Zk, PC, Pk)
        gi, fi = interval.map(N - 1)(Zk[:, :-1], Zk[:, 1:], Zi, PI)
        weights = dict(zip(WEIGHT_NAMES, ca.vertsplit(pc[self.param_layout["weights"]])))
        w_fr = weights["force_rate"]
        self.x, self.p = x, p
        self.g = ca.vertcat(ca.vec(gk), ca.vec(gi), ca.mtimes(C, x))
        self.f = ca.sum2(fk) + ca.sum2(fi) + w_fr * ca.sumsqr(ca.mtimes(D, x))
        self.g_fun = ca.Function("g", [x, p], [self.g])
        self.f_fun = ca.Function("f", [x, p], [self.f])
        # Derivatives, assembled from the knots' and intervals' own (small, SX)
        # derivatives: CasADi's automatic MX Hessian through the maps is several
        # times slower per iteration, and expanding the whole problem to SX
        # takes half a second. Those that were slow to build are kept on disk.
        t0 = time.perf_counter()
        path = cache_dir() / f"nlp-derivatives-{self._cache_key()}.casadi"
        saved = load_functions(path, 3)
        if saved is not None:
            self.grad_f, self.jac_g, self.hess_lag = saved
        else:
            self.grad_f = self._gradient(knot, interval, Zk, Zi, PC, PI, Pk, D, w_fr)
            self.jac_g = self._jacobian(knot, interval, Zk, Zi, PC, PI, Pk, C)
            self.hess_lag = self._hessian(knot, interval, Zk, Zi, PC, PI, Pk, D, w_fr)
            if time.perf_counter() - t0 > SAVE_AFTER:
                save_functions(path, [self.grad_f, self.jac_g, self.hess_lag])
        self.solvers: dict = {}
        #: the functions as compiled C, loaded on first use (footfall.nlp.compiled)
        self.compiled: dict | None = None

    # ---------------------------------------------------------- derivatives
    def _cache_key(self) -> str:
        """What the derivatives depend on, hashed: the robot (its URDF and
        description, through its model's key), the spec, the code that writes
        the rows and costs, and CasADi's version."""
        import importlib

        import casadi as ca

        digest = hashlib.sha256()
        digest.update(self.model.cache_key().encode())
        digest.update(repr((self.robot.to_dict(), self.spec, ca.__version__)).encode())
        for name in (__name__, "footfall.nlp.costs", "footfall.nlp.model", "footfall.plan"):
            digest.update(Path(importlib.import_module(name).__file__).read_bytes())
        return digest.hexdigest()[:24]

    def _interval_inputs(self):
        import casadi as ca

        z0, z1 = ca.SX.sym("z0", self.nz), ca.SX.sym("z1", self.nz)
        zi = ca.SX.sym("zi", self.ni)
        return z0, z1, zi, ca.vertcat(z0, z1, zi)

    def interval_columns(self, n: int) -> np.ndarray:
        """Indices in x of interval n's inputs [z_n, z_n+1, zi_n]."""
        nz, ni, N = self.nz, self.ni, self.spec.N
        return np.concatenate(
            [n * nz + np.arange(nz), (n + 1) * nz + np.arange(nz), nz * N + n * ni + np.arange(ni)]
        )

    def _gradient(self, knot, interval, Zk, Zi, PC, PI, Pk, D, w_fr):
        import casadi as ca

        N, nz = self.spec.N, self.nz
        z = ca.SX.sym("z", self.nz)
        pc, pk = ca.SX.sym("pc", self.np_cycle), ca.SX.sym("pk", self.np_knot)
        _, fk = knot(z, pc, pk)
        gk = ca.Function("knot_grad", [z, pc, pk], [ca.gradient(fk, z)], _CSE).map(N)(Zk, PC, Pk)
        z0, z1, zi, w = self._interval_inputs()
        _, fi = interval(z0, z1, zi, pc)
        gi = ca.Function("interval_grad", [z0, z1, zi, pc], [ca.gradient(fi, w)], _CSE)
        gi = gi.map(N - 1)(Zk[:, :-1], Zk[:, 1:], Zi, PI)
        zero = ca.MX.zeros(nz, 1)
        knots = gk + ca.horzcat(gi[:nz, :], zero) + ca.horzcat(zero, gi[nz : 2 * nz, :])
        grad = ca.vertcat(ca.vec(knots), ca.vec(gi[2 * nz :, :]))
        grad += 2 * w_fr * ca.mtimes(ca.mtimes(D.T, D), self.x)
        return ca.Function(
            "grad_f", [self.x, self.p], [self.f, grad], ["x", "p"], ["f", "grad_f_x"]
        )

    def _jacobian(self, knot, interval, Zk, Zi, PC, PI, Pk, C):
        import casadi as ca

        N, nz = self.spec.N, self.nz
        K, I = self.knot_rows.size, self.interval_rows.size
        z = ca.SX.sym("z", self.nz)
        pc, pk = ca.SX.sym("pc", self.np_cycle), ca.SX.sym("pk", self.np_knot)
        gk = knot(z, pc, pk)[0]
        Jk = ca.jacobian(gk, z)
        z0, z1, zi, w = self._interval_inputs()
        gi = interval(z0, z1, zi, pc)[0]
        Ji = ca.jacobian(gi, w)
        #: (z, pc, pk) -> (rows, d rows / d z) of one knot; and of one interval,
        #: (w = [z_n, z_n+1, zi_n], pc) -> (rows, d rows / d w)
        self.knot_jacobian = ca.Function("knot_jacobian", [z, pc, pk], [gk, Jk], _CSE)
        self.interval_jacobian = ca.Function("interval_jacobian", [w, pc], [gi, Ji], _CSE)
        jk = self.knot_jacobian.map(N)(Zk, PC, Pk)[1]
        ji = self.interval_jacobian.map(N - 1)(ca.vertcat(Zk[:, :-1], Zk[:, 1:], Zi), PI)[1]
        rows, cols = [], []
        r, c = Jk.sparsity().get_triplet()
        for n in range(N):
            rows.append(n * K + np.array(r, dtype=int))
            cols.append(n * nz + np.array(c, dtype=int))
        r, c = Ji.sparsity().get_triplet()
        for n in range(N - 1):
            rows.append(K * N + n * I + np.array(r, dtype=int))
            cols.append(self.interval_columns(n)[np.array(c, dtype=int)])
        r, c = C.sparsity().get_triplet()
        rows.append(K * N + I * (N - 1) + np.array(r, dtype=int))
        cols.append(np.array(c, dtype=int))
        values = ca.vertcat(jk.nz[:], ji.nz[:], ca.DM(C.nonzeros()))
        J = _scatter(self.num_rows, self.n, np.concatenate(rows), np.concatenate(cols), values)
        return ca.Function("jac_g", [self.x, self.p], [self.g, J], ["x", "p"], ["g", "jac_g_x"])

    def _hessian(self, knot, interval, Zk, Zi, PC, PI, Pk, D, w_fr):
        import casadi as ca

        N, nz = self.spec.N, self.nz
        K, I = self.knot_rows.size, self.interval_rows.size
        lam_f = ca.MX.sym("lam_f")
        lam_g = ca.MX.sym("lam_g", self.num_rows)
        z = ca.SX.sym("z", self.nz)
        pc, pk = ca.SX.sym("pc", self.np_cycle), ca.SX.sym("pk", self.np_knot)
        sigma, lk = ca.SX.sym("sigma"), ca.SX.sym("lk", K)
        g, f = knot(z, pc, pk)
        Hk = ca.hessian(sigma * f + ca.dot(lk, g), z)[0]
        z0, z1, zi, w = self._interval_inputs()
        li = ca.SX.sym("li", I)
        g, f = interval(z0, z1, zi, pc)
        Hi = ca.hessian(sigma * f + ca.dot(li, g), w)[0]
        hk = ca.Function("knot_hess", [z, pc, pk, sigma, lk], [Hk], _CSE).map(N)(
            Zk, PC, Pk, ca.repmat(lam_f, 1, N), ca.reshape(lam_g[: K * N], K, N)
        )
        li_all = ca.reshape(lam_g[K * N : K * N + I * (N - 1)], I, N - 1)
        hi = ca.Function("interval_hess", [z0, z1, zi, pc, sigma, li], [Hi], _CSE).map(N - 1)(
            Zk[:, :-1], Zk[:, 1:], Zi, PI, ca.repmat(lam_f, 1, N - 1), li_all
        )
        rows, cols = [], []
        r, c = (np.array(a, dtype=int) for a in Hk.sparsity().get_triplet())
        for n in range(N):
            rows.append(n * nz + r)
            cols.append(n * nz + c)
        r, c = (np.array(a, dtype=int) for a in Hi.sparsity().get_triplet())
        for n in range(N - 1):
            idx = self.interval_columns(n)
            rows.append(idx[r])
            cols.append(idx[c])
        M = ca.DM(ca.mtimes(D.T, D)) * 2
        r, c = M.sparsity().get_triplet()
        rows.append(np.array(r, dtype=int))
        cols.append(np.array(c, dtype=int))
        values = ca.vertcat(hk.nz[:], hi.nz[:], lam_f * w_fr * ca.DM(M.nonzeros()))
        rows, cols = np.concatenate(rows), np.concatenate(cols)
        upper = rows <= cols  # IPOPT takes the upper triangle
        H = _scatter(self.n, self.n, rows, cols, values, keep=upper)
        return ca.Function(
            "hess_lag",
            [self.x, self.p, lam_f, lam_g],
            [H],
            ["x", "p", "lam_f", "lam_g"],
            ["triu_hess_gamma_x_x"],
        )

    # --------------------------------------------------------------- layout
    def index(self, name: str) -> np.ndarray:
        """Indices in x of one variable, shaped like the problem's ``Variables``:
        h (N-1,), q (N, nq), v (N, nv), com, comdot (N, d), H (N, a),
        Hdot (N-1, a), r (F, N, d), f (F, N-1, d)."""
        N, nf, d = self.spec.N, self.nf, self.d
        if name in self.knot_layout:
            s = self.knot_layout[name]
            idx = np.arange(N)[:, None] * self.nz + np.arange(s.start, s.stop)[None, :]
            if name == "r":
                return idx.reshape(N, nf, d).transpose(1, 0, 2)
            return idx
        s = self.interval_layout[name]
        base = self.nz * N
        idx = base + np.arange(N - 1)[:, None] * self.ni + np.arange(s.start, s.stop)[None, :]
        if name == "f":
            return idx.reshape(N - 1, nf, d).transpose(1, 0, 2)
        if name == "h":
            return idx[:, 0]
        return idx

    @property
    def num_rows(self) -> int:
        N = self.spec.N
        return self.knot_rows.size * N + self.interval_rows.size * (N - 1) + self.cycle_rows.size

    # ------------------------------------------------------------ functions
    def _split_knot(self, z):
        L = self.knot_layout
        r = z[L["r"]]
        d = self.d
        return (
            z[L["q"]],
            z[L["v"]],
            z[L["com"]],
            z[L["comdot"]],
            z[L["H"]],
            [r[i * d : (i + 1) * d] for i in range(self.nf)],
        )

    def _split_params(self, pc):
        return {k: pc[s] for k, s in self.param_layout.items()}

    def _knot_function(self):
        """Rows and cost of one knot: kinematics (eq. 11), the body's lower
        corners, the legs' clearance, terrain clearance; the posture cost."""
        import casadi as ca

        m, robot, spec = self.model, self.robot, self.spec
        z = ca.SX.sym("z", self.nz)
        pc = ca.SX.sym("pc", self.np_cycle)
        pk = ca.SX.sym("pk", self.np_knot)
        q, v, com, comdot, H, r = self._split_knot(z)
        P = self._split_params(pc)
        feet = [self._contact(f, q)[0] for f in robot.feet]
        corners = [m.point(robot.body, c)(q) for c in robot.body_corners()]
        _, ang = m.momentum(q, v)
        cols = self.knot_rows
        rows = [self._axes(m.com(q)) - com, ang[list(self.rot_axes)] / H_SCALE - H]
        rows += [p - ri for p, ri in zip(feet, r)]
        cols.add("kinematics", "kinematics", self.d + self.a + self.nf * self.d)
        if hasattr(m.base, "quaternion"):  # a free body's orientation is a unit quaternion
            rows += [ca.sumsqr(q[m.base.quaternion]) - 1.0]
            cols.add("unit_quaternion", "kinematics", 1)
        if spec.integration == "trapezoidal":
            # the knots' velocities are instantaneous, so the COM velocity is
            # the full model's (backward Euler ties them only over an interval)
            lin, _ = m.momentum(q, v)
            rows += [self._axes(lin) / m.mass - comdot]
            cols.add("com_velocity", "kinematics", self.d)
            # a landing foot arrives at rest (bounded at touchdown knots only:
            # the trapezoid then keeps the stance foot at rest, and bounding
            # every stance knot over-determines a pivoting stance)
            rows += [ca.mtimes(self._contact_jacobian(f, q), v) for f in robot.feet]
            cols.add("foot_velocity", "stance", self.nf * self.d)
        rows += [c[2] for c in corners]
        cols.add("corners", "kinematics", len(corners))
        apart, shins = self._leg_clearance(q)
        rows += apart
        cols.add("legs_apart", "leg_clearance", len(apart))
        rows += self._above_ground(shins)
        cols.add("above_ground", "leg_clearance", len(shins))
        if spec.profile is not None:
            rows += [ri[self.up] - _profile(spec.profile, ri[0]) for ri in r]
            rows += [c[2] - _profile(spec.profile, c[0]) for c in corners]
            cols.add("terrain", "terrain_clearance", self.nf + len(corners))
        # posture cost: (q - q0)' C1 (q - q0) + v' C2 v, and footholds against targets
        w = dict(zip(WEIGHT_NAMES, ca.vertsplit(P["weights"])))
        c1, c2 = self._posture_weights(w)
        tx = pk[self.knot_param_layout["target_x"]]
        tw = pk[self.knot_param_layout["target_weight"]]
        cost = knot_cost(w, c1, c2, q, P["q_nominal"], v, r, tx, tw)
        L = self.knot_param_layout
        e_q, e_v = q - pk[L["track_q"]], v - pk[L["track_v"]]
        w_t = pk[L["track_weight"]]  # per position (and its rate)
        w_v = ca.mtimes(ca.DM(self._rate_of()), w_t)
        cost += ca.dot(w_t, e_q * e_q) + TRACK_RATE_WEIGHT * ca.dot(w_v, e_v * e_v)
        return ca.Function(
            "knot", [z, pc, pk], [ca.vertcat(*rows), cost], ["z", "pc", "pk"], ["rows", "cost"]
        )

    def _rate_of(self) -> np.ndarray:
        """[nv, nq]: 1 where a velocity is the rate of a position (a planar
        robot's identity; a free body's angular velocity pairs with its
        quaternion's vector part)."""
        M = np.zeros((self.nv, self.nq))
        for k, j in self.model.base.rate_pairs:
            M[k, j] = 1.0
        for j, k in zip(self.model.joint_index, self.model.joint_v_index):
            M[k, j] = 1.0
        return M

    def _posture_weights(self, w):
        import casadi as ca

        m, base = self.model, self.model.base
        c1, c2 = [ca.SX(0)] * self.nq, [ca.SX(0)] * self.nv
        rate = {j: k for k, j in base.rate_pairs}  # position in q -> its rate's in v
        c1[base.z_index], c2[rate[base.z_index]] = w["z"], w["vz"]
        if base.y_index is not None:
            c2[rate[base.y_index]] = w["vy"]
        for j in base.orientation:  # each body angle weighted alike
            c1[j], c2[rate[j]] = base.angle_scale**2 * w["pitch"], w["pitch_rate"]
        for j, k in zip(m.joint_index, m.joint_v_index):
            c1[j], c2[k] = w["hip_roll" if j in m.hip_roll_index else "joint"], w["joint_rate"]
        return ca.vertcat(*c1), ca.vertcat(*c2)

    def _leg_clearance(self, q):
        """The legs' collision spheres: for each pair of legs that must not
        cross, the gaps between their spheres along the body axis that
        separates the pair's hips (to stay >= LEG_GAP): a front leg's spheres
        ahead of the next leg behind it along the body's x (x_a - x_b - r_a -
        r_b; a spatial robot's front legs ahead of both back legs, and its left
        leg of each end left of its right one along the body's y). A plane
        between two legs' spheres keeps their capsules apart too. And in the
        world, the spheres that are not a foot (centre, radius), to stay
        above the ground."""
        import casadi as ca

        m, robot = self.model, self.robot
        T = m.base.transform(q)
        R, o = T[:3, :3], T[:3, 3]

        def in_body(link, centre):
            return ca.mtimes(R.T, m.point(link, centre)(q) - o)

        spheres = {
            f.name: [(in_body(link, c), r) for link, c, r in m.leg_spheres[f.name]]
            for f in robot.feet
        }
        shins = [
            (m.point(link, c)(q), r)
            for f in robot.feet
            for link, c, r in m.leg_spheres[f.name]
            if not (link == f.frame and np.allclose(c, f.centre, atol=1e-9))
        ]
        origin = robot.nominal_q()
        origin[[m.base.x_index, m.base.z_index]] = 0.0
        hips = {f.name: np.asarray(m.hip_point(f)(origin)).ravel() for f in robot.feet}
        apart = []

        def keep(ahead, behind, axis):  # ahead's spheres beyond behind's along axis
            apart.extend(
                pa[axis] - pb[axis] - ra - rb
                for pa, ra in spheres[ahead]
                for pb, rb in spheres[behind]
            )

        def rounded(p, axis):
            return round(float(p[axis]), 6)

        def side_of(p):  # a planar robot's legs all swing in its one plane
            return 0.0 if self.d == 2 else rounded(p, 1)

        for side in sorted({side_of(p) for p in hips.values()}):
            # the legs of one side (all of a planar robot's), front first
            order = sorted(
                (n for n, p in hips.items() if side_of(p) == side),
                key=lambda n: -hips[n][0],
            )
            for ahead, behind in zip(order, order[1:]):
                keep(ahead, behind, 0)
        if self.d == 3:
            for a, pa in hips.items():
                for b, pb in hips.items():
                    if rounded(pa, 1) > rounded(pb, 1):
                        if rounded(pa, 0) == rounded(pb, 0):  # one end: left beyond right
                            keep(a, b, 1)
                        else:  # a diagonal: the front leg ahead
                            keep(*((a, b) if pa[0] > pb[0] else (b, a)), 0)
        return apart, shins

    def _above_ground(self, shins) -> list:
        """Rows: the lowest point of each (centre, radius) sphere of
        :meth:`_leg_clearance`'s shins over the ground, flat z = 0 or the
        terrain's profile [m]."""
        profile = self.spec.profile
        return [p[2] - r - (0.0 if profile is None else _profile(profile, p[0])) for p, r in shins]

    def _contact(self, foot, q):
        """Where `foot` touches the ground, in the plane [m], and for a rolling
        foot its sphere's angle in the side view [rad] (None for a point foot)."""
        point = self._axes(self.model.point(foot.frame, foot.point)(q))
        if not foot.rolling:
            return point, None
        down = [0.0] * self.d
        down[self.up] = foot.radius
        return point - down, self.model.angle(foot.frame)(q)

    def _contact_jacobian(self, foot, q):
        """d (velocity of the foot's material contact point) / d v, in the
        plane [2 x nv]: a rolling sphere's contact point moves at its centre's
        velocity plus r dtheta/dt along x."""
        import casadi as ca

        qs = ca.SX.sym("q", self.nq)  # q may be an expression (an interval's middle)
        contact, angle = self._contact(foot, qs)
        J = ca.jacobian(contact, qs)
        if angle is not None:
            J[0, :] += foot.radius * ca.jacobian(angle, qs)
        if self.nv != self.nq:  # q̇ = N(q) v, so d/dv = d/dq N(q)
            vs = ca.SX.sym("v", self.nv)
            J = ca.mtimes(J, ca.jacobian(self.model.base.qdot(qs, vs), vs))
        return ca.substitute(J, qs, q)

    def _axes(self, p3):
        """The plan's components (:attr:`axes`) of a world 3-vector."""
        return p3[list(self.axes)]

    def _moment(self, arm, force):
        """The world torque (its :attr:`rot_axes` components) of `force` at
        `arm`, both in the plan's axes: planar (x, z) x (fx, fz) about world
        y, z fx - x fz."""
        import casadi as ca

        if self.d == 2:
            return arm[1] * force[0] - arm[0] * force[1]
        return ca.cross(arm, force)

    def _interval_function(self):
        """Rows and cost of one interval (knots n, n+1): velocity consistency
        (eq. 6), COM dynamics, angular momentum (eqs. 10, 12), friction cone
        (eq. 7), joint torques, no slip, touchdown speed; accelerations and
        time-step cost."""
        import casadi as ca

        m, robot, spec = self.model, self.robot, self.spec
        z0, z1 = ca.SX.sym("z0", self.nz), ca.SX.sym("z1", self.nz)
        zi = ca.SX.sym("zi", self.ni)
        pc = ca.SX.sym("pc", self.np_cycle)
        q0, v0, com0, cd0, H0, r0 = self._split_knot(z0)
        q1, v1, com1, cd1, H1, r1 = self._split_knot(z1)
        L = self.interval_layout
        h, Hd = zi[L["h"]], zi[L["Hdot"]]
        fv = zi[L["f"]]
        f = [fv[i * self.d : (i + 1) * self.d] for i in range(self.nf)]
        P = self._split_params(pc)
        g = -float(m.gravity[2])
        mass = m.mass
        cols = self.interval_rows
        if spec.integration == "trapezoidal":
            # constant acceleration over the interval: exact for the COM under
            # the interval's constant force
            qm, vm, vc = 0.5 * (q0 + q1), 0.5 * (v0 + v1), 0.5 * (cd0 + cd1)
        else:  # the paper's eq. (6): backward Euler, the interval's end values
            qm, vm, vc = q1, v1, cd1
        arm_com = lever_origin(spec.integration, com0, cd0, cd1, h)
        rows = [m.base.step(q0, q1, h, vm)]
        cols.add("velocity", "velocity_consistency", self.nv)
        gravity = ca.DM(np.asarray(m.gravity)[list(self.axes)] / g)
        rows += [com1 - com0 - h * vc, cd1 - cd0 - g * h * (sum(f, ca.SX.zeros(self.d)) + gravity)]
        cols.add("com", "com_dynamics", 2 * self.d)
        torque = sum(
            (mass * g / spec.hdot_scale * self._moment(ri - arm_com, fi) for ri, fi in zip(r0, f)),
            ca.SX.zeros(self.a),
        )
        rows += [H1 - H0 - (spec.hdot_scale / H_SCALE) * h * Hd, Hd - torque]
        cols.add("angular", "angular_momentum", 2 * self.a)
        mu = axis_friction(P["friction"], self.d)
        flat = [k for k in range(self.d) if k != self.up]  # the ground's axes
        for fi in f:  # |f_x| <= mu f_z (and |f_y|): a pyramid inside the cone in 3D
            rows += [s * fi[k] - mu * fi[self.up] for k in flat for s in (1, -1)]
        cols.add("friction", "contact_forces", 2 * len(flat) * self.nf)
        # joint torques by inverse dynamics at the interval's end (backward
        # Euler) or its middle (trapezoidal), q and v there:
        # M(q) (v1 - v0) / h + bias(q, v) - sum_i J_i(q)' F_i
        tau = ca.mtimes(m.mass_matrix(qm), (v1 - v0) / h) + m.bias(qm, vm)
        for foot, fi in zip(robot.feet, f):
            tau -= ca.mtimes(self._contact_jacobian(foot, qm).T, mass * g * fi)
        actuated = [j for j in range(self.nv) if np.isfinite(m.effort[j])]
        rows += [tau[j] / m.effort[j] for j in actuated]
        count = len(actuated)
        cols.add("torque", "torque_limits", count)
        for foot, a, b in zip(robot.feet, r0, r1):
            _, angle0 = self._contact(foot, q0)
            if angle0 is None:  # a point foot stays put
                rows += [b[k] - a[k] for k in flat]
            else:  # a rolling sphere's contact moves by -r d(theta) (planar)
                rows.append(b[0] - a[0] + foot.radius * (self._contact(foot, q1)[1] - angle0))
        cols.add("no_slip", "stance", len(flat) * self.nf)
        if spec.profile is not None:
            # over rough terrain the shanks also stay off the ground half way
            # through each interval, where backward Euler moves q linearly
            _, shins = self._leg_clearance(0.5 * (q0 + q1))
            rows += self._above_ground(shins)
            cols.add("above_ground_mid", "leg_clearance", len(shins))
        if spec.touchdown:
            s = P["touchdown_speed"]
            for a, b in zip(r0, r1):
                rows += [b - a - s * h, a - b - s * h]
            cols.add("touchdown", "touchdown", 2 * self.d * self.nf)
        w = dict(zip(WEIGHT_NAMES, ca.vertsplit(P["weights"])))
        effort = [tau[j] / m.effort[j] for j in actuated]
        cost = interval_cost(w, v0, v1, h, P["h_nominal"], effort)
        return ca.Function(
            "interval",
            [z0, z1, zi, pc],
            [ca.vertcat(*rows), cost],
            ["z0", "z1", "zi", "pc"],
            ["rows", "cost"],
        )

    def _cycle_matrices(self):
        """The rows of the whole cycle as a constant matrix C (g = C x): the
        duration, and periodicity (eq. 16); and D with D x the change of the
        forces between consecutive intervals (for the force-rate cost)."""
        import casadi as ca

        N, nz, ni = self.spec.N, self.nz, self.ni
        h = self.index("h")
        rows = [np.zeros(self.n)]
        rows[0][h] = 1.0
        self.cycle_rows.add("duration", "time_steps", 1)
        if self.spec.periodic:
            # knot N-1 = M knot 0, M the identity or the left-right mirror
            L = self.knot_layout
            ix = self.model.base.x_index
            Mq, Mv = np.eye(self.nq), np.eye(self.nv)
            Mc = np.eye(self.d)
            if self.spec.mirrored:
                Mq, Mv, _ = self.robot.mirror()
                Mc = np.diag([1.0, -1.0, 1.0])
            blocks = [(L["q"], Mq, [i for i in range(self.nq) if i != ix])]
            blocks += [(L["v"], Mv, range(self.nv)), (L["comdot"], Mc, range(self.d))]
            count = 0
            for sl, M, which in blocks:
                for i in which:
                    row = np.zeros(self.n)
                    row[(N - 1) * nz + sl.start + i] = 1.0
                    row[sl.start : sl.stop] -= M[i]
                    rows.append(row)
                    count += 1
            self.cycle_rows.add("periodicity", "periodicity", count)
        f = self.index("f")  # [feet, N-1, d]
        diff = []
        for n in range(N - 2):
            for k in np.ravel(f[:, n]):
                row = np.zeros(self.n)
                row[k + ni], row[k] = 1.0, -1.0
                diff.append(row)
        return ca.DM(ca.sparsify(ca.DM(np.array(rows)))), ca.DM(ca.sparsify(ca.DM(np.array(diff))))


def axis_friction(mu, d: int):
    """The bound on |f_k| / f_z along each ground axis for Coulomb friction mu
    in d dimensions: mu itself in the plane; mu / sqrt(2) in 3D, the pyramid
    inscribed in the friction cone (its rows stay linear, and no force it
    allows leaves the cone)."""
    return mu if d == 2 else mu / np.sqrt(2.0)


def _scatter(nrow: int, ncol: int, rows, cols, values, keep=None):
    """The sparse MX matrix with values[k] added at (rows[k], cols[k]) (entries
    where `keep` is False dropped; duplicates summed)."""
    import casadi as ca

    rows, cols = np.asarray(rows, dtype=int), np.asarray(cols, dtype=int)
    entries = np.arange(len(rows)) if keep is None else np.flatnonzero(keep)
    sp, mapping = ca.Sparsity.triplet(
        nrow, ncol, rows[entries].tolist(), cols[entries].tolist(), True
    )
    A = ca.DM(ca.Sparsity.triplet(sp.nnz(), len(rows), list(mapping), entries.tolist()), 1.0)
    return ca.MX(sp, ca.mtimes(A, values))


#: CasADi's common-subexpression elimination for the block derivatives
_CSE = {"cse": True}


def _offsets(items) -> dict[str, slice]:
    out, k = {}, 0
    for name, size in items:
        out[name] = slice(k, k + size)
        k += size
    return out


def _profile(profile, x):
    """The smooth terrain height P(x) [m] (see footfall.nlp.terrain_profile)."""
    import casadi as ca

    (base, edges, steps, width) = profile
    z = base
    for edge, step in zip(edges, steps):
        z = z + step * 0.5 * (1.0 + ca.tanh(0.5 * (x - edge) / width))
    return z
