"""The fixed-mode NLP of Dai, Valenzuela & Tedrake (2014), as in the paper's §III.B.

Decision variables, for N knots and the feet i of the robot::

    h[n]          time steps, n = 0..N-2                          [s]
    q[n], v[n]    generalized positions and velocities            [m, rad, m/s, rad/s]
    com[n]        centre of mass (x, z)                           [m]
    comdot[n]     its velocity                                    [m/s]
    H[n]          angular momentum about the COM, world y, in units of H_SCALE
    Hdot[n]       its rate over interval n (the net torque), in units of m g L
    r_i[n]        foot position (x, z)                            [m]
    f_i[n]        contact force over interval n, in units of m g  [-]

The formulation is a list of named constraint families; each adds its
bindings to one MathematicalProgram and remembers them, so a built problem
can be inspected (and its violation measured family by family) without
solving. The families, and where they depart from the paper:

* ``variable_bounds`` -- generous physical bounds on every variable (never
  active at a sensible solution; IPOPT needs them to converge).
* ``terrain_clearance`` -- on non-flat terrain only: swing feet epsilon above,
  and the body box's lower corners above, a smooth terrain profile.
* ``time_steps`` -- 0.5 T/(N-1) <= h[n] <= 2 T/(N-1) and 0.9 T <= sum h <= 1.1 T
  (the paper's eq. (2) has a typo: T/2 <= h <= 2T cannot hold with sum h = T).
* ``joint_limits`` -- eq. (4), limits read from the URDF.
* ``velocity_consistency`` -- eq. (6), backward Euler: q[n+1] = q[n] + h[n] v[n+1].
* ``com_dynamics`` -- what the paper leaves implicit: com[n+1] = com[n] +
  h[n] comdot[n+1] and m (comdot[n+1] - comdot[n]) = h[n] (sum_i F_i[n] + m g).
* ``angular_momentum`` -- eqs. (10) and (12): H[n+1] = H[n] + h[n] Hdot[n],
  Hdot[n] = sum_i (r_i[n] - com[n]) x F_i[n].
* ``kinematics`` -- eq. (11) with the full multibody model: com[n] = f_com(q[n]),
  H[n] = f_H(q[n], v[n]), r_i[n] = FK_i(q[n]); plus the *body clearance* rows
  (not in the paper): the lower corners of the body box stay above the ground.
* ``contact_forces`` -- friction cone eq. (7) and normal-force bounds eq. (8);
  ``NlpOptions.force_gating`` says whether a foot lifting off may still push
  over its last interval (eq. (8), the default) or not (rigid contact).
* ``torque_limits`` -- not in the paper, which plans forces that the hips
  cannot deliver (up to 11 N m on the run against a 5 N m motor): the hip
  torque that transmits each stance force, tau = J_foot' F (quasi-static, leg
  inertia left out), stays within the URDF effort limit.
* ``stance`` -- eqs. (13)-(14): stance feet on their terrain segment at its
  height and not slipping, swing feet at least epsilon above the lowest ground;
  optionally (``NlpOptions.stance_hip_speed``) a stance hip no faster than a
  rigid leg can carry it over the top, |v_hip|^2 <= c g L cos(tilt).
* ``touchdown`` -- optional (``NlpOptions.touchdown_speed``): a landing foot
  arrives slowly, since real contact stops it at once.
* ``task`` -- eq. (15); a non-periodic task also starts and ends at rest.
* ``periodicity`` -- eq. (16) and, new, comdot[N-1] = comdot[0]: without it the
  COM velocity jumps for free where the cycle wraps around.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from footfall.errors import FootfallError, ParameterError, ScheduleError
from footfall.gaits import Gait, get_gait
from footfall.nlp.legacy.kinematics import KnotFeatures, PlanarKinematics
from footfall.nlp.legacy.options import NlpOptions
from footfall.robot import GRAVITY, Robot, get_robot

H_SCALE = 0.01  # [kg m^2/s] unit of the angular-momentum variables
PITCH_LIMIT = np.pi / 3  # [rad]; keeps the box's lower corners its lowest points

FAMILIES = (
    "variable_bounds",
    "terrain_clearance",
    "time_steps",
    "joint_limits",
    "velocity_consistency",
    "com_dynamics",
    "angular_momentum",
    "kinematics",
    "contact_forces",
    "torque_limits",
    "stance",
    "touchdown",
    "task",
    "periodicity",
)

_KIN_CACHE: dict[str, tuple[PlanarKinematics, KnotFeatures]] = {}


def knot_features(robot: Robot) -> KnotFeatures:
    """The (cached) fast kinematics of a robot."""
    if robot.name not in _KIN_CACHE:
        kin = PlanarKinematics(robot)
        kin.self_check()
        _KIN_CACHE[robot.name] = (kin, KnotFeatures(kin))
    return _KIN_CACHE[robot.name][1]


@dataclass
class Variables:
    h: np.ndarray
    q: np.ndarray
    v: np.ndarray
    com: np.ndarray
    comdot: np.ndarray
    H: np.ndarray
    Hdot: np.ndarray
    r: np.ndarray  # [feet, N, 2]
    f: np.ndarray  # [feet, N-1, 2]


class _KnotKinematicsConstraint:
    """com(q) - com, H(q, v) - H, FK(q) - r, corner_z(q) at one knot.

    Evaluated with the fast planar kinematics; with AutoDiff input the
    Jacobian is chained onto the incoming derivatives (for the solvers Drake
    calls this with, they are the identity).
    """

    def __init__(self, feats: KnotFeatures, nq: int, row_scale=None):
        self.feats = feats
        self.nq = nq
        nf = feats.n_feet
        self.n_in = 2 * nq + 3 + 2 * nf
        nc = len(feats.corner_models)
        self.n_out = 3 + 2 * nf + nc
        # d(output)/d(com, H, r) is -I on the first rows.
        self.lin = np.zeros((self.n_out, self.n_in))
        k = 3 + 2 * nf
        self.lin[:k, 2 * nq :] = -np.eye(k)
        self.row_scale = np.ones(self.n_out) if row_scale is None else np.asarray(row_scale)
        self.calls = 0

    def __call__(self, z):
        from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff

        ad = z.dtype == object
        x = ExtractValue(z).ravel() if ad else np.asarray(z, dtype=float)
        nq = self.nq
        val, jac = self.feats.features1(x[:nq], x[nq : 2 * nq])
        k = self.n_out - len(self.feats.corner_models)
        out = val * self.row_scale
        out[:k] -= x[2 * nq :]
        if not ad:
            return out
        self.calls += 1
        J = self.lin.copy()
        J[:, : 2 * nq] += jac * self.row_scale[:, None]
        dz = ExtractGradient(z)
        if dz.shape[1] != self.n_in or not _is_identity(dz):
            J = J @ dz
        return InitializeAutoDiff(out, J)


class _DrakeKnotKinematicsConstraint:
    """The same rows as :class:`_KnotKinematicsConstraint`, computed the
    straightforward way: Drake's MultibodyPlant (AutoDiff for gradients) inside
    a Python closure. Works for any robot Drake can load; about 10x slower
    per call. ``NlpOptions(kinematics="drake")`` selects it."""

    def __init__(self, robot: Robot, nq: int, n_feet: int, box, h_scale: float = 1.0):
        self.nq = nq
        self.h_scale = h_scale
        self.plants = {}
        for kind in ("double", "autodiff"):
            plant = robot.make_plant()
            if kind == "autodiff":
                plant = plant.ToAutoDiffXd()
            ctx = plant.CreateDefaultContext()
            frames = [plant.GetFrameByName(f.frame) for f in robot.feet]
            self.plants[kind] = (plant, ctx, frames, plant.GetFrameByName(robot.body))
        self.points = [np.array(f.point, dtype=float).reshape(3, 1) for f in robot.feet]
        bx, _, bz = box
        self.corners = np.array([[bx, 0.0, -bz], [-bx, 0.0, -bz]]).T
        self.n_feet = n_feet
        self.calls = 0

    def __call__(self, z):
        ad = z.dtype == object
        plant, ctx, frames, body = self.plants["autodiff" if ad else "double"]
        nq = self.nq
        plant.SetPositionsAndVelocities(ctx, z[: 2 * nq])
        com = plant.CalcCenterOfMassPositionInWorld(ctx)
        H = plant.CalcSpatialMomentumInWorldAboutPoint(ctx, com).rotational()
        out = [com[0], com[2], H[1] * (1.0 / self.h_scale)]
        for frame, point in zip(frames, self.points):
            p = plant.CalcPointsPositions(ctx, frame, point, plant.world_frame())
            out += [p[0, 0], p[2, 0]]
        k = len(out)
        c = plant.CalcPointsPositions(ctx, body, self.corners, plant.world_frame())
        out = np.array(out + list(c[2]))
        out[:k] = out[:k] - z[2 * nq :]
        if ad:
            self.calls += 1
        return out


class _HipTorqueConstraint:
    """tau_i / effort_i = m g J_i[:, hip_i] . f_i / effort_i for the loaded feet
    at one interval; inputs [q, f_a (x, z), f_b (x, z), ...] (f in m g)."""

    def __init__(self, problem, feet: list[int]):
        kin, robot = problem.kin, problem.robot
        self.nq, self.feet = problem.nq, feet
        lim = robot.limits()["effort_upper"]
        names = robot.position_names
        self.models, self.cols, self.scale = [], [], []
        for i in feet:
            foot = robot.feet[i]
            self.models.append(kin.point_model(foot.frame, foot.point))
            col = names.index(f"{foot.hip_joint}_q")
            self.cols.append(col)
            # actuator order follows the joints in the URDF; look the limit up by joint
            effort = _effort_limit(robot, foot.hip_joint, lim) * problem.options.effort_fraction
            self.scale.append(problem.mass * problem.g / effort)

    def expressions(self, z):
        """The same rows as symbolic expressions of the symbolic inputs z."""
        nq = self.nq
        q = z[:nq]
        rows = []
        for row, (pm, j, sc) in enumerate(zip(self.models, self.cols, self.scale)):
            p = PlanarKinematics.point_expression(pm, q)
            col = [p[0].Differentiate(q[j]), p[1].Differentiate(q[j])]  # d foot / d q_j
            fx, fz = z[nq + 2 * row], z[nq + 2 * row + 1]
            rows.append(sc * (col[0] * fx + col[1] * fz))
        return np.array(rows, dtype=object)

    def __call__(self, z):
        from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff

        ad = z.dtype == object
        x = ExtractValue(z).ravel() if ad else np.asarray(z, dtype=float)
        nq, k = self.nq, len(self.feet)
        q = x[:nq]
        val = np.empty(k)
        J = np.zeros((k, nq + 2 * k))
        for row, (pm, j, sc) in enumerate(zip(self.models, self.cols, self.scale)):
            f = x[nq + 2 * row : nq + 2 * row + 2]
            alpha = pm.A @ q + pm.b
            c, s = np.cos(alpha), np.sin(alpha)
            dx, dz = pm.D[:, 0], pm.D[:, 1]
            Rd = np.stack([c * dx - s * dz, s * dx + c * dz], axis=1)  # (T, 2)
            RJd = np.stack([-Rd[:, 1], Rd[:, 0]], axis=1)
            col = RJd.T @ pm.A[:, j] + pm.E[:, j]  # d foot / d q_j
            dcol = -np.einsum("ti,t,tk->ik", Rd, pm.A[:, j], pm.A)  # d col / d q
            val[row] = sc * col @ f
            J[row, :nq] = sc * f @ dcol
            J[row, nq + 2 * row : nq + 2 * row + 2] = sc * col
        if not ad:
            return val
        return InitializeAutoDiff(val, J @ ExtractGradient(z))


class _StanceHipSpeedConstraint:
    """|v_hip|^2 - c g L cos(leg angle) at one knot, for a foot in stance;
    inputs [q, v]. A rigid leg of length L pinned at its foot moves its hip
    on a circle: at hip speed |v_hip| that needs a centripetal acceleration
    |v_hip|^2 / L towards the foot, which gravity (g cos of the leg's tilt)
    must supply, since the ground cannot pull. The point-mass-at-the-hip
    reading of that limit (the walking speed limit sqrt(g L)), with c <= 1."""

    def __init__(self, problem, foot: int, fraction: float):
        kin, robot = problem.kin, problem.robot
        from footfall.nlp.legacy.guess import hip_offsets

        f = robot.feet[foot]
        self.ix, self.iz, self.ith = kin.base_x_index, kin.base_z_index, kin.pitch_index
        self.ihip = robot.index(f"{f.hip_joint}_q")
        self.off = np.asarray(hip_offsets(problem)[foot], dtype=float)  # (x, z) at zero pitch
        self.nq = problem.nq
        self.k = fraction * problem.g * f.leg_length

    def __call__(self, z):
        from pydrake.math import cos, sin

        nq = self.nq
        q, v = z[:nq], z[nq:]
        th, w = q[self.ith], v[self.ith]
        ox, oz = self.off
        # d/dt of R(th) (ox, oz), R a rotation by th in the x-z side view
        vx = v[self.ix] + w * (-sin(th) * ox - cos(th) * oz)
        vz = v[self.iz] + w * (cos(th) * ox - sin(th) * oz)
        leg = q[self.ihip] + th
        return np.array([(vx * vx + vz * vz) - self.k * cos(leg)]) / self.k


def _effort_limit(robot: Robot, joint: str, limits: np.ndarray) -> float:
    plant = robot.make_plant()
    for a in range(plant.num_actuators()):
        from pydrake.multibody.tree import JointActuatorIndex

        act = plant.get_joint_actuator(JointActuatorIndex(a))
        if act.joint().name() == joint:
            return float(limits[a])
    raise FootfallError(f"joint {joint!r} of robot {robot.name!r} has no actuator")


class _TerrainClearanceConstraint:
    """Rows foot_z - P(foot_x) for each foot and corner_z - P(corner_x) for
    the body box's lower corners, P the smooth terrain profile; inputs
    [q, r_1 (x, z), r_2 (x, z), ...] at one knot."""

    def __init__(self, problem):
        self.kin, self.profile = problem.kin, problem.profile
        self.nq, self.nf = problem.nq, len(problem.robot.feet)
        self.corners = problem.feats.corner_models

    def __call__(self, z):
        from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff

        ad = z.dtype == object
        x = ExtractValue(z).ravel() if ad else np.asarray(z, dtype=float)
        nq, nf = self.nq, self.nf
        q, r = x[:nq], x[nq:].reshape(nf, 2)
        rows = len(self.corners) + nf
        val = np.empty(rows)
        J = np.zeros((rows, nq + 2 * nf))
        P, dP = self.profile(r[:, 0])
        val[:nf] = r[:, 1] - P
        for i in range(nf):
            J[i, nq + 2 * i] = -dP[i]
            J[i, nq + 2 * i + 1] = 1.0
        for k, pm in enumerate(self.corners):
            p, Jp = self.kin.eval_point(pm, q)
            Pc, dPc = self.profile(p[0, 0])
            val[nf + k] = p[0, 1] - Pc
            J[nf + k, :nq] = Jp[0, 1] - dPc * Jp[0, 0]
        if not ad:
            return val
        return InitializeAutoDiff(val, J @ ExtractGradient(z))


def stance_runs(S: np.ndarray, periodic: bool = True) -> list[np.ndarray]:
    """Knot indices of each stance phase of one schedule row, within 0..N-1.

    A periodic phase that wraps around shows up as two runs, one ending at
    knot N-1 and one starting at knot 0: its footholds differ by exactly one
    stride, which is what periodicity of q makes them.
    """
    runs, n, N = [], 0, len(S)
    while n < N:
        if S[n]:
            m = n
            while m < N and S[m]:
                m += 1
            runs.append(np.arange(n, m))
            n = m
        else:
            n += 1
    return runs


def _col(c) -> str:
    return "".join("#" if x else "." for x in c)


def _is_identity(a) -> bool:
    n = a.shape[0]
    return a.shape == (n, n) and np.array_equal(a, np.eye(n))


#: How reference footholds enter a problem (``GaitProblem(foothold_mode=...)``):
#: "guess" picks each stance phase's segment and seeds the guess; "target"
#: also pulls the footholds to them with a cost.
FOOTHOLD_MODES = ("guess", "target")


class GaitProblem:
    """The NLP for one gait cycle: build with the constructor, then :meth:`solve`.

    Args:
        gait: a :class:`Gait` or a registered gait name. A periodic gait repeats;
            a non-periodic one is a task that starts and ends at rest.
        robot: a :class:`Robot` or a registered robot name.
        options: formulation settings.
        terrain: a :class:`footfall.terrain.Terrain`, a registered terrain name,
            or the plan-file dict. Stance feet stand on the segment chosen for
            their stance phase; swing feet and the body clear the ground.
        footholds: optional [feet, N] foothold x [m] per stance knot (nan in
            swing), e.g. from an MIQP plan. They pick each stance phase's
            segment and seed the initial guess; with ``foothold_mode="target"``
            a cost also pulls the footholds to them.
        start_x: COM x at knot 0 [m]; the COM ends at start_x + stride.
    """

    def __init__(
        self,
        gait: Gait | str = "walk",
        robot: Robot | str = "planar_littledog",
        options: NlpOptions | None = None,
        terrain=None,
        footholds: np.ndarray | None = None,
        foothold_mode: str = "guess",
        start_x: float = 0.0,
    ):
        from pydrake.solvers import MathematicalProgram

        from footfall.nlp.terrain_profile import SmoothProfile
        from footfall.terrain import Terrain, get_terrain

        t0 = time.perf_counter()
        self.gait = get_gait(gait)
        self.robot = get_robot(robot)
        self.options = options or NlpOptions.for_gait(self.gait)
        if foothold_mode not in FOOTHOLD_MODES:
            raise ParameterError(
                f"foothold_mode must be one of {', '.join(FOOTHOLD_MODES)}, got {foothold_mode!r}"
            )
        self.foothold_mode = foothold_mode
        self.start_x = float(start_x)
        if terrain is None:
            terrain = "flat"
        self.terrain_model = (
            Terrain.from_dict(terrain) if isinstance(terrain, dict) else get_terrain(terrain)
        )
        self.terrain = self.terrain_model.to_dict()
        lo, hi = self.start_x - 0.5, self.start_x + self.gait.stride + 0.5
        local = self.terrain_model.clipped(lo, hi)
        self.profile = SmoothProfile(local)
        self.flat = self.profile.flat and not local.gaps()
        self.ground = min(r.height for r in local.regions)  # lowest ground nearby [m]
        if self.gait.periodic and not self.flat:
            raise ParameterError(
                f"terrain {self.terrain_model.name!r} is not flat; a periodic gait repeats "
                "itself, so it needs flat ground. Plan a crossing instead (a non-periodic "
                "gait, e.g. from `footfall cross`)."
            )
        S = self.gait.schedule
        if not self.gait.periodic and not np.array_equal(S[:, -1], S[:, -2]):
            raise ScheduleError(
                "a non-periodic task ends at rest (v = 0 at the last knot), so under backward "
                "Euler its last two knots have the same pose and must have the same contacts; "
                f"the last two columns are {_col(S[:, -2])} and {_col(S[:, -1])}"
            )
        if tuple(self.gait.feet) != tuple(self.robot.foot_names):
            raise ScheduleError(
                f"gait {self.gait.name!r} schedules feet {list(self.gait.feet)} but robot "
                f"{self.robot.name!r} has feet {self.robot.foot_names}"
            )
        self.feats = knot_features(self.robot)
        self.kin = self.feats.kin
        self.mass = self.kin.mass
        self.g = float(-GRAVITY[2])
        self.N = self.gait.knots
        self.nq = self.kin.nq
        # Angular momentum and torque are scaled to O(1) for the solver;
        # values() and variable_vector() convert to and from SI units.
        leg = max(f.leg_length for f in self.robot.feet)
        self.scale = {"H": H_SCALE, "Hdot": self.mass * self.g * leg}
        self.targets = None if footholds is None else np.asarray(footholds, dtype=float)
        if self.targets is not None and self.targets.shape != self.stance.shape:
            raise ParameterError(
                f"footholds have shape {self.targets.shape}; expected {self.stance.shape} "
                "(feet x knots, nan where a foot swings)"
            )
        self.footholds = self._plan_footholds()
        self.prog = MathematicalProgram()
        self.vars = self._new_variables()
        # The time steps are O(T/(N-1)), about 0.02 s, where every other
        # variable is O(0.1-1): SNOPT sees h / (T/(N-1)) instead (Drake's
        # variable scaling; values stay in seconds). Measured on 24
        # walk/run/bound/pronk variants (stride x0.8, speed x0.8 and x1.2, N 17
        # and 25): the median solve 1.3x faster, faster in 18 of 24, all solve.
        if self.options.scale_time_steps:
            for h in self.vars.h:
                self.prog.SetVariableScaling(h, self.T / (self.N - 1))
        self.bindings: dict[str, list] = {}
        self._kin_evaluators: list[_KnotKinematicsConstraint] = []
        for name in FAMILIES:
            self.bindings[name] = getattr(self, f"_add_{name}")()
        self.bindings["cost"] = self._add_cost()
        self.build_time = time.perf_counter() - t0

    # ------------------------------------------------------------ variables
    def _new_variables(self) -> Variables:
        p, N, nq = self.prog, self.N, self.nq
        return Variables(
            h=p.NewContinuousVariables(N - 1, "h"),
            q=p.NewContinuousVariables(N, nq, "q"),
            v=p.NewContinuousVariables(N, nq, "v"),
            com=p.NewContinuousVariables(N, 2, "com"),
            comdot=p.NewContinuousVariables(N, 2, "comdot"),
            H=p.NewContinuousVariables(N, "H"),
            Hdot=p.NewContinuousVariables(N - 1, "Hdot"),
            r=np.array([p.NewContinuousVariables(N, 2, f"r_{f.name}") for f in self.robot.feet]),
            f=np.array(
                [p.NewContinuousVariables(N - 1, 2, f"f_{f.name}") for f in self.robot.feet]
            ),
        )

    @property
    def T(self) -> float:
        return self.gait.period

    @property
    def stance(self) -> np.ndarray:
        """[feet, N] bool schedule."""
        return self.gait.schedule

    @property
    def loaded(self) -> np.ndarray:
        """[feet, N-1] bool: the foot may push over interval n.

        ``force_gating="start"`` (eq. (8)): S[n]. A known artefact of this
        discretization: over the interval at whose end a foot lifts off, it
        may still push although it rises by up to a few centimetres.
        ``force_gating="both"``: S[n] and S[n+1], what rigid contact allows;
        with straight legs it leaves every shipped gait infeasible from the
        default guess (measured: SNOPT info 13 on walk, run, bound, pronk).
        """
        S = self.stance
        if self.options.force_gating == "both":
            return S[:, :-1] & S[:, 1:]
        return S[:, :-1]

    # -------------------------------------------------------------- helpers
    @property
    def symbolic(self) -> bool:
        """Whether the nonlinear rows are symbolic expressions that Drake
        evaluates in C++ (``kinematics="symbolic"``) or Python callables."""
        return self.options.kinematics == "symbolic"

    def _add_nonlinear(self, ev, z, lb, ub, description: str, expressions=None):
        """lb <= rows <= ub. With ``kinematics="symbolic"`` the rows are the
        symbolic `expressions` (default ``ev(z)`` on the symbolic inputs z), one
        constraint that Drake evaluates and differentiates itself; otherwise
        the Python callable `ev` evaluated at z."""
        if not self.symbolic:
            return self.prog.AddConstraint(ev, lb, ub, z, description=description)
        from pydrake.solvers import ExpressionConstraint

        e = ev(z) if expressions is None else expressions
        c = ExpressionConstraint(
            np.asarray(e, dtype=object), np.asarray(lb, float), np.asarray(ub, float)
        )
        c.set_description(description)
        return self.prog.AddConstraint(c, c.vars())

    def _bilinear(self, linear: list, products: list, constant: float = 0.0):
        """Add sum(c x) + sum(c x y) + constant == 0 as a native QuadraticConstraint."""
        variables, index = [], {}

        def idx(var):
            key = var.get_id()
            if key not in index:
                index[key] = len(variables)
                variables.append(var)
            return index[key]

        for _, x in linear:
            idx(x)
        for _, x, y in products:
            idx(x), idx(y)
        n = len(variables)
        Q, b = np.zeros((n, n)), np.zeros(n)
        for c, x in linear:
            b[idx(x)] += c
        for c, x, y in products:
            i, j = idx(x), idx(y)
            Q[i, j] += c
            Q[j, i] += c
        return self.prog.AddQuadraticConstraint(Q, b, -constant, -constant, np.array(variables))

    # ------------------------------------------------------------- families
    def _add_variable_bounds(self):
        """Generous physical bounds on every variable. They never bind at a
        sensible solution, but interior-point solvers (IPOPT) need them."""
        V, p, N = self.vars, self.prog, self.N
        L = self.gait.stride + 1.0  # [m] room around the cycle
        g0 = self.ground
        vmax, hmax, f = 10.0, 1.0, self.options.max_force
        out = [
            p.AddBoundingBoxConstraint(-L, L + self.gait.stride, V.com[:, 0]),
            p.AddBoundingBoxConstraint(g0 - 0.5, g0 + 1.0, V.com[:, 1]),
            p.AddBoundingBoxConstraint(-vmax, vmax, V.comdot.ravel()),
            p.AddBoundingBoxConstraint(-hmax / self.scale["H"], hmax / self.scale["H"], V.H),
            p.AddBoundingBoxConstraint(
                -100.0 / self.scale["Hdot"], 100.0 / self.scale["Hdot"], V.Hdot
            ),
            p.AddBoundingBoxConstraint(-L, L + self.gait.stride, V.r[:, :, 0].ravel()),
            p.AddBoundingBoxConstraint(g0 - 0.5, g0 + 1.0, V.r[:, :, 1].ravel()),
            p.AddBoundingBoxConstraint(-f, f, V.f.ravel()),
        ]
        for n in range(N):
            out.append(
                p.AddBoundingBoxConstraint(-L, L + self.gait.stride, V.q[n, self.kin.base_x_index])
            )
            out.append(
                p.AddBoundingBoxConstraint(g0 - 0.5, g0 + 1.0, V.q[n, self.kin.base_z_index])
            )
            for idx in (self.kin.base_x_index, self.kin.base_z_index, self.kin.pitch_index):
                out.append(p.AddBoundingBoxConstraint(-vmax, vmax, V.v[n, idx]))
        return out

    def _add_time_steps(self):
        T, N, o = self.T, self.N, self.options
        h = self.vars.h
        nominal = T / (N - 1)
        return [
            self.prog.AddBoundingBoxConstraint(
                o.step_bounds[0] * nominal, o.step_bounds[1] * nominal, h
            ),
            self.prog.AddLinearConstraint(
                np.ones((1, N - 1)), [o.duration_bounds[0] * T], [o.duration_bounds[1] * T], h
            ),
        ]

    def _add_joint_limits(self):
        lim = self.robot.limits()
        q, v = self.vars.q, self.vars.v
        qlo, qhi = lim["q_lower"].copy(), lim["q_upper"].copy()
        qlo[self.kin.pitch_index], qhi[self.kin.pitch_index] = -PITCH_LIMIT, PITCH_LIMIT
        # the joints' velocity limits, scaled by NlpOptions.velocity_fraction
        # (the base's bounds, if any, are left as they are)
        frac = np.ones(self.nq)
        for f in self.robot.feet:
            frac[self.robot.index(f"{f.hip_joint}_q")] = self.options.velocity_fraction
        vlo, vhi = lim["v_lower"] * frac, lim["v_upper"] * frac
        out = []
        for n in range(self.N):
            out.append(self.prog.AddBoundingBoxConstraint(qlo, qhi, q[n]))
            out.append(self.prog.AddBoundingBoxConstraint(vlo, vhi, v[n]))
        return out

    def _add_velocity_consistency(self):
        V = self.vars
        return [
            self._bilinear([(1, V.q[n + 1, i]), (-1, V.q[n, i])], [(-1, V.h[n], V.v[n + 1, i])])
            for n in range(self.N - 1)
            for i in range(self.nq)
        ]

    def _add_com_dynamics(self):
        V, g = self.vars, self.g
        out = []
        for n in range(self.N - 1):
            for d in range(2):
                # backward Euler, like q. (Trapezoidal would be exact for the constant
                # force over an interval, but measured: the pronk then fails, SNOPT info 13.)
                step = [(-1, V.h[n], V.comdot[n + 1, d])]
                out.append(self._bilinear([(1, V.com[n + 1, d]), (-1, V.com[n, d])], step))
                # comdot[n+1] - comdot[n] - h g (sum_i f_i + gravity_d / g) = 0, f in m g
                lin = [(1, V.comdot[n + 1, d]), (-1, V.comdot[n, d])]
                if d == 1:
                    lin.append((g, V.h[n]))  # gravity: -h * (-g)
                prods = [(-g, V.h[n], V.f[i, n, d]) for i in self._loaded(n)]
                out.append(self._bilinear(lin, prods))
        return out

    def _add_angular_momentum(self):
        V = self.vars
        mg = self.mass * self.g / self.scale["Hdot"]
        out = []
        for n in range(self.N - 1):
            ratio = self.scale["Hdot"] / self.scale["H"]
            out.append(
                self._bilinear([(1, V.H[n + 1]), (-1, V.H[n])], [(-ratio, V.h[n], V.Hdot[n])])
            )
            # Hdot = sum_i mg [(r_z - c_z) f_x - (r_x - c_x) f_z]   (world y), scaled
            prods = []
            for i in self._loaded(n):
                fx, fz = V.f[i, n]
                rx, rz = V.r[i, n]
                cx, cz = V.com[n]
                prods += [(-mg, rz, fx), (mg, cz, fx), (mg, rx, fz), (-mg, cx, fz)]
            out.append(
                self._bilinear([(1, V.Hdot[n])], prods)
                if prods
                else self.prog.AddBoundingBoxConstraint(0.0, 0.0, V.Hdot[n])
            )
        return out

    def _loaded(self, n: int) -> list[int]:
        """Feet that may carry force over interval n (swing feet are fixed at zero)."""
        return [i for i in range(len(self.robot.feet)) if self.loaded[i, n]]

    def _add_kinematics(self):
        V, nf = self.vars, len(self.robot.feet)
        row_scale = np.ones(3 + 2 * nf + len(self.feats.corner_models))
        row_scale[2] = 1.0 / self.scale["H"]
        ev = None  # "symbolic": Drake evaluates the expressions itself
        if self.options.kinematics == "drake":
            ev = _DrakeKnotKinematicsConstraint(
                self.robot, self.nq, nf, self.robot.body_box, h_scale=self.scale["H"]
            )
        elif self.options.kinematics == "planar":
            ev = _KnotKinematicsConstraint(self.feats, self.nq, row_scale)
        if ev is not None:
            self._kin_evaluators.append(ev)
        nc = len(self.feats.corner_models)
        lb = np.concatenate(
            [np.zeros(3 + 2 * nf), np.full(nc, self.ground + self.options.body_clearance)]
        )
        ub = np.concatenate([np.zeros(3 + 2 * nf), np.full(nc, np.inf)])
        out = []
        for n in range(self.N):
            z = np.concatenate([V.q[n], V.v[n], V.com[n], [V.H[n]], V.r[:, n].ravel()])
            e = None
            if self.symbolic:
                e = self.feats.expressions(V.q[n], V.v[n]) * row_scale
                e[: z.size - 2 * self.nq] -= z[2 * self.nq :]
            out.append(self._add_nonlinear(ev, z, lb, ub, f"kinematics[{n}]", e))
        return out

    def _add_contact_forces(self):
        V, mu, o = self.vars, self.gait.friction, self.options
        out = []
        A = np.array([[1.0, -mu], [-1.0, -mu]])  # |f_x| <= mu f_z
        for i in range(len(self.robot.feet)):
            for n in range(self.N - 1):
                if self.loaded[i, n]:
                    out.append(self.prog.AddBoundingBoxConstraint(0.0, o.max_force, V.f[i, n, 1]))
                    out.append(
                        self.prog.AddLinearConstraint(A, [-np.inf] * 2, [0.0] * 2, V.f[i, n])
                    )
                else:  # no force in swing
                    out.append(self.prog.AddBoundingBoxConstraint(0.0, 0.0, V.f[i, n]))
        return out

    def _add_torque_limits(self):
        V, out = self.vars, []
        for n in range(self.N - 1):
            feet = self._loaded(n)
            if not feet:
                continue
            ev = _HipTorqueConstraint(self, feet)
            z = np.concatenate([V.q[n]] + [V.f[i, n] for i in feet])
            k, e = len(feet), ev.expressions(z) if self.symbolic else None
            out.append(
                self._add_nonlinear(ev, z, -np.ones(k), np.ones(k), f"torque_limits[{n}]", e)
            )
        return out

    def _plan_footholds(self) -> dict[str, np.ndarray]:
        """Per foot and knot: the stance foothold's x guess, its segment's
        height and x-range (nan in swing). One segment per stance phase: the one
        under the target (or under the hip at mid-stance), clamped inside it."""
        from footfall.nlp.legacy.guess import foot_guess, hip_offsets

        S, N, nf = self.stance, self.N, len(self.robot.feet)
        offsets = hip_offsets(self)
        margin = self.robot.foot_radius
        out = {k: np.full((nf, N), np.nan) for k in ("x", "z", "x_min", "x_max")}
        for i in range(nf):
            fx, _ = foot_guess(
                S[i],
                lambda n, i=i: self.start_x + self.gait.stride * n / (N - 1) + offsets[i][0],
                self.gait.clearance,
                self.gait.stride,
                periodic=self.gait.periodic,
            )
            for run in stance_runs(S[i]):
                want = fx[run].mean()
                if self.targets is not None and np.isfinite(self.targets[i, run]).any():
                    want = float(np.nanmean(self.targets[i, run]))
                region = self._region_near(want)
                lo = region.x_min + margin
                hi = max(region.x_max - margin, lo)
                x = min(max(want, lo), hi)
                out["x"][i, run] = x
                out["z"][i, run] = region.height
                out["x_min"][i, run] = lo
                out["x_max"][i, run] = hi
        return out

    def _region_near(self, x: float):
        regions = self.terrain_model.regions
        k = self.terrain_model.region_index(x)
        if k is not None:
            return regions[k]
        return min(regions, key=lambda r: min(abs(x - r.x_min), abs(x - r.x_max)))

    def _add_stance(self):
        V, eps = self.vars, self.gait.clearance
        fh = self.footholds
        out = []
        last = self.N - 1
        for i in range(len(self.robot.feet)):
            S = self.stance[i]
            # A periodic gait's last knot repeats the first, shifted by the stride.
            # A foot standing at both has its height at the last knot fixed by
            # periodicity already; saying it again makes the linearized constraints
            # redundant, and SNOPT's QP subproblems then turn infeasible (measured
            # on the walk: elastic mode at 44 of 46 major iterations, 3188 minor
            # iterations; without the repeat, 3 and 2577).
            implied = self.gait.periodic and S[0] and S[last]
            for n in range(self.N):
                if S[n]:
                    z = fh["z"][i, n]
                    wrap = implied and n == last  # the height here is implied
                    if not wrap:
                        out.append(self.prog.AddBoundingBoxConstraint(z, z, V.r[i, n, 1]))
                    if not self.flat:
                        out.append(
                            self.prog.AddBoundingBoxConstraint(
                                fh["x_min"][i, n], fh["x_max"][i, n], V.r[i, n, 0]
                            )
                        )
                    if n > 0 and S[n - 1]:  # no slip: x only, the height is fixed already
                        out.append(
                            self.prog.AddLinearEqualityConstraint(
                                np.array([[1.0, -1.0]]), [0.0], [V.r[i, n, 0], V.r[i, n - 1, 0]]
                            )
                        )
                else:
                    out.append(
                        self.prog.AddBoundingBoxConstraint(self.ground + eps, np.inf, V.r[i, n, 1])
                    )
        c = self.options.stance_hip_speed
        if c is not None:  # a stance leg cannot pull its hip round the top
            for i in range(len(self.robot.feet)):
                ev = _StanceHipSpeedConstraint(self, i, c)
                for n in range(self.N):
                    # v[n] is the motion over interval n-1 (backward Euler):
                    # constrain it where that interval is a stance interval
                    prev = n - 1 if n > 0 else (self.N - 2 if self.gait.periodic else None)
                    if self.stance[i, n] and prev is not None and self.stance[i, prev]:
                        z = np.concatenate([V.q[n], V.v[n]])
                        name = f"stance_hip_speed[{i},{n}]"
                        out.append(self._add_nonlinear(ev, z, [-np.inf], [0.0], name))
        return out

    def _add_terrain_clearance(self):
        """Swing feet at least epsilon, and the body box's lower corners at
        least body_clearance, above the smoothed terrain profile (non-flat
        terrain only; on flat ground the linear bounds say the same)."""
        if self.flat:
            return []
        V = self.vars
        ev = _TerrainClearanceConstraint(self)
        out = []
        for n in range(self.N):
            lb = np.concatenate(
                [
                    np.where(self.stance[:, n], -np.inf, self.gait.clearance),
                    np.full(len(ev.corners), self.options.body_clearance),
                ]
            )
            z = np.concatenate([V.q[n], V.r[:, n].ravel()])
            out.append(
                self.prog.AddConstraint(
                    ev, lb, np.full(lb.shape, np.inf), z, description=f"terrain_clearance[{n}]"
                )
            )
        return out

    def _add_task(self):
        V, N, p = self.vars, self.N, self.prog
        x0, x1 = self.start_x, self.start_x + self.gait.stride
        out = [
            p.AddBoundingBoxConstraint(x0, x0, V.com[0, 0]),
            p.AddBoundingBoxConstraint(0.0, 0.0, V.comdot[0, 1]),
            p.AddBoundingBoxConstraint(x1, x1, V.com[N - 1, 0]),
            p.AddBoundingBoxConstraint(
                self.ground + self.options.min_com_height, np.inf, V.com[:, 1]
            ),
        ]
        if self.options.forward_velocity_nonnegative:
            out.append(p.AddBoundingBoxConstraint(0.0, np.inf, V.comdot[:, 0]))
        if not self.gait.periodic:  # a task starts and ends at rest
            for n in (0, N - 1):
                out.append(p.AddBoundingBoxConstraint(0.0, 0.0, V.v[n]))
                out.append(p.AddBoundingBoxConstraint(0.0, 0.0, V.comdot[n]))
        return out

    def _add_touchdown(self):
        """With ``NlpOptions.touchdown_speed``: a landing foot arrives at most that
        fast, |r[n] - r[n-1]| <= s h[n-1] per axis at each touchdown knot n
        (swing at n-1, stance at n), i.e. its backward-Euler velocity. Linear
        in r and h. Real contact stops a landing foot at once (an impact)."""
        s = self.options.touchdown_speed
        if s is None:
            return []
        V, S, N, out = self.vars, self.stance, self.N, []
        for i in range(S.shape[0]):
            for n in range(1, N):
                if S[i, n] and not S[i, n - 1]:
                    for d in range(2):
                        # r[n] - r[n-1] - s h <= 0 and -(r[n] - r[n-1]) - s h <= 0
                        A = np.array([[1.0, -1.0, -s], [-1.0, 1.0, -s]])
                        z = [V.r[i, n, d], V.r[i, n - 1, d], V.h[n - 1]]
                        out.append(self.prog.AddLinearConstraint(A, [-np.inf] * 2, [0.0] * 2, z))
        return out

    def _add_periodicity(self):
        if not self.gait.periodic:
            return []
        V, N, p = self.vars, self.N, self.prog
        keep = [i for i in range(self.nq) if i != self.kin.base_x_index]

        def equal(a, b):
            a, b = np.atleast_1d(a), np.atleast_1d(b)
            A = np.hstack([np.eye(len(a)), -np.eye(len(a))])
            return p.AddLinearEqualityConstraint(A, np.zeros(len(a)), np.concatenate([a, b]))

        return [
            equal(V.q[N - 1, keep], V.q[0, keep]),
            equal(V.v[N - 1], V.v[0]),
            equal(V.comdot[N - 1], V.comdot[0]),
        ]

    # ----------------------------------------------------------------- cost
    def _add_cost(self):
        from footfall.nlp.legacy.costs import add_cost

        return add_cost(self)

    # ------------------------------------------------------------ solution
    def variable_vector(self, values: dict[str, np.ndarray]) -> np.ndarray:
        """A full decision vector from arrays shaped like :class:`Variables`."""
        x = np.zeros(self.prog.num_vars())
        for name, arr in values.items():
            var = getattr(self.vars, name)
            unit = self.scale.get(name, 1.0)
            x[self.prog.FindDecisionVariableIndices(var.ravel())] = np.asarray(arr).ravel() / unit
        return x

    def values(self, x: np.ndarray) -> dict[str, np.ndarray]:
        """Split a decision vector into arrays shaped like :class:`Variables`, in SI units."""
        out = {}
        for name in Variables.__dataclass_fields__:
            var = getattr(self.vars, name)
            unit = self.scale.get(name, 1.0)
            out[name] = (
                x[self.prog.FindDecisionVariableIndices(var.ravel())].reshape(var.shape) * unit
            )
        return out

    def violations(self, x: np.ndarray) -> dict[str, float]:
        """Largest bound violation of each constraint family at x."""
        out = {}
        for name, bindings in self.bindings.items():
            if name == "cost":
                continue
            worst = 0.0
            for b in bindings:
                val = np.atleast_1d(self.prog.EvalBinding(b, x))
                ev = b.evaluator()
                lo, hi = ev.lower_bound(), ev.upper_bound()
                worst = max(
                    worst,
                    float(np.max(np.maximum(lo - val, 0), initial=0)),
                    float(np.max(np.maximum(val - hi, 0), initial=0)),
                )
            out[name] = worst
        return out

    def max_violation(self, x: np.ndarray) -> float:
        return max(self.violations(x).values())

    def cost(self, x: np.ndarray) -> float:
        return float(sum(np.sum(self.prog.EvalBinding(b, x)) for b in self.bindings["cost"]))

    # ---------------------------------------------------------------- solve
    def initial_guess(self) -> np.ndarray:
        from footfall.nlp.legacy.guess import initial_guess

        return initial_guess(self)

    def solve(self, solver: str = "snopt", solver_options: dict | None = None, guess=None):
        from footfall.nlp.legacy.solve import solve

        return solve(self, solver=solver, solver_options=solver_options, guess=guess)
