"""Inverse kinematics of a planar robot, from body and feet.

The mixed-integer planner gives the COM, the pitch and the feet in the world.
Each leg's joint angles put its contact point there
(:meth:`footfall.miqp.centroidal.Leg.angles_for`: one angle for a straight
leg, the hip and the knee for a leg with a knee, within the joint limits). A
foot the relaxation put where the leg cannot reach (a straight leg's foot
inside its arc's hull: a shorter leg) or beyond a limit cannot be matched
exactly; the distance between the planned foot and the foot of the resulting
pose, by Drake's kinematics, is the *reach error*.

The base is placed so that Drake's COM of the pose equals the planned COM
(the legs' masses shift the COM with the joint angles; a few fixed-point
steps settle it to well below a micrometre).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from footfall.miqp.centroidal import CentroidalModel, rot
from footfall.robot import Robot, get_robot


@dataclass
class PoseSolution:
    """Generalized positions per knot and what could not be matched."""

    q: np.ndarray  # [N, nq]
    feet_fk: np.ndarray  # [N, n_feet, 2] feet of the poses, world x, z [m]
    reach_error: np.ndarray  # [N, n_feet] |planned foot - foot of q| [m]
    leg_stretch: np.ndarray  # [N, n_feet] |foot - hip| - L [m], < 0: leg too long for it
    at_limit: np.ndarray  # [N, n_feet] bool, hip angle clamped to a joint limit
    com_error: np.ndarray  # [N] |COM of q - planned COM| [m]


class PlanarIK:
    """IK for a planar robot with a PlanarJoint base and planar legs."""

    def __init__(self, robot: str | Robot = "planar_littledog"):
        self.robot = get_robot(robot)
        self.model = CentroidalModel.from_robot(self.robot)
        self.plant = self.robot.make_plant()
        self.context = self.plant.CreateDefaultContext()
        self.names = list(self.plant.GetPositionNames(add_model_instance_prefix=False))
        p = self.plant
        self.legs = self.model.legs
        self.hips = {f: np.asarray(h) for f, h in self.model.hips.items()}
        self.frames = {
            f.name: (p.GetFrameByName(f.frame), np.asarray(f.point, float), f)
            for f in self.robot.feet
        }
        base = self.robot.base_joint
        self.i_x = self.names.index(f"{base}_x")
        self.i_z = self.names.index(f"{base}_y")
        self.i_th = self.names.index(f"{base}_qz")
        self.i_joints = {
            name: [self.names.index(f"{j}_q") for j in leg.joints]
            for name, leg in self.legs.items()
        }
        self.com_in_body = np.asarray(self.model.com_in_body)

    def _com(self, q: np.ndarray) -> np.ndarray:
        self.plant.SetPositions(self.context, q)
        c = self.plant.CalcCenterOfMassPositionInWorld(self.context)
        return np.array([c[0], c[2]])

    def _foot(self, q: np.ndarray, name: str) -> np.ndarray:
        """The foot's contact point (x, z) by Drake's kinematics [m]."""
        self.plant.SetPositions(self.context, q)
        frame, point, foot = self.frames[name]
        p = self.plant.CalcPointsPositions(
            self.context, frame, point.reshape(3, 1), self.plant.world_frame()
        ).ravel()
        down = foot.radius if foot.rolling else 0.0
        return np.array([p[0], p[2] - down])

    def pose(self, com: np.ndarray, pitch: float, feet: dict[str, np.ndarray], iterations: int = 8):
        """q with COM `com` (x, z) [m], pitch [rad] and legs reaching for `feet`."""
        q = np.zeros(len(self.names))
        q[self.i_th] = pitch
        base = np.asarray(com, float) - rot(pitch) @ self.com_in_body
        angles = {name: None for name in feet}
        for _ in range(iterations):
            q[self.i_x], q[self.i_z] = base
            for name, target in feet.items():
                hip = base + rot(pitch) @ self.hips[name]
                angles[name] = self.legs[name].angles_for(
                    np.asarray(target, float) - hip, pitch, angles[name]
                )
                q[self.i_joints[name]] = angles[name]
            err = self._com(q) - np.asarray(com, float)
            base = base - err
            if np.linalg.norm(err) < 1e-10:
                break
        q[self.i_x], q[self.i_z] = base
        return q

    def solve(
        self, com: np.ndarray, pitch: np.ndarray, feet: dict[str, np.ndarray]
    ) -> PoseSolution:
        """Poses for every knot: com [N, 2], pitch [N], feet {name: [N, 2]}."""
        N = len(pitch)
        names = list(feet)
        q = np.zeros((N, len(self.names)))
        fk = np.zeros((N, len(names), 2))
        err = np.zeros((N, len(names)))
        stretch = np.zeros((N, len(names)))
        at_limit = np.zeros((N, len(names)), dtype=bool)
        com_err = np.zeros(N)
        for n in range(N):
            qn = self.pose(com[n], float(pitch[n]), {k: feet[k][n] for k in names})
            q[n] = qn
            com_err[n] = float(np.linalg.norm(self._com(qn) - com[n]))
            base = qn[[self.i_x, self.i_z]]
            for j, name in enumerate(names):
                fk[n, j] = self._foot(qn, name)
                err[n, j] = float(np.linalg.norm(fk[n, j] - feet[name][n]))
                hip = base + rot(qn[self.i_th]) @ self.hips[name]
                length = float(np.linalg.norm(fk[n, j] - hip))
                stretch[n, j] = float(np.linalg.norm(feet[name][n] - hip)) - length
                leg, a = self.legs[name], qn[self.i_joints[name]]
                at_limit[n, j] = bool(
                    np.any(a <= np.asarray(leg.lower) + 1e-9)
                    or np.any(a >= np.asarray(leg.upper) - 1e-9)
                )
        return PoseSolution(q, fk, err, stretch, at_limit, com_err)
