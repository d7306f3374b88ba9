"""The plan: what a planner returns, what is saved, what everything downstream reads.

A plan file is self-describing JSON. An independent program can check its
physics with nothing but the file and the shipped URDF. Layout (version 1)::

    format            "footfall-plan"
    version           1
    method            "nlp" | "miqp"
    robot             registry name, e.g. "planar_littledog"
    urdf              URDF path inside the footfall package
    position_names    Drake GetPositionNames(add_model_instance_prefix=False)
    velocity_names    Drake GetVelocityNames(add_model_instance_prefix=False)
    t                 [N] knot times [s], t[0] = 0
    q, v              [N][nq], [N][nv] generalized positions / velocities
    feet              list of {name, frame, point [3] (in frame) [m],
                               radius [m], rolling (bool; optional, default
                               a point foot: 0, false),
                               in_stance [N] bool,
                               position [N][3] world, where the foot touches [m],
                               force [N-1][3] world, over interval n [N]}
                      A point foot touches at `point`; a rolling foot is the
                      sphere of `radius` centred at `point`, touching `radius`
                      below its centre, and rolls without slipping.
    com               [N][3] centre of mass, world [m]
    com_velocity      [N][3] [m/s]
    angular_momentum  [N][3] about the COM, world axes [kg m^2/s]
    mass              total mass [kg]
    gravity           [3] [m/s^2]
    friction          Coulomb coefficient mu used by the planner
    clearance         swing-foot clearance epsilon [m]
    periodic          true if knot N-1 is knot 0 of the next cycle,
                      shifted forward by `stride` along x
    terrain           {"name": str, "regions": [{"x_min", "x_max", "height"} ...]}:
                      the ground the plan was made for, as horizontal contact
                      segments [m]; the ground is solid below each segment and
                      absent (a gap) where no segment is
    gait              the gait settings (name, speed, stride, knots, schedule)
    robot_spec        the robot as footfall knows it (footfall.robot.Robot.to_dict:
                      URDF, body, base joint, feet, body box, nominal pose), so
                      that a plan of a robot of one's own can be reloaded
    solver            the solver report (status, success, iterations, times, cost, violation)
    integration       how the knots are read over an interval (optional, default
                      "backward_euler"); see INTEGRATIONS

All vectors are 3D in the world frame, even for the planar robot.
"""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from footfall.errors import PlanFileError
from footfall.terrain import Region, Terrain, TerrainError

FORMAT = "footfall-plan"
VERSION = 1
#: How a plan's knots are read over interval n (knots n, n+1), with its force
#: F[n] constant over it:
#: "backward_euler" (the paper's eq. (6)): q[n+1] = q[n] + h qdot[n+1],
#: com[n+1] = com[n] + h com_velocity[n+1], the torques at knot n+1, the
#: angular momentum's lever arms from com[n];
#: "trapezoidal": the velocity linear over the interval, so q[n+1] = q[n] +
#: h (qdot[n] + qdot[n+1]) / 2 and the same for the COM (exact under a constant
#: force), the torques at the interval's middle ((q[n] + q[n+1]) / 2, (v[n] +
#: v[n+1]) / 2), lever arms from the COM's mean over the interval,
#: com[n] + h (com_velocity[n] / 3 + com_velocity[n+1] / 6).
INTEGRATIONS = ("backward_euler", "trapezoidal")


def lever_origin(integration: str, com0, comdot0, comdot1, h):
    """The point about which an interval's contact torques act [m], as
    :data:`INTEGRATIONS` says: com0 (backward Euler) or the COM's mean over
    the interval, com0 + h (comdot0 / 3 + comdot1 / 6) (trapezoidal). Takes an
    interval's values [m, m/s, s], numpy arrays of intervals (h shaped to
    broadcast) or CasADi expressions."""
    if integration == "trapezoidal":
        return com0 + h * (comdot0 / 3 + comdot1 / 6)
    return com0


#: The ground of a plan that names none: flat at z = 0 over x in [-100, 100] m.
FLAT_TERRAIN = Terrain("flat", (Region(-100.0, 100.0, 0.0),))


@dataclass
class FootTrajectory:
    """One foot's part of a plan: schedule, positions and forces.

    Attributes:
        name, frame: the foot and the body frame it is fixed in.
        point: [3] in `frame` [m]: the contact point of a point foot, the
            sphere's centre of a rolling one.
        in_stance: [N] bool.
        position: [N, 3] world [m]: where the foot touches (a rolling foot:
            `radius` below its centre).
        force: [N-1, 3] world [N], constant over interval n.
        radius: the foot sphere's radius [m] (0: a point foot).
        rolling: the sphere rolls on the ground (else `point` is pinned).
    """

    name: str
    frame: str
    point: np.ndarray
    in_stance: np.ndarray
    position: np.ndarray
    force: np.ndarray
    radius: float = 0.0
    rolling: bool = False


@dataclass
class Plan:
    """A motion plan at the knots, plus everything needed to check it.

    ``terrain`` is a :class:`~footfall.terrain.Terrain` (given in the plan
    file's dict form, it is read into one); the other fields are as in the
    file (see the module docstring).
    """

    robot: str
    urdf: str
    position_names: list[str]
    velocity_names: list[str]
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    feet: list[FootTrajectory]
    com: np.ndarray
    com_velocity: np.ndarray
    angular_momentum: np.ndarray
    mass: float
    gravity: np.ndarray
    friction: float
    clearance: float
    periodic: bool
    method: str = "nlp"
    terrain: Terrain = FLAT_TERRAIN
    gait: dict[str, Any] = field(default_factory=dict)
    solver: dict[str, Any] = field(default_factory=dict)
    extra: dict[str, Any] = field(default_factory=dict)
    robot_spec: dict[str, Any] = field(default_factory=dict)
    integration: str = "backward_euler"

    def __post_init__(self):
        if self.integration not in INTEGRATIONS:
            raise PlanFileError(
                f"unknown integration {self.integration!r}; a plan's knots are read by one "
                f"of {', '.join(INTEGRATIONS)}"
            )
        if not isinstance(self.terrain, Terrain):
            self.terrain = Terrain.from_dict(self.terrain, source="plan terrain")

    @classmethod
    def for_robot(cls, robot, **fields) -> Plan:
        """A plan for a :class:`footfall.robot.Robot`: its name, URDF, Drake
        position and velocity names and the standard gravity are filled in;
        ``fields`` are the rest of the plan's fields."""
        from footfall.robot import GRAVITY

        return cls(
            robot=robot.name,
            urdf=robot.to_dict()["urdf"],
            robot_spec=robot.to_dict(),
            position_names=fields.pop("position_names", robot.position_names),
            velocity_names=fields.pop("velocity_names", robot.velocity_names),
            gravity=fields.pop("gravity", GRAVITY.copy()),
            **fields,
        )

    # ----------------------------------------------------------------- shape
    @property
    def knots(self) -> int:
        return len(self.t)

    @property
    def h(self) -> np.ndarray:
        """Time steps between knots [s], length N-1."""
        return np.diff(self.t)

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    @property
    def stride(self) -> float:
        """Forward travel of the COM over the plan [m]."""
        return float(self.com[-1, 0] - self.com[0, 0])

    def robot_model(self):
        """The plan's :class:`footfall.robot.Robot`: the registered one of its
        name, unless the plan describes another (a robot of one's own, or a
        variant), which is then rebuilt from the plan's ``robot_spec``."""
        from footfall.robot import ROBOTS, Robot

        known = ROBOTS.get(self.robot)
        if known is not None and (not self.robot_spec or known.to_dict() == self.robot_spec):
            return known
        if self.robot_spec:
            return Robot.from_dict(self.robot_spec, source=f"plan of robot {self.robot!r}")
        raise PlanFileError(
            f"the plan's robot {self.robot!r} is not registered, and the plan carries no "
            "robot description (made by an older footfall); register the robot first"
        )

    def foot(self, name: str) -> FootTrajectory:
        for f in self.feet:
            if f.name == name:
                return f
        raise KeyError(f"no foot {name!r} in this plan; feet: {[f.name for f in self.feet]}")

    def position(self, name: str) -> np.ndarray:
        """The trajectory of one generalized position, by Drake name."""
        return self.q[:, self.position_names.index(name)]

    def velocity(self, name: str) -> np.ndarray:
        return self.v[:, self.velocity_names.index(name)]

    @property
    def mirrored(self) -> bool:
        """True if knot N-1 is knot 0 mirrored left to right and one stride on
        (half the stride of a laterally symmetric gait, e.g. a trot)."""
        return bool(self.gait.get("mirrored", False))

    @property
    def base_x_index(self) -> int | None:
        """Where the base's world x is in q (Drake names it after the base
        joint: ``base_x``, a free body's ``body_x``), or None."""
        name = f"{self.robot_spec.get('base_joint', 'base')}_x"
        return self.position_names.index(name) if name in self.position_names else None

    def mirror_maps(self) -> tuple[np.ndarray, np.ndarray, list[int]]:
        """The plan's robot mirrored left to right (:meth:`footfall.robot.Robot.mirror`)
        in the plan's own terms: Mq and Mv on its q and v columns, and per foot
        of ``feet`` the index of its mirror foot there. A plan whose columns or
        feet are not its robot's raises PlanFileError."""
        from footfall.robot import mirror_indices

        robot = self.robot_model()
        if self.position_names != robot.position_names or (
            self.velocity_names != robot.velocity_names
        ):
            raise PlanFileError(
                f"the plan's positions and velocities are not those of robot {robot.name!r} "
                "in Drake's order; re-plan it with this footfall to mirror it"
            )
        Mq, Mv, _ = robot.mirror()
        pairs, missing = mirror_indices(f.name for f in self.feet)
        if missing:
            raise PlanFileError(f"the plan's feet {missing} have no mirror feet in the plan")
        return Mq, Mv, pairs

    def whole_stride(self) -> Plan:
        """The plan of one whole repeat: this plan, or a mirrored plan followed
        by its mirror image one stride on (2N - 1 knots, twice the stride; every
        foot takes its mirror foot's part, y -> -y, angular momentum as a
        pseudovector), periodic without mirroring."""
        if not self.mirrored:
            return self
        from dataclasses import replace

        Mq, Mv, pairs = self.mirror_maps()
        S = np.diag([1.0, -1.0, 1.0])
        shift = np.array([self.stride, 0.0, 0.0])
        ix = self.base_x_index

        def joined(first, second):
            return np.concatenate([first, second], axis=0)

        q2 = self.q[1:] @ Mq.T
        if ix is not None:
            q2[:, ix] += self.stride
        feet = []
        for foot, j in zip(self.feet, pairs, strict=True):
            other = self.feet[j]  # this foot does in the second half what `other` did
            feet.append(
                replace(
                    foot,
                    in_stance=joined(foot.in_stance, other.in_stance[1:]),
                    position=joined(foot.position, other.position[1:] @ S + shift),
                    force=joined(foot.force, other.force @ S),
                )
            )
        gait = {k: v for k, v in self.gait.items() if k not in ("mirrored", "schedule")}
        gait.update(knots=2 * self.knots - 1, stride=2 * self.stride, period=2 * self.duration)
        return replace(
            self,
            t=joined(self.t, self.t[1:] + self.duration),
            q=joined(self.q, q2),
            v=joined(self.v, self.v[1:] @ Mv.T),
            feet=feet,
            com=joined(self.com, self.com[1:] @ S + shift),
            com_velocity=joined(self.com_velocity, self.com_velocity[1:] @ S),
            angular_momentum=joined(self.angular_momentum, -self.angular_momentum[1:] @ S),
            gait=gait,
        )

    @property
    def succeeded(self) -> bool:
        return bool(self.solver.get("success", False))

    # ---------------------------------------------------------------- checks
    def check(self, **tolerances):
        """Physics checks recomputed with Drake from this plan alone.

        Returns a :class:`footfall.checks.CheckReport`.
        """
        from footfall.checks import check_plan

        return check_plan(self, **tolerances)

    def max_violation(self) -> float:
        """Worst residual over all physics checks (in each check's own unit)."""
        return self.check().max_violation

    # -------------------------------------------------------------------- io
    def to_dict(self) -> dict[str, Any]:
        def arr(x):
            return np.asarray(x).tolist()

        return {
            "format": FORMAT,
            "version": VERSION,
            "method": self.method,
            "robot": self.robot,
            "urdf": self.urdf,
            "position_names": list(self.position_names),
            "velocity_names": list(self.velocity_names),
            "t": arr(self.t),
            "q": arr(self.q),
            "v": arr(self.v),
            "feet": [
                {
                    "name": f.name,
                    "frame": f.frame,
                    "point": arr(f.point),
                    "radius": float(f.radius),
                    "rolling": bool(f.rolling),
                    "in_stance": [bool(s) for s in f.in_stance],
                    "position": arr(f.position),
                    "force": arr(f.force),
                }
                for f in self.feet
            ],
            "com": arr(self.com),
            "com_velocity": arr(self.com_velocity),
            "angular_momentum": arr(self.angular_momentum),
            "mass": float(self.mass),
            "gravity": arr(self.gravity),
            "friction": float(self.friction),
            "clearance": float(self.clearance),
            "periodic": bool(self.periodic),
            "terrain": self.terrain.to_dict(),
            "gait": _jsonable(self.gait),
            "solver": _jsonable(self.solver),
            "extra": _jsonable(self.extra),
            "robot_spec": _jsonable(self.robot_spec),
            "integration": self.integration,
        }

    @classmethod
    def from_dict(cls, data: Any, source: str = "plan") -> Plan:
        if not isinstance(data, dict):
            raise PlanFileError(f"{source}: a plan is a JSON object, got {type(data).__name__}")
        if data.get("format") != FORMAT:
            raise PlanFileError(
                f"{source}: not a footfall plan (format is {data.get('format')!r}, "
                f"expected {FORMAT!r}); make one with `footfall plan`"
            )
        if data.get("version") != VERSION:
            raise PlanFileError(
                f"{source}: plan version {data.get('version')!r} is not supported "
                f"(this footfall reads version {VERSION}); re-plan to get a current file"
            )
        try:
            t = _array(data, "t", 1)
            n = len(t)
            q = _array(data, "q", 2, rows=n)
            v = _array(data, "v", 2, rows=n)
            pos_names = [str(s) for s in data["position_names"]]
            vel_names = [str(s) for s in data["velocity_names"]]
            if q.shape[1] != len(pos_names) or v.shape[1] != len(vel_names):
                raise PlanFileError(
                    f"{source}: q has {q.shape[1]} columns for {len(pos_names)} position names"
                    f" and v {v.shape[1]} for {len(vel_names)} velocity names"
                )
            feet = []
            for k, fd in enumerate(data["feet"]):
                feet.append(
                    FootTrajectory(
                        name=str(fd["name"]),
                        frame=str(fd["frame"]),
                        point=_array(fd, "point", 1, rows=3, where=f"feet[{k}]"),
                        in_stance=_stance(fd, f"feet[{k}]"),
                        position=_array(fd, "position", 2, rows=n, cols=3, where=f"feet[{k}]"),
                        force=_array(fd, "force", 2, rows=n - 1, cols=3, where=f"feet[{k}]"),
                        radius=float(fd.get("radius", 0.0)),
                        rolling=bool(fd.get("rolling", False)),
                    )
                )
                if feet[-1].in_stance.shape != (n,):
                    raise PlanFileError(f"{source}: feet[{k}].in_stance must have {n} entries")
                if not (np.isfinite(feet[-1].radius) and feet[-1].radius >= 0):
                    raise PlanFileError(f"{source}: feet[{k}].radius must be >= 0 m")
            plan = cls(
                robot=str(data["robot"]),
                urdf=str(data["urdf"]),
                position_names=pos_names,
                velocity_names=vel_names,
                t=t,
                q=q,
                v=v,
                feet=feet,
                com=_array(data, "com", 2, rows=n, cols=3),
                com_velocity=_array(data, "com_velocity", 2, rows=n, cols=3),
                angular_momentum=_array(data, "angular_momentum", 2, rows=n, cols=3),
                mass=_scalar(data, "mass", positive=True),
                gravity=_array(data, "gravity", 1, rows=3),
                friction=_scalar(data, "friction", positive=True),
                clearance=_scalar(data, "clearance"),
                periodic=_flag(data, "periodic"),
                method=str(data.get("method", "nlp")),
                terrain=Terrain.from_dict(
                    data.get("terrain", FLAT_TERRAIN.to_dict()), source=f"{source}: terrain"
                ),
                gait=dict(data.get("gait", {})),
                solver=dict(data.get("solver", {})),
                extra=dict(data.get("extra", {})),
                robot_spec=dict(data.get("robot_spec") or {}),
                integration=str(data.get("integration", "backward_euler")),
            )
        except PlanFileError:
            raise
        except TerrainError as e:
            raise PlanFileError(str(e)) from None
        except KeyError as e:
            raise PlanFileError(f"{source}: missing field {e.args[0]!r}") from None
        except (TypeError, ValueError) as e:
            raise PlanFileError(f"{source}: malformed plan ({e})") from None
        if not plan.robot.strip():
            raise PlanFileError(f"{source}: the plan names no robot")
        if not isinstance(plan.gait.get("mirrored", False), bool):
            raise PlanFileError(
                f"{source}: gait.mirrored must be true or false, got {plan.gait['mirrored']!r}"
            )
        spec_name = plan.robot_spec.get("name") if plan.robot_spec else plan.robot
        if spec_name != plan.robot:
            raise PlanFileError(
                f"{source}: the plan's robot {plan.robot!r} is not the robot it describes "
                f"({spec_name!r}); the file was edited or is corrupt"
            )
        return plan

    def save(self, path: str | os.PathLike) -> Path:
        """Write the plan as JSON, atomically (no half-written file on error)."""
        path = Path(path)
        write_atomic(path, json.dumps(self.to_dict(), indent=1) + "\n")
        return path

    @classmethod
    def load(cls, path: str | os.PathLike) -> Plan:
        """Read a plan file; any problem raises :class:`PlanFileError`."""
        path = Path(path)
        try:
            text = path.read_text()
        except FileNotFoundError:
            raise PlanFileError(f"{path}: no such plan file") from None
        except (OSError, UnicodeDecodeError) as e:
            raise PlanFileError(f"{path}: cannot read plan file ({e})") from None
        try:
            data = json.loads(text)
        except json.JSONDecodeError as e:
            raise PlanFileError(
                f"{path}: not valid JSON ({e}); the file may be truncated"
            ) from None
        return cls.from_dict(data, source=str(path))

    def summary(self) -> str:
        """A few human-readable lines."""
        s = self.solver
        lines = [
            f"{self.method} plan for {self.robot}: gait {self.gait.get('name', '?')}, "
            f"{self.knots} knots, {self.duration:.3f} s, stride {self.stride:.3f} m, "
            f"mean speed {self.stride / max(self.duration, 1e-12):.3f} m/s",
        ]
        if s:
            lines.append(
                f"solver {s.get('solver', '?')}: {s.get('status', '?')} "
                f"(success={s.get('success')}), {s.get('iterations', '?')} iterations, "
                f"build {s.get('build_time', float('nan')):.3f} s, "
                f"solve {s.get('solve_time', float('nan')):.3f} s, "
                f"cost {s.get('cost', float('nan')):.4g}, "
                f"max constraint violation {s.get('max_violation', float('nan')):.2e}"
            )
        for f in self.feet:
            lines.append(f"  {f.name:>6}: " + "".join("#" if x else "." for x in f.in_stance))
        return "\n".join(lines)


def json_safe(x: Any) -> Any:
    """A copy of nested dicts/lists with NaN and inf floats replaced by None
    (JSON has no NaN)."""
    if isinstance(x, dict):
        return {k: json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [json_safe(v) for v in x]
    if isinstance(x, float) and not np.isfinite(x):
        return None
    return x


def write_json(path: str | os.PathLike, data: Any, indent: int | None = 1) -> Path:
    """Write ``data`` as JSON (NaN/inf as null), atomically (see write_atomic)."""
    path = Path(path)
    write_atomic(path, json.dumps(json_safe(_jsonable(data)), indent=indent) + "\n")
    return path


def write_atomic(path: Path, text: str | bytes) -> None:
    """Write a file via a temporary sibling and rename, so a crash or an
    exception never leaves a half-written file behind."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    mode = "wb" if isinstance(text, bytes) else "w"
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, mode) as fh:
            fh.write(text)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the usual mode
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _scalar(d: dict, key: str, positive: bool = False) -> float:
    """A finite number, positive or >= 0 (mass [kg], friction, clearance [m])."""
    from numbers import Real

    value = d[key]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, Real) or not np.isfinite(value):
        raise PlanFileError(f"field {key!r} must be a finite number, got {value!r}")
    if value < 0 or (positive and value == 0):
        raise PlanFileError(f"field {key!r} must be {'> 0' if positive else '>= 0'}, got {value}")
    return float(value)


def _flag(d: dict, key: str) -> bool:
    if not isinstance(d[key], (bool, np.bool_)):
        raise PlanFileError(f"field {key!r} must be true or false, got {d[key]!r}")
    return bool(d[key])


def _stance(fd: dict, where: str) -> np.ndarray:
    """A foot's in_stance: true/false (or 1/0) per knot."""
    a = np.asarray(fd["in_stance"])
    if a.dtype != bool and not (a.dtype.kind in "iu" and np.isin(a, (0, 1)).all()):
        raise PlanFileError(f"field '{where}.in_stance' must be a list of true/false per knot")
    return a.astype(bool)


def _array(d: dict, key: str, ndim: int, rows=None, cols=None, where: str = "") -> np.ndarray:
    name = f"{where}.{key}" if where else key
    try:
        a = np.asarray(d[key], dtype=float)
    except KeyError:
        raise
    except (TypeError, ValueError):
        raise PlanFileError(f"field {name!r} is not a numeric array") from None
    if (
        a.ndim != ndim
        or (rows is not None and a.shape[0] != rows)
        or (cols is not None and a.shape[1] != cols)
    ):
        want = "x".join(str(s) for s in (rows, cols)[:ndim] if s is not None) or f"{ndim}-D"
        raise PlanFileError(f"field {name!r} has shape {a.shape}, expected {want}")
    if not np.all(np.isfinite(a)):
        raise PlanFileError(f"field {name!r} contains NaN or infinity")
    return a


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, (np.bool_,)):
        return bool(x)
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.floating):
        return float(x)
    if hasattr(x, "__dataclass_fields__"):
        return _jsonable(asdict(x))
    return x
