"""The planar centroidal model the mixed-integer planner uses, read from Drake.

Side view: x forward, z up, angles counter-clockwise (positive pitch = nose
up). The robot is a rigid body of mass m and inertia I about its centre of
mass (both from the URDF at the standing pose), with massless legs hinged at
the hips: each leg a chain of joints about the body's y axis (:class:`Leg`),
whatever their number. Drake's angular momentum about world y is ``-H`` of
the counter-clockwise H used here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from footfall.errors import ParameterError
from footfall.robot import GRAVITY, Robot, get_robot

MAX_WORKSPACE_SAMPLES = 2_000_000  # joint configurations Leg.workspace samples at most


@dataclass(frozen=True)
class Leg:
    """A planar leg: joints about the body's y axis, hip first, read from Drake.

    Angles are the joints' own (Drake's sign); positions are in the body frame
    (x, z) relative to the hip [m].

    Attributes:
        joints: the joints' names, hip first.
        lower, upper: joint limits [rad] (:meth:`footfall.robot.Robot.bend_limits`).
        nominal: joint angles of the standing pose [rad].
        origins: each joint's axis at all-zero angles [m] (the first is 0).
        signs: +1 where a joint turns about +y, -1 about -y.
        tip: the foot's planned point at all-zero angles [m].
        radius: foot sphere radius [m]; rolling: the planned point is the
            sphere's centre (the contact is `radius` below it).
    """

    joints: tuple[str, ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    nominal: tuple[float, ...]
    origins: tuple[tuple[float, float], ...]
    signs: tuple[float, ...]
    tip: tuple[float, float]
    radius: float
    rolling: bool

    @property
    def dof(self) -> int:
        return len(self.joints)

    def angles_for(self, u, pitch: float = 0.0, start=None, iterations: int = 50) -> np.ndarray:
        """Joint angles [rad] within the limits that put the contact point at
        `u` (contact - hip, world x, z [m]) on a body pitched by `pitch`, or
        as near it as the leg goes: damped Gauss-Newton with a backtracking
        line search, from `start` and from the standing angles (which keep the
        knee bent the standing pose's way); the nearer result wins."""
        u = np.asarray(u, dtype=float)
        if self.dof == 1:
            return self._hip_angle(u, pitch)
        lo, hi = np.asarray(self.lower), np.asarray(self.upper)
        starts = [np.asarray(self.nominal, dtype=float)]
        if start is not None:
            starts.insert(0, np.asarray(start, dtype=float))
        best, best_miss = None, np.inf
        for a in starts:
            a = np.clip(a, lo, hi)
            miss = float(np.sum((self.contact(a, pitch) - u) ** 2))
            for _ in range(iterations):
                if miss < 1e-24:
                    break
                r = self.contact(a, pitch) - u
                J = self.jacobian(a, pitch)
                g = J.T @ r
                # stationary within the limits: the nearest the leg gets to an unreachable u
                g[((a <= lo) & (g > 0)) | ((a >= hi) & (g < 0))] = 0.0
                if np.linalg.norm(g) < 1e-13:
                    break
                step = np.linalg.solve(J.T @ J + 1e-9 * np.eye(self.dof), -J.T @ r)
                trial, trial_miss = a, miss
                for _ in range(30):  # halve the step until the miss shrinks
                    trial = np.clip(a + step, lo, hi)
                    if np.array_equal(trial, a):
                        break  # the limits stop it
                    trial_miss = float(np.sum((self.contact(trial, pitch) - u) ** 2))
                    if trial_miss < miss:
                        break
                    step = 0.5 * step
                if not trial_miss < miss:
                    break
                a, miss = trial, trial_miss
            if miss < best_miss:
                best, best_miss = a, miss
            if best_miss < 1e-20:
                break
        return best

    def _hip_angle(self, u: np.ndarray, pitch: float) -> np.ndarray:
        """A one-joint leg's angle [rad] that points it at u (the nearest
        point of its circle), clipped to the limits: the closed form of
        :meth:`angles_for`."""
        if self.rolling:
            u = u + [0.0, self.radius]
        w = _turn(u, pitch) - np.asarray(self.origins[0])  # back into the body frame
        t = np.asarray(self.tip, dtype=float) - np.asarray(self.origins[0])
        turn = math.atan2(t[1], t[0]) - math.atan2(w[1], w[0])  # _turn(t, turn) points along w
        a = self.signs[0] * turn
        lo, hi = self.lower[0], self.upper[0]
        mid = 0.5 * (lo + hi)
        a = mid + (a - mid + math.pi) % (2 * math.pi) - math.pi  # the turn nearest the range
        return np.array([min(max(a, lo), hi)])

    def contact(self, angles, pitch=0.0) -> np.ndarray:
        """Contact point - hip [..., 2] (x, z) [m] for joint angles [..., dof]
        [rad], in the world for a body pitched by `pitch` [rad] (nose up
        positive; 0: the body frame)."""
        angles = np.atleast_1d(np.asarray(angles, dtype=float))
        p = np.broadcast_to(np.asarray(self.tip, dtype=float), angles.shape[:-1] + (2,))
        for k in range(self.dof - 1, -1, -1):  # rotate everything beyond joint k about it
            o = np.asarray(self.origins[k])
            p = o + _turn(p - o, self.signs[k] * angles[..., k])
        p = _turn(p, np.full(p.shape[:-1], -pitch, dtype=float))  # nose up turns about -y
        if self.rolling:
            p = p - [0.0, self.radius]  # the contact is below the centre, in the world
        return p

    def jacobian(self, angles, pitch=0.0, step=1e-7) -> np.ndarray:
        """d contact / d angles [2, dof] (central differences)."""
        angles = np.asarray(angles, dtype=float)
        cols = []
        for k in range(self.dof):
            e = np.zeros(self.dof)
            e[k] = step
            ahead, behind = self.contact(angles + e, pitch), self.contact(angles - e, pitch)
            cols.append((ahead - behind) / (2 * step))
        return np.array(cols).T

    def workspace(self, cell: float = 0.002) -> np.ndarray:
        """Contact points - hip [K, 2] (body frame) over the joint limits
        (:meth:`footfall.robot.Robot.bend_limits`: a knee bends one way), no
        two neighbours farther apart than about cell/2 [m]."""
        reach = float(np.hypot(*self.tip)) + 1e-9
        most = int(MAX_WORKSPACE_SAMPLES ** (1.0 / self.dof))  # per joint: a long leg is coarser
        axes = []
        for lo, hi in zip(self.lower, self.upper):
            count = int(np.ceil((hi - lo) * reach / (0.5 * cell))) + 1
            axes.append(np.linspace(lo, hi, min(max(count, 2), most)))
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, self.dof)
        return self.contact(grid)


@dataclass(frozen=True)
class CentroidalModel:
    """Mass properties and leg geometry at the standing pose.

    Attributes:
        robot: registry name.
        mass: total mass m [kg].
        inertia: rotational inertia about the COM, about the pitch axis [kg m^2].
        com_in_body: COM in the body frame (x, z) at the standing pose [m].
        feet: foot names, front first as in the robot.
        hips: hip position (x, z) in the body frame per foot [m].
        legs: each foot's leg.
        standing_height: COM height above the feet's contact points at the
            standing pose [m].
        gravity: magnitude g [m/s^2].
    """

    robot: str
    mass: float
    inertia: float
    com_in_body: tuple[float, float]
    feet: tuple[str, ...]
    hips: dict[str, tuple[float, float]]
    legs: dict[str, Leg]
    standing_height: float
    gravity: float

    @property
    def weight(self) -> float:
        """m g [N]."""
        return self.mass * self.gravity

    def hip_from_com(self, foot: str) -> np.ndarray:
        """Hip relative to the COM in the body frame, d = hip - com [m]."""
        return np.asarray(self.hips[foot]) - np.asarray(self.com_in_body)

    @classmethod
    def from_robot(cls, robot: str | Robot = "planar_littledog") -> CentroidalModel:
        """Read the model from the robot's URDF through Drake (cached per robot)."""
        robot = get_robot(robot)
        key = (robot.name, str(robot.urdf_path), repr(robot.feet), repr(robot.nominal))
        if key not in _CACHE:
            _CACHE[key] = _build(robot)
        return _CACHE[key]


_CACHE: dict[tuple, CentroidalModel] = {}


def rot(theta: float) -> np.ndarray:
    """Counter-clockwise rotation in the side view (x, z) by theta [rad]."""
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])


def _turn(p: np.ndarray, theta) -> np.ndarray:
    """Rotate (x, z) vectors by theta about +y, as Drake does [rad]."""
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([c * p[..., 0] + s * p[..., 1], -s * p[..., 0] + c * p[..., 1]], axis=-1)


def _axis_sign(joint, context) -> float:
    """+1 if `joint` turns about the world's +y in `context`, -1 about -y."""
    R = joint.frame_on_child().CalcPoseInWorld(context).rotation().matrix()
    return float(np.sign((R @ np.asarray(joint.revolute_axis()))[1]))


def _build(robot: Robot) -> CentroidalModel:
    from pydrake.multibody.tree import RevoluteJoint

    plant = robot.make_plant()
    ctx = plant.CreateDefaultContext()
    q_home = robot.nominal_q()
    q_lower, q_upper = robot.bend_limits()
    plant.SetPositions(ctx, q_home)
    instance = robot.model_instance(plant)
    bodies = plant.GetBodyIndices(instance)
    com = plant.CalcCenterOfMassPositionInWorld(ctx)
    spatial = plant.CalcSpatialInertia(ctx, plant.world_frame(), bodies).Shift(com)
    inertia = float(spatial.CalcRotationalInertia().CopyToFullMatrix3()[1, 1])
    body = plant.GetBodyByName(robot.body)
    X_WB = plant.EvalBodyPoseInWorld(ctx, body)
    com_b = X_WB.inverse().multiply(com)
    # the legs at all-zero angles, base pose kept: where each joint's axis is
    q_zero = q_home.copy()
    hips, legs, heights = {}, {}, []
    for foot in robot.feet:
        chain = robot.leg_joints(plant, foot)
        for joint in chain:
            axis = np.asarray(joint.revolute_axis()) if isinstance(joint, RevoluteJoint) else None
            if axis is None or abs(abs(axis[1]) - 1.0) > 1e-9:
                raise ParameterError(
                    f"robot {robot.name!r}: joint {joint.name()!r} of the {foot.name} leg does "
                    "not turn about the body's y axis; the mixed-integer planner takes planar "
                    "legs of revolute joints"
                )
            q_zero[joint.position_start()] = 0.0
        legs[foot.name] = chain
    plant.SetPositions(ctx, q_zero)
    X_BW = plant.EvalBodyPoseInWorld(ctx, body).inverse()

    def in_body(frame, point=(0.0, 0.0, 0.0)):
        p = plant.CalcPointsPositions(
            ctx, frame, np.reshape(point, (3, 1)), plant.world_frame()
        ).ravel()
        b = X_BW.multiply(p)
        return np.array([b[0], b[2]])

    for foot in robot.feet:
        chain = legs[foot.name]
        hip = in_body(chain[0].frame_on_child())
        hips[foot.name] = (float(hip[0]), float(hip[1]))
        origins = tuple(tuple(in_body(j.frame_on_child()) - hip) for j in chain)
        signs = tuple(_axis_sign(j, ctx) for j in chain)
        tip = in_body(plant.GetFrameByName(foot.frame), foot.point) - hip
        legs[foot.name] = Leg(
            joints=tuple(j.name() for j in chain),
            lower=tuple(float(q_lower[j.position_start()]) for j in chain),
            upper=tuple(float(q_upper[j.position_start()]) for j in chain),
            nominal=tuple(float(q_home[j.position_start()]) for j in chain),
            origins=tuple((float(a), float(b)) for a, b in origins),
            signs=signs,
            tip=(float(tip[0]), float(tip[1])),
            radius=float(foot.radius),
            rolling=bool(foot.rolling),
        )
    plant.SetPositions(ctx, q_home)
    for foot in robot.feet:  # the planar chain must be Drake's leg: checked at the standing pose
        leg = legs[foot.name]
        drake = in_body(plant.GetFrameByName(foot.frame), foot.point) - hips[foot.name]
        if leg.rolling:
            drake = drake - [0.0, leg.radius]
        if np.linalg.norm(leg.contact(leg.nominal) - drake) > 1e-9:
            raise ParameterError(
                f"robot {robot.name!r}: the {foot.name} leg is not a planar chain in the "
                "body's x-z plane; the mixed-integer planner takes planar legs"
            )
        heights.append(float(com_b[2]) - (hips[foot.name][1] + leg.contact(leg.nominal)[1]))
    return CentroidalModel(
        robot=robot.name,
        mass=float(plant.CalcTotalMass(ctx)),
        inertia=inertia,
        com_in_body=(float(com_b[0]), float(com_b[2])),
        feet=tuple(f.name for f in robot.feet),
        hips=hips,
        legs=legs,
        standing_height=min(heights),
        gravity=float(-GRAVITY[2]),
    )
