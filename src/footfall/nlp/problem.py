"""The fixed-mode NLP of Dai, Valenzuela & Tedrake (2014), as in the paper's §III.B.

Decision variables, for N knots and the feet i of the robot (planar: positions
are world (x, z), angular momentum is its world-y component)::

    h[n]          time steps, n = 0..N-2                          [s]
    q[n], v[n]    generalized positions and velocities            [m, rad, m/s, rad/s]
    com[n]        centre of mass                                  [m]
    comdot[n]     its velocity                                    [m/s]
    H[n]          angular momentum about the COM, in units of H_SCALE
    Hdot[n]       its rate over interval n (the net torque), in units of m g L
    r_i[n]        foot position                                   [m]
    f_i[n]        contact force over interval n, in units of m g  [-]

The formulation is a list of named constraint families (:data:`FAMILIES`);
each adds rows (CasADi expressions with bounds) or variable bounds, and a
built problem remembers which, so it can be inspected and its violation
measured family by family without solving:

* ``variable_bounds`` -- generous physical bounds on every variable (never
  active at a sensible solution; interior-point solvers need them).
* ``terrain_clearance`` -- on non-flat terrain only: swing feet epsilon above,
  and the body box's lower corners above, a smooth terrain profile.
* ``time_steps`` -- lo T/(N-1) <= h[n] <= hi T/(N-1) and sum h = T, or within
  ``NlpOptions.period_slack`` of T (the paper's eq. (2), typo corrected).
* ``joint_limits`` -- eq. (4), limits read from the URDF.
* ``velocity_consistency`` -- eq. (6), backward Euler: q[n+1] = q[n] + h[n] v[n+1]
  (``NlpOptions.integration="trapezoidal"``: h[n] (v[n] + v[n+1]) / 2).
* ``com_dynamics`` -- com[n+1] = com[n] + h[n] comdot[n+1] (trapezoidal: the
  mean of both knots' comdot) and m (comdot[n+1] - comdot[n]) = h[n] (sum_i F_i[n] + m g).
* ``angular_momentum`` -- eqs. (10), (12): H[n+1] = H[n] + h[n] Hdot[n],
  Hdot[n] = sum_i (r_i[n] - com[n]) x F_i[n] (trapezoidal: lever arms from the
  COM's mean over the interval).
* ``kinematics`` -- eq. (11) on the full multibody model: com[n] = f_com(q[n]),
  H[n] = f_H(q[n], v[n]), r_i[n] = FK_i(q[n]); and the lower corners of the body
  box above the ground; trapezoidal: also comdot[0] = J_com(q[0]) v[0] (a
  periodic gait's; a task's knot 0 is at rest, which says it already).
* ``leg_clearance`` -- not in the paper: the legs' collision spheres (from the
  URDF's collision geometry) stay apart from each other, so that the legs
  cannot cross, and a shank stays off the ground.
* ``contact_forces`` -- friction cone eq. (7) and normal-force bounds eq. (8);
  ``NlpOptions.force_gating`` says over which intervals a foot may push.
* ``torque_limits`` -- not in the paper, which plans torques the motors cannot
  give: the joint torques of inverse dynamics at each interval's end (its
  middle, trapezoidal), M(q) (v[n+1] - v[n]) / h + bias - sum_i J_iᵀ F_i, stay
  within the URDF effort limits (times ``NlpOptions.effort_fraction``).
* ``stance`` -- eqs. (13)-(14): stance feet on their terrain segment, not
  slipping; swing feet at least epsilon above the ground; trapezoidal: a
  landing foot at rest at its touchdown knot (a task's landing at knot N-2 is
  kept still by its rest at N-1 already).
* ``touchdown`` -- optional: a landing foot arrives slowly.
* ``task`` -- eq. (15); a non-periodic task also starts and ends at rest.
* ``periodicity`` -- eq. (16), and comdot[N-1] = comdot[0].

The rows and the cost are CasADi expressions built once per *structure*
(:mod:`footfall.nlp.structure`: robot, knot count, terrain shape, optional
families) and cached in the process. The schedule and the numbers (speed,
stride, mu, clearance, footholds, cost weights) are bounds and parameters, so
a second problem of the same structure builds in milliseconds.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from footfall.errors import ParameterError, ScheduleError
from footfall.gaits import Gait, get_gait, stance_runs
from footfall.nlp.costs import WEIGHT_NAMES
from footfall.nlp.guess import foot_guess, hip_offsets, initial_guess
from footfall.nlp.model import RobotFunctions, robot_functions
from footfall.nlp.options import NlpOptions
from footfall.nlp.solve import DEFAULT_SOLVER
from footfall.nlp.structure import H_SCALE, Spec, Structure
from footfall.robot import GRAVITY, Robot, get_robot

LEG_GAP = 0.005  # [m] between the collision spheres of two legs, and of a shank and the ground
STEP_BOUNDS = (0.5, 2.0)  # each time step within these multiples of T/(N-1) (eq. 2)

FAMILIES = (
    "variable_bounds",
    "terrain_clearance",
    "time_steps",
    "joint_limits",
    "velocity_consistency",
    "com_dynamics",
    "angular_momentum",
    "kinematics",
    "leg_clearance",
    "contact_forces",
    "torque_limits",
    "stance",
    "touchdown",
    "task",
    "periodicity",
)

#: How reference footholds enter a problem (``GaitProblem(foothold_mode=...)``):
#: "guess" picks each stance phase's segment and seeds the guess; "target"
#: also pulls the footholds to them with a cost.
FOOTHOLD_MODES = ("guess", "target")

_STRUCTURES: dict[tuple, Structure] = {}


def structure_for(robot: Robot, spec: Spec) -> tuple[Structure, bool]:
    """The (per process cached) structure of `spec` for `robot`, and whether it was cached."""
    key = (robot.name, str(robot.urdf_path), repr(robot.feet), repr(robot.body_box), spec)
    cached = key in _STRUCTURES
    if not cached:
        _STRUCTURES[key] = Structure(robot_functions(robot), robot, spec)
    return _STRUCTURES[key], cached


@dataclass
class Family:
    """The rows (indices into g) and variable bounds one constraint family set."""

    rows: list[np.ndarray] = field(default_factory=list)
    bounds: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = field(default_factory=list)

    @property
    def size(self) -> int:
        """Number of bounded rows plus bounded variables."""
        return sum(len(r) for r in self.rows) + sum(len(b[0]) for b in self.bounds)


@dataclass
class Variables:
    """Indices of each variable in the decision vector x."""

    h: np.ndarray  # [N-1]
    q: np.ndarray  # [N, nq]
    v: np.ndarray  # [N, nv]
    com: np.ndarray  # [N, d]: d = 2 (x, z) for a planar robot, 3 for a spatial one
    comdot: np.ndarray  # [N, d]
    H: np.ndarray  # [N, a]: a = 1 (about y) for a planar robot, 3 for a spatial one
    Hdot: np.ndarray  # [N-1, a]
    r: np.ndarray  # [feet, N, d]
    f: np.ndarray  # [feet, N-1, d]


def _col(c) -> str:
    return "".join("#" if x else "." for x in c)


class GaitProblem:
    """The NLP for one gait cycle: build with the constructor, then :meth:`solve`.

    Args:
        gait: a :class:`Gait` or a registered gait name. A periodic gait repeats;
            a non-periodic one is a task that starts and ends at rest.
        robot: a :class:`Robot` or a registered robot name (default: the
            gait's, :attr:`footfall.gaits.Gait.robot`).
        options: formulation settings (default: the gait's ``nlp_options``).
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
        robot: Robot | str | None = None,
        options: NlpOptions | None = None,
        terrain=None,
        footholds: np.ndarray | None = None,
        foothold_mode: str = "guess",
        start_x: float = 0.0,
    ):
        from footfall.nlp.terrain_profile import SmoothProfile
        from footfall.terrain import Terrain, get_terrain

        t0 = time.perf_counter()
        self.gait = get_gait(gait)
        self.robot = get_robot(self.gait.robot if robot is None else robot)
        self.options = options or NlpOptions.for_gait(self.gait, self.robot)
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
        self.model: RobotFunctions = robot_functions(self.robot)
        self.mass = self.model.mass
        self.g = float(-GRAVITY[2])
        self.N = self.gait.knots
        self.nq, self.nv = self.model.nq, self.model.nv
        self.nf = len(self.robot.feet)
        leg = max(f.leg_length for f in self.robot.feet)
        self.scale = {"H": H_SCALE, "Hdot": self.mass * self.g * leg}
        self.targets = None if footholds is None else np.asarray(footholds, dtype=float)
        if self.targets is not None and self.targets.shape != self.stance.shape:
            raise ParameterError(
                f"footholds have shape {self.targets.shape}; expected {self.stance.shape} "
                "(feet x knots, nan where a foot swings)"
            )
        o = self.options
        spec = Spec(
            N=self.N,
            periodic=self.gait.periodic,
            profile=None if self.flat else self.profile.key(),
            touchdown=o.touchdown_speed is not None,
            hdot_scale=self.scale["Hdot"],
            integration=o.integration,
            mirrored=self.gait.mirrored,
        )
        self.structure, self.cached = structure_for(self.robot, spec)
        s = self.structure
        base = self.model.base
        self.base_x_index, self.base_z_index = base.x_index, base.z_index
        #: positions in q of the body's orientation (planar: its pitch)
        self.orientation_index = list(base.orientation)
        self.up = s.up  # where world z is in the plan's axes
        self.n = s.n
        self.vars = Variables(**{k: s.index(k) for k in Variables.__dataclass_fields__})
        self.footholds = self._plan_footholds()
        # the numbers: variable bounds, row bounds (free unless a family bounds them), parameters
        self.lbx, self.ubx = np.full(self.n, -np.inf), np.full(self.n, np.inf)
        self.lbg, self.ubg = np.full(s.num_rows, -np.inf), np.full(s.num_rows, np.inf)
        self._segments = _segment_indices(s)
        self.families: dict[str, Family] = {}
        for name in FAMILIES:
            self._family = self.families.setdefault(name, Family())
            getattr(self, f"_add_{name}")()
        self.p = self._parameters()
        self.build_time = time.perf_counter() - t0

    # ------------------------------------------------------------ schedule
    @property
    def T(self) -> float:
        """Nominal cycle time T = stride / speed [s]."""
        return self.gait.period

    @property
    def stance(self) -> np.ndarray:
        """[feet, N] bool schedule."""
        return self.gait.schedule

    @property
    def loaded(self) -> np.ndarray:
        """[feet, N-1] bool: the foot may push over interval n.

        ``force_gating="start"`` (eq. (8)): S[n]; a foot may then still push
        over the interval at whose end it lifts off, which rigid contact cannot
        do. ``force_gating="both"``: S[n] and S[n+1], what rigid contact allows.
        """
        S = self.stance
        if self.options.force_gating == "both":
            return S[:, :-1] & S[:, 1:]
        return S[:, :-1]

    def _target_mask(self) -> np.ndarray:
        """[feet, N] where the foothold-target cost applies."""
        if self.foothold_mode != "target" or self.targets is None:
            return np.zeros(self.stance.shape, dtype=bool)
        return self.stance & np.isfinite(self.targets)

    def _parameters(self) -> np.ndarray:
        from footfall.nlp.costs import weights_for

        s, o = self.structure, self.options
        w = weights_for(o)
        values = {
            "friction": self.gait.friction,
            "touchdown_speed": o.touchdown_speed or 0.0,
            "weights": [w[k] for k in WEIGHT_NAMES],
            "q_nominal": self.robot.nominal_q(),
            "h_nominal": self.T / (self.N - 1),
        }
        cycle = np.zeros(s.np_cycle)
        for name, sl in s.param_layout.items():
            cycle[sl] = values[name]
        mask = self._target_mask()
        knot = np.zeros((self.N, s.np_knot))
        knot[:, s.knot_param_layout["target_x"]] = np.where(
            mask, np.nan_to_num(self.targets), 0.0
        ).T
        knot[:, s.knot_param_layout["target_weight"]] = mask.T
        return np.concatenate([cycle, knot.ravel()])

    # -------------------------------------------------------------- helpers
    def _bound(self, idx, lb, ub) -> None:
        """lb <= x[idx] <= ub (intersected with earlier bounds on the same variables)."""
        idx = np.asarray(idx)
        lb = np.broadcast_to(np.asarray(lb, dtype=float), idx.shape).ravel().copy()
        ub = np.broadcast_to(np.asarray(ub, dtype=float), idx.shape).ravel().copy()
        idx = idx.ravel()
        np.maximum.at(self.lbx, idx, lb)
        np.minimum.at(self.ubx, idx, ub)
        self._family.bounds.append((idx, lb, ub))

    def _rows(self, segment: str, lb, ub) -> None:
        """Bound the rows of one segment: lb <= g <= ub, broadcast over
        [columns (knots or intervals), rows of the segment]."""
        idx = self._segments[segment]
        lb = np.broadcast_to(np.asarray(lb, dtype=float), idx.shape)
        ub = np.broadcast_to(np.asarray(ub, dtype=float), idx.shape)
        self.lbg[idx] = lb
        self.ubg[idx] = ub
        self._family.rows.append(idx.ravel())

    # ------------------------------------------------------------- families
    def _add_variable_bounds(self):
        """Generous physical bounds on every variable. They never bind at a
        sensible solution, but interior-point solvers need them."""
        V = self.vars
        L, stride, g0 = self.gait.stride + 1.0, self.gait.stride, self.ground
        x_lo, x_hi = self.start_x - L, self.start_x + L + stride
        vmax, hmax, fmax = 10.0, 1.0, self.options.max_force
        up = self.up
        self._bound(V.com[:, 0], x_lo, x_hi)
        self._bound(V.com[:, up], g0 - 0.5, g0 + 1.0)
        self._bound(V.comdot, -vmax, vmax)
        self._bound(V.H, -hmax / self.scale["H"], hmax / self.scale["H"])
        self._bound(V.Hdot, -100.0 / self.scale["Hdot"], 100.0 / self.scale["Hdot"])
        self._bound(V.r[:, :, 0], x_lo, x_hi)
        self._bound(V.r[:, :, up], g0 - 0.5, g0 + 1.0)
        self._bound(V.f, -fmax, fmax)
        self._bound(V.q[:, self.base_x_index], x_lo, x_hi)
        self._bound(V.q[:, self.base_z_index], g0 - 0.5, g0 + 1.0)
        base = self.model.base
        if up == 2:  # a spatial robot's sideways coordinates
            self._bound(V.com[:, 1], -L, L)
            self._bound(V.r[:, :, 1], -L, L)
            self._bound(V.q[:, base.y_index], -L, L)
        self._bound(V.v[:, list(base.rates)], -vmax, vmax)

    def _add_time_steps(self):
        T, N, o = self.T, self.N, self.options
        nominal = T / (N - 1)
        self._bound(self.vars.h, STEP_BOUNDS[0] * nominal, STEP_BOUNDS[1] * nominal)
        self._rows("duration", (1 - o.period_slack) * T, (1 + o.period_slack) * T)

    def _add_joint_limits(self):
        lim = self.robot.limits()
        qlo, qhi = self.robot.bend_limits()
        tilt = self.orientation_index
        most = self.options.max_tilt
        if len(tilt) == 1:  # planar: the pitch
            qlo[tilt], qhi[tilt] = -most, most
        else:  # a quaternion's vector part is sin(angle / 2) times the axis
            qlo[tilt], qhi[tilt] = -np.sin(most / 2), np.sin(most / 2)
            w = self.model.base.quaternion[0]
            qlo[w], qhi[w] = 0.0, 1.0  # the hemisphere of the level pose
        self._bound(self.vars.q, qlo, qhi)
        self._bound(self.vars.v, lim["v_lower"], lim["v_upper"])

    def _add_velocity_consistency(self):
        self._rows("velocity", 0.0, 0.0)

    def _add_com_dynamics(self):
        self._rows("com", 0.0, 0.0)

    def _add_angular_momentum(self):
        self._rows("angular", 0.0, 0.0)

    def _add_kinematics(self):
        self._rows("kinematics", 0.0, 0.0)
        if "com_velocity" in self._segments and self.gait.periodic:
            # a task's knot 0 is at rest, which says this row already (a row of
            # fixed variables only has no gradient, and IPOPT stalls on it)
            idx = self._segments["com_velocity"][0]
            self.lbg[idx], self.ubg[idx] = 0.0, 0.0
            self._family.rows.append(idx.ravel())
        if "unit_quaternion" in self._segments:  # a free body's orientation
            self._rows("unit_quaternion", 0.0, 0.0)
        self._rows("corners", self.ground + self.options.body_clearance, np.inf)

    def _add_leg_clearance(self):
        """The legs' collision spheres (from the URDF) stay clear of each other
        (legs may not cross), and those that are not a foot (a shank) stay off
        the ground."""
        self._rows("legs_apart", LEG_GAP, np.inf)
        ground = self.ground if self.flat else 0.0  # the terrain's rows measure from its profile
        self._rows("above_ground", ground + LEG_GAP, np.inf)
        if not self.flat:
            self._rows("above_ground_mid", LEG_GAP, np.inf)  # measured from the profile

    def _add_contact_forces(self):
        V, loaded = self.vars, self.loaded
        self._bound(V.f[:, :, self.up][loaded], 0.0, self.options.max_force)
        self._bound(V.f[~loaded], 0.0, 0.0)  # no force in swing
        # |f_x| <= mu f_z where a foot may push; elsewhere f = 0 makes the rows
        # constant, and a constant row held at its bound stalls IPOPT
        per_foot = 2 * (self.structure.d - 1)
        self._rows_where("friction", np.repeat(loaded.T, per_foot, axis=1), -np.inf, 0.0)

    def _add_torque_limits(self):
        """Each actuated joint's torque by inverse dynamics at the interval's
        end or middle (see :meth:`Structure._interval_function`), within
        ``effort_fraction`` of its URDF effort limit."""
        frac = self.options.effort_fraction
        self._rows("torque", -frac, frac)

    def _plan_footholds(self) -> dict[str, np.ndarray]:
        """Per foot and knot: the stance foothold's x guess, its segment's
        height and x-range (nan in swing). One segment per stance phase: the one
        under the target (or under the hip at mid-stance), clamped inside it."""
        S, N, nf = self.stance, self.N, self.nf
        offsets = hip_offsets(self)
        margin = self.robot.foot_radius
        out = {k: np.full((nf, N), np.nan) for k in ("x", "z", "x_min", "x_max")}
        whole, travel = self.gait.whole_stride()
        for i in range(nf):
            fx, _ = foot_guess(
                whole[i],
                lambda n, i=i: self.start_x + self.gait.stride * n / (N - 1) + offsets[i][0],
                self.gait.clearance,
                travel,
                periodic=self.gait.periodic,
            )
            fx = fx[:N]
            for run in stance_runs(S[i]):
                want = fx[run].mean()
                if self.targets is not None and np.isfinite(self.targets[i, run]).any():
                    want = float(np.nanmean(self.targets[i, run]))
                region = self._region_near(want)
                lo = region.x_min + margin
                hi = max(region.x_max - margin, lo)
                out["x"][i, run] = min(max(want, lo), hi)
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
        V, eps, fh = self.vars, self.gait.clearance, self.footholds
        S = self.stance
        for i in range(self.nf):
            stand = np.flatnonzero(S[i])
            self._bound(V.r[i, stand, self.up], fh["z"][i, stand], fh["z"][i, stand])
            if not self.flat:
                self._bound(V.r[i, stand, 0], fh["x_min"][i, stand], fh["x_max"][i, stand])
            swing = np.flatnonzero(~S[i])
            self._bound(V.r[i, swing, self.up], self.ground + eps, np.inf)
        # no slip over intervals with the foot down at both ends (along the
        # ground: the height is fixed already)
        both = (S[:, :-1] & S[:, 1:]).T
        rows = self.segment_rows("no_slip").shape[1] // self.nf  # per foot
        self._rows_where("no_slip", np.repeat(both, rows, axis=1), 0.0, 0.0)
        knots = range(self.N)
        if not self.gait.periodic:
            # at rest at knot 0, nothing moves; a foot landing at knot N-2
            # stays put into the last knot, at rest, so q[N-1] - q[N-2] =
            # h v[N-2] / 2 keeps it still already (to first order: asking it
            # twice leaves IPOPT's multipliers unbounded, 3000 iterations)
            knots = [n for n in knots if n not in (0, self.N - 2)]
        self.bound_landings(knots)

    def bound_landings(self, knots) -> None:
        """A foot landing at one of these knots arrives there at rest: the
        ``foot_velocity`` rows of trapezoidal integration (backward Euler has
        none, and this does nothing)."""
        if "foot_velocity" not in self._segments:
            return
        landing = np.zeros_like(self.stance)
        landing[:, list(knots)] = self.touchdowns()[:, list(knots)]
        idx = self._segments["foot_velocity"][np.repeat(landing.T, self.structure.d, axis=1)]
        self.lbg[idx], self.ubg[idx] = 0.0, 0.0
        self.families["stance"].rows.append(idx.ravel())  # the family that asks it

    def touchdowns(self) -> np.ndarray:
        """[feet, N] the first knot of each stance phase (a periodic gait's
        knot 0 follows knot N-2; a task's first knot counts if in stance)."""
        S = self.stance
        before = np.roll(S, 1, axis=1)
        if self.gait.mirrored:  # knot 0 follows knot N-2 of the mirror image
            before[:, 0] = S[self.gait.mirror_pairs(), -2]
        elif self.gait.periodic:
            before[:, 0] = S[:, -2]
        else:
            before[:, 0] = False
        return S & ~before

    def segment_rows(self, segment: str) -> np.ndarray:
        """Indices into g of one row segment (:mod:`footfall.nlp.structure`),
        shaped [columns (knots or intervals), rows of the segment]; an empty
        array if the structure has no such segment."""
        return self._segments.get(segment, np.zeros((0, 0), dtype=int))

    def free_rows(self, segment: str, columns=None) -> None:
        """Leave the rows of one segment (at the given knots or intervals, or
        all) unbounded; a segment the structure lacks is skipped."""
        idx = self.segment_rows(segment)
        if idx.size:
            idx = idx if columns is None else idx[list(columns)]
            self.lbg[idx], self.ubg[idx] = -np.inf, np.inf

    def bound_rows(self, segment: str, columns, lb: float, ub: float) -> None:
        """Bound the rows of one segment at the given knots or intervals to
        [lb, ub]; a segment the structure lacks is skipped."""
        idx = self.segment_rows(segment)
        if idx.size:
            self.lbg[idx[list(columns)]], self.ubg[idx[list(columns)]] = lb, ub

    def set_tracking(self, q: np.ndarray, v: np.ndarray, weight) -> None:
        """Add sum_n sum_j w_j ((q[n, j] - q_ref[n, j])^2 + 0.01 s^2 (v[n, j] -
        v_ref[n, j])^2) to the cost: stay near a reference trajectory q [N, nq],
        v [N, nv] (re-planning near a plan); `weight` is w, one per position
        [1/m^2 or 1/rad^2], or one for all (for a planar robot q and v pair up)."""
        s = self.structure
        L = s.knot_param_layout
        knot = self.p[s.np_cycle :].reshape(self.N, s.np_knot)  # a view into p
        knot[:, L["track_q"]] = np.asarray(q, dtype=float)
        knot[:, L["track_v"]] = np.asarray(v, dtype=float)
        knot[:, L["track_weight"]] = np.broadcast_to(np.asarray(weight, dtype=float), (self.nq,))

    def _rows_where(self, segment: str, mask, lb, ub) -> None:
        """Bound the rows of a per-foot segment where mask [columns, feet] holds."""
        idx = self._segments[segment][np.asarray(mask, dtype=bool)]
        self.lbg[idx] = lb
        self.ubg[idx] = ub
        self._family.rows.append(idx.ravel())

    def _add_terrain_clearance(self):
        """Swing feet at least epsilon, and the body box's lower corners at
        least body_clearance, above the smoothed terrain profile (non-flat
        terrain only; on flat ground the linear bounds say the same)."""
        if self.flat:
            return
        lb = np.concatenate(
            [
                np.where(self.stance.T, -np.inf, self.gait.clearance),
                np.full((self.N, len(self.robot.body_corners())), self.options.body_clearance),
            ],
            axis=1,
        )
        self._rows("terrain", lb, np.inf)

    def _add_touchdown(self):
        """With ``NlpOptions.touchdown_speed``: |r[n] - r[n-1]| <= s h[n-1] per
        axis at each touchdown knot n (swing at n-1, stance at n), the foot's
        backward-Euler velocity; real contact stops a landing foot at once."""
        if self.options.touchdown_speed is None:
            return
        S = self.stance
        land = (~S[:, :-1] & S[:, 1:]).T  # [intervals, feet]
        self._rows_where("touchdown", np.repeat(land, 2 * self.structure.d, axis=1), -np.inf, 0.0)

    def _add_task(self):
        V, N, o = self.vars, self.N, self.options
        x0, x1 = self.start_x, self.start_x + self.gait.stride
        self._bound(V.com[0, 0], x0, x0)
        if self.up == 2:  # a spatial robot starts on the x axis (nothing else fixes its y)
            self._bound(V.com[0, 1], 0.0, 0.0)
        self._bound(V.comdot[0, self.up], 0.0, 0.0)
        self._bound(V.com[N - 1, 0], x1, x1)
        self._bound(V.com[:, self.up], self.ground + o.min_com_height, np.inf)
        self._bound(V.comdot[:, 0], 0.0, np.inf)
        if not self.gait.periodic:  # a task starts and ends at rest
            for n in (0, N - 1):
                self._bound(V.v[n], 0.0, 0.0)
                self._bound(V.comdot[n], 0.0, 0.0)

    def _add_periodicity(self):
        """Knot N-1 repeats knot 0 (but for the base's x). What that fixes at
        the last knot is then bounded at knot 0 only: saying it twice makes the
        active constraints' Jacobian rank deficient, and IPOPT stalls on the
        unbounded multipliers (the 41-knot walk did)."""
        if not self.gait.periodic:
            return
        self._rows("periodicity", 0.0, 0.0)
        V, last = self.vars, self.N - 1
        tied = [V.q[last, k] for k in range(self.nq) if k != self.base_x_index]
        tied += [V.v[last], V.comdot[last], V.com[last, self.up], V.H[last], V.r[:, last, self.up]]
        for idx in tied:
            self.lbx[idx], self.ubx[idx] = -np.inf, np.inf
        for segment in (
            "corners",
            "legs_apart",
            "above_ground",
            "foot_velocity",
            "unit_quaternion",
        ):
            self.free_rows(segment, [last])

    # ------------------------------------------------------------ solution
    def variable_vector(self, values: dict[str, np.ndarray]) -> np.ndarray:
        """A full decision vector from arrays shaped like :class:`Variables`, in SI units."""
        x = np.zeros(self.n)
        for name, arr in values.items():
            idx = getattr(self.vars, name)
            unit = self.scale.get(name, 1.0)
            x[idx.ravel()] = np.asarray(arr, dtype=float).reshape(idx.shape).ravel() / unit
        return x

    def values(self, x: np.ndarray) -> dict[str, np.ndarray]:
        """Split a decision vector into arrays shaped like :class:`Variables`, in SI units."""
        x = np.asarray(x, dtype=float)
        return {
            name: x[getattr(self.vars, name)] * self.scale.get(name, 1.0)
            for name in Variables.__dataclass_fields__
        }

    def violations(self, x: np.ndarray) -> dict[str, float]:
        """Largest bound violation of each constraint family at x (in the
        problem's scaled units: forces in m g, momenta in H_SCALE and m g L)."""
        x = np.asarray(x, dtype=float)
        g = np.asarray(self.structure.g_fun(x, self.p)).ravel()
        over = np.maximum(self.lbg - g, 0) + np.maximum(g - self.ubg, 0)
        out = {}
        for name, fam in self.families.items():
            worst = max((float(np.max(over[r], initial=0.0)) for r in fam.rows), default=0.0)
            for idx, lb, ub in fam.bounds:
                v = x[idx]
                gap = np.maximum(lb - v, 0) + np.maximum(v - ub, 0)
                worst = max(worst, float(np.max(gap, initial=0.0)))
            out[name] = worst
        return out

    def segment_values(self, x: np.ndarray) -> dict[str, np.ndarray]:
        """The rows of g at x, per row segment (see :mod:`footfall.nlp.structure`),
        shaped [knots or intervals, rows of the segment]."""
        g = np.asarray(self.structure.g_fun(np.asarray(x, dtype=float), self.p)).ravel()
        return {key: g[idx] for key, idx in self._segments.items()}

    def max_violation(self, x: np.ndarray) -> float:
        return max(self.violations(x).values())

    def cost(self, x: np.ndarray) -> float:
        return float(self.structure.f_fun(np.asarray(x, dtype=float), self.p))

    @property
    def num_rows(self) -> int:
        """Number of bounded constraint rows (free rows not counted)."""
        return int(np.count_nonzero(np.isfinite(self.lbg) | np.isfinite(self.ubg)))

    # ---------------------------------------------------------------- solve
    def initial_guess(self) -> np.ndarray:
        return initial_guess(self)

    def solve(
        self,
        solver: str = DEFAULT_SOLVER,
        solver_options: dict | None = None,
        guess=None,
        duals=None,
        compiled: bool = False,
    ):
        """Solve the problem: see :func:`footfall.nlp.solve.solve`."""
        from footfall.nlp.solve import solve

        return solve(
            self,
            solver=solver,
            solver_options=solver_options,
            guess=guess,
            duals=duals,
            compiled=compiled,
        )


def _segment_indices(s: Structure) -> dict[str, np.ndarray]:
    """Per row segment: indices into g shaped [columns, rows of the segment]."""
    N = s.spec.N
    K, I = s.knot_rows.size, s.interval_rows.size
    out = {}
    for cols, offset, stride, count in (
        (s.knot_rows, 0, K, N),
        (s.interval_rows, K * N, I, N - 1),
        (s.cycle_rows, K * N + I * (N - 1), 0, 1),
    ):
        for key, (_, sl) in cols.segments.items():
            out[key] = (
                offset + np.arange(count)[:, None] * stride + np.arange(sl.start, sl.stop)[None, :]
            )
    return out
