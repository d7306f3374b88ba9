"""The planar centroidal model the mixed-integer planner uses, read from Drake.

Side view: x forward, z up, angles counter-clockwise (positive pitch = nose
up). The robot is a rigid body of mass m and inertia I about its centre of
mass (both from the URDF at the standing pose), with straight legs of length
L hinged at the hips. Drake's angular momentum about world y is ``-H`` of the
counter-clockwise H used here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from footfall.errors import ParameterError
from footfall.robot import GRAVITY, Robot, get_robot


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
        leg_length: hip axis to contact point per foot [m].
        joint_limits: (lower, upper) hip angle per foot [rad], 0 = leg straight down.
        gravity: magnitude g [m/s^2].
    """

    robot: str
    mass: float
    inertia: float
    com_in_body: tuple[float, float]
    feet: tuple[str, ...]
    hips: dict[str, tuple[float, float]]
    leg_length: dict[str, float]
    joint_limits: dict[str, tuple[float, float]]
    gravity: float

    @property
    def weight(self) -> float:
        """m g [N]."""
        return self.mass * self.gravity

    def hip_from_com(self, foot: str) -> np.ndarray:
        """Hip relative to the COM in the body frame, d = hip - com [m]."""
        return np.asarray(self.hips[foot]) - np.asarray(self.com_in_body)

    def standing_com_height(self, foot: str | None = None) -> float:
        """COM height above the ground standing with straight vertical legs [m]."""
        foot = foot or self.feet[0]
        return float(self.leg_length[foot] - self.hip_from_com(foot)[1])

    @classmethod
    def from_robot(cls, robot: str | Robot = "planar_littledog") -> CentroidalModel:
        """Read the model from the robot's URDF through Drake (cached per robot)."""
        robot = get_robot(robot)
        if robot.name not in _CACHE:
            _CACHE[robot.name] = _build(robot)
        return _CACHE[robot.name]


_CACHE: dict[str, CentroidalModel] = {}


def _build(robot: Robot) -> CentroidalModel:
    plant = robot.make_plant()
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, robot.nominal_q())
    instance = robot.model_instance(plant)
    bodies = plant.GetBodyIndices(instance)
    com = plant.CalcCenterOfMassPositionInWorld(ctx)
    spatial = plant.CalcSpatialInertia(ctx, plant.world_frame(), bodies).Shift(com)
    inertia = float(spatial.CalcRotationalInertia().CopyToFullMatrix3()[1, 1])
    body = plant.GetBodyByName(robot.body)
    X_WB = plant.EvalBodyPoseInWorld(ctx, body)
    com_b = X_WB.inverse().multiply(com)
    hips, legs, limits = {}, {}, {}
    for foot in robot.feet:
        joint = plant.GetJointByName(foot.hip_joint)
        if joint.child_body().name() != plant.GetFrameByName(foot.frame).body().name():
            raise ParameterError(
                f"the mixed-integer planner models straight legs (a foot on the link its hip "
                f"turns); robot {robot.name!r} has more joints between the {foot.hip_joint} "
                f"and the {foot.name} foot. Plan it with the NLP (`footfall plan --robot "
                f"{robot.name}`)"
            )
        X_BH = joint.frame_on_parent().CalcPoseInBodyFrame(ctx)
        p = X_BH.translation()
        hips[foot.name] = (float(p[0]), float(p[2]))
        legs[foot.name] = float(np.linalg.norm(foot.point))
        limits[foot.name] = (
            float(joint.position_lower_limits()[0]),
            float(joint.position_upper_limits()[0]),
        )
    return CentroidalModel(
        robot=robot.name,
        mass=float(plant.CalcTotalMass(ctx)),
        inertia=inertia,
        com_in_body=(float(com_b[0]), float(com_b[2])),
        feet=tuple(f.name for f in robot.feet),
        hips=hips,
        leg_length=legs,
        joint_limits=limits,
        gravity=float(-GRAVITY[2]),
    )
