"""The plan as a continuous-time reference for the controller.

A plan lives at knots. The simulation needs q(t), v(t), vdot(t), the planned
contact forces and the planned contact schedule at every control step, for K
strides. A periodic plan's knot N-1 is knot 0 of the next cycle shifted
forward by the plan's stride along world x, so stride k is the plan with
times shifted by k*T [s] and the base's world x (and foot/COM x) shifted by
k*stride [m]. A mirrored half stride (``Plan.mirrored``) is first made its
whole stride (``Plan.whole_stride``), which repeats without mirroring.

The velocity is linear between the knot velocities, and the acceleration
over interval n is the constant (v[n+1] - v[n]) / h[n], which is what the
planned force on that interval produces. Positions are the cubic Hermite
through the knot positions with the knot rates q̇ = N(q) v as slopes (Drake's
``MapVelocityToQDot``: v itself for a planar robot; for a free body's
quaternion, ½ (0, ω) ⊗ quat), with the quaternion scaled back to unit length
(at the knots it already is, and its slope is tangent to the unit sphere).
For a planar plan with trapezoidal integration (``Plan.integration``) that is
its own reading: the cubic is then the quadratic of constant acceleration,
and the velocity its derivative. Under backward Euler the velocity is not
exactly the derivative of the position (they differ by up to h^2 |a| / 2
within an interval); the controller's position feedback closes that gap.

Planned forces are piecewise constant over each interval (as in the plan).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from footfall.errors import ParameterError
from footfall.plan import FLAT_TERRAIN, FootTrajectory, Plan
from footfall.sim.base import Base, base_of
from footfall.terrain import Terrain

TIME_TIE = 1e-9  # [s]: times closer than this to a knot are at the knot


@dataclass
class Reference:
    """K strides of a plan, at the knots and as interpolants.

    Attributes:
        plan: the plan it was made from.
        strides: number of cycles K.
        t: [M] knot times over all strides [s].
        q, v: [M, nq], [M, nv] knot positions / velocities.
        stance: [n_feet, M] planned stance at each knot.
        force: [n_feet, M-1, 3] planned world force over each interval [N].
        foot_position: [n_feet, M, 3] planned world foot positions [m].
        com: [M, 3] planned COM [m].
        com_velocity: [M, 3] planned COM velocity [m/s].
        shift: forward shift per stride [m].
        base: where the base is in q and v (:class:`~footfall.sim.base.Base`).
    """

    plan: Plan
    strides: int
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    stance: np.ndarray
    force: np.ndarray
    foot_position: np.ndarray
    com: np.ndarray
    shift: float
    _pp: object = None
    com_velocity: np.ndarray = None
    _com_pp: object = None
    _runs: list = None  # per foot, per interval: (first knot, last knot) of its phase
    base: Base = None

    def __post_init__(self):
        # Group intervals into phases of equal stance; a phase over intervals
        # a..b spans knots a..b+1.
        self._runs = []
        m = self.stance.shape[1] - 1
        for row in self.stance:
            runs = [None] * m
            a = 0
            for n in range(1, m + 1):
                if n == m or row[n] != row[a]:
                    for j in range(a, n):
                        runs[j] = (a, n)
                    a = n
            self._runs.append(runs)

    @property
    def duration(self) -> float:
        """Total reference time [s]."""
        return float(self.t[-1] - self.t[0])

    @property
    def period(self) -> float:
        return self.plan.duration

    @property
    def distance(self) -> float:
        """Planned forward travel of the base over all strides [m]."""
        ix = self.base.x
        return float(self.q[-1, ix] - self.q[0, ix])

    @property
    def speed(self) -> float:
        """Planned mean forward speed [m/s]."""
        return self.distance / max(self.duration, 1e-12)

    def interval(self, t: float) -> int:
        """Index n of the interval [t_n, t_n+1) holding t (clamped). A time
        within TIME_TIE of a knot is at the knot: a sample clock that lands on
        the knots (np.arange rounds) must not pick the interval by rounding."""
        n = int(np.searchsorted(self.t, t + TIME_TIE, side="right")) - 1
        return min(max(n, 0), len(self.t) - 2)

    def positions(self, t: float) -> np.ndarray:
        """Reference q at time t [m, rad] (unit quaternion)."""
        return self.base.normalized(self._pp.value(_clamp(t, self.t)).ravel())

    def state(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Reference q [m, rad], v [m/s, rad/s], vdot [m/s^2, rad/s^2] at time t [s].
        Outside the reference time range the end state is held (zero velocity
        is *not* assumed: the end velocity is held too, acceleration is 0)."""
        tc = _clamp(t, self.t)
        q = self.base.normalized(self._pp.value(tc).ravel())
        n = self.interval(tc)
        h = self.t[n + 1] - self.t[n]
        s = (tc - self.t[n]) / h
        v = (1.0 - s) * self.v[n] + s * self.v[n + 1]
        a = (self.v[n + 1] - self.v[n]) / h if tc == t else np.zeros_like(v)
        return q, v, a

    def forces(self, t: float) -> np.ndarray:
        """Planned world force on each foot [n_feet, 3] at time t [N]."""
        return self.force[:, self.interval(t), :]

    def in_stance(self, t: float) -> np.ndarray:
        """Planned stance of each foot over the interval holding t."""
        return self.stance[:, self.interval(t)]

    def phase(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Per foot: planned stance over the interval holding t, and how far
        through the current stance or swing phase t is (0 at its start, 1 at
        its end) [-]."""
        n = self.interval(t)
        stance = self.stance[:, n]
        frac = np.zeros(len(stance))
        for k in range(len(stance)):
            lo, hi = self._runs[k][n]
            frac[k] = (t - self.t[lo]) / max(self.t[hi] - self.t[lo], 1e-9)
        return stance, np.clip(frac, 0.0, 1.0)

    def com_state(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Planned COM position [3] [m] and velocity [3] [m/s] at time t [s]:
        cubic Hermite through the plan's knot COM and COM velocity (held
        outside the reference time range)."""
        tc = _clamp(t, self.t)
        return self._com_pp.value(tc).ravel(), self._com_pp.EvalDerivative(tc, 1).ravel()

    def total_force(self, t: float) -> np.ndarray:
        """Sum of the planned foot forces [3] at time t [N]."""
        return self.forces(t).sum(axis=0)

    def foot_x(self, t: float) -> np.ndarray:
        """Planned world x of each foot [n_feet] at time t [m], linear between knots."""
        tc = _clamp(t, self.t)
        return np.array([np.interp(tc, self.t, fp[:, 0]) for fp in self.foot_position])

    def foot_height(self, t: float) -> np.ndarray:
        """Planned height of each foot [n_feet] at time t [m], linear between
        knots."""
        tc = _clamp(t, self.t)
        return np.array([np.interp(tc, self.t, fp[:, 2]) for fp in self.foot_position])

    def sample(self, times: np.ndarray) -> dict[str, np.ndarray]:
        """Reference q, v, vdot at many times: arrays [len(times), n]."""
        out = {"q": [], "v": [], "vdot": []}
        for t in times:
            q, v, a = self.state(float(t))
            out["q"].append(q)
            out["v"].append(v)
            out["vdot"].append(a)
        return {k: np.array(x) for k, x in out.items()}


def make_reference(plan: Plan, strides: int = 1) -> Reference:
    """Repeat ``plan`` (its whole stride, if it is a mirrored half) for
    ``strides`` cycles and build the interpolant."""
    from pydrake.trajectories import PiecewisePolynomial

    if int(strides) != strides or strides < 1:
        raise ParameterError(f"strides must be a positive integer, got {strides}")
    strides = int(strides)
    if strides > 1 and not plan.periodic:
        raise ParameterError(
            f"the plan is not periodic, so it cannot be repeated for {strides} strides; "
            "simulate it with strides=1 (--strides 1)"
        )
    if plan.knots < 2 or np.any(np.diff(plan.t) <= 0):
        raise ParameterError("plan knot times must be strictly increasing (at least 2 knots)")
    robot = plan.robot_model()
    plan = plan.whole_stride()
    plant = robot.make_plant()
    base = base_of(plant, robot.base_joint)
    ix = base.x
    shift = float(plan.q[-1, ix] - plan.q[0, ix]) if plan.periodic else 0.0
    N = plan.knots
    T = plan.duration

    ts, qs, vs, stances, forces, feet_pos, coms, comvs = [], [], [], [], [], [], [], []
    for k in range(strides):
        last = k == strides - 1
        stop = N if last else N - 1  # knot N-1 is knot 0 of the next stride
        ts.append(plan.t[:stop] - plan.t[0] + k * T)
        q = plan.q[:stop].copy()
        q[:, ix] += k * shift
        qs.append(q)
        vs.append(plan.v[:stop])
        stances.append(np.array([f.in_stance[:stop] for f in plan.feet]))
        forces.append(np.array([f.force for f in plan.feet]))  # N-1 intervals each
        fp = np.array([f.position[:stop] for f in plan.feet])
        fp[:, :, 0] += k * shift
        feet_pos.append(fp)
        c = plan.com[:stop].copy()
        c[:, 0] += k * shift
        coms.append(c)
        comvs.append(plan.com_velocity[:stop])
    t = np.concatenate(ts)
    q = np.concatenate(qs)
    v = np.concatenate(vs)
    context = plant.CreateDefaultContext()
    qdot = np.empty_like(q)
    for k in range(len(t)):
        plant.SetPositions(context, q[k])
        qdot[k] = plant.MapVelocityToQDot(context, v[k])
    pp = PiecewisePolynomial.CubicHermite(t, q.T, qdot.T)
    com = np.concatenate(coms)
    com_v = np.concatenate(comvs)
    com_pp = PiecewisePolynomial.CubicHermite(t, com.T, com_v.T)
    return Reference(
        plan=plan,
        strides=strides,
        t=t,
        q=q,
        v=v,
        stance=np.concatenate(stances, axis=1),
        force=np.concatenate(forces, axis=1),
        foot_position=np.concatenate(feet_pos, axis=1),
        com=com,
        shift=shift,
        _pp=pp,
        com_velocity=com_v,
        _com_pp=com_pp,
        base=base,
    )


def _clamp(t: float, knots: np.ndarray) -> float:
    return float(min(max(t, knots[0]), knots[-1]))


def standing_plan(
    robot_name: str = "planar_littledog",
    duration: float = 1.0,
    knots: int = 11,
    height: float | None = None,
    terrain: Terrain | None = None,
) -> Plan:
    """A synthetic plan: stand still on all feet, each carrying an equal share
    of the weight. Periodic with zero stride, so it can be repeated.

    Args:
        robot_name: registry name.
        duration: length of one cycle [s].
        knots: number of knots N.
        height: base height [m] (the robot's nominal pose if None).
        terrain: ground (flat at 0 if None); the feet stand at height 0.
    """
    from footfall.robot import GRAVITY, get_robot

    robot = get_robot(robot_name)
    plant = robot.make_plant()
    ctx = plant.CreateDefaultContext()
    q0 = robot.nominal_q()
    if height is not None:
        q0[base_of(plant, robot.base_joint).up] = height
    plant.SetPositions(ctx, q0)
    world = plant.world_frame()
    t = np.linspace(0.0, duration, knots)
    mass = robot.mass
    feet = []
    for f in robot.feet:
        p = plant.CalcPointsPositions(ctx, plant.GetFrameByName(f.frame), np.array(f.point), world)
        p = p.ravel() - ([0.0, 0.0, f.radius] if f.rolling else 0.0)  # where it touches
        feet.append(
            FootTrajectory(
                name=f.name,
                frame=f.frame,
                point=np.array(f.point, dtype=float),
                in_stance=np.ones(knots, dtype=bool),
                position=np.tile(p, (knots, 1)),
                force=np.tile(-GRAVITY * mass / len(robot.feet), (knots - 1, 1)),
                radius=f.radius,
                rolling=f.rolling,
            )
        )
    com = plant.CalcCenterOfMassPositionInWorld(ctx)
    nv = plant.num_velocities()
    return Plan.for_robot(
        robot,
        t=t,
        q=np.tile(q0, (knots, 1)),
        v=np.zeros((knots, nv)),
        feet=feet,
        com=np.tile(com, (knots, 1)),
        com_velocity=np.zeros((knots, 3)),
        angular_momentum=np.zeros((knots, 3)),
        mass=mass,
        friction=1.0,
        clearance=0.0,
        periodic=True,
        method="synthetic",
        terrain=terrain or FLAT_TERRAIN,
        gait={"name": "stand", "speed": 0.0, "stride": 0.0, "period": duration, "knots": knots},
        solver={"solver": "none", "status": "synthetic", "success": True},
    )
