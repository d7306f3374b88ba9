"""A robot's kinematics and dynamics as CasADi functions, built from its URDF by ADAM.

The NLP needs, at every knot, the centre of mass, the centroidal momentum,
points fixed on bodies (feet, body corners) and, for full dynamics, the mass
matrix and the bias forces, all as symbolic expressions with exact
derivatives. ADAM (``adam-robotics``) builds them from the URDF; footfall only
maps its own generalized coordinates onto ADAM's floating base.

footfall's coordinates are Drake's (:attr:`footfall.robot.Robot.position_names`):
a planar robot has a URDF ``planar`` joint with positions (x, y, angle) in that
joint's frame F, followed by its revolute joints, and v = q̇. ADAM models a free
floating base by its pose (a 4x4 transform) and a twist in the *mixed*
representation (linear velocity of the base origin and angular velocity, both
in world axes). So a planar robot is handed to ADAM as the same URDF without its
planar joint, and footfall writes the pose and twist of the base from (x, y,
angle) with the joint frame read from Drake. Drake then remains the checker's
independent implementation of the same URDF.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from footfall.errors import FootfallError
from footfall.robot import GRAVITY, Robot


@dataclass(frozen=True)
class PlanarBase:
    """The pose of a body on a Drake PlanarJoint, written for ADAM.

    A planar robot's plan lives in the world's x-z plane: its points are
    (x, z) (:attr:`axes`), its angular momentum is the world-y component
    (:attr:`rot_axes`), and v = q̇.

    Attributes:
        R: rotation of the joint frame F in the world (F's z is the plane normal).
        p: origin of F in the world [m].
        index: positions of (x, y, angle) in q (and of their rates in v).
    """

    R: np.ndarray
    p: np.ndarray
    index: tuple[int, int, int]

    axes = (0, 2)  # the world axes of the plan's points: x, z
    rot_axes = (1,)  # the world axes of its angular momentum: y
    up = 1  # where world z is in `axes`
    angle_scale = 1.0  # the body's angle per unit of an orientation coordinate
    y_index = None  # no sideways coordinate in the plane

    @property
    def rate_pairs(self) -> tuple[tuple[int, int], ...]:
        """(position in v, position in q) of each base rate and the coordinate
        it is the rate of."""
        return tuple((i, i) for i in self.index)

    @property
    def x_index(self) -> int:
        """Position in q of the base's world x."""
        ix, iy, _ = self.index
        return ix if abs(self.R[0, 0]) > 0.5 else iy

    @property
    def z_index(self) -> int:
        """Position in q of the base's world z."""
        ix, iy, _ = self.index
        return iy if abs(self.R[0, 0]) > 0.5 else ix

    @property
    def orientation(self) -> tuple[int, ...]:
        """Positions in q of the base's orientation: its pitch."""
        return (self.index[2],)

    @property
    def rates(self) -> tuple[int, ...]:
        """Positions in v of the base's rates."""
        return self.index

    def transform(self, q):
        """4x4 world pose of the body as a CasADi expression of q."""
        import casadi as ca

        ix, iy, ia = self.index
        c, s = ca.cos(q[ia]), ca.sin(q[ia])
        Rz = ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))
        R = ca.DM(self.R)
        pos = ca.DM(self.p) + ca.DM(self.R[:, :2]) @ ca.vertcat(q[ix], q[iy])
        return ca.vertcat(ca.horzcat(R @ Rz @ R.T, pos), ca.DM([[0, 0, 0, 1]]))

    def velocity_map(self, nv: int) -> np.ndarray:
        """P with ADAM's mixed base twist (linear, angular; world axes) = P[:6] v."""
        ix, iy, ia = self.index
        P = np.zeros((6, nv))
        P[:3, ix], P[:3, iy] = self.R[:, 0], self.R[:, 1]
        P[3:, ia] = self.R[:, 2]
        return P

    def qdot(self, q, v):
        """q̇ as an expression of q and v: v itself."""
        return v

    def step(self, q0, q1, h, v):
        """Rows that vanish when the pose moves from q0 to q1 in h [s] at the
        velocity v (the interval's end or mean): q1 - q0 - h v [nq rows]."""
        return q1 - q0 - h * v

    def rates_between(self, q0: np.ndarray, q1: np.ndarray, h) -> np.ndarray:
        """The velocities v [.., nv] that move q0 to q1 [.., nq] in h [s]
        (what backward Euler reads off two knots)."""
        return (np.asarray(q1) - np.asarray(q0)) / h


@dataclass(frozen=True)
class FloatingBase:
    """The pose of a free body (Drake's quaternion floating joint), written for ADAM.

    A spatial robot's points are world (x, y, z), its angular momentum has all
    three components. Drake's q holds the unit quaternion (w, x, y, z) of the
    body in the world and then the body origin's world position; v holds the
    body's angular velocity and then its origin's velocity, both in world
    axes, so q̇ ≠ v for the quaternion.

    Attributes:
        q_start: position of the quaternion's w in q (x, y, z follow, then the
            origin's position).
        v_start: position of the angular velocity's x in v (the linear
            velocity follows).
    """

    q_start: int
    v_start: int

    axes = (0, 1, 2)
    rot_axes = (0, 1, 2)
    up = 2
    angle_scale = 2.0  # near level, a quaternion's vector part is half the body's angles

    @property
    def rate_pairs(self) -> tuple[tuple[int, int], ...]:
        """(position in v, position in q) of each base rate and the coordinate
        it is (about, for the angular velocity) the rate of: the angular
        velocity and the quaternion's vector part, the linear velocity and
        the position."""
        a, b = self.q_start, self.v_start
        return tuple((b + k, a + 1 + k) for k in range(3)) + tuple(
            (b + 3 + k, a + 4 + k) for k in range(3)
        )

    @property
    def quaternion(self) -> list[int]:
        return list(range(self.q_start, self.q_start + 4))

    @property
    def x_index(self) -> int:
        return self.q_start + 4

    @property
    def y_index(self) -> int:
        return self.q_start + 5

    @property
    def z_index(self) -> int:
        return self.q_start + 6

    @property
    def orientation(self) -> tuple[int, ...]:
        """Positions in q of the quaternion's vector part (x, y, z): about half
        the body's roll, pitch and yaw near level [-]."""
        return tuple(self.quaternion[1:])

    @property
    def rates(self) -> tuple[int, ...]:
        return tuple(range(self.v_start, self.v_start + 6))

    def transform(self, q):
        import casadi as ca

        w, x, y, z = (q[k] for k in self.quaternion)
        # the rotation of the unit quaternion q / |q| (as Drake reads q): an
        # interval's mean quaternion (trapezoidal rows) is a little shorter
        s = 2 / (w * w + x * x + y * y + z * z)
        R = ca.vertcat(
            ca.horzcat(1 - s * (y * y + z * z), s * (x * y - w * z), s * (x * z + w * y)),
            ca.horzcat(s * (x * y + w * z), 1 - s * (x * x + z * z), s * (y * z - w * x)),
            ca.horzcat(s * (x * z - w * y), s * (y * z + w * x), 1 - s * (x * x + y * y)),
        )
        pos = q[self.q_start + 4 : self.q_start + 7]
        return ca.vertcat(ca.horzcat(R, pos), ca.DM([[0, 0, 0, 1]]))

    def velocity_map(self, nv: int) -> np.ndarray:
        P = np.zeros((6, nv))
        P[:3, self.v_start + 3 : self.v_start + 6] = np.eye(3)
        P[3:, self.v_start : self.v_start + 3] = np.eye(3)
        return P

    def qdot(self, q, v):
        """q̇ as an expression of q and v: the quaternion turns by ½ (0, ω) ⊗ quat
        for the world angular velocity ω; every other coordinate's rate is in v."""
        import casadi as ca

        a, b = self.q_start, self.v_start
        w, qv = q[a], q[a + 1 : a + 4]
        omega = v[b : b + 3]
        quat_dot = ca.vertcat(-0.5 * ca.dot(omega, qv), 0.5 * (w * omega + ca.cross(omega, qv)))
        parts = [v[k] for k in _outside(v.shape[0], b, 3)]
        out = parts[:a] + list(ca.vertsplit(quat_dot)) + parts[a:]
        return ca.vertcat(*out)

    def step(self, q0, q1, h, v):
        """Rows that vanish when the pose moves from q0 to q1 in h [s] at the
        velocity v [nv rows]: q1 - q0 - h v for every coordinate but the
        quaternion, and for it the Cayley rule, quat1 ⊗ conj(quat0) parallel
        to (1, h ω / 2) (three rows). With a unit-norm row on each knot's
        quaternion this keeps both unit; q1 = q0 + h q̇ (four rows) cannot,
        since an Euler step off the unit sphere leaves it."""
        import casadi as ca

        a, b = self.q_start, self.v_start
        w0, u0 = q0[a], q0[a + 1 : a + 4]
        w1, u1 = q1[a], q1[a + 1 : a + 4]
        # the vector and scalar parts of quat1 ⊗ conj(quat0)
        vec = w0 * u1 - w1 * u0 - ca.cross(u1, u0)
        scalar = w1 * w0 + ca.dot(u1, u0)
        turn = vec - 0.5 * h * scalar * v[b : b + 3]
        rest_q, rest_v = _outside(q0.shape[0], a, 4), _outside(v.shape[0], b, 3)
        move = q1[rest_q] - q0[rest_q] - h * v[rest_v]
        return ca.vertcat(move[:a], turn, move[a:])

    def rates_between(self, q0: np.ndarray, q1: np.ndarray, h) -> np.ndarray:
        if np.ndim(q0) == 1:
            return self.rates_between(q0[None], np.asarray(q1)[None], h)[0]
        q0, q1 = np.atleast_2d(q0), np.atleast_2d(q1)
        h = np.broadcast_to(np.asarray(h, dtype=float).reshape(-1, 1), (len(q0), 1))
        a, b = self.q_start, self.v_start
        nv = q0.shape[1] - 1
        v = np.zeros((len(q0), nv))
        rest_q, rest_v = _outside(q0.shape[1], a, 4), _outside(nv, b, 3)
        v[:, rest_v] = (q1[:, rest_q] - q0[:, rest_q]) / h
        # ω = 2 (dquat/dt ⊗ conj(quat)) in world axes, at the interval's end
        dq = (q1[:, a : a + 4] - q0[:, a : a + 4]) / h
        w, qv = q1[:, a], q1[:, a + 1 : a + 4]
        v[:, b : b + 3] = 2 * (-dq[:, :1] * qv + w[:, None] * dq[:, 1:] - np.cross(dq[:, 1:], qv))
        return v


def _outside(n: int, start: int, width: int) -> list[int]:
    """The indices 0..n-1 but start..start+width-1 (the coordinates of a free
    body other than its quaternion, or than its angular velocity)."""
    return [k for k in range(n) if not start <= k < start + width]


def floating_base_urdf(robot: Robot) -> str:
    """The robot's URDF as ADAM reads it: the joint that ties the body to the
    world (a ``planar`` joint) and any ``world`` link removed, and the visual
    and collision geometry, which ADAM does not need (and whose capsules its
    URDF parser does not know), dropped."""
    try:
        root = ET.parse(robot.urdf_path).getroot()
    except (OSError, ET.ParseError) as e:
        raise FootfallError(f"robot {robot.name!r}: cannot read {robot.urdf_path} ({e})") from None
    for joint in list(root.findall("joint")):
        parent = joint.find("parent")
        if joint.get("name") == robot.base_joint or (
            parent is not None and parent.get("link") == "world"
        ):
            root.remove(joint)
    for link in list(root.findall("link")):
        if link.get("name") == "world":
            root.remove(link)
        for tag in ("collision", "visual"):
            for element in link.findall(tag):
                link.remove(element)
    return ET.tostring(root, encoding="unicode")


#: bump when what the cached functions mean changes
MODEL_VERSION = 2


class RobotFunctions:
    """CasADi functions of one robot, in Drake's coordinates q and v.

    All outputs are world-frame 3-vectors (a planar robot's lie in its plane):

    * :attr:`com` (q) -> centre of mass [m]
    * :attr:`momentum` (q, v) -> (linear [kg m/s], angular about the COM [kg m^2/s])
    * :meth:`point` (frame, point) -> (q) -> world position of a point fixed on a body [m]
    * :attr:`mass_matrix` (q) and :attr:`bias` (q, v): M(q) v̇ + bias(q, v) = B u + Σ Jᵀ F,
      with gravity in the bias [kg, N].

    The facts about the tree (base joint, joint order, legs, effort limits)
    come from Drake's parse of the URDF. The functions come from ADAM, once
    per URDF: they are saved in footfall's cache folder (:func:`cache_dir`)
    and loaded from there afterwards, which spares the next process ADAM's
    import (most of a second).
    """

    def __init__(self, robot: Robot):
        from pydrake.multibody.tree import PlanarJoint, QuaternionFloatingJoint

        self.robot = robot
        plant = robot.make_plant()
        self.nq, self.nv = plant.num_positions(), plant.num_velocities()
        if not plant.HasJointNamed(robot.base_joint):
            raise FootfallError(f"robot {robot.name!r}: the URDF has no joint {robot.base_joint!r}")
        base = plant.GetJointByName(robot.base_joint)
        if isinstance(base, PlanarJoint):
            X_PF = base.frame_on_parent().GetFixedPoseInBodyFrame()
            X_CM = base.frame_on_child().GetFixedPoseInBodyFrame()
            if not np.allclose(X_CM.translation(), 0.0, atol=1e-12):
                raise FootfallError(
                    f"robot {robot.name!r}: the base joint must sit at the body origin"
                )
            i0 = base.position_start()
            self.base = PlanarBase(
                R=X_PF.rotation().matrix().copy(),
                p=X_PF.translation().copy(),
                index=(i0, i0 + 1, i0 + 2),
            )
        elif isinstance(base, QuaternionFloatingJoint):
            self.base = FloatingBase(q_start=base.position_start(), v_start=base.velocity_start())
        else:
            raise FootfallError(
                f"robot {robot.name!r}: the NLP plans a robot on a planar base joint or a free "
                f"body (a quaternion floating joint); {robot.base_joint!r} is a "
                f"{base.type_name()}"
            )
        if robot.planar != isinstance(self.base, PlanarBase):
            raise FootfallError(
                f"robot {robot.name!r} says planar={robot.planar}, but its base joint "
                f"{robot.base_joint!r} is a {base.type_name()}"
            )
        # The other joints, in the order of their coordinates in q.
        joints = []
        for index in plant.GetJointIndices(robot.model_instance(plant)):
            joint = plant.get_joint(index)
            if joint.index() == base.index() or joint.num_positions() == 0:
                continue
            if joint.num_positions() != 1 or joint.num_velocities() != 1:
                raise FootfallError(
                    f"robot {robot.name!r}: joint {joint.name()!r} ({joint.type_name()}) is not "
                    "1-DoF; the NLP takes a planar or free base and 1-DoF joints"
                )
            joints.append((joint.position_start(), joint.velocity_start(), joint.name()))
        joints.sort()
        #: positions in q, and in v, of the joints (not the base), in the order of q
        self.joint_index = np.array([k for k, _, _ in joints], dtype=int)
        self.joint_v_index = np.array([k for _, k, _ in joints], dtype=int)
        self.joint_names = [n for _, _, n in joints]
        self.mass = robot.mass
        self.gravity = np.asarray(GRAVITY, dtype=float)
        P = np.zeros((6 + len(self.joint_names), self.nv))
        P[:6] = self.base.velocity_map(self.nv)
        for row, k in enumerate(self.joint_v_index):
            P[6 + row, k] = 1.0
        self.P = P  # ADAM's velocity (mixed base twist, joint rates) = P v
        self._tree_facts(plant)
        self._load_or_build()

    def _tree_facts(self, plant) -> None:
        """Per foot: the links between the body and the foot, its hip point
        and its collision spheres; per coordinate its URDF effort limit [N m]
        (inf if unactuated)."""
        from pydrake.multibody.tree import JointActuatorIndex, RevoluteJoint

        robot = self.robot
        self._links, self._hips = {}, {}
        for foot in robot.feet:
            # the links from the foot's up to the one below the body
            joints = robot.leg_joints(plant, foot)
            self._links[foot.name] = [j.child_body().name() for j in reversed(joints)]
            hip = plant.GetJointByName(foot.hip_joint)
            offset = hip.frame_on_child().GetFixedPoseInBodyFrame().translation()
            self._hips[foot.name] = (hip.child_body().name(), tuple(float(c) for c in offset))
        # a joint on the body turning a leg about the body's forward axis
        self.hip_roll_index = []
        for foot in robot.feet:
            for joint in robot.leg_joints(plant, foot):
                if not isinstance(joint, RevoluteJoint):
                    continue
                R_BF = joint.frame_on_parent().GetFixedPoseInBodyFrame().rotation().matrix()
                axis = R_BF @ np.asarray(joint.revolute_axis())
                if joint.parent_body().name() == robot.body and abs(axis[0]) > 0.9:
                    self.hip_roll_index.append(joint.position_start())
        self.effort = np.full(self.nv, np.inf)
        limits = robot.limits()["effort_upper"]
        for a in range(plant.num_actuators()):
            joint = plant.get_joint_actuator(JointActuatorIndex(a)).joint()
            self.effort[joint.velocity_start()] = float(limits[a])
        self.leg_spheres = _leg_spheres(robot, self._links)
        for foot in robot.feet:  # the foot must be one of its leg's collision spheres
            if not any(
                link == foot.frame
                and np.allclose(c, foot.centre, atol=1e-9)
                and abs(r - foot.radius) < 1e-9
                for link, c, r in self.leg_spheres[foot.name]
            ):
                found = [(c, r) for link, c, r in self.leg_spheres[foot.name] if link == foot.frame]
                raise FootfallError(
                    f"robot {robot.name!r}: foot {foot.name!r} is a sphere of radius "
                    f"{foot.radius} m centred at {tuple(foot.centre.round(6))} in {foot.frame!r}, "
                    f"but the URDF's collision spheres there are {found or 'none'}; make "
                    "Foot.point, radius and rolling match the URDF"
                )

    # --------------------------------------------------------------- build
    def _standard_points(self) -> list[tuple[str, tuple]]:
        """The points every NLP asks for: feet, hips, the legs' collision
        spheres and the body's lower corners."""
        robot = self.robot
        points = [(f.frame, tuple(float(c) for c in f.point)) for f in robot.feet]
        points += list(self._hips.values())
        points += [
            (link, centre) for spheres in self.leg_spheres.values() for link, centre, _ in spheres
        ]
        points += [(robot.body, c) for c in robot.body_corners()]
        return list(dict.fromkeys(points))

    def cache_key(self) -> str:
        """What the cached functions of this robot depend on, hashed."""
        robot = self.robot
        text = robot.urdf_path.read_bytes()
        spec = repr(
            (
                MODEL_VERSION,
                robot.base_joint,
                self.joint_names,
                self._standard_points(),
                self._standard_angles(),
            )
        )
        return hashlib.sha256(text + spec.encode()).hexdigest()[:24]

    def _standard_angles(self) -> list[str]:
        """The frames whose angle every NLP asks for: those of rolling feet."""
        return list(dict.fromkeys(f.frame for f in self.robot.feet if f.rolling))

    def _load_or_build(self) -> None:

        path = cache_dir() / f"model-{self.cache_key()}.casadi"
        names = ["com", "momentum", "mass_matrix", "bias"]
        points, angles = self._standard_points(), self._standard_angles()
        count = len(names) + len(points) + len(angles)
        functions = load_functions(path, count)
        if functions is None:
            functions = [self._adam_function(name) for name in names]
            functions += [self._adam_point(*key) for key in points]
            functions += [self._adam_angle(frame) for frame in angles]
            save_functions(path, functions)
        self.com, self.momentum, self.mass_matrix, self.bias = functions[: len(names)]
        self._points = dict(zip(points, functions[len(names) : len(names) + len(points)]))
        self._angles = dict(zip(angles, functions[len(names) + len(points) :]))

    @cached_property
    def _adam(self):
        """ADAM's model of the floating-base URDF, with footfall's symbols."""
        import casadi as ca
        from adam.casadi import KinDynComputations

        kd = KinDynComputations(
            floating_base_urdf(self.robot),
            self.joint_names,
            gravity=np.concatenate([self.gravity, np.zeros(3)]),
        )
        adam_mass = float(kd.get_total_mass())
        if abs(adam_mass - self.mass) > 1e-9 * max(1.0, self.mass):
            # the two read the URDF differently, which nothing downstream could fix
            raise FootfallError(
                f"robot {self.robot.name!r}: ADAM reads a total mass of {adam_mass} kg, Drake "
                f"{self.mass} kg; check the URDF's inertial tags"
            )
        q = ca.SX.sym("q", self.nq)
        v = ca.SX.sym("v", self.nv)
        H = self.base.transform(q)
        s = q[self.joint_index.tolist()]
        nu = ca.DM(self.P) @ v
        return kd, q, v, H, s, nu

    def _adam_function(self, name: str):
        import casadi as ca

        kd, q, v, H, s, nu = self._adam
        P = ca.DM(self.P)
        if name == "com":
            return ca.Function("com", [q], [kd.CoM_position(H, s)])
        if name == "momentum":
            hG = kd.centroidal_momentum_matrix(H, s) @ nu
            return ca.Function("momentum", [q, v], [hG[:3], hG[3:]])
        if name == "mass_matrix":
            return ca.Function("mass_matrix", [q], [P.T @ kd.mass_matrix(H, s) @ P])
        b = kd.bias_force(H, s, nu[:6], nu[6:])
        return ca.Function("bias", [q, v], [P.T @ b])

    def _adam_point(self, frame: str, p_frame: tuple):
        import casadi as ca

        kd, q, _, H, s, _ = self._adam
        try:
            X = kd.forward_kinematics(frame, H, s)
        except Exception as e:  # ADAM raises KeyError / ValueError for unknown links
            raise FootfallError(f"robot {self.robot.name!r} has no link {frame!r} ({e})") from None
        p = X[:3, :3] @ ca.DM(list(p_frame)) + X[:3, 3]
        return ca.Function(f"point_{frame}", [q], [p])

    def _adam_angle(self, frame: str):
        import casadi as ca

        if not isinstance(self.base, PlanarBase):
            raise FootfallError(
                f"robot {self.robot.name!r}: rolling feet are planned on planar robots only; "
                "give its feet rolling=false"
            )

        kd, q, _, H, s, _ = self._adam
        R = kd.forward_kinematics(frame, H, s)[:3, :3]
        e1, n = ca.DM(self.base.R[:, 0]), ca.DM(self.base.R[:, 2])
        x = R @ e1
        return ca.Function(
            f"angle_{frame}", [q], [ca.atan2(ca.dot(n, ca.cross(e1, x)), ca.dot(e1, x))]
        )

    # ----------------------------------------------------------- functions
    def point(self, frame: str, p_frame=(0.0, 0.0, 0.0)):
        """CasADi Function q -> world position [m] of the point p_frame [m] fixed in `frame`."""
        key = (frame, tuple(float(c) for c in p_frame))
        if key not in self._points:
            self._points[key] = self._adam_point(*key)
        return self._points[key]

    def angle(self, frame: str):
        """CasADi Function q -> the frame's angle in the side view [rad],
        counter-clockwise about the plane's normal (the planar joint's axis)."""
        if frame not in self._angles:
            self._angles[frame] = self._adam_angle(frame)
        return self._angles[frame]

    def hip_point(self, foot):
        """CasADi Function q -> world position [m] of the hip (the origin of
        the foot's ``hip_joint`` child frame)."""
        return self.point(*self._hips[foot.name])


def _leg_spheres(robot: Robot, links: dict[str, list[str]]) -> dict[str, list]:
    """Per foot, the collision geometry of its leg's links as spheres
    (link, centre in the link frame [m], radius [m]): a sphere as it is, a
    capsule or a cylinder as the spheres at its two ends."""
    from pydrake.geometry import Capsule, Cylinder, SceneGraph, Sphere
    from pydrake.multibody.plant import MultibodyPlant

    plant = MultibodyPlant(0.0)
    scene_graph = SceneGraph()
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    robot.add_to(plant)
    plant.Finalize()
    inspector = scene_graph.model_inspector()
    out = {}
    for foot, names in links.items():
        spheres = []
        for name in names:
            for gid in plant.GetCollisionGeometriesForBody(plant.GetBodyByName(name)):
                shape, X = inspector.GetShape(gid), inspector.GetPoseInFrame(gid)
                if isinstance(shape, Sphere):
                    ends, radius = [0.0], shape.radius()
                elif isinstance(shape, (Capsule, Cylinder)):
                    ends, radius = [-0.5 * shape.length(), 0.5 * shape.length()], shape.radius()
                else:
                    continue
                for e in ends:
                    centre = X.multiply(np.array([0.0, 0.0, e]))
                    spheres.append(
                        (name, tuple(round(float(c), 12) for c in centre), float(radius))
                    )
        out[foot] = spheres
    return out


def cache_dir() -> Path:
    """footfall's cache folder: $FOOTFALL_CACHE_DIR, else $XDG_CACHE_HOME/footfall,
    else ~/.cache/footfall."""
    if os.environ.get("FOOTFALL_CACHE_DIR"):
        return Path(os.environ["FOOTFALL_CACHE_DIR"])
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "footfall"


def load_functions(path: Path, count: int) -> list | None:
    """The `count` CasADi functions saved at `path` (:func:`save_functions`),
    or None when there is no such file or it cannot be read."""
    import casadi as ca

    if not path.is_file():
        return None
    try:
        reader = ca.FileDeserializer(str(path))
        return [reader.unpack() for _ in range(count)]
    except Exception:  # a stale or broken cache file is rebuilt, never trusted
        return None


def save_functions(path: Path, functions: list) -> None:
    """Write the functions to `path` atomically; a cache that cannot be written is skipped."""
    import casadi as ca

    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".model-", suffix=".tmp")
        os.close(fd)
        writer = ca.FileSerializer(tmp)
        for fn in functions:
            writer.pack(fn)
        del writer  # flushes and closes the file
        os.replace(tmp, path)
    except OSError:
        return


_CACHE: dict[tuple, RobotFunctions] = {}


def robot_functions(robot: Robot) -> RobotFunctions:
    """The (per process cached) CasADi functions of `robot`."""
    key = (robot.name, str(robot.urdf_path), robot.base_joint)
    if key not in _CACHE:
        _CACHE[key] = RobotFunctions(robot)
    return _CACHE[key]
