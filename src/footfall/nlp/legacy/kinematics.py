"""Fast planar kinematics with hand-written gradients, read off a MultibodyPlant.

The NLP evaluates the centre of mass, the angular momentum about it and the
foot positions at every knot, many times per solve. Drake's AutoDiff plant
does this in about 180 us per knot from Python; this module does it in a few
tens of microseconds with exact first derivatives, for robots that are planar
trees: a PlanarJoint base and revolute joints whose axes are +-y.

Every point fixed on a body is written as

    p(q) = c0 + E q + sum_t R(a_t . q + b_t) d_t        (world x, z)

where R is the counter-clockwise rotation in the x-z side view, a_t selects the
joint angles that rotate term t, and d_t is a constant offset. Derivatives of
p and of pdot = dp/dq v then follow term by term. Nothing here is an
approximation: the masses, inertias and offsets come from the plant, and
:meth:`PlanarKinematics.self_check` compares against Drake at random states.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from footfall.errors import FootfallError
from footfall.robot import Robot

_J = np.array([[0.0, -1.0], [1.0, 0.0]])  # d/dalpha R(alpha) = R(alpha) J


@dataclass
class _PointModel:
    """p(q) = c0 + E q + sum_t R(A[t] . q + b[t]) D[t]; shapes E (2,nq), A (T,nq), D (T,2)."""

    c0: np.ndarray
    E: np.ndarray
    A: np.ndarray
    b: np.ndarray
    D: np.ndarray


class PlanarKinematics:
    """COM, angular momentum about the COM, and points on bodies, for a planar tree.

    All quantities are in world x-z; angular momentum is the world-y component
    [kg m^2/s] (Drake's convention), so counter-clockwise motion in the side
    view has negative H_y. Each ``eval_*`` accepts q of shape (K, nq) (and v
    (K, nv)) and returns values with a leading K axis, plus Jacobians.
    """

    def __init__(self, robot: Robot, plant=None):
        from pydrake.multibody.tree import JointIndex, PlanarJoint, RevoluteJoint

        self.robot = robot
        plant = plant if plant is not None else robot.make_plant()
        self.plant = plant
        ctx = plant.CreateDefaultContext()
        self.nq, self.nv = plant.num_positions(), plant.num_velocities()
        if self.nq != self.nv:
            raise FootfallError("PlanarKinematics needs v = qdot (a planar robot)")
        yhat = np.array([0.0, 1.0, 0.0])
        xz = [0, 2]

        def rot_angle(R):  # CCW angle in the side view of a rotation about +-y
            m = R.matrix()
            if abs(abs(m[1, 1]) - 1.0) > 1e-9:
                raise FootfallError("PlanarKinematics: a joint frame is not a rotation about y")
            return float(np.arctan2(-m[0, 2], m[0, 0]))  # R_y(phi) maps x to (c, 0, -s)

        # body index -> (E, c0, terms[(a, b, d)], a_body, b_body)
        bodies: dict[int, tuple] = {}
        order = []
        for idx in plant.GetBodyIndices(robot.model_instance(plant)):
            order.append(idx)
        pending = list(order)
        guard = 0
        while pending:
            guard += 1
            if guard > 1000:
                raise FootfallError("PlanarKinematics: could not order the kinematic tree")
            idx = pending.pop(0)
            body = plant.get_body(idx)
            joint = None
            for j in range(plant.num_joints()):
                jj = plant.get_joint(JointIndex(j))
                if jj.child_body().index() == idx:
                    joint = jj
            if joint is None:
                raise FootfallError(f"PlanarKinematics: body {body.name()} has no joint")
            parent = joint.parent_body().index()
            X_PF = joint.frame_on_parent().GetFixedPoseInBodyFrame()
            X_CM = joint.frame_on_child().GetFixedPoseInBodyFrame()
            # The child frame must sit at the body origin; a planar joint may
            # rotate it the same way as its parent frame (Drake's URDF parser does).
            R_allowed = X_PF.rotation().matrix() if isinstance(joint, PlanarJoint) else np.eye(3)
            if not (
                np.allclose(X_CM.translation(), 0, atol=1e-12)
                and np.allclose(X_CM.rotation().matrix(), R_allowed, atol=1e-12)
            ):
                raise FootfallError("PlanarKinematics: joint child frames must be the body frame")
            if isinstance(joint, PlanarJoint):
                if parent != plant.world_body().index():
                    raise FootfallError("PlanarKinematics: the planar joint must attach to world")
                R = X_PF.rotation().matrix()
                axis = R[:, 2]
                if abs(abs(axis @ yhat) - 1) > 1e-9:
                    raise FootfallError("PlanarKinematics: the planar joint axis must be +-y")
                sign = -float(axis @ yhat)  # CCW angle = sign * qz
                i0 = joint.position_start()
                E = np.zeros((2, self.nq))
                E[:, i0] = R[xz, 0]
                E[:, i0 + 1] = R[xz, 1]
                a = np.zeros(self.nq)
                a[i0 + 2] = sign
                bodies[idx] = (E, X_PF.translation()[xz].copy(), [], a, 0.0)
                self.base_x_index = i0 if abs(R[0, 0]) > 0.5 else i0 + 1
                self.base_z_index = i0 + 1 if abs(R[0, 0]) > 0.5 else i0
                self.pitch_index = i0 + 2
                self.pitch_sign = sign
            elif isinstance(joint, RevoluteJoint):
                if parent not in bodies:
                    pending.append(idx)
                    continue
                E, c0, terms, a_p, b_p = bodies[parent]
                axis_P = X_PF.rotation().matrix() @ joint.revolute_axis()
                if abs(abs(axis_P @ yhat) - 1) > 1e-9:
                    raise FootfallError("PlanarKinematics: revolute axes must be +-y")
                a = a_p.copy()
                a[joint.position_start()] += -float(axis_P @ yhat)
                beta = b_p + rot_angle(X_PF.rotation())
                new_terms = terms + [(a_p, b_p, X_PF.translation()[xz].copy())]
                bodies[idx] = (E, c0, new_terms, a, beta)
            else:
                raise FootfallError(
                    f"PlanarKinematics: joint {joint.name()} of type {joint.type_name()} "
                    "is not supported (planar base + revolute joints about y only)"
                )
        self._bodies = bodies
        self.mass = float(plant.CalcTotalMass(ctx))

        # Per body: point model of its COM, mass, inertia about COM around y.
        self._body_models = []
        for idx in order:
            body = plant.get_body(idx)
            m = body.default_mass()
            if m <= 0:
                continue
            com_B = body.default_com()
            I = body.default_unit_inertia().CopyToFullMatrix3() * m
            # Unit inertia is about the body origin; shift to the COM.
            Iyy_o = I[1, 1]
            Iyy_c = Iyy_o - m * (com_B[0] ** 2 + com_B[2] ** 2)
            self._body_models.append(
                (m, Iyy_c, self.point_model(body.name(), com_B), bodies[idx][3])
            )

        # COM as one point model (mass-weighted terms).
        E = self._body_models[0][2].E
        c0 = self._body_models[0][2].c0
        A, b, D = [], [], []
        for m, _, pm, _ in self._body_models:
            A.append(pm.A)
            b.append(pm.b)
            D.append(pm.D * (m / self.mass))
        self._com_model = _PointModel(c0, E, np.vstack(A), np.concatenate(b), np.vstack(D))

    # ------------------------------------------------------------------ models
    def point_model(self, body_name: str, p_B) -> _PointModel:
        """The point model of a point fixed in a body (p_B in the body frame [m])."""
        idx = self.plant.GetBodyByName(body_name).index()
        E, c0, terms, a, beta = self._bodies[idx]
        p = np.asarray(p_B, dtype=float)[[0, 2]]
        all_terms = terms + [(a, beta, p)]
        A = np.array([t[0] for t in all_terms])
        b = np.array([t[1] for t in all_terms])
        D = np.array([t[2] for t in all_terms])
        return _PointModel(c0.copy(), E.copy(), A, b, D)

    @staticmethod
    def point_expression(pm: _PointModel, q):
        """World (x, z) of a point as Drake symbolic expressions of symbolic q."""
        q = np.asarray(q, dtype=object)
        c, s = _cos_sin_expressions(pm.A @ q + pm.b)
        dx, dz = pm.D[:, 0], pm.D[:, 1]
        return pm.c0 + pm.E @ q + np.array([np.sum(c * dx - s * dz), np.sum(s * dx + c * dz)])

    # -------------------------------------------------------------- evaluation
    @staticmethod
    def _terms(pm: _PointModel, q):
        alpha = q @ pm.A.T + pm.b  # (K, T)
        c, s = np.cos(alpha), np.sin(alpha)
        dx, dz = pm.D[:, 0], pm.D[:, 1]
        Rd = np.stack([c * dx - s * dz, s * dx + c * dz], axis=-1)  # (K, T, 2)
        RJd = np.stack([-(s * dx + c * dz), c * dx - s * dz], axis=-1)  # R J d
        return Rd, RJd

    def eval_point(self, pm: _PointModel, q):
        """World (x, z) of a point and its Jacobian d p / d q: (K, 2), (K, 2, nq)."""
        q = np.atleast_2d(q)
        Rd, RJd = self._terms(pm, q)
        p = pm.c0 + q @ pm.E.T + Rd.sum(axis=1)
        J = pm.E[None] + np.einsum("kti,tj->kij", RJd, pm.A)
        return p, J

    def _point_with_velocity(self, pm: _PointModel, q, v, relative: bool):
        """Point, Jacobian, velocity and d(velocity)/dq; `relative` drops c0 + E q."""
        Rd, RJd = self._terms(pm, q)
        w = v @ pm.A.T  # (K, T) angle rates
        p = Rd.sum(axis=1)
        J = np.einsum("kti,tj->kij", RJd, pm.A)
        pdot = np.einsum("kti,kt->ki", RJd, w)
        dpdot_dq = -np.einsum("kti,kt,tj->kij", Rd, w, pm.A)
        if not relative:
            p = p + pm.c0 + q @ pm.E.T
            J = J + pm.E[None]
            pdot = pdot + v @ pm.E.T
        return p, J, pdot, dpdot_dq

    def eval_com(self, q):
        """COM (K, 2) world (x, z) [m] and d com / d q (K, 2, nq)."""
        return self.eval_point(self._com_model, q)

    def eval_angular_momentum(self, q, v):
        """H_y about the COM [kg m^2/s] (K,), dH/dq (K, nq), dH/dv (K, nv)."""
        q, v = np.atleast_2d(q), np.atleast_2d(v)
        K = q.shape[0]
        L = np.zeros(K)
        dLq = np.zeros((K, self.nq))
        dLv = np.zeros((K, self.nv))
        rbar = np.zeros((K, 2))
        rbar_q = np.zeros((K, 2, self.nq))
        rbar_dot = np.zeros((K, 2))
        rbar_dot_q = np.zeros((K, 2, self.nq))
        for m, Iyy, pm, a in self._body_models:
            r, Jr, rd, rd_q = self._point_with_velocity(pm, q, v, relative=True)
            L += m * _cross2(r, rd) + Iyy * (v @ a)
            dLq += m * (_cross2_cols(Jr, rd) - _cross2_cols(rd_q, r))
            dLv += m * _cross2_vec_cols(r, Jr) + Iyy * a
            rbar += m * r
            rbar_q += m * Jr
            rbar_dot += m * rd
            rbar_dot_q += m * rd_q
        M = self.mass
        rbar, rbar_q, rbar_dot, rbar_dot_q = rbar / M, rbar_q / M, rbar_dot / M, rbar_dot_q / M
        L -= M * _cross2(rbar, rbar_dot)
        dLq -= M * (_cross2_cols(rbar_q, rbar_dot) - _cross2_cols(rbar_dot_q, rbar))
        dLv -= M * _cross2_vec_cols(rbar, rbar_q)
        return -L, -dLq, -dLv

    def self_check(self, samples: int = 5, seed: int = 0, tol: float = 1e-9) -> float:
        """Largest difference to Drake over random states; raises if above `tol`."""
        rng = np.random.default_rng(seed)
        plant, ctx = self.plant, self.plant.CreateDefaultContext()
        worst = 0.0
        for _ in range(samples):
            q = rng.uniform(-1, 1, self.nq)
            v = rng.uniform(-2, 2, self.nv)
            plant.SetPositionsAndVelocities(ctx, np.concatenate([q, v]))
            com = plant.CalcCenterOfMassPositionInWorld(ctx)
            H = plant.CalcSpatialMomentumInWorldAboutPoint(ctx, com).rotational()
            c, _ = self.eval_com(q)
            h, _, _ = self.eval_angular_momentum(q, v)
            worst = max(worst, np.abs(c[0] - com[[0, 2]]).max(), abs(h[0] - H[1]))
            for foot in self.robot.feet:
                pm = self.point_model(foot.frame, foot.point)
                p, _ = self.eval_point(pm, q)
                X = plant.CalcPointsPositions(
                    ctx,
                    plant.GetFrameByName(foot.frame),
                    np.array(foot.point).reshape(3, 1),
                    plant.world_frame(),
                ).ravel()
                worst = max(worst, np.abs(p[0] - X[[0, 2]]).max())
        if worst > tol:
            raise FootfallError(
                f"PlanarKinematics disagrees with Drake by {worst:.2e}; "
                "this robot is not a supported planar tree"
            )
        return worst


def _cos_sin_expressions(angles):
    """Elementwise cos and sin of an array of Drake symbolic expressions."""
    from pydrake.symbolic import cos, sin

    return (
        np.array([cos(a) for a in angles], dtype=object),
        np.array([sin(a) for a in angles], dtype=object),
    )


def _cross2(a, b):
    """Side-view cross product a_x b_z - a_z b_x, row-wise: (K,)."""
    return a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]


def _cross2_cols(Ja, b):
    """d/dq of cross2(a(q), b) for fixed b: (K, nq), Ja (K, 2, nq)."""
    return Ja[:, 0, :] * b[:, 1:2] - Ja[:, 1, :] * b[:, 0:1]


def _cross2_vec_cols(a, Jb):
    """d/dx of cross2(a, b(x)) for fixed a: (K, n)."""
    return a[:, 0:1] * Jb[:, 1, :] - a[:, 1:2] * Jb[:, 0, :]


class KnotFeatures:
    """Everything the NLP needs from the kinematics at a knot, in one pass.

    ``features(q, v)`` returns, for K knots, the values
    ``[com_x, com_z, H_y, foot_1 x, z, foot_2 x, z, ..., corner_1 z, corner_2 z]``
    and their Jacobian with respect to ``[q, v]``. Corners are the lower
    corners of the body's collision box (for the body-ground clearance).

    All points (body COMs, feet, corners) are stacked into one term table so
    that a knot costs a few dozen small numpy operations; the results equal
    :class:`PlanarKinematics`' (tested) to rounding.
    """

    def __init__(self, kin: PlanarKinematics):
        self.kin = kin
        robot = kin.robot
        bx, _, bz = robot.body_box
        bodies = kin._body_models
        points = [pm for _, _, pm, _ in bodies]
        points += [kin.point_model(f.frame, f.point) for f in robot.feet]
        self.corner_models = [kin.point_model(robot.body, (sx * bx, 0.0, -bz)) for sx in (1, -1)]
        points += self.corner_models
        self.n_bodies = len(bodies)
        self.n_feet = len(robot.feet)
        # Distinct angle rows, and a term table: (point, angle, d).
        angles: list = []
        t_point, t_angle, t_d = [], [], []
        for p_i, pm in enumerate(points):
            for a, b, d in zip(pm.A, pm.b, pm.D):
                key = (tuple(a), float(b))
                if key not in angles:
                    angles.append(key)
                t_point.append(p_i)
                t_angle.append(angles.index(key))
                t_d.append(d)
        self.A = np.array([k[0] for k in angles])  # (U, nq)
        self.b = np.array([k[1] for k in angles])
        self.t_angle = np.array(t_angle)
        self.dx = np.array([d[0] for d in t_d])
        self.dz = np.array([d[1] for d in t_d])
        self.At = self.A[self.t_angle]  # (T, nq)
        self.Sel = np.zeros((len(points), len(t_d)))
        self.Sel[t_point, np.arange(len(t_d))] = 1.0
        self.E = points[0].E  # base translation, common to every point
        self.c0 = points[0].c0
        for pm in points:
            assert np.allclose(pm.E, self.E) and np.allclose(pm.c0, self.c0)
        self.m = np.array([m for m, _, _, _ in bodies])
        self.I = np.array([i for _, i, _, _ in bodies])
        self.body_angle = np.array([a for _, _, _, a in bodies])  # (B, nq)
        self.M = float(self.m.sum())
        self.w = self.m / self.M
        self._flip = np.array([-1.0, 1.0])
        nf = self.n_feet
        self.size = 3 + 2 * nf + len(self.corner_models)
        self.slices = {
            "com": slice(0, 2),
            "H": slice(2, 3),
            "feet": slice(3, 3 + 2 * nf),
            "corners": slice(3 + 2 * nf, self.size),
        }

    def features(self, q, v):
        """Values (K, size) and Jacobians (K, size, nq + nv) at K knots."""
        q, v = np.atleast_2d(q), np.atleast_2d(v)
        out = [self.features1(qk, vk) for qk, vk in zip(q, v)]
        return np.array([o[0] for o in out]), np.array([o[1] for o in out])

    def features1(self, q, v):
        """Values (size,) and Jacobian (size, nq + nv) at one knot: the hot path."""
        nq = q.shape[0]
        B, nf = self.n_bodies, self.n_feet
        Sel, At, ta = self.Sel, self.At, self.t_angle
        alpha = (self.A @ q + self.b)[ta]
        c, s = np.cos(alpha), np.sin(alpha)
        T = ta.shape[0]
        Rd, RJd, wt = self._rotated(c, s, v)
        P = Sel @ Rd  # (P, 2) relative positions
        J = (Sel @ (RJd[:, :, None] * At[:, None, :]).reshape(T, 2 * nq)).reshape(-1, 2, nq)
        # bodies: relative velocities and their q-derivatives
        SB = Sel[:B]
        Vb = SB @ (RJd * wt[:, None])  # (B, 2)
        dVb = (
            -(SB @ ((Rd * wt[:, None])[:, :, None] * At[:, None, :]).reshape(T, 2 * nq))
        ).reshape(B, 2, nq)
        val = self._assemble(q, v, P, Vb)
        Pb, Jb = P[:B], J[:B]
        w, m, M = self.w, self.m, self.M
        cb, cv = w @ Pb, w @ Vb
        cJ = (w @ Jb.reshape(B, -1)).reshape(2, nq)
        cdv = (w @ dVb.reshape(B, -1)).reshape(2, nq)
        jac = np.zeros((self.size, 2 * nq))
        jac[0:2, :nq] = self.E + cJ
        # d/d(q, v) of L; see _assemble for L
        x, z, vx, vz = Pb[:, 0], Pb[:, 1], Vb[:, 0], Vb[:, 1]
        Jx, Jz, dvx, dvz = Jb[:, 0], Jb[:, 1], dVb[:, 0], dVb[:, 1]
        Ia = self.I @ self.body_angle
        dLq = m @ (
            Jx * vz[:, None] + x[:, None] * dvz - Jz * vx[:, None] - z[:, None] * dvx
        ) - M * (cJ[0] * cv[1] + cb[0] * cdv[1] - cJ[1] * cv[0] - cb[1] * cdv[0])
        dLv = m @ (x[:, None] * Jz - z[:, None] * Jx) - M * (cb[0] * cJ[1] - cb[1] * cJ[0]) + Ia
        jac[2, :nq] = -dLq
        jac[2, nq:] = -dLv
        # feet (x, z) and corners (z)
        k = 3 + 2 * nf
        jac[3:k, :nq] = (J[B : B + nf] + self.E).reshape(2 * nf, nq)
        jac[k:, :nq] = J[B + nf :, 1] + self.E[1]
        return val, jac

    def expressions(self, q, v):
        """The values of :meth:`features1` as Drake symbolic expressions of
        arrays of symbolic variables (or expressions) q and v: for constraints
        that Drake evaluates and differentiates itself, in C++, with no Python
        call per evaluation (``NlpOptions(kinematics="symbolic")``)."""
        q, v = np.asarray(q, dtype=object), np.asarray(v, dtype=object)
        cu, su = _cos_sin_expressions(self.A @ q + self.b)
        ta = self.t_angle
        Rd, RJd, wt = self._rotated(cu[ta], su[ta], v)
        return self._assemble(q, v, self.Sel @ Rd, self.Sel[: self.n_bodies] @ (RJd * wt[:, None]))

    def _rotated(self, c, s, v):
        """Per term: R d, R J d (its d/dangle) and the angle's rate."""
        Rd = np.stack([c * self.dx - s * self.dz, s * self.dx + c * self.dz], axis=1)
        RJd = Rd[:, ::-1] * self._flip  # R J d = (-Rd_z, Rd_x)
        return Rd, RJd, (self.A @ v)[self.t_angle]

    def _assemble(self, q, v, P, Vb):
        """The feature values from the points' positions P relative to the base
        and the bodies' relative velocities Vb; any scalar type."""
        B, nf = self.n_bodies, self.n_feet
        base = self.E @ q + self.c0
        Pb = P[:B]
        w, m, M = self.w, self.m, self.M
        cb, cv = w @ Pb, w @ Vb
        x, z, vx, vz = Pb[:, 0], Pb[:, 1], Vb[:, 0], Vb[:, 1]
        # L (counter-clockwise) = sum m cross2(r, rdot) - M cross2(c, cdot) + sum I alphadot
        L = (
            m @ (x * vz - z * vx)
            - M * (cb[0] * cv[1] - cb[1] * cv[0])
            + (self.I @ self.body_angle) @ v
        )
        feet = (P[B : B + nf] + base).ravel()
        corners = P[B + nf :, 1] + base[1]
        return np.concatenate([base + cb, [-L], feet, corners])
