"""Robots as data: a URDF shipped in the package plus the few facts a planner
needs that a URDF cannot say (which frames are feet, the nominal pose).

Everything physical (masses, inertias, joint limits, geometry) is read from
the URDF through Drake, so the URDF alone defines the robot.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from importlib import resources
from pathlib import Path

import numpy as np

from footfall.errors import FootfallError, UnknownNameError

GRAVITY = np.array([0.0, 0.0, -9.81])  # [m/s^2], world frame


@dataclass(frozen=True)
class Foot:
    """A contact point on the robot.

    Attributes:
        name: short name used in schedules and plan files ("front").
        frame: name of the body frame the point is fixed in.
        point: contact point in that frame [m].
        hip_joint: the joint that swings this leg.
        leg_length: hip axis to contact point [m].
    """

    name: str
    frame: str
    point: tuple[float, float, float]
    hip_joint: str
    leg_length: float


@dataclass(frozen=True)
class Robot:
    """A legged robot the planners can use.

    Attributes:
        name: registry name.
        urdf: path of the URDF inside the ``footfall`` package.
        body: name of the floating base link.
        base_joint: name of the joint that connects the body to the world.
        feet: contact points, in schedule order.
        body_box: half extents (x, y, z) of the body's collision box [m],
            used for the body-ground clearance constraint.
        foot_radius: radius of the foot spheres [m].
        nominal: standing pose by position name; unnamed positions are zero.
        planar: True when the robot moves in the x-z plane only.
    """

    name: str
    description: str
    urdf: str
    body: str
    base_joint: str
    feet: tuple[Foot, ...]
    body_box: tuple[float, float, float]
    foot_radius: float
    nominal: dict[str, float] = field(default_factory=dict)
    planar: bool = True

    @property
    def urdf_path(self) -> Path:
        """Absolute path of the shipped URDF."""
        return Path(str(resources.files("footfall").joinpath(self.urdf)))

    @property
    def foot_names(self) -> list[str]:
        return [f.name for f in self.feet]

    def foot(self, name: str) -> Foot:
        for f in self.feet:
            if f.name == name:
                return f
        raise UnknownNameError("foot", name, self.foot_names)

    def add_to(self, plant):
        """Parse the URDF into ``plant``; return the model instance."""
        from pydrake.multibody.parsing import Parser

        (instance,) = Parser(plant).AddModels(str(self.urdf_path))
        return instance

    @cached_property
    def urdf_robot_name(self) -> str:
        """The ``<robot name=...>`` of the URDF: Drake's model instance name."""
        import xml.etree.ElementTree as ET

        try:
            name = ET.parse(self.urdf_path).getroot().get("name")
        except (OSError, ET.ParseError) as e:
            raise FootfallError(
                f"robot {self.name!r}: cannot read {self.urdf_path} ({e})"
            ) from None
        return name or self.name

    def model_instance(self, plant):
        """This robot's model instance in a plant that holds it (by the
        registry name, else by the URDF's robot name, which may differ)."""
        for name in (self.name, self.urdf_robot_name):
            if plant.HasModelInstanceNamed(name):
                return plant.GetModelInstanceByName(name)
        raise FootfallError(
            f"robot {self.name!r}: the plant has no model instance named {self.name!r} "
            f"or {self.urdf_robot_name!r}"
        )

    def make_plant(self, time_step: float = 0.0):
        """A finalized MultibodyPlant holding just this robot (no ground)."""
        from pydrake.multibody.plant import MultibodyPlant

        plant = MultibodyPlant(time_step)
        self.add_to(plant)
        plant.Finalize()
        return plant

    @cached_property
    def _facts(self) -> dict:
        plant = self.make_plant()
        context = plant.CreateDefaultContext()
        return {
            "position_names": list(plant.GetPositionNames(add_model_instance_prefix=False)),
            "velocity_names": list(plant.GetVelocityNames(add_model_instance_prefix=False)),
            "mass": float(plant.CalcTotalMass(context)),
            "q_lower": plant.GetPositionLowerLimits(),
            "q_upper": plant.GetPositionUpperLimits(),
            "v_lower": plant.GetVelocityLowerLimits(),
            "v_upper": plant.GetVelocityUpperLimits(),
            "effort_upper": plant.GetEffortUpperLimits(),
        }

    @property
    def position_names(self) -> list[str]:
        """Drake's ``GetPositionNames(add_model_instance_prefix=False)``."""
        return list(self._facts["position_names"])

    @property
    def velocity_names(self) -> list[str]:
        """Drake's ``GetVelocityNames(add_model_instance_prefix=False)``."""
        return list(self._facts["velocity_names"])

    @property
    def mass(self) -> float:
        """Total mass [kg]."""
        return self._facts["mass"]

    def limits(self) -> dict[str, np.ndarray]:
        """Joint limits from the URDF: q [rad or m], v [rad/s or m/s], effort [N m]."""
        return {k: v.copy() for k, v in self._facts.items() if isinstance(v, np.ndarray)}

    def nominal_q(self) -> np.ndarray:
        """The standing pose as a position vector (the paper's q0)."""
        names = self.position_names
        q = np.zeros(len(names))
        for key, value in self.nominal.items():
            q[names.index(key)] = value
        return q

    def index(self, position_name: str) -> int:
        return self.position_names.index(position_name)

    def body_corners(self) -> list[tuple[float, float, float]]:
        """The lower corners of the body's collision box in the body frame [m]
        (front, back), which the planners keep above the ground."""
        bx, _, bz = self.body_box
        return [(bx, 0.0, -bz), (-bx, 0.0, -bz)]


PLANAR_LITTLEDOG = Robot(
    name="planar_littledog",
    description=(
        "Planar LittleDog: 1.8 kg body, two straight 0.1 m legs of 0.47 kg with one "
        "hip actuator each, hips at x = +-0.101 m; moves in the x-z plane."
    ),
    urdf="models/planar_littledog.urdf",
    body="body",
    base_joint="base",
    feet=(
        Foot("front", "front_leg", (0.0, 0.0, -0.1), "front_hip", 0.1),
        Foot("back", "back_leg", (0.0, 0.0, -0.1), "back_hip", 0.1),
    ),
    body_box=(0.165, 0.055, 0.025),
    foot_radius=0.01,
    nominal={"base_y": 0.1},
)

ROBOTS: dict[str, Robot] = {PLANAR_LITTLEDOG.name: PLANAR_LITTLEDOG}


def get_robot(name: str | Robot) -> Robot:
    """Look a robot up by name; an unknown name lists the known ones."""
    if isinstance(name, Robot):
        return name
    try:
        return ROBOTS[name]
    except KeyError:
        raise UnknownNameError("robot", name, list(ROBOTS)) from None
