"""Where the simulated robot's base is in q and v.

A planar robot's base is a Drake ``PlanarJoint`` (``base_x``, ``base_y``,
``base_qz``: world x, height and pitch, with v = q̇); a spatial robot's is a
``QuaternionFloatingJoint`` (the unit quaternion (w, x, y, z) of the body in
the world, then the world position; v holds the world angular velocity, then
the world linear velocity, so q̇ = N(q) v ≠ v). :class:`Base` names the
coordinates the simulation reads (the forward position, the height, the
orientation) so that one code path serves both.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from footfall.errors import ParameterError


@dataclass(frozen=True)
class Base:
    """The base's coordinates in q and v.

    Attributes:
        x: position in q of the base's world x [m].
        up: position in q of its world z (height) [m].
        position: positions in q of its world position, along ``axes`` [m].
        axes: the world axes the robot moves along: (x, z) for a planar
            robot, (x, y, z) for a spatial one (also the rows of a foot's
            Jacobian that a stance foot must keep still).
        quaternion: positions in q of (w, x, y, z), () for a planar base.
        angle: position in q of a planar base's pitch [rad], None for a
            spatial one.
        coordinates: every position of the base in q.
        vx: position in v of the base's world x velocity [m/s].
        rates: positions in v of the base's velocities: (x, z, pitch rate),
            or the world angular velocity and then the world linear velocity.
    """

    x: int
    up: int
    position: tuple[int, ...]
    axes: tuple[int, ...]
    quaternion: tuple[int, ...]
    angle: int | None
    coordinates: tuple[int, ...]
    vx: int
    rates: tuple[int, ...]

    @property
    def planar(self) -> bool:
        return not self.quaternion

    def normalized(self, q: np.ndarray) -> np.ndarray:
        """q ([nq] or [K, nq]) with its quaternion scaled to unit length (a
        copy; unchanged for a planar base)."""
        q = np.array(q, dtype=float)
        if self.quaternion:
            i = list(self.quaternion)
            q[..., i] /= np.linalg.norm(q[..., i], axis=-1, keepdims=True)
        return q

    def roll_pitch_yaw(self, q: np.ndarray) -> np.ndarray:
        """The body's roll, pitch and yaw [rad] ([3] or [K, 3]): Drake's
        RollPitchYaw of the quaternion; for a planar base (0, its angle, 0),
        the angle with the sign of ``base_qz``."""
        q = np.asarray(q, dtype=float)
        if q.ndim == 2:
            return np.array([self.roll_pitch_yaw(row) for row in q]).reshape(-1, 3)
        if self.planar:
            return np.array([0.0, q[self.angle], 0.0])
        from pydrake.common.eigen_geometry import Quaternion
        from pydrake.math import RollPitchYaw

        w = q[list(self.quaternion)]
        return RollPitchYaw(Quaternion(w / np.linalg.norm(w))).vector()

    def error(self, q_ref: np.ndarray, q: np.ndarray) -> np.ndarray:
        """The base's pose error "q_ref - q" in the coordinates of its
        velocities (``rates``): for a planar base the plain difference; for a
        free body the world rotation vector of R_ref R^T [rad] and then the
        world position difference [m]."""
        if self.planar:
            i = list(self.coordinates)
            return np.asarray(q_ref)[i] - np.asarray(q)[i]
        from pydrake.common.eigen_geometry import Quaternion
        from pydrake.math import RotationMatrix

        def rotation(x):
            w = np.asarray(x)[list(self.quaternion)]
            return RotationMatrix(Quaternion(w / np.linalg.norm(w)))

        turn = rotation(q_ref).multiply(rotation(q).inverse()).ToAngleAxis()
        pos = list(self.position)
        return np.concatenate(
            [turn.angle() * turn.axis(), np.asarray(q_ref)[pos] - np.asarray(q)[pos]]
        )


def base_of(plant, base_joint: str) -> Base:
    """The :class:`Base` of the robot whose base joint in ``plant`` is named
    ``base_joint`` (``Robot.base_joint``)."""
    from pydrake.multibody.tree import PlanarJoint, QuaternionFloatingJoint

    joint = plant.GetJointByName(base_joint)
    a, b = joint.position_start(), joint.velocity_start()
    if isinstance(joint, PlanarJoint):  # (x, y, angle) in the x-z plane: x, height, pitch
        return Base(
            x=a,
            up=a + 1,
            position=(a, a + 1),
            axes=(0, 2),
            quaternion=(),
            angle=a + 2,
            coordinates=(a, a + 1, a + 2),
            vx=b,
            rates=(b, b + 1, b + 2),
        )
    if isinstance(joint, QuaternionFloatingJoint):  # (qw, qx, qy, qz, x, y, z); (w, v)
        return Base(
            x=a + 4,
            up=a + 6,
            position=(a + 4, a + 5, a + 6),
            axes=(0, 1, 2),
            quaternion=(a, a + 1, a + 2, a + 3),
            angle=None,
            coordinates=tuple(range(a, a + 7)),
            vx=b + 3,
            rates=tuple(range(b, b + 6)),
        )
    raise ParameterError(
        f"base joint {base_joint!r} is a {type(joint).__name__}; footfall's simulation takes a "
        "planar joint or a free (quaternion floating) body as the base"
    )
