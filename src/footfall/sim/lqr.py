"""Time-varying LQR around the plan, in the coordinates its contacts leave free.

The plan is a trajectory of a hybrid system: over each interval the feet
that carry force (planned in stance at both of its knots, with at least
:data:`MIN_PINNED_FORCE`) are pinned, the others swing. Around that
trajectory the robot's motion is linearised every ``dt`` [s] (semi-implicit
Euler; pinned feet are holonomic constraints solved together with their
contact forces, so the linear model knows that a stance hip also moves the
body), and a discrete Riccati recursion gives the optimal feedback gain of
every step. The feedback is

    u = u_ref(t, m) - K(t, m) [N(t, m)^T (x - x_ref(t, m)); u_prev - u_ref_prev],

clipped to the URDF effort limit, with ``x = (q, v)`` and ``m`` the contact
mode that holds *now* (see below). ``u_ref`` is the plan's inverse dynamics
under the contacts of m (the actuation and contact forces closest to the
planned forces that produce the reference acceleration), and ``N(t, m)`` an
orthonormal basis of the motions the pinned feet of m allow, for positions
and velocities alike: an error that would move a pinned foot can be neither
measured as a tracking error nor corrected, so the recursion runs in those
reduced coordinates (6 states in single support, 2 in double support, 10 in
flight). The state is augmented with the previous input, because a torque
computed at an update reaches the plant one plant step later.

Contacts, which is where a plain tracking controller fails on these plans:

* *Touchdown is an impact.* The plans' swing feet land at up to 1.2 m/s
  (the plan then spends its first stance interval braking what real contact
  stops at once). The recursion maps velocities through the rigid inelastic
  impact ``v+ = P v-``, ``P = I - M^-1 J^T (J M^-1 J^T)^-1 J``, and the
  feedback is *impact invariant*: the velocity error is taken as
  ``P (v - v_ref)`` whenever feet are pinned, so that the part of the error
  an impact is about to remove (or just removed) does not ask for torque;
  without it the controller answers every touchdown with saturated torques.
* *The reference is made contact-consistent*: with feet pinned, v_ref is
  replaced by P v_ref, and its acceleration by the time derivative of that.
* *The contact state that holds is used, not the planned one*: gains, bases
  and feed-forward are computed for every contact mode at every step (with
  the plan's cost-to-go), and the mode is chosen from the feet's heights
  (with hysteresis, :class:`LqrGains`), so a foot that lands early or late, or a lightly loaded
  foot that leaves the ground, does not get the gains of the wrong mode. A
  foot in its planned lift-off interval is never taken as pinned (it may
  only unload), and a foot that the plan pins but that is still in the air
  has its position error penalised like a landing foot's.
* Just before a planned touchdown the landing foot's position error is
  penalised (:data:`TOUCHDOWN_WEIGHT`), so the gains care where and when it
  lands.

Why this controller: over one point foot the robot is underactuated (the
stance leg's angle about the foot has no motor), and with both feet down
the rigid legs leave one degree of freedom. A controller that weights base,
pitch and swing-hip errors separately trades them greedily at each instant
(the whole-body QP of before 2026-12-21 did, and fell); the LQR trades them
over the remaining stride with the true coupling, including what the swing
leg's motion does to the body.

A periodic plan's gains are periodic: the recursion is run over one period
repeatedly (backwards) until it converges, and stride k uses the gains of
t - k T. Tables are cached per plan and settings (building them takes 1-4 s).
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass

import numpy as np

from footfall.errors import ParameterError
from footfall.sim.controller import EARLY_CONTACT, ControllerStats, Gains, controller_system
from footfall.sim.model import RobotModel
from footfall.sim.reference import Reference
from footfall.terrain import Terrain

# Fixed settings of the gain tables (not tuning knobs).
TOUCHDOWN_WEIGHT = (1.0e4, 1.0e4)  # [1/m^2] (x, z) landing-foot error just before touchdown
MIN_PINNED_FORCE = 2.0  # [N] a planned stance foot carrying less is not taken as pinned
RICCATI_PASSES = 20  # at most this many backward passes to converge a periodic recursion


@dataclass(frozen=True)
class LqrGains(Gains):
    """Gains of the time-varying LQR (``controller="lqr"``, the default).

    The weights are per second of the running cost, in SI units of the
    state: the base's (x, z, pitch), one weight for every joint's angle and
    rate, one for every actuator's torque, so the same gains serve any robot
    with a planar base (:meth:`weights`).

    Attributes:
        base_q: base position error weights (x, z, pitch) [1/m^2, 1/m^2, 1/rad^2].
        joint_q: each joint's angle error weight [1/rad^2].
        base_qd: base velocity error weights [s^2/m^2, s^2/m^2, s^2/rad^2].
        joint_qd: each joint's rate error weight [s^2/rad^2].
        r: each actuator's torque weight [1/(N m)^2], > 0.
        touch_height: a foot whose lowest point comes within this of the
            ground is taken as pinned [m] ...
        release_height: ... and as off the ground again above this [m]
            (>= touch_height; the gap is the hysteresis).
    """

    controller = "lqr"

    base_q: tuple[float, float, float] = (400.0, 4.0e4, 400.0)
    joint_q: float = 100.0
    base_qd: tuple[float, float, float] = (25.0, 100.0, 1.0)
    joint_qd: float = 0.25
    r: float = 1.0
    touch_height: float = 2e-3
    release_height: float = 5e-3

    def __post_init__(self):
        self._numbers("base_q", 3)
        self._number("joint_q")
        self._numbers("base_qd", 3)
        self._number("joint_qd")
        self._number("r", positive=True)
        self._number("touch_height", signed=True)
        self._number("release_height", signed=True)
        if self.release_height < self.touch_height:
            raise ParameterError(
                f"LqrGains.release_height ({self.release_height} m) must be at least "
                f"touch_height ({self.touch_height} m)"
            )

    def weights(self, nq: int, nu: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The diagonal weights of positions [nq], velocities [nq] and
        actuators [nu]: the base's three, then one per joint."""
        joints = nq - 3
        q = np.concatenate([np.asarray(self.base_q, float), np.full(joints, self.joint_q)])
        qd = np.concatenate([np.asarray(self.base_qd, float), np.full(joints, self.joint_qd)])
        return q, qd, np.full(nu, self.r)


@dataclass
class LqrTables:
    """The per-step data of one period (or of the whole non-periodic plan)."""

    dt: float  # [s] step of the tables
    times: np.ndarray  # [N] step times from the reference start [s]
    modes: list  # [N] tuple of bools: feet pinned over step k
    u_ref: list  # [N] {mode: [nu]} [N m]
    K: list  # [N] {mode: gain [nu, n_k + nu]}
    basis: list  # [N] {mode: [nx, n_k]} orthonormal bases T_k
    periodic: bool
    build_time: float = 0.0
    passes: int = 0


_TABLES: dict = {}  # gain tables of recent plans (a plan is often simulated many times)
_CACHE_SIZE = 8


def _cache_key(model: RobotModel, ref: Reference, gains: LqrGains, dt: float, delay: float) -> str:
    """What the tables depend on: the plan's motion, forces and schedule
    (one period of it if periodic), the model, the weights and the steps."""
    import hashlib

    plan = ref.plan
    h = hashlib.sha1()
    for arr in (plan.t, plan.q, plan.v):
        h.update(np.ascontiguousarray(arr, dtype=float).tobytes())
    for f in plan.feet:
        h.update(np.ascontiguousarray(f.force, dtype=float).tobytes())
        h.update(np.ascontiguousarray(f.in_stance, dtype=bool).tobytes())
    strides = 1 if plan.periodic else ref.strides
    h.update(repr((plan.robot, plan.periodic, strides, _table_weights(gains), dt, delay)).encode())
    return h.hexdigest()


def _table_weights(gains: LqrGains) -> tuple:
    """The gains the tables depend on (not the contact thresholds)."""
    return (gains.base_q, gains.joint_q, gains.base_qd, gains.joint_qd, gains.r)


def _null_basis(J: np.ndarray, n: int) -> np.ndarray:
    """Orthonormal basis [n, n - rank] of the null space of J (rows)."""
    if J.shape[0] == 0:
        return np.eye(n)
    _, s, vt = np.linalg.svd(J)
    rank = int(np.sum(s > 1e-9 * max(s[0], 1.0)))
    return vt[rank:].T


class PlanLQR:
    """TVLQR tables for a reference, and the feedback law.

    Args:
        model: the controller's robot model.
        ref: the reference (K strides of the plan).
        gains: the :class:`LqrGains`.
        dt: step of the linearisation and of the gain table [s].
        delay: a torque reaches the plant this long after it is computed [s].
        terrain: the ground the feet are measured against (the plan's if
            None).
    """

    def __init__(
        self,
        model: RobotModel,
        ref: Reference,
        gains: LqrGains,
        dt: float,
        delay: float = 0.0,
        terrain: Terrain | None = None,
    ):
        if model.nq != model.nv:
            raise ParameterError(
                "the LQR controller needs v = qdot (a planar base); use controller='pd'"
            )
        self.model, self.ref, self.gains = model, ref, gains
        self.delay = float(delay)
        self.n_feet = len(model.feet)
        self.stats = ControllerStats()
        self.terrain = ref.plan.terrain if terrain is None else terrain
        self._pinned = [True] * self.n_feet  # contact hysteresis state
        self.mismatch = 0  # control steps whose contact mode was not the plan's
        self.last = {"u": np.zeros(model.nu), "du": np.zeros(model.nu)}
        t0 = time.perf_counter()
        key = _cache_key(model, ref, gains, dt, self.delay)
        cached = _TABLES.get(key)
        if cached is None:
            cached = self._build(dt)
            cached.build_time = time.perf_counter() - t0
            if len(_TABLES) >= _CACHE_SIZE:
                _TABLES.pop(next(iter(_TABLES)))
            _TABLES[key] = cached
        self.tables = cached

    # ---------------------------------------------------------- dynamics
    def _mode(self, t: float) -> tuple:
        """Feet pinned at t: planned in stance at both knots of the interval
        and carrying at least :data:`MIN_PINNED_FORCE` [N] there (a foot the
        plan barely loads is not relied on to stay put)."""
        n = self.ref.interval(t)
        st = self.ref.stance
        fz = self.ref.force[:, n, 2]
        return tuple(
            bool(st[i, n] and st[i, n + 1] and fz[i] >= MIN_PINNED_FORCE)
            for i in range(self.n_feet)
        )

    def _contact(self, d: dict, mode: tuple) -> tuple[np.ndarray, np.ndarray]:
        rows = [0, 2]
        J = [d["J"][i][rows] for i in range(self.n_feet) if mode[i]]
        Jd = [d["Jdv"][i][rows] for i in range(self.n_feet) if mode[i]]
        nv = self.model.nv
        if not J:
            return np.zeros((0, nv)), np.zeros(0)
        return np.vstack(J), np.concatenate(Jd)

    def _kkt(self, d: dict, mode: tuple):
        M = d["M"]
        J, Jd = self._contact(d, mode)
        nv, m = M.shape[0], J.shape[0]
        K = np.zeros((nv + m, nv + m))
        K[:nv, :nv] = M
        K[:nv, nv:] = -J.T
        K[nv:, :nv] = J
        return K, J, Jd

    def _inverse_dynamics(self, q, v, a, f_plan, mode) -> np.ndarray:
        """u [nu] (and contact forces) closest to the planned forces that
        produce acceleration a with the pinned feet of ``mode``."""
        d = self.model.update(q, v)
        J, _ = self._contact(d, mode)
        B = self.model.B
        nu, m = B.shape[1], J.shape[0]
        lam_plan = np.concatenate(
            [f_plan[i][[0, 2]] for i in range(self.n_feet) if mode[i]] or [[]]
        )
        w = 1e-2  # [-] pull of the planned forces where the dynamics leave them free
        A = np.zeros((self.model.nv + m, nu + m))
        A[: self.model.nv, :nu] = B
        A[: self.model.nv, nu:] = J.T
        A[self.model.nv :, nu:] = w * np.eye(m)
        b = np.concatenate([d["M"] @ a + d["C"] - d["g"], w * lam_plan])
        z = np.linalg.lstsq(A, b, rcond=None)[0]
        return z[:nu]

    def ref_state(self, t: float, mode: tuple | None = None, accel: bool = True):
        """Reference (q, v, vdot) at t [s], made consistent with the feet
        pinned in ``mode`` (default: the plan's): v is replaced by its rigid-impact
        image P(q) v, the velocity closest to it in the kinetic-energy
        metric at which the pinned feet do not move, and vdot by the time
        derivative of that (within the interval). The plan's velocity over
        its first stance interval still carries the landing foot's speed (up
        to 1.2 m/s), which real contact takes out at once; its acceleration
        there is that impact spread over the interval."""
        q, v, a = self.ref.state(t)
        mode = self._mode(t) if mode is None else mode
        if not any(mode):
            return q, v, a
        n = self.ref.interval(t)
        lo, hi = float(self.ref.t[n]), float(self.ref.t[n + 1])
        if not lo <= t <= hi or not accel:  # outside the reference: held
            return q, self._impact(q, mode) @ v, np.zeros_like(a)
        delta = min(1e-4, 0.25 * (hi - lo))
        t0, t1 = max(lo + 1e-9, t - delta), min(hi - 1e-9, t + delta)

        def vc(s):
            qs, vs, _ = self.ref.state(s)
            return self._impact(qs, mode) @ vs

        return q, self._impact(q, mode) @ v, (vc(t1) - vc(t0)) / (t1 - t0)

    def _impact_from(self, d: dict, mode) -> np.ndarray:
        """Velocity map P [nv, nv] of a rigid inelastic impact that pins the
        feet of mode, at the state of ``d`` (from RobotModel.update)."""
        J, _ = self._contact(d, mode)
        if J.shape[0] == 0:
            return np.eye(self.model.nv)
        Minv_Jt = np.linalg.solve(d["M"], J.T)
        return np.eye(self.model.nv) - Minv_Jt @ np.linalg.solve(J @ Minv_Jt, J)

    def _impact(self, q, mode) -> np.ndarray:
        """The same at positions q."""
        return self._impact_from(self.model.update(q, np.zeros(self.model.nv)), mode)

    def _accel_from(self, d: dict, u: np.ndarray, mode: tuple) -> np.ndarray:
        K, _, Jd = self._kkt(d, mode)
        nv = self.model.nv
        rhs = np.concatenate([self.model.B @ u + d["g"] - d["C"], -Jd])
        return np.linalg.solve(K, rhs)[:nv]

    def _linearise(self, q, v, u_by_mode: dict, dt: float) -> dict:
        """Discrete (A [nx, nx], B [nx, nu]) of one semi-implicit Euler step
        of dt [s] from (q, v), for each contact mode (u its input there);
        the derivatives are forward differences, shared across modes."""
        nq, nv = self.model.nq, self.model.nv
        eps = 1e-6
        modes = list(u_by_mode)
        fq = {m: np.zeros((nv, nq)) for m in modes}
        fv = {m: np.zeros((nv, nv)) for m in modes}
        d = self.model.update(q, v)
        a0 = {m: self._accel_from(d, u_by_mode[m], m) for m in modes}
        for j in range(nq + nv):  # forward differences
            dx = np.zeros(nq + nv)
            dx[j] = eps
            dp = self.model.update(q + dx[:nq], v + dx[nq:])
            for m in modes:
                col = (self._accel_from(dp, u_by_mode[m], m) - a0[m]) / eps
                if j < nq:
                    fq[m][:, j] = col
                else:
                    fv[m][:, j - nq] = col
        d = self.model.update(q, v)
        out = {}
        I = np.eye(nv)
        for m in modes:
            K, _, _ = self._kkt(d, m)
            rhs = np.zeros((K.shape[0], self.model.nu))
            rhs[:nv] = self.model.B
            fu = np.linalg.solve(K, rhs)[:nv]
            A = np.block(
                [[I + dt * dt * fq[m], dt * (I + dt * fv[m])], [dt * fq[m], I + dt * fv[m]]]
            )
            out[m] = (A, np.vstack([dt * dt * fu, dt * fu]))
        return out

    # ------------------------------------------------------------ tables
    def _build(self, dt_target: float) -> LqrTables:
        ref, model, g = self.ref, self.model, self.gains
        nq, nv, nu = model.nq, model.nv, model.nu
        nx = nq + nv
        periodic = bool(ref.plan.periodic)
        span = ref.period if periodic else ref.duration
        N = max(2, int(round(span / dt_target)))
        dt = span / N
        t0 = float(ref.t[0])
        times = t0 + dt * np.arange(N)
        planned = [self._mode(t) for t in times]
        all_modes = list(itertools.product((False, True), repeat=self.n_feet))
        w_q, w_qd, w_r = g.weights(nq, nu)
        Q = dt * np.diag(np.concatenate([w_q, w_qd]))
        R = dt * np.diag(w_r)
        W_td = np.diag(np.asarray(TOUCHDOWN_WEIGHT, float))
        old = min(max(self.delay / dt, 0.0), 1.0)

        def nxt(k):
            return (k + 1) % N if periodic else min(k + 1, N - 1)

        u_ref, lin, T, Qk, late = [], [], [], [], []
        for k, t in enumerate(times):
            pm, pn = planned[k], planned[nxt(k)]
            q, v, a = ref.state(float(t))
            f_plan = ref.forces(float(t))
            u_m = {}
            for m in all_modes:
                qm, vm, am = self.ref_state(float(t), m)
                u_m[m] = self._inverse_dynamics(qm, vm, am, f_plan, m)
            L = self._linearise(q, v, u_m, dt)
            d = model.update(q, v)
            landing = [i for i in range(self.n_feet) if pn[i] and not pm[i]]
            Qextra = np.zeros((nx, nx))
            for i in landing:  # where and when a planned landing foot is, just before
                Jf = d["J"][i][[0, 2]]
                Qextra[:nq, :nq] += Jf.T @ W_td @ Jf
            bases, pens = {}, {}
            for m in all_modes:
                J, _ = self._contact(d, m)
                Nb = _null_basis(J, nv)
                bases[m] = np.block([[Nb, np.zeros_like(Nb)], [np.zeros_like(Nb), Nb]])
                A, Bm = L[m]
                hit = [i for i in landing if not m[i]]
                if hit:  # the planned touchdown, as a rigid impact
                    q1 = ref.state(float(t + dt))[0]
                    P = self._impact(q1, tuple(m[i] or i in hit for i in range(self.n_feet)))
                    A, Bm = A.copy(), Bm.copy()
                    A[nq:] = P @ A[nq:]
                    Bm[nq:] = P @ Bm[nq:]
                L[m] = (A, Bm)
                # a foot the plan has pinned next step but that is still in the
                # air (a late touchdown): its position error costs, as a landing's
                pen = np.zeros((nx, nx))
                for i in range(self.n_feet):
                    if pn[i] and not m[i] and i not in landing:
                        Jf = d["J"][i][[0, 2]]
                        pen[:nq, :nq] += Jf.T @ W_td @ Jf
                pens[m] = pen
            u_ref.append(u_m)
            lin.append(L)
            T.append(bases)
            Qk.append(Q + Qextra)
            late.append(pens)

        def aug_Q(k):
            Tk = T[k][planned[k]]
            n = Tk.shape[1]
            Qa = np.zeros((n + nu, n + nu))
            Qa[:n, :n] = Tk.T @ Qk[k] @ Tk
            return Qa

        def gain(k, m, S):
            """Optimal gain at step k in mode m, given the planned cost-to-go
            S of step k+1 (in its planned coordinates + previous input)."""
            Tn = T[nxt(k)][planned[nxt(k)]]
            n1 = Tn.shape[1]
            W = np.zeros((nx + nu, nx + nu))
            W[:nx, :nx] = Tn @ S[:n1, :n1] @ Tn.T + late[k][m]
            W[:nx, nx:] = Tn @ S[:n1, n1:]
            W[nx:, :nx] = W[:nx, nx:].T
            W[nx:, nx:] = S[n1:, n1:]
            A, Bm = lin[k][m]
            Tm = T[k][m]
            n0 = Tm.shape[1]
            Aa = np.zeros((nx + nu, n0 + nu))
            Aa[:nx, :n0] = A @ Tm
            Aa[:nx, n0:] = old * Bm
            Ba = np.vstack([(1.0 - old) * Bm, np.eye(nu)])
            H = R + Ba.T @ W @ Ba
            Kk = np.linalg.solve(H, Ba.T @ W @ Aa)
            return Kk, Aa, Ba, W

        # Riccati recursion along the planned modes (backwards), repeated over
        # the period if periodic. The state is augmented with the previous
        # input: a new input reaches the plant only after ``delay`` [s], so
        # over the first delay/dt of a step the previous one still acts.
        S = aug_Q(0) if periodic else aug_Q(N - 1)
        S_next = [None] * N
        passes = 0
        S_prev = None
        for _ in range(RICCATI_PASSES if periodic else 1):
            passes += 1
            for k in range(N - 1, -1, -1):
                S_next[k] = S
                Kk, Aa, Ba, W = gain(k, planned[k], S)
                # cost-to-go at k, in the planned mode's coordinates
                Sk = aug_Q(k) + Aa.T @ W @ (Aa - Ba @ Kk)
                S = 0.5 * (Sk + Sk.T)
            if (
                S_prev is not None
                and S.shape == S_prev.shape
                and np.allclose(S, S_prev, rtol=1e-4, atol=1e-8)
            ):
                break
            S_prev = S
        K = [{m: gain(k, m, S_next[k])[0] for m in all_modes} for k in range(N)]
        return LqrTables(
            dt=dt,
            times=times,
            modes=planned,
            u_ref=u_ref,
            K=K,
            basis=T,
            periodic=periodic,
            passes=passes,
        )

    # ------------------------------------------------------------ control
    def index(self, t: float) -> int:
        tb = self.tables
        s = t - float(self.ref.t[0])
        N = len(tb.times)
        if tb.periodic:
            if s >= self.ref.duration:  # the held end state
                return N - 1
            k = int(np.floor((s % (N * tb.dt)) / tb.dt + 1e-9))
            return min(k, N - 1)
        return int(min(max(np.floor(s / tb.dt + 1e-9), 0), N - 1))

    def contact_mode(self, tau: float, d: dict) -> tuple:
        """Feet taken as pinned now: on the ground, and planned in stance
        (not in their lift-off interval) or late enough in their planned
        swing for an early touchdown. "On the ground" has hysteresis: a foot
        is pinned when its lowest point is within ``LqrGains.touch_height``
        [m] of the ground and released when it is more than
        ``LqrGains.release_height`` above (a lightly loaded foot hovering at
        one threshold would switch the gains back and forth)."""
        g = self.gains
        n = self.ref.interval(tau)
        st = self.ref.stance
        _, frac = self.ref.phase(tau)
        mode = []
        for i in range(self.n_feet):
            p = d["p"][i]
            z = p[2] - self.terrain.height(p[0])
            limit = g.release_height if self._pinned[i] else g.touch_height
            down = bool(z < limit)
            self._pinned[i] = down
            lifting = st[i, n] and not st[i, n + 1]
            mode.append(bool(down and not lifting and (st[i, n] or frac[i] >= EARLY_CONTACT)))
        return tuple(mode)

    def solve(self, tau: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Actuation [N m] at reference time tau [s] and state (q, v)."""
        t0 = time.perf_counter()
        k = self.index(tau)
        tb = self.tables
        d = self.model.update(q, v)
        mode = self.contact_mode(tau, d)
        qr, vr, _ = self.ref_state(tau, mode, accel=False)
        dv = v - vr
        if any(mode):
            # only the velocity error that survives a contact impact counts
            # (a foot that has just touched may not have been stopped yet)
            dv = self._impact_from(d, mode) @ dv
        e = tb.basis[k][mode].T @ np.concatenate([q - qr, dv])
        u_ref = tb.u_ref[k][mode]
        u = u_ref - tb.K[k][mode] @ np.concatenate([e, self.last["du"]])
        u = np.clip(u, -self.model.effort, self.model.effort)
        self.stats.count(mode, time.perf_counter() - t0)
        if mode != tb.modes[k]:
            self.mismatch += 1
        self.last["u"] = u
        self.last["du"] = u - u_ref
        self.last["mode"] = mode
        return u


def make_lqr_controller(
    model: RobotModel,
    ref: Reference,
    gains: LqrGains,
    control_period: float,
    time_step: float,
    terrain: Terrain,
):
    """A Drake LeafSystem around :class:`PlanLQR` (see
    :func:`~footfall.sim.controller.controller_system`); its clock is
    simulated time, and its gains are tabulated every ``control_period`` [s]."""
    # The torque computed at an update reaches the plant one plant step later.
    core = PlanLQR(model, ref, gains, control_period, delay=time_step, terrain=terrain)
    return controller_system(core, model, ref.t[0], control_period)
