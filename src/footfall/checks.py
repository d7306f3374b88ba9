"""Independent physics checks of a plan, re-derived with Drake from the plan
file and the shipped URDF alone.

A user can trust a plan because this module does not share code with the
planners: it imports no footfall optimizer module (``nlp``, ``kinematics``,
``miqp``), only the plan data, the robot's URDF (resolved from ``plan.urdf``
inside the footfall package, or from the robot registry) and pydrake. Every
kinematic and momentum quantity is recomputed with a ``MultibodyPlant`` parsed
from the URDF; the body's collision box is read through a ``SceneGraph``.

The discretisation the plan file promises (the contract with the planners):

* knot times ``t[0] = 0``, steps ``h[n] = t[n+1] - t[n] > 0`` [s];
* positions and the COM by the plan's ``integration``
  (:data:`footfall.plan.INTEGRATIONS`), backward Euler by default:
  ``q[n+1] = q[n] + h[n] * qdot(q[n+1], v[n+1])`` and
  ``com[n+1] = com[n] + h[n] * com_velocity[n+1]``; trapezoidal: the mean of
  the two knots' rates instead of the end one's;
* foot force ``F[n]`` acts over interval ``n`` (knots ``n`` to ``n+1``):
  ``m (com_velocity[n+1] - com_velocity[n]) = h[n] (sum_feet F[n] + m g)`` and
  ``H[n+1] - H[n] = h[n] sum_feet (p_foot[n] - c[n]) x F[n]``, with the lever
  arms from ``c[n] = com[n]`` (backward Euler) or from the COM's mean over the
  interval (trapezoidal);
* a foot not in stance at knot ``n`` carries no force over interval ``n``.

Where a quantity is both stored in the plan and computable with Drake (foot
positions, COM, angular momentum) the residual is evaluated with both and the
worse one is reported.

Each check is a :class:`Check`; ``value`` is its worst residual in the check's
own unit (``unit``) and ``knot`` the knot (or interval start) where it occurs.
Informational checks (``com_velocity_kinematic``, ``liftoff_impulse``) are
reported but never make a report fail. :attr:`CheckReport.max_violation` is the
worst *raw* residual over the non-informational checks, each in its own unit
(the same convention as a solver's "max constraint violation");
:attr:`CheckReport.worst_ratio` is the worst residual divided by its tolerance
(below 1 means every check passes).

    >>> report = plan.check()                   # doctest: +SKIP
    >>> report.ok, report.max_violation         # doctest: +SKIP
    (True, 3.1e-07)
    >>> print(report.table())                   # doctest: +SKIP
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from footfall.errors import ParameterError, PlanFileError, UnknownNameError

# Default tolerances, chosen for solver output (SNOPT/SCIP feasibility ~1e-6).
DEFAULT_TOLERANCES: dict[str, float] = {
    "position_tol": 1e-5,  # [m] for lengths, [rad] for angles (kinematics, stance, slip, q)
    "velocity_tol": 1e-5,  # [m/s], [rad/s] (periodicity of v and com_velocity)
    "force_tol": 1e-4,  # [N] friction cone, zero swing force
    "impulse_tol": 1e-4,  # [N s] linear momentum balance per interval
    "angular_momentum_tol": 1e-5,  # [kg m^2/s] = [N m s] stored H and its balance
    "mass_tol": 1e-6,  # [kg] plan mass vs URDF
    "gravity_tol": 1e-6,  # [m/s^2] plan gravity vs Drake's gravity field
    "time_tol": 1e-9,  # [s] t[0] = 0
    "limit_tol": 1e-6,  # [m, rad, m/s, rad/s] joint position / velocity limits
    "torque_tol": 1e-4,  # [N m] joint torques (inverse dynamics) vs the URDF effort limits
    "base_wrench_tol": 0.1,  # [m g] informational: RMS base wrench the knots need from outside
    "body_clearance_tol": 1e-5,  # [m] body box / leg capsule into the terrain or another leg
    "com_velocity_kinematic_tol": 0.15,  # [m/s] informational: O(h) discretisation gap
}
#: samples per interval at which leg_clearance and legs_apart look, the knot included
LEG_SAMPLES = 5


# ============================================================== report types
@dataclass
class Check:
    """One named physics check.

    Attributes:
        name: stable check name (see the module docstring).
        value: worst residual, in ``unit`` (0 when nothing is violated).
        tol: the tolerance it was compared with, in ``unit``.
        ok: True if ``value <= tol`` (always True for a skipped check).
        detail: where and what the worst residual is, in words.
        unit: unit of ``value`` and ``tol``.
        knot: knot index of the worst residual (interval start for checks over
            intervals), or None.
        informational: reported only; never makes the report fail.
        skipped: not applicable to this plan (``detail`` says why).
    """

    name: str
    value: float
    tol: float
    ok: bool
    detail: str = ""
    unit: str = ""
    knot: int | None = None
    informational: bool = False
    skipped: bool = False

    @property
    def status(self) -> str:
        if self.skipped:
            return "skip"
        if self.informational:
            return "info" if self.ok else "WARN"
        return "ok" if self.ok else "FAIL"

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "value": _finite(self.value),
            "tol": _finite(self.tol),
            "ok": bool(self.ok),
            "unit": self.unit,
            "knot": None if self.knot is None else int(self.knot),
            "informational": bool(self.informational),
            "skipped": bool(self.skipped),
            "detail": self.detail,
        }


@dataclass
class CheckReport:
    """All checks of one plan.

    Attributes:
        checks: every check, in a fixed order.
        flight_knots: knots where no foot is in stance and every foot is at
            least ``clearance - position_tol`` above the terrain surface below it
            (a foot over a gap counts as above the ground).
        tolerances: the tolerances used.
    """

    checks: list[Check]
    flight_knots: list[int] = field(default_factory=list)
    tolerances: dict[str, float] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """True if every non-informational check passes."""
        return all(c.ok for c in self.checks if not c.informational)

    @property
    def max_violation(self) -> float:
        """Worst raw residual over the non-informational checks, each in its own unit."""
        vals = [c.value for c in self.checks if not (c.informational or c.skipped)]
        return float(max(vals, default=0.0))

    @property
    def worst_ratio(self) -> float:
        """Worst residual / tolerance over the non-informational checks (< 1: all pass)."""
        ratios = [
            c.value / c.tol if c.tol > 0 else (0.0 if c.value <= 0 else math.inf)
            for c in self.checks
            if not (c.informational or c.skipped)
        ]
        return float(max(ratios, default=0.0))

    def failed(self) -> list[Check]:
        """The non-informational checks that fail."""
        return [c for c in self.checks if not c.ok and not c.informational]

    def warnings(self) -> list[Check]:
        """The informational checks beyond their (loose) tolerance."""
        return [c for c in self.checks if not c.ok and c.informational]

    def __getitem__(self, name: str) -> Check:
        for c in self.checks:
            if c.name == name:
                return c
        raise KeyError(f"no check {name!r}; checks: {[c.name for c in self.checks]}")

    def __contains__(self, name: object) -> bool:
        return any(c.name == name for c in self.checks)

    def table(self) -> str:
        """A readable text table, one line per check, then a verdict line."""
        head = f"{'check':<25}{'worst':>11}{'tol':>11}  {'unit':<13}{'status':<7}detail"
        lines = [head, "-" * len(head)]
        for c in self.checks:
            value = "-" if c.skipped else f"{c.value:.3g}"
            lines.append(
                f"{c.name:<25}{value:>11}{c.tol:>11.3g}  {c.unit:<13}{c.status:<7}{c.detail}"
            )
        bad = self.failed()
        verdict = (
            "all checks pass"
            if not bad
            else f"{len(bad)} check(s) FAIL: {', '.join(c.name for c in bad)}"
        )
        lines.append(
            f"{verdict}; max violation {self.max_violation:.3g}, worst residual/tol "
            f"{self.worst_ratio:.3g}; flight knots {self.flight_knots or 'none'}"
        )
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.table()

    def to_dict(self) -> dict[str, Any]:
        """JSON-able summary, e.g. for a plan's solver report."""
        return {
            "ok": self.ok,
            "max_violation": _finite(self.max_violation),
            "worst_ratio": _finite(self.worst_ratio),
            "failed": [c.name for c in self.failed()],
            "flight_knots": [int(k) for k in self.flight_knots],
            "tolerances": {k: float(v) for k, v in self.tolerances.items()},
            "checks": [c.to_dict() for c in self.checks],
        }


def _finite(x: float) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


# =================================================================== model
@dataclass
class _Model:
    """The robot as Drake parses it from the URDF (shared, read-only)."""

    plant: Any
    scene_graph: Any
    diagram: Any  # the plant and its SceneGraph, for distance queries
    position_names: list[str]
    velocity_names: list[str]
    mass: float
    gravity: np.ndarray
    q_lower: np.ndarray
    q_upper: np.ndarray
    v_lower: np.ndarray
    v_upper: np.ndarray
    effort: np.ndarray  # [nu] URDF effort limits [N m]
    B: np.ndarray  # [nv, nu] actuation matrix
    boxes: list[tuple[Any, np.ndarray]]  # (body, [8, 3] corners in the body frame)
    spheres: dict[str, list[tuple[np.ndarray, float]]]  # body name -> (centre in body, radius)
    # (body, [K, 3] points of a capsule's side-view outline in the body frame)
    capsules: list[tuple[Any, np.ndarray]] = field(default_factory=list)
    # (position, velocity) index of each free body's quaternion and angular velocity
    quaternions: list[tuple[int, int]] = field(default_factory=list)
    # (geometry A, geometry B, name A, name B): collision shapes on different legs
    leg_pairs: list[tuple[Any, Any, str, str]] = field(default_factory=list)


@lru_cache(maxsize=4)
def _load_model(urdf_path: str) -> _Model:
    from pydrake.geometry import Box, Capsule, Sphere
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
    from pydrake.multibody.tree import BodyIndex, QuaternionFloatingJoint
    from pydrake.systems.framework import DiagramBuilder

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    try:
        Parser(plant).AddModels(urdf_path)
    except RuntimeError as e:  # Drake's parser reports bad URDFs this way
        raise PlanFileError(f"cannot parse the plan's URDF {urdf_path}: {e}") from None
    plant.Finalize()
    diagram = builder.Build()
    context = plant.CreateDefaultContext()
    inspector = scene_graph.model_inspector()
    boxes: list[tuple[Any, np.ndarray]] = []
    capsules: list[tuple[Any, np.ndarray]] = []
    spheres: dict[str, list[tuple[np.ndarray, float]]] = {}
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    for i in range(plant.num_bodies()):
        body = plant.get_body(BodyIndex(i))
        for gid in plant.GetCollisionGeometriesForBody(body):
            shape = inspector.GetShape(gid)
            X_BG = inspector.GetPoseInFrame(gid)
            if isinstance(shape, Box):
                corners_G = 0.5 * signs * np.asarray(shape.size())
                corners_B = (X_BG.rotation().matrix() @ corners_G.T).T + X_BG.translation()
                boxes.append((body, corners_B))
            elif isinstance(shape, Sphere):
                spheres.setdefault(body.name(), []).append(
                    (np.asarray(X_BG.translation()), float(shape.radius()))
                )
            elif isinstance(shape, Capsule):
                capsules.append((body, _capsule_outline(X_BG, shape.radius(), shape.length())))
    return _Model(
        plant=plant,
        scene_graph=scene_graph,
        diagram=diagram,
        position_names=list(plant.GetPositionNames(add_model_instance_prefix=False)),
        velocity_names=list(plant.GetVelocityNames(add_model_instance_prefix=False)),
        mass=float(plant.CalcTotalMass(context)),
        gravity=np.asarray(plant.gravity_field().gravity_vector(), dtype=float),
        q_lower=np.asarray(plant.GetPositionLowerLimits()),
        q_upper=np.asarray(plant.GetPositionUpperLimits()),
        v_lower=np.asarray(plant.GetVelocityLowerLimits()),
        v_upper=np.asarray(plant.GetVelocityUpperLimits()),
        effort=np.asarray(plant.GetEffortUpperLimits()),
        B=plant.MakeActuationMatrix(),
        boxes=boxes,
        spheres=spheres,
        capsules=capsules,
        quaternions=[
            (j.position_start(), j.velocity_start())
            for j in (plant.get_joint(i) for i in plant.GetJointIndices())
            if isinstance(j, QuaternionFloatingJoint)
        ],
        leg_pairs=_leg_pairs(plant, inspector),
    )


def _leg_pairs(plant, inspector) -> list[tuple[Any, Any, str, str]]:
    """The pairs of collision geometries on different legs (a leg: the bodies
    below one child of the base body), with their names."""
    from pydrake.multibody.tree import BodyIndex

    world = plant.world_body().index()
    parent = {}
    for j in plant.GetJointIndices():
        joint = plant.get_joint(j)
        if joint.parent_body().index() != world:
            parent[joint.child_body().index()] = joint.parent_body().index()

    def leg(index):  # the base body's child this body hangs from (None: the base)
        below = None
        while index in parent:
            index, below = parent[index], index
        return below

    geometries = []
    for i in range(plant.num_bodies()):
        body = plant.get_body(BodyIndex(i))
        branch = leg(body.index())
        if branch is not None:
            for gid in plant.GetCollisionGeometriesForBody(body):
                geometries.append((branch, gid, f"{body.name()} {inspector.GetName(gid)}"))
    return [
        (a[1], b[1], a[2], b[2])
        for k, a in enumerate(geometries)
        for b in geometries[k + 1 :]
        if a[0] != b[0]
    ]


def _capsule_outline(X_BG, radius: float, length: float, points: int = 32) -> np.ndarray:
    """[2 * points, 3]: points on the side-view (body x-z plane) outline of a
    capsule: the circles of its two end spheres, in the body frame [m]."""
    phi = np.linspace(0.0, 2.0 * np.pi, points, endpoint=False)
    ring = radius * np.column_stack([np.cos(phi), np.zeros_like(phi), np.sin(phi)])
    ends = [X_BG.multiply(np.array([0.0, 0.0, z])) for z in (-0.5 * length, 0.5 * length)]
    return np.vstack([e + ring for e in ends])


def resolve_urdf(plan) -> Path:
    """The URDF a plan refers to: ``plan.urdf`` if it is there, as a path inside
    the footfall package or an absolute path to a ``.urdf`` file (a robot of
    one's own); else the registry robot ``plan.robot``'s URDF."""
    root = Path(str(resources.files("footfall"))).resolve()
    rel = str(plan.urdf or "")
    if rel:
        candidate = (root / rel).resolve()
        inside = candidate.is_relative_to(root)
        own = Path(rel).is_absolute() and candidate.suffix == ".urdf"
        if (inside or own) and candidate.is_file():
            return candidate
    from footfall.robot import get_robot

    try:
        path = get_robot(plan.robot).urdf_path
    except UnknownNameError as e:
        raise PlanFileError(
            f"plan's URDF {rel!r} is not in the footfall package and its robot is unknown ({e})"
        ) from None
    if not path.is_file():
        raise PlanFileError(f"robot {plan.robot!r}: URDF {path} is missing; reinstall footfall")
    return path


# ================================================================= terrain
class _Terrain:
    """Horizontal contact regions; solid ground below each, a gap elsewhere."""

    def __init__(self, terrain: Any):
        if not isinstance(terrain, dict):
            raise PlanFileError(f"terrain must be an object with 'regions', got {terrain!r}")
        regions = terrain.get("regions")
        if regions is None and "height" in terrain:  # older flat-terrain form
            regions = [{"x_min": -math.inf, "x_max": math.inf, "height": terrain["height"]}]
        if not isinstance(regions, list) or not regions:
            raise PlanFileError(
                f"terrain {terrain.get('name', '?')!r} has no contact regions; give "
                "'regions': [{'x_min': .., 'x_max': .., 'height': ..}, ...] in metres"
            )
        try:
            arr = np.array(
                [[float(r["x_min"]), float(r["x_max"]), float(r["height"])] for r in regions]
            )
        except (KeyError, TypeError, ValueError) as e:
            raise PlanFileError(
                f"terrain region malformed ({e!r}); each region needs x_min, x_max, height [m]"
            ) from None
        if np.isnan(arr).any() or np.any(arr[:, 0] > arr[:, 1]):
            raise PlanFileError("terrain regions need x_min <= x_max and no NaN")
        self.x_min, self.x_max, self.height = arr[:, 0], arr[:, 1], arr[:, 2]

    def surface(self, x: np.ndarray) -> np.ndarray:
        """Top surface height at each x [m]; NaN over a gap."""
        x = np.asarray(x, dtype=float)[..., None]
        inside = (x >= self.x_min) & (x <= self.x_max)
        h = np.where(inside, self.height, -np.inf).max(axis=-1)
        return np.where(np.isfinite(h), h, np.nan)

    def gap_distance(self, x: np.ndarray) -> np.ndarray:
        """Horizontal distance from x to the nearest region (0 inside one) [m]."""
        x = np.asarray(x, dtype=float)[..., None]
        d = np.maximum(self.x_min - x, x - self.x_max).clip(min=0.0)
        return d.min(axis=-1)

    def penetration(self, points_xz: np.ndarray) -> float:
        """Deepest penetration [m] of the convex hull of ``points_xz`` (side view)
        into the solid ground; 0 if it does not touch it."""
        hull = _lower_hull(points_xz)
        hx, hz = hull[:, 0], hull[:, 1]
        worst = 0.0
        for a, b, height in zip(self.x_min, self.x_max, self.height, strict=True):
            lo, hi = max(a, hx[0]), min(b, hx[-1])
            if lo > hi:
                continue
            xs = np.concatenate(([lo, hi], hx[(hx > lo) & (hx < hi)]))
            zmin = float(np.interp(xs, hx, hz).min()) if len(hx) > 1 else float(hz[0])
            worst = max(worst, height - zmin)
        return worst


def _lower_hull(points: np.ndarray) -> np.ndarray:
    """Lower convex hull of 2-D points, x increasing (Andrew's monotone chain)."""
    pts = np.asarray(points, dtype=float)
    order = np.lexsort((pts[:, 1], pts[:, 0]))
    pts = pts[order]
    # keep the lowest point of each (numerically) repeated x
    keep = np.ones(len(pts), dtype=bool)
    keep[1:] = np.diff(pts[:, 0]) > 1e-12
    pts = pts[keep]
    hull: list[np.ndarray] = []
    for p in pts:
        while len(hull) >= 2:
            o, a = hull[-2], hull[-1]
            if (a[0] - o[0]) * (p[1] - o[1]) - (a[1] - o[1]) * (p[0] - o[0]) <= 0:
                hull.pop()
            else:
                break
        hull.append(p)
    return np.array(hull)


# ===================================================== per-knot Drake values
@dataclass
class _Data:
    """The plan plus everything Drake recomputes from it, evaluated once."""

    plan: Any
    model: _Model
    terrain: _Terrain
    tol: dict[str, float]
    h: np.ndarray
    state_ok: bool  # the plan's q/v columns are Drake's, in Drake's order
    fk: dict[str, np.ndarray] = field(default_factory=dict)  # foot -> [N, 3] contact
    angle: dict[str, np.ndarray] = field(default_factory=dict)  # rolling foot -> [N] [rad]
    com: np.ndarray | None = None  # [N, 3]
    H: np.ndarray | None = None  # [N, 3] about Drake's COM
    com_vel: np.ndarray | None = None  # [N, 3] J_com(q) v
    qdot: np.ndarray | None = None  # [N, nq] N(q) v
    box_corners: list[list[np.ndarray]] = field(default_factory=list)  # [N][box] -> [8, 3]
    # M(q) v̇ + C - g - sum J' F over each interval, where the plan's
    # integration evaluates it (its end knot, or its middle)
    generalized: np.ndarray | None = None  # [N-1, nv] [N or N m]

    @property
    def n(self) -> int:
        return len(self.plan.t)

    def foot_positions(self, foot) -> list[tuple[str, np.ndarray]]:
        """Both versions of a foot's trajectory: the stored one and Drake's FK."""
        out = [("stored", np.asarray(foot.position))]
        if foot.name in self.fk:
            out.append(("Drake FK", self.fk[foot.name]))
        return out


def _evaluate(plan, model: _Model, terrain: _Terrain, tol: dict[str, float]) -> _Data:
    h = np.diff(np.asarray(plan.t, dtype=float))
    state_ok = (
        list(plan.position_names) == model.position_names
        and list(plan.velocity_names) == model.velocity_names
        and plan.q.shape[1] == len(model.position_names)
        and plan.v.shape[1] == len(model.velocity_names)
    )
    data = _Data(plan=plan, model=model, terrain=terrain, tol=tol, h=h, state_ok=state_ok)
    if not state_ok:
        return data
    plant = model.plant
    context = plant.CreateDefaultContext()
    world = plant.world_frame()
    frames = _foot_frames(plan, plant)
    n = data.n
    com = np.zeros((n, 3))
    H = np.zeros((n, 3))
    com_vel = np.zeros((n, 3))
    qdot = np.zeros((n, plan.q.shape[1]))
    fk = {foot.name: np.zeros((n, 3)) for foot in plan.feet}
    angle = {foot.name: np.zeros(n) for foot in plan.feet if foot.rolling}
    points = [np.asarray(foot.point, dtype=float).reshape(3, 1) for foot in plan.feet]
    for k in range(n):
        plant.SetPositions(context, plan.q[k])
        plant.SetVelocities(context, plan.v[k])
        com[k] = plant.CalcCenterOfMassPositionInWorld(context)
        H[k] = plant.CalcSpatialMomentumInWorldAboutPoint(context, com[k]).rotational()
        com_vel[k] = plant.CalcCenterOfMassTranslationalVelocityInWorld(context)
        qdot[k] = plant.MapVelocityToQDot(context, plan.v[k])
        for foot, frame, p in zip(plan.feet, frames, points, strict=True):
            fk[foot.name][k] = plant.CalcPointsPositions(context, frame, p, world).ravel()
            if foot.rolling:  # it touches `radius` below the sphere's centre
                fk[foot.name][k, 2] -= foot.radius
                R = frame.CalcPoseInWorld(context).rotation().matrix()
                angle[foot.name][k] = np.arctan2(R[2, 0], R[0, 0])  # side view, counter-clockwise
        corners = []
        for body, corners_B in model.boxes:
            X = plant.EvalBodyPoseInWorld(context, body)
            corners.append((X.rotation().matrix() @ corners_B.T).T + X.translation())
        data.box_corners.append(corners)
    data.com, data.H, data.com_vel, data.qdot, data.fk = com, H, com_vel, qdot, fk
    data.angle = angle
    data.generalized = _inverse_dynamics(plan, plant, context, frames, h)
    return data


def _trapezoidal(plan) -> bool:
    return plan.integration == "trapezoidal"


def _rate_over_interval(rate: np.ndarray, plan) -> np.ndarray:
    """[N-1, k] the rate that advances each interval: the end knot's
    (backward Euler) or the mean of both knots' (trapezoidal)."""
    return 0.5 * (rate[1:] + rate[:-1]) if _trapezoidal(plan) else rate[1:]


def _lever_origin(com: np.ndarray, com_velocity: np.ndarray, h: np.ndarray, plan) -> np.ndarray:
    """[N-1, 3] the point about which each interval's contact torques act:
    com[n] (backward Euler), or the COM's mean over the interval under a
    constant force (trapezoidal)."""
    # written here again, not imported: the checker is the planners' independent check
    if not _trapezoidal(plan):
        return com[:-1]
    return com[:-1] + h[:, None] * (com_velocity[:-1] / 3 + com_velocity[1:] / 6)


def _foot_frames(plan, plant) -> list:
    """The plant frame of each of the plan's feet."""
    frames = []
    for foot in plan.feet:
        if not plant.HasFrameNamed(foot.frame):
            known = sorted({plant.get_frame(i).name() for i in _frame_indices(plant)})
            raise PlanFileError(
                f"foot {foot.name!r} is on frame {foot.frame!r}, which the URDF does not "
                f"have; frames: {', '.join(known)}"
            )
        frames.append(plant.GetFrameByName(foot.frame))
    return frames


def _inverse_dynamics(plan, plant, context, frames, h) -> np.ndarray:
    """Per interval n: M(q) a + C(q, v) - g(q) - sum_feet J' F[n] with
    a = (v[n+1] - v[n]) / h[n], at the interval's end knot (q = q[n+1],
    v = v[n+1]; backward Euler) or its middle (the knots' means; trapezoidal),
    the forces acting at the feet's material contact points [N or N m]."""
    from pydrake.multibody.tree import JacobianWrtVariable

    n = len(plan.t)
    out = np.zeros((max(n - 1, 0), plan.v.shape[1]))
    world = plant.world_frame()
    for k in range(1, n):
        if h[k - 1] <= 0:  # the time check reports it; no acceleration to speak of
            continue
        if _trapezoidal(plan):
            plant.SetPositions(context, 0.5 * (plan.q[k] + plan.q[k - 1]))
            plant.SetVelocities(context, 0.5 * (plan.v[k] + plan.v[k - 1]))
        else:
            plant.SetPositions(context, plan.q[k])
            plant.SetVelocities(context, plan.v[k])
        a = (plan.v[k] - plan.v[k - 1]) / h[k - 1]
        f = plant.CalcMassMatrix(context) @ a + plant.CalcBiasTerm(context)
        f -= plant.CalcGravityGeneralizedForces(context)
        for foot, frame in zip(plan.feet, frames, strict=True):
            F = np.asarray(foot.force[k - 1], dtype=float)
            if not F.any():
                continue
            p = np.asarray(foot.point, dtype=float)
            if foot.rolling:  # the sphere's material point that touches now
                R = frame.CalcPoseInWorld(context).rotation().matrix()
                p = p + R.T @ np.array([0.0, 0.0, -foot.radius])
            J = plant.CalcJacobianTranslationalVelocity(
                context, JacobianWrtVariable.kV, frame, p, world, world
            )
            f -= J.T @ F
        out[k - 1] = f
    return out


def joint_torques(plan) -> np.ndarray:
    """The joint torques u [N-1, nu] [N m] the plan needs over each interval, in
    actuator order: the inverse dynamics of :func:`check_joint_torques`.

    Raises:
        PlanFileError: the plan's URDF cannot be found or parsed, or does not
            match the plan's velocities or foot frames.
    """
    model = _load_model(str(resolve_urdf(plan)))
    if list(plan.velocity_names) != model.velocity_names:
        raise PlanFileError(
            f"the plan's velocities {plan.velocity_names} are not its URDF's "
            f"{model.velocity_names}; re-plan with this footfall"
        )
    plant = model.plant
    frames = _foot_frames(plan, plant)
    generalized = _inverse_dynamics(plan, plant, plant.CreateDefaultContext(), frames, plan.h)
    return _actuation(generalized, model.B)


def _actuation(generalized: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Generalized forces [K, nv] -> the actuation u [K, nu] that gives their actuated part."""
    return generalized @ np.linalg.pinv(B).T


def _frame_indices(plant):
    from pydrake.multibody.tree import FrameIndex

    return [FrameIndex(i) for i in range(plant.num_frames())]


# ================================================================= helpers
def _worst(res: np.ndarray) -> tuple[float, int]:
    """(max value, index) of a 1-D residual array; (0, None) if empty."""
    res = np.asarray(res, dtype=float)
    if res.size == 0:
        return 0.0, None  # type: ignore[return-value]
    k = int(np.argmax(res))
    return float(res[k]), k


def _make(name: str, value: float, tol: float, unit: str, detail: str, knot=None, **kw) -> Check:
    ok = kw.pop("ok", None)
    if ok is None:
        ok = bool(value <= tol)
    return Check(name, float(value), float(tol), bool(ok), detail, unit, knot, **kw)


def _skip(name: str, why: str, tol: float = 0.0, unit: str = "", **kw) -> Check:
    return Check(name, 0.0, float(tol), True, f"skipped: {why}", unit, None, skipped=True, **kw)


def _inf(x: np.ndarray, axis: int = -1) -> np.ndarray:
    """Max-norm along an axis."""
    return np.abs(np.asarray(x)).max(axis=axis) if np.size(x) else np.zeros(0)


def _vec(x: np.ndarray) -> str:
    return "(" + ", ".join(f"{c:.4g}" for c in np.asarray(x).ravel()) + ")"


_NEEDS_STATE = "skipped: the plan's position/velocity names do not match the URDF"


# ================================================================== checks
def check_names(d: _Data) -> Check:
    """Plan position/velocity names equal Drake's (no model-instance prefix)."""
    plan, m = d.plan, d.model
    bad = []
    for kind, mine, drake in (
        ("position", list(plan.position_names), m.position_names),
        ("velocity", list(plan.velocity_names), m.velocity_names),
    ):
        if mine != drake:
            wrong = sum(a != b for a, b in zip(mine, drake, strict=False))
            wrong += abs(len(mine) - len(drake))
            bad.append((kind, wrong, mine, drake))
    if not bad:
        return _make(
            "names",
            0,
            0,
            "names",
            f"{len(m.position_names)} q, {len(m.velocity_names)} v as in the URDF",
        )
    value = sum(b[1] for b in bad)
    detail = "; ".join(f"{k} names {mine} but the URDF has {drake}" for k, _, mine, drake in bad)
    return _make("names", value, 0, "names", detail)


def check_time(d: _Data) -> Check:
    """t[0] = 0 and every step h[n] = t[n+1] - t[n] > 0 [s]."""
    t = np.asarray(d.plan.t, dtype=float)
    t0 = abs(float(t[0]))
    if d.h.size:
        k = int(np.argmin(d.h))
        hmin = float(d.h[k])
    else:
        k, hmin = None, math.inf
    value = max(t0, max(0.0, -hmin))
    ok = t0 <= d.tol["time_tol"] and hmin > 0
    if t0 > d.tol["time_tol"]:
        detail, knot = f"t[0] = {t[0]:.6g} s, must be 0", 0
    elif not hmin > 0:
        detail, knot = f"step h[{k}] = t[{k + 1}] - t[{k}] = {hmin:.3g} s is not positive", k
    else:
        detail, knot = (
            (f"{len(t)} knots, h in [{hmin:.4g}, {d.h.max():.4g}] s" if d.h.size else "one knot"),
            None,
        )
    return _make("time", value, d.tol["time_tol"], "s", detail, knot, ok=ok)


def check_mass(d: _Data) -> Check:
    """The plan's total mass equals the URDF's (CalcTotalMass) [kg]."""
    err = abs(float(d.plan.mass) - d.model.mass)
    return _make(
        "mass",
        err,
        d.tol["mass_tol"],
        "kg",
        f"plan {float(d.plan.mass):.6g} kg, URDF {d.model.mass:.6g} kg",
    )


def check_gravity(d: _Data) -> Check:
    """The plan's gravity equals Drake's default gravity field [m/s^2]."""
    g = np.asarray(d.plan.gravity, dtype=float)
    err = float(_inf(g - d.model.gravity))
    return _make(
        "gravity",
        err,
        d.tol["gravity_tol"],
        "m/s^2",
        f"plan {_vec(g)}, Drake {_vec(d.model.gravity)} m/s^2",
    )


def check_foot_points(d: _Data) -> Check:
    """Each point foot's contact point lies on the surface of a collision sphere
    of its body in the URDF (the foot sphere); a rolling foot's point is the
    centre of a collision sphere of its radius [m]."""
    plant = d.model.plant
    worst, where, tested = 0.0, "", 0
    for foot in d.plan.feet:
        if not plant.HasFrameNamed(foot.frame):
            continue
        frame = plant.GetFrameByName(foot.frame)
        X_BF = frame.GetFixedPoseInBodyFrame()
        p_B = X_BF.multiply(np.asarray(foot.point, dtype=float))
        spheres = d.model.spheres.get(frame.body().name(), [])
        if not spheres:
            continue
        tested += 1
        if foot.rolling:
            err = min(float(np.linalg.norm(p_B - c)) + abs(r - foot.radius) for c, r in spheres)
        else:
            err = min(abs(float(np.linalg.norm(p_B - c)) - r) for c, r in spheres)
        if err >= worst:
            worst, where = (
                err,
                (
                    f"{foot.name} point {_vec(foot.point)} in {foot.frame} is {err:.3g} m "
                    + (
                        "off its collision sphere's centre"
                        if foot.rolling
                        else "off its collision sphere's surface"
                    )
                ),
            )
    if not tested:
        return _skip(
            "foot_points", "no foot body has a collision sphere", d.tol["position_tol"], "m"
        )
    if worst <= d.tol["position_tol"]:
        where = f"{tested} foot point(s) on their collision spheres"
    return _make("foot_points", worst, d.tol["position_tol"], "m", where)


def check_foot_kinematics(d: _Data) -> Check:
    """Stored foot positions equal Drake FK of (frame, point) at q[n] [m]."""
    worst, where, knot = 0.0, "stored foot positions match Drake FK", None
    for foot in d.plan.feet:
        err = _inf(np.asarray(foot.position) - d.fk[foot.name])
        value, k = _worst(err)
        if k is not None and value > worst:
            worst, knot = value, k
            where = (
                f"{foot.name} foot at knot {k}: stored {_vec(foot.position[k])}, "
                f"Drake {_vec(d.fk[foot.name][k])} m"
            )
    return _make("foot_kinematics", worst, d.tol["position_tol"], "m", where, knot)


def check_stance_on_ground(d: _Data) -> Check:
    """In stance, a foot is on a contact region (not over a gap) and its z equals
    that region's height [m]."""
    terrain = d.terrain
    worst, where, knot, count = 0.0, "", None, 0
    for foot in d.plan.feet:
        idx = np.flatnonzero(foot.in_stance)
        count += idx.size
        for source, pos in d.foot_positions(foot):
            if not idx.size:
                continue
            x, z = pos[idx, 0], pos[idx, 2]
            surf = terrain.surface(x)
            gap = np.isnan(surf)
            res = np.where(gap, terrain.gap_distance(x), np.abs(z - np.nan_to_num(surf)))
            value, j = _worst(res)
            if value > worst:
                worst, knot = value, int(idx[j])
                if gap[j]:
                    where = (
                        f"{foot.name} foot ({source}) at knot {knot} is in stance over a "
                        f"gap at x = {x[j]:.4g} m, {value:.3g} m from the nearest region"
                    )
                else:
                    where = (
                        f"{foot.name} foot ({source}) at knot {knot}: z = {z[j]:.4g} m, "
                        f"ground {surf[j]:.4g} m"
                    )
    if not count:
        return _skip("stance_on_ground", "no foot is in stance", d.tol["position_tol"], "m")
    if knot is None:
        where = f"{count} stance knots on the ground"
    return _make("stance_on_ground", worst, d.tol["position_tol"], "m", where, knot)


def check_no_slip(d: _Data) -> Check:
    """A foot in stance at knots n-1 and n does not slip between them: a point
    foot stays put; a rolling foot's contact moves only as its sphere rolls,
    x + r theta constant, theta its side-view angle [m]."""
    worst, where, knot, count = 0.0, "", None, 0
    for foot in d.plan.feet:
        s = np.asarray(foot.in_stance, dtype=bool)
        idx = np.flatnonzero(s[1:] & s[:-1]) + 1
        count += idx.size
        if not idx.size:
            continue
        for source, pos in d.foot_positions(foot):
            step = pos[idx] - pos[idx - 1]
            if foot.rolling and foot.name in d.angle:
                step[:, 0] += foot.radius * (d.angle[foot.name][idx] - d.angle[foot.name][idx - 1])
            value, j = _worst(_inf(step))
            if value > worst:
                worst, knot = value, int(idx[j])
                where = (
                    f"{foot.name} foot ({source}) moved {value:.3g} m between stance "
                    f"knots {knot - 1} and {knot}"
                )
    if not count:
        return _skip(
            "no_slip", "no foot stays in stance over two knots", d.tol["position_tol"], "m"
        )
    if knot is None:
        where = f"{count} stance-to-stance steps without slip"
    return _make("no_slip", worst, d.tol["position_tol"], "m", where, knot)


def check_swing_clearance(d: _Data) -> Check:
    """A swing foot is at least ``plan.clearance`` above the region surface below
    it; over a gap there is no surface and no requirement [m]."""
    eps = float(d.plan.clearance)
    worst, where, knot, count, over_gap = 0.0, "", None, 0, 0
    for foot in d.plan.feet:
        idx = np.flatnonzero(~np.asarray(foot.in_stance, dtype=bool))
        if not idx.size:
            continue
        for source, pos in d.foot_positions(foot):
            x, z = pos[idx, 0], pos[idx, 2]
            surf = d.terrain.surface(x)
            gap = np.isnan(surf)
            if source == "stored":
                count += int((~gap).sum())
                over_gap += int(gap.sum())
            res = np.where(gap, 0.0, np.clip(np.nan_to_num(surf) + eps - z, 0.0, None))
            value, j = _worst(res)
            if value > worst:
                worst, knot = value, int(idx[j])
                inside = " (inside the ground)" if z[j] < surf[j] else ""
                where = (
                    f"{foot.name} foot ({source}) swinging at knot {knot}: z = "
                    f"{z[j]:.4g} m, needs >= ground {surf[j]:.4g} + {eps:.4g} m{inside}"
                )
    if not count and not over_gap:
        return _skip("swing_clearance", "no swing knots", d.tol["position_tol"], "m")
    if knot is None:
        where = f"{count} swing knots clear by >= {eps:.3g} m" + (
            f", {over_gap} over a gap (no surface)" if over_gap else ""
        )
    return _make("swing_clearance", worst, d.tol["position_tol"], "m", where, knot)


def check_friction_cone(d: _Data) -> Check:
    """Over interval n: F_z >= 0 and |(F_x, F_y)| <= mu F_z (the Coulomb cone)
    for a foot in stance at knot n; zero force for a foot not in stance at
    knot n [N]."""
    mu = float(d.plan.friction)
    worst, where, knot = 0.0, "", None
    intervals = d.n - 1
    for foot in d.plan.feet:
        F = np.asarray(foot.force, dtype=float)[:intervals]
        if not F.size:
            continue
        s = np.asarray(foot.in_stance, dtype=bool)[:intervals]
        cone = np.stack(
            [
                -F[:, 2],
                np.hypot(F[:, 0], F[:, 1]) - mu * F[:, 2],
                np.zeros(len(F)),
            ],
            axis=1,
        ).max(axis=1)
        res = np.where(s, cone, _inf(F))
        value, k = _worst(res)
        if value > worst:
            worst, knot = value, k
            if s[k]:
                where = (
                    f"{foot.name} foot over interval {k} (knots {k}-{k + 1}): force "
                    f"{_vec(F[k])} N outside the cone mu = {mu:.3g}"
                )
            else:
                where = (
                    f"{foot.name} foot over interval {k} (knots {k}-{k + 1}) is not in "
                    f"stance at knot {k} but pushes {_vec(F[k])} N"
                )
    if knot is None:
        where = f"all forces inside the friction cone (mu = {mu:.3g}), none in swing"
    return _make("friction_cone", worst, d.tol["force_tol"], "N", where, knot)


def check_liftoff_impulse(d: _Data) -> Check:
    """Informational: the impulse F[n] h[n] a foot delivers over the interval in
    which it lifts off (stance at knot n, swing at knot n+1) [N s].

    Eq. (8) gates the force by the stance flag at the interval's start, so the
    planner may let the ground push on a foot that rises during the interval.
    Rigid contact cannot do that (contact complementarity: no force on a foot
    that leaves the ground), so such a plan is not exactly realizable; the
    simulation has to make up that impulse some other way. A plan made with
    ``NlpOptions(force_gating="both")`` has none."""
    worst, where, knot = 0.0, "", None
    intervals = d.n - 1
    h = np.diff(np.asarray(d.plan.t, dtype=float))
    count = 0
    for foot in d.plan.feet:
        F = np.asarray(foot.force, dtype=float)[:intervals]
        s = np.asarray(foot.in_stance, dtype=bool)
        lift = np.flatnonzero(s[:intervals] & ~s[1 : intervals + 1])
        count += len(lift)
        if not lift.size:
            continue
        impulse = np.linalg.norm(F[lift], axis=1) * h[lift]
        value, j = _worst(impulse)
        if value > worst:
            worst, knot = value, int(lift[j])
            z = np.asarray(foot.position, dtype=float)[:, 2]
            where = (
                f"{foot.name} foot pushes {value:.3g} N s ({_vec(F[knot])} N) over interval "
                f"{knot} while it rises {1000 * (z[knot + 1] - z[knot]):.1f} mm; rigid "
                "contact cannot push a foot that leaves the ground"
            )
    if not count:
        return _skip(
            "liftoff_impulse", "no lift-off", d.tol["impulse_tol"], "N s", informational=True
        )
    if knot is None:
        where = f"no force over any of the {count} lift-off intervals"
    return _make(
        "liftoff_impulse", worst, d.tol["impulse_tol"], "N s", where, knot, informational=True
    )


def check_com(d: _Data) -> Check:
    """Stored COM equals Drake's CalcCenterOfMassPositionInWorld [m]."""
    value, k = _worst(_inf(np.asarray(d.plan.com) - d.com))
    detail = (
        f"worst at knot {k}: stored {_vec(d.plan.com[k])}, Drake {_vec(d.com[k])} m"
        if k is not None
        else ""
    )
    return _make("com", value, d.tol["position_tol"], "m", detail, k)


def check_angular_momentum(d: _Data) -> Check:
    """Stored angular momentum about the COM equals Drake's
    CalcSpatialMomentumInWorldAboutPoint(com).rotational() at (q, v) [kg m^2/s]."""
    value, k = _worst(_inf(np.asarray(d.plan.angular_momentum) - d.H))
    detail = (
        f"worst at knot {k}: stored {_vec(d.plan.angular_momentum[k])}, Drake "
        f"{_vec(d.H[k])} kg m^2/s"
        if k is not None
        else ""
    )
    return _make("angular_momentum", value, d.tol["angular_momentum_tol"], "kg m^2/s", detail, k)


def check_position_integration(d: _Data) -> Check:
    """q[n+1] - q[n] = h[n] qdot(q[n+1], v[n+1]) (backward Euler), or h[n]
    times the mean of both knots' qdot (trapezoidal) [m or rad]; a free body's
    quaternion turns by the rotation h[n] w of that angular velocity, as
    quat[n+1] (x) conj(quat[n]) parallel to (1, h w / 2) (its rows: the
    vector part minus h w / 2 times the scalar part), and stays of unit
    length [-]."""
    q = np.asarray(d.plan.q)
    if d.n < 2:
        return _skip("position_integration", "one knot", d.tol["position_tol"], "m, rad")
    rate = _rate_over_interval(d.qdot, d.plan)
    res = q[1:] - q[:-1] - d.h[:, None] * rate
    v = _rate_over_interval(np.asarray(d.plan.v), d.plan)
    for a, b in d.model.quaternions:
        w0, u0 = q[:-1, a], q[:-1, a + 1 : a + 4]
        w1, u1 = q[1:, a], q[1:, a + 1 : a + 4]
        vec = w0[:, None] * u1 - w1[:, None] * u0 - np.cross(u1, u0)
        scalar = w1 * w0 + np.sum(u1 * u0, axis=1)
        # and both knots' quaternions are unit ones
        res[:, a] = np.maximum(
            np.abs(np.linalg.norm(q[1:, a : a + 4], axis=1) - 1.0),
            np.abs(np.linalg.norm(q[:-1, a : a + 4], axis=1) - 1.0),
        )
        res[:, a + 1 : a + 4] = vec - 0.5 * (d.h * scalar)[:, None] * v[:, b : b + 3]
    value, k = _worst(_inf(res))
    j = int(np.argmax(np.abs(res[k])))
    detail = (
        f"interval {k} (knots {k}-{k + 1}), {d.plan.position_names[j]}: "
        f"q[{k + 1}] - q[{k}] = {q[k + 1, j] - q[k, j]:.4g}, "
        f"h qdot = {d.h[k] * rate[k, j]:.4g} ({d.plan.integration})"
    )
    return _make("position_integration", value, d.tol["position_tol"], "m, rad", detail, k)


def check_com_integration(d: _Data) -> Check:
    """com[n+1] = com[n] + h[n] com_velocity[n+1] (backward Euler), or h[n]
    times the mean of both knots' com_velocity (trapezoidal), with the stored
    and with Drake's COM [m]."""
    if d.n < 2:
        return _skip("com_integration", "one knot", d.tol["position_tol"], "m")
    rate = _rate_over_interval(np.asarray(d.plan.com_velocity), d.plan)
    worst, where, knot = -1.0, "", None
    for source, com in (("stored", np.asarray(d.plan.com)), ("Drake", d.com)):
        value, k = _worst(_inf(com[1:] - com[:-1] - d.h[:, None] * rate))
        if value > worst:
            worst, knot = value, k
            where = (
                f"interval {k} (knots {k}-{k + 1}), {source} COM: "
                f"com[{k + 1}] - com[{k}] = {_vec(com[k + 1] - com[k])}, "
                f"h com_velocity = {_vec(d.h[k] * rate[k])} m ({d.plan.integration})"
            )
    return _make("com_integration", worst, d.tol["position_tol"], "m", where, knot)


def _total_force(d: _Data) -> np.ndarray:
    total = np.zeros((d.n - 1, 3))
    for foot in d.plan.feet:
        total += np.asarray(foot.force, dtype=float)[: d.n - 1]
    return total


def check_linear_momentum(d: _Data) -> Check:
    """m (com_velocity[n+1] - com_velocity[n]) = h[n] (sum F[n] + m g), with the
    URDF mass and Drake's gravity [N s]."""
    if d.n < 2:
        return _skip("linear_momentum", "one knot", d.tol["impulse_tol"], "N s")
    m, g = d.model.mass, d.model.gravity
    cv = np.asarray(d.plan.com_velocity)
    lhs = m * (cv[1:] - cv[:-1])
    rhs = d.h[:, None] * (_total_force(d) + m * g)
    value, k = _worst(_inf(lhs - rhs))
    detail = (
        f"interval {k} (knots {k}-{k + 1}): m dv = {_vec(lhs[k])}, h (F + m g) = {_vec(rhs[k])} N s"
    )
    return _make("linear_momentum", value, d.tol["impulse_tol"], "N s", detail, k)


def check_angular_momentum_balance(d: _Data) -> Check:
    """H[n+1] - H[n] = h[n] sum_feet (p_foot[n] - c[n]) x F[n], c[n] as the
    plan's integration says (:func:`_lever_origin`): with the stored H, COM and
    foot positions, and with Drake's [N m s]."""
    if d.n < 2:
        return _skip("angular_momentum_balance", "one knot", d.tol["angular_momentum_tol"], "N m s")
    worst, where, knot = -1.0, "", None
    sources = [
        (
            "stored",
            np.asarray(d.plan.angular_momentum),
            np.asarray(d.plan.com),
            [np.asarray(f.position) for f in d.plan.feet],
        ),
        ("Drake", d.H, d.com, [d.fk[f.name] for f in d.plan.feet]),
    ]
    # the plan's com_velocity in both: it is the integrated one, which J_com v
    # equals only to O(h^2) under the trapezoid
    cv = np.asarray(d.plan.com_velocity)
    for source, H, com, feet_p in sources:
        torque = np.zeros((d.n - 1, 3))
        origin = _lever_origin(com, cv, d.h, d.plan)
        for foot, p in zip(d.plan.feet, feet_p, strict=True):
            F = np.asarray(foot.force, dtype=float)[: d.n - 1]
            torque += np.cross(p[:-1] - origin, F)
        dH = H[1:] - H[:-1]
        value, k = _worst(_inf(dH - d.h[:, None] * torque))
        if value > worst:
            worst, knot = value, k
            where = (
                f"interval {k} (knots {k}-{k + 1}), {source}: H[{k + 1}] - H[{k}] = "
                f"{_vec(dH[k])}, h torque = {_vec(d.h[k] * torque[k])} N m s"
            )
    return _make(
        "angular_momentum_balance", worst, d.tol["angular_momentum_tol"], "N m s", where, knot
    )


def check_com_velocity_kinematic(d: _Data) -> Check:
    """Informational: stored com_velocity vs Drake's J_com(q) v. Backward Euler makes
    them differ by O(h) (trapezoidal integration by O(h^2)), so the tolerance is
    loose [m/s]."""
    value, k = _worst(_inf(np.asarray(d.plan.com_velocity) - d.com_vel))
    detail = (
        f"worst at knot {k}: stored {_vec(d.plan.com_velocity[k])}, J_com v "
        f"{_vec(d.com_vel[k])} m/s (differs by O(h) under backward Euler, O(h^2) trapezoidal)"
    )
    return _make(
        "com_velocity_kinematic",
        value,
        d.tol["com_velocity_kinematic_tol"],
        "m/s",
        detail,
        k,
        informational=True,
    )


def check_periodicity(d: _Data) -> Check:
    """For a periodic plan: q[N-1] = q[0] except base_x, which advances by the COM
    travel; v, com_velocity, angular momentum and stance equal at the first and
    last knot; for a mirrored plan, knot N-1 equals knot 0 reflected left to
    right (:meth:`footfall.robot.Robot.mirror`). One tolerance for all
    (``position_tol`` for q, ``velocity_tol`` for v and com_velocity,
    ``angular_momentum_tol`` for H); a stance mismatch counts as a residual of 1."""
    plan = d.plan
    if not plan.periodic:
        return _skip("periodicity", "plan is not periodic")
    q, v = np.asarray(plan.q), np.asarray(plan.v)
    names = list(plan.position_names)
    # a mirrored plan's knot N-1 is knot 0 reflected left to right (y -> -y):
    # every foot as its mirror foot, momentum a pseudovector
    Mq, Mv, pairs = np.eye(len(names)), np.eye(v.shape[1]), list(range(len(plan.feet)))
    S = np.eye(3)
    if plan.mirrored:
        Mq, Mv, pairs = plan.mirror_maps()
        S = np.diag([1.0, -1.0, 1.0])
    items: list[tuple[float, float, str]] = []  # (residual, tol, description)
    dq = q[-1] - Mq @ q[0]
    x_idx = plan.base_x_index
    for j, name in enumerate(names):
        if j == x_idx:
            for source, com in (("stored", np.asarray(plan.com)), ("Drake", d.com)):
                travel = float(com[-1, 0] - com[0, 0])
                items.append(
                    (
                        abs(dq[j] - travel),
                        d.tol["position_tol"],
                        f"base_x advances {dq[j]:.6g} m but the {source} COM {travel:.6g} m",
                    )
                )
        else:
            items.append(
                (abs(dq[j]), d.tol["position_tol"], f"{name}: q[N-1] - q[0] = {dq[j]:.4g}")
            )
    dv = v[-1] - Mv @ v[0]
    for j, name in enumerate(plan.velocity_names):
        items.append((abs(dv[j]), d.tol["velocity_tol"], f"{name}: v[N-1] - v[0] = {dv[j]:.4g}"))
    dcv = np.asarray(plan.com_velocity[-1]) - S @ np.asarray(plan.com_velocity[0])
    items.append(
        (
            float(_inf(dcv)),
            d.tol["velocity_tol"],
            f"com_velocity[N-1] - com_velocity[0] = {_vec(dcv)} m/s",
        )
    )
    dH = np.asarray(plan.angular_momentum[-1]) - np.linalg.det(S) * S @ np.asarray(
        plan.angular_momentum[0]
    )
    items.append(
        (float(_inf(dH)), d.tol["angular_momentum_tol"], f"H[N-1] - H[0] = {_vec(dH)} kg m^2/s")
    )
    for foot, pair in zip(plan.feet, pairs, strict=True):
        if bool(plan.feet[pair].in_stance[0]) != bool(foot.in_stance[-1]):
            items.append((1.0, 0.0, f"{foot.name} foot stance differs at knots 0 and N-1"))
    ratio = [r / t if t > 0 else (math.inf if r > 0 else 0.0) for r, t, _ in items]
    j = int(np.argmax(ratio))
    value, tol, _ = items[j]
    bad = [desc for (r, t, desc) in items if r > t]
    if bad:
        detail = "; ".join(bad[:3]) + (f"; +{len(bad) - 3} more" if len(bad) > 3 else "")
        return _make(
            "periodicity", value, tol, "mixed", f"knot {d.n - 1} vs 0: {detail}", d.n - 1, ok=False
        )
    shift = float(dq[x_idx]) if x_idx is not None else 0.0
    return _make(
        "periodicity",
        value,
        tol,
        "mixed",
        f"knot {d.n - 1} repeats knot 0{' mirrored' if plan.mirrored else ''} shifted "
        f"{shift:.4g} m along x",
        ok=True,
    )


def check_joint_limits(d: _Data) -> Check:
    """q and v within the URDF's position and velocity limits [m, rad, m/s, rad/s]."""
    m, plan = d.model, d.plan
    worst, where, knot = 0.0, "", None
    for kind, x, lo, hi, names in (
        ("position", np.asarray(plan.q), m.q_lower, m.q_upper, plan.position_names),
        ("velocity", np.asarray(plan.v), m.v_lower, m.v_upper, plan.velocity_names),
    ):
        res = np.maximum(x - hi, lo - x).clip(min=0.0)
        value, k = _worst(res.max(axis=1))
        if value > worst:
            j = int(np.argmax(res[k]))
            worst, knot = value, k
            where = (
                f"knot {k}: {names[j]} = {x[k, j]:.4g} outside its {kind} limits "
                f"[{lo[j]:.4g}, {hi[j]:.4g}]"
            )
    if knot is None:
        where = "all q and v within the URDF limits"
    return _make("joint_limits", worst, d.tol["limit_tol"], "m, rad, /s", where, knot)


def check_joint_torques(d: _Data) -> Check:
    """The joint torques the plan needs, by inverse dynamics over each interval
    (:func:`_inverse_dynamics`) with the planned contact forces, stay within
    the URDF effort limits [N m]."""
    B, effort = d.model.B, d.model.effort
    if d.generalized is None or not d.generalized.size or not B.size:
        return _skip("joint_torques", "no interval or no actuator", d.tol["torque_tol"], "N m")
    u = _actuation(d.generalized, B)  # [N-1, nu]
    excess = (np.abs(u) - effort).clip(min=0.0)
    value, k = _worst(excess.max(axis=1))
    j = int(np.argmax(np.abs(u[k]) / effort))
    names = [d.plan.velocity_names[i] for i in np.flatnonzero(np.abs(B).sum(axis=1) > 0)]
    share = np.abs(u).max(axis=0) / effort
    peak = int(np.argmax(share))
    detail = (
        f"interval {k}: {names[j]} needs {u[k, j]:+.4g} N m, beyond its {effort[j]:g} N m"
        if value > d.tol["torque_tol"]
        else f"peak {np.abs(u[:, peak]).max():.3g} N m at {names[peak]} "
        f"({100 * share[peak]:.0f}% of {effort[peak]:g} N m)"
    )
    knot = k if value > d.tol["torque_tol"] else None
    return _make("joint_torques", value, d.tol["torque_tol"], "N m", detail, knot)


def check_base_wrench(d: _Data) -> Check:
    """Informational: the wrench on the unactuated base that the plan's knots
    need from outside (inverse dynamics with the planned contact forces over
    each interval, :func:`_inverse_dynamics`), RMS over the intervals [m g]. The centroidal
    dynamics holds exactly over each interval, the full dynamics at the knots
    only up to the discretisation."""
    B = d.model.B
    if d.generalized is None or not d.generalized.size:
        return _skip(
            "base_wrench", "no interval", d.tol["base_wrench_tol"], "m g", informational=True
        )
    base = d.generalized[:, np.abs(B).sum(axis=1) == 0]
    mg = d.model.mass * float(np.linalg.norm(d.model.gravity))
    rms = float(np.sqrt(np.mean(np.sum(base**2, axis=1)))) / mg
    k = int(np.argmax(np.linalg.norm(base, axis=1)))
    detail = f"RMS {rms * mg:.3g} (max {np.linalg.norm(base[k]):.3g} at interval {k}) N or N m"
    return _make("base_wrench", rms, d.tol["base_wrench_tol"], "m g", detail, informational=True)


def check_body_clearance(d: _Data) -> Check:
    """The body collision boxes (from the URDF) do not penetrate the terrain:
    their side-view outline stays above every contact region it overlaps [m]."""
    if not d.model.boxes:
        return _skip(
            "body_clearance", "the URDF has no collision box", d.tol["body_clearance_tol"], "m"
        )
    worst, where, knot = 0.0, "", None
    for k, corners in enumerate(d.box_corners):
        for (body, _), c in zip(d.model.boxes, corners, strict=True):
            pen = d.terrain.penetration(c[:, [0, 2]])
            if pen > worst:
                worst, knot = pen, k
                where = (
                    f"knot {k}: {body.name()} box {pen:.3g} m inside the ground "
                    f"(lowest corner z = {c[:, 2].min():.4g} m)"
                )
    if knot is None:
        low = min(float(c[:, 2].min()) for cs in d.box_corners for c in cs)
        where = f"{len(d.model.boxes)} box(es) above ground; lowest corner z = {low:.4g} m"
    return _make("body_clearance", worst, d.tol["body_clearance_tol"], "m", where, knot)


def _leg_samples(d: _Data):
    """The plan at the knots and at LEG_SAMPLES points of each interval, where
    backward Euler moves q linearly: (knot k, fraction s of interval k, time
    [s], q) for each."""
    q = np.asarray(d.plan.q, dtype=float)
    t = np.asarray(d.plan.t, dtype=float)
    for k in range(d.n):
        for s in np.linspace(0.0, 1.0, LEG_SAMPLES, endpoint=False) if k < d.n - 1 else [0.0]:
            if s == 0.0:
                yield k, s, t[k], q[k]
            else:
                yield k, s, (1.0 - s) * t[k] + s * t[k + 1], (1.0 - s) * q[k] + s * q[k + 1]


def _sample_name(k: int, s: float) -> str:
    return f"{'knot' if s == 0.0 else 'after knot'} {k}"


def check_leg_clearance(d: _Data) -> Check:
    """The legs' collision capsules (from the URDF: shanks) stay out of the
    terrain along the plan: at the knots and at LEG_SAMPLES points of each
    interval, where backward Euler moves q linearly [m]."""
    tol = d.tol["body_clearance_tol"]
    if not d.model.capsules:
        return _skip("leg_clearance", "the URDF has no capsule", tol, "m")
    plant = d.model.plant
    context = plant.CreateDefaultContext()
    worst, where, knot = 0.0, "", None
    for k, s, at, qs in _leg_samples(d):
        plant.SetPositions(context, qs)
        for body, outline in d.model.capsules:
            X = plant.EvalBodyPoseInWorld(context, body)
            points = (X.rotation().matrix() @ outline.T).T + X.translation()
            pen = d.terrain.penetration(points[:, [0, 2]])
            if pen > worst:
                worst, knot = pen, k
                where = (
                    f"{body.name()} {1000 * pen:.3g} mm inside the ground at t = {at:.3f} s "
                    f"({_sample_name(k, s)})"
                )
    if knot is None:
        where = f"{len(d.model.capsules)} leg capsule(s) above the ground at every sample"
    return _make("leg_clearance", worst, tol, "m", where, knot)


def check_legs_apart(d: _Data) -> Check:
    """No two legs' collision shapes (from the URDF: shanks, feet) overlap
    along the plan: their signed distance (Drake's proximity queries) at the
    knots and at LEG_SAMPLES points of each interval, where backward Euler
    moves q linearly, is not negative [m]."""
    tol = d.tol["body_clearance_tol"]
    model = d.model
    if not model.leg_pairs:
        return _skip("legs_apart", "no two legs carry collision shapes", tol, "m")
    context = model.diagram.CreateDefaultContext()
    plant_context = model.plant.GetMyMutableContextFromRoot(context)
    sg_context = model.scene_graph.GetMyContextFromRoot(context)
    nearest, where, knot = np.inf, "", None
    for k, s, at, qs in _leg_samples(d):
        model.plant.SetPositions(plant_context, qs)
        query = model.scene_graph.get_query_output_port().Eval(sg_context)
        for a, b, name_a, name_b in model.leg_pairs:
            distance = query.ComputeSignedDistancePairClosestPoints(a, b).distance
            if distance < nearest:
                nearest, knot = distance, k
                where = (
                    f"{name_a} and {name_b} {1000 * distance:.3g} mm apart at t = {at:.3f} s "
                    f"({_sample_name(k, s)})"
                )
    return _make("legs_apart", max(0.0, -nearest), tol, "m", where, knot)


# name -> (function, tolerance key, unit, needs Drake state)
_CHECKS: dict[str, tuple[Callable[[_Data], Check], str, str, bool]] = {
    "names": (check_names, "", "names", False),
    "time": (check_time, "time_tol", "s", False),
    "mass": (check_mass, "mass_tol", "kg", False),
    "gravity": (check_gravity, "gravity_tol", "m/s^2", False),
    "foot_points": (check_foot_points, "position_tol", "m", False),
    "foot_kinematics": (check_foot_kinematics, "position_tol", "m", True),
    "stance_on_ground": (check_stance_on_ground, "position_tol", "m", True),
    "no_slip": (check_no_slip, "position_tol", "m", True),
    "swing_clearance": (check_swing_clearance, "position_tol", "m", True),
    "friction_cone": (check_friction_cone, "force_tol", "N", False),
    "com": (check_com, "position_tol", "m", True),
    "angular_momentum": (check_angular_momentum, "angular_momentum_tol", "kg m^2/s", True),
    "position_integration": (check_position_integration, "position_tol", "m, rad", True),
    "com_integration": (check_com_integration, "position_tol", "m", True),
    "linear_momentum": (check_linear_momentum, "impulse_tol", "N s", False),
    "angular_momentum_balance": (
        check_angular_momentum_balance,
        "angular_momentum_tol",
        "N m s",
        True,
    ),
    "com_velocity_kinematic": (
        check_com_velocity_kinematic,
        "com_velocity_kinematic_tol",
        "m/s",
        True,
    ),
    "liftoff_impulse": (check_liftoff_impulse, "impulse_tol", "N s", False),
    "periodicity": (check_periodicity, "position_tol", "mixed", True),
    "joint_limits": (check_joint_limits, "limit_tol", "m, rad, /s", True),
    "joint_torques": (check_joint_torques, "torque_tol", "N m", True),
    "base_wrench": (check_base_wrench, "base_wrench_tol", "m g", True),
    "body_clearance": (check_body_clearance, "body_clearance_tol", "m", True),
    "leg_clearance": (check_leg_clearance, "body_clearance_tol", "m", True),
    "legs_apart": (check_legs_apart, "body_clearance_tol", "m", True),
}


INFORMATIONAL = frozenset({"com_velocity_kinematic", "liftoff_impulse", "base_wrench"})


def _flight_knots(d: _Data) -> list[int]:
    if not d.state_ok:
        return []
    threshold = float(d.plan.clearance) - d.tol["position_tol"]
    airborne = np.ones(d.n, dtype=bool)
    for foot in d.plan.feet:
        airborne &= ~np.asarray(foot.in_stance, dtype=bool)
        for _, pos in d.foot_positions(foot):
            surf = d.terrain.surface(pos[:, 0])
            airborne &= np.isnan(surf) | (pos[:, 2] - np.nan_to_num(surf) >= threshold)
    return [int(k) for k in np.flatnonzero(airborne)]


def _tolerances(overrides: dict[str, Any]) -> dict[str, float]:
    unknown = sorted(set(overrides) - set(DEFAULT_TOLERANCES))
    if unknown:
        raise ParameterError(
            f"unknown tolerance(s) {', '.join(unknown)}; known: {', '.join(DEFAULT_TOLERANCES)}"
        )
    tol = dict(DEFAULT_TOLERANCES)
    for key, value in overrides.items():
        try:
            value = float(value)
        except (TypeError, ValueError):
            raise ParameterError(f"tolerance {key} must be a number, got {value!r}") from None
        if not value >= 0 or not math.isfinite(value):
            raise ParameterError(f"tolerance {key} must be finite and >= 0, got {value}")
        tol[key] = value
    return tol


def check_plan(plan, **tolerances: float) -> CheckReport:
    """Re-derive a plan's physics with Drake from the plan and its URDF alone.

    Args:
        plan: a :class:`footfall.plan.Plan`.
        **tolerances: overrides of :data:`DEFAULT_TOLERANCES`, e.g.
            ``position_tol=1e-4`` [m], ``force_tol=1e-3`` [N],
            ``impulse_tol`` [N s], ``angular_momentum_tol`` [kg m^2/s].

    Returns:
        A :class:`CheckReport`; ``report.ok`` is True if every
        non-informational check passes.

    Raises:
        ParameterError: an unknown or negative tolerance.
        PlanFileError: the plan's URDF cannot be found or parsed, a foot frame is
            not in the URDF, or the terrain is malformed.
    """
    tol = _tolerances(tolerances)
    model = _load_model(str(resolve_urdf(plan)))
    terrain = _Terrain(plan.terrain.to_dict())  # read in the plan file's form, as the rest
    d = _evaluate(plan, model, terrain, tol)
    checks = []
    for name, (fn, tol_key, unit, needs_state) in _CHECKS.items():
        if needs_state and not d.state_ok:
            checks.append(
                Check(
                    name,
                    0.0,
                    tol.get(tol_key, 0.0),
                    True,
                    _NEEDS_STATE,
                    unit,
                    skipped=True,
                    informational=name in INFORMATIONAL,
                )
            )
        else:
            checks.append(fn(d))
    return CheckReport(checks=checks, flight_knots=_flight_knots(d), tolerances=tol)


__all__ = ["Check", "CheckReport", "DEFAULT_TOLERANCES", "check_plan", "resolve_urdf"]
