"""Robots as data: a URDF shipped in the package plus the few facts a planner
needs that a URDF cannot say (which frames are feet, the nominal pose).

Everything physical (masses, inertias, joint limits, geometry) is read from
the URDF through Drake, so the URDF alone defines the robot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from importlib import resources
from pathlib import Path

import numpy as np

from footfall.errors import FootfallError, UnknownNameError

GRAVITY = np.array([0.0, 0.0, -9.81])  # [m/s^2], world frame
#: The simulation's tracking controllers a robot may name (footfall.sim.run.CONTROLLERS).
CONTROLLERS = ("lqr", "pd", "mpc")


def mirror_name(name: str) -> str:
    """The name of a part's mirror image: "left" and "right" swapped."""
    return name.replace("left", "\0").replace("right", "left").replace("\0", "right")


def mirror_indices(names) -> tuple[list[int], list[str]]:
    """Per name, the index of its mirror image's name in `names`
    (:func:`mirror_name`), and the names whose mirror image is missing
    (their index is -1)."""
    names = list(names)
    missing = [n for n in names if mirror_name(n) not in names]
    return [names.index(mirror_name(n)) if n not in missing else -1 for n in names], missing


@dataclass(frozen=True)
class Foot:
    """A foot: a sphere at the end of a leg, and how it touches the ground.

    Attributes:
        name: short name used in schedules and plan files ("front").
        frame: name of the body frame the foot is fixed in.
        point: the planned contact point in that frame [m]: the bottom of the
            foot sphere for a point foot, its centre for a rolling one.
        hip_joint: the joint at the top of this leg.
        leg_length: the farthest the foot reaches from the hip axis [m].
        radius: the foot sphere's radius [m].
        rolling: True if the sphere rolls on the ground (its centre stays
            `radius` above the ground and the contact point moves as the
            sphere turns); False for a point foot, pinned at `point`.
    """

    name: str
    frame: str
    point: tuple[float, float, float]
    hip_joint: str
    leg_length: float
    radius: float = 0.0
    rolling: bool = False

    @property
    def centre(self) -> np.ndarray:
        """The foot sphere's centre in `frame` [m]."""
        offset = 0.0 if self.rolling else self.radius
        return np.asarray(self.point, dtype=float) + [0.0, 0.0, offset]

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "frame": self.frame,
            "point": [float(c) for c in self.point],
            "hip_joint": self.hip_joint,
            "leg_length": float(self.leg_length),
            "radius": float(self.radius),
            "rolling": bool(self.rolling),
        }


@dataclass(frozen=True)
class Robot:
    """A legged robot the planners can use.

    Attributes:
        name: registry name.
        description: one line for ``footfall robots``.
        urdf: the URDF: a path inside the ``footfall`` package, or absolute.
        body: name of the floating base link.
        base_joint: name of the joint that connects the body to the world.
        feet: the feet, in schedule order.
        body_box: half extents (x, y, z) of the body's collision box [m],
            used for the body-ground clearance constraint.
        nominal: standing pose by position name; unnamed positions are zero.
        planar: True when the robot moves in the x-z plane only.
        nlp_options: this robot's defaults for :class:`footfall.nlp.NlpOptions`
            fields (a gait's preset and explicit options override them).
        miqp_options: this robot's defaults for
            :class:`footfall.miqp.CrossingTask` fields (explicit settings
            override them).
        controller: the simulation's tracking controller for this robot
            ("lqr", "pd" or "mpc", see :func:`footfall.sim.simulate`).
    """

    name: str
    description: str
    urdf: str
    body: str
    base_joint: str
    feet: tuple[Foot, ...]
    body_box: tuple[float, float, float]
    nominal: dict[str, float] = field(default_factory=dict)
    planar: bool = True
    nlp_options: dict = field(default_factory=dict)
    miqp_options: dict = field(default_factory=dict)
    controller: str = "lqr"

    @property
    def foot_radius(self) -> float:
        """The largest foot sphere radius [m]."""
        return max(f.radius for f in self.feet)

    def to_dict(self) -> dict:
        """Everything it takes to make this robot again (see :meth:`from_dict`);
        the URDF as an absolute path unless it ships in the package."""
        return {
            "name": self.name,
            "description": self.description,
            "urdf": self.urdf if not Path(self.urdf).is_absolute() else str(self.urdf_path),
            "body": self.body,
            "base_joint": self.base_joint,
            "feet": [f.to_dict() for f in self.feet],
            "body_box": [float(c) for c in self.body_box],
            "nominal": {k: float(v) for k, v in self.nominal.items()},
            "planar": bool(self.planar),
            "nlp_options": dict(self.nlp_options),
            "miqp_options": dict(self.miqp_options),
            "controller": self.controller,
        }

    @classmethod
    def from_dict(cls, data: dict, source: str = "robot") -> Robot:
        """The robot :meth:`to_dict` describes; a bad description (a missing
        field, a value of the wrong type or size, a URDF that does not load or
        lacks a link or joint the description names) raises FootfallError."""

        def bad(what: str, value, want: str) -> FootfallError:
            return FootfallError(f"{source}: {what} must be {want}, got {value!r}")

        def text(value, what: str, *, empty: bool = False) -> str:
            if not isinstance(value, str) or not (empty or value):
                raise bad(what, value, "a string" if empty else "a non-empty string")
            return value

        def number(value, what: str, low: float = -math.inf, *, open_low: bool = False):
            if (
                not isinstance(value, (int, float))
                or isinstance(value, bool)
                or not math.isfinite(value)
                or value < low
                or (open_low and value == low)
            ):
                want = (
                    "a finite number"
                    if low == -math.inf
                    else (f"a finite number {'>' if open_low else '>='} {low:g}")
                )
                raise bad(what, value, want)
            return float(value)

        def vector(value, what: str, low: float = -math.inf, open_low: bool = False):
            if not isinstance(value, (list, tuple)) or len(value) != 3:
                raise bad(what, value, "a list of 3 numbers")
            return tuple(number(c, what, low, open_low=open_low) for c in value)

        def flag(value, what: str) -> bool:
            if not isinstance(value, bool):
                raise bad(what, value, "true or false")
            return value

        def table(value, what: str) -> dict:
            if not isinstance(value, dict):
                raise bad(what, value, "a JSON object")
            return value

        try:
            feet_data = data["feet"]
            if not isinstance(feet_data, (list, tuple)) or not feet_data:
                raise bad("feet", feet_data, "a non-empty list of feet")
            feet = []
            for k, f in enumerate(feet_data):
                f = table(f, f"feet[{k}]")
                feet.append(
                    Foot(
                        name=text(f["name"], f"feet[{k}].name"),
                        frame=text(f["frame"], f"feet[{k}].frame"),
                        point=vector(f["point"], f"feet[{k}].point"),
                        hip_joint=text(f["hip_joint"], f"feet[{k}].hip_joint"),
                        leg_length=number(
                            f["leg_length"], f"feet[{k}].leg_length", 0.0, open_low=True
                        ),
                        radius=number(f.get("radius", 0.0), f"feet[{k}].radius", 0.0),
                        rolling=flag(f.get("rolling", False), f"feet[{k}].rolling"),
                    )
                )
            names = [f.name for f in feet]
            if len(set(names)) != len(names):
                raise bad("the feet's names", names, "different from each other")
            nominal = table(data.get("nominal", {}), "nominal")
            controller = text(data.get("controller", "lqr"), "controller")
            if controller not in CONTROLLERS:
                raise bad("controller", controller, f"one of {', '.join(CONTROLLERS)}")
            robot = cls(
                name=text(data["name"], "name"),
                description=text(data.get("description", ""), "description", empty=True),
                urdf=text(data["urdf"], "urdf"),
                body=text(data["body"], "body"),
                base_joint=text(data["base_joint"], "base_joint"),
                feet=tuple(feet),
                body_box=vector(data["body_box"], "body_box", 0.0, open_low=True),
                nominal={
                    text(k, "a nominal position name"): number(v, f"nominal[{k!r}]")
                    for k, v in nominal.items()
                },
                planar=flag(data.get("planar", True), "planar"),
                nlp_options=dict(table(data.get("nlp_options", {}), "nlp_options")),
                miqp_options=dict(table(data.get("miqp_options", {}), "miqp_options")),
                controller=controller,
            )
        except KeyError as e:
            raise FootfallError(
                f"{source}: not a robot description: it lacks {e.args[0]!r} "
                "(see `footfall robots --json NAME` for a complete one)"
            ) from None
        if not robot.urdf_path.is_file():
            raise FootfallError(f"{source}: robot {robot.name!r} has no URDF at {robot.urdf_path}")
        robot._check_urdf(source)
        return robot

    def _check_urdf(self, source: str) -> None:
        """Refuse a URDF Drake cannot load, or one without the body, base joint,
        foot frames, hip joints and nominal positions this robot names."""
        try:
            plant = self.make_plant()
        except RuntimeError as e:
            first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
            raise FootfallError(
                f"{source}: cannot load the URDF {self.urdf_path}: {first}"
            ) from None
        joints = [self.base_joint] + [f.hip_joint for f in self.feet]
        missing = [f"link {self.body!r}"] if not plant.HasBodyNamed(self.body) else []
        missing += [f"joint {j!r}" for j in joints if not plant.HasJointNamed(j)]
        missing += [f"frame {f.frame!r}" for f in self.feet if not plant.HasFrameNamed(f.frame)]
        if missing:
            raise FootfallError(
                f"{source}: the URDF {self.urdf_path.name} has no {', '.join(missing)}"
            )
        positions = set(plant.GetPositionNames(add_model_instance_prefix=False))
        unknown = sorted(set(self.nominal) - positions)
        if unknown:
            raise FootfallError(
                f"{source}: nominal names {unknown}, not positions of the URDF "
                f"({', '.join(sorted(positions))})"
            )

    @property
    def urdf_path(self) -> Path:
        """Absolute path of the URDF."""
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

    def leg_joints(self, plant, foot: Foot) -> list:
        """The joints of ``plant`` from this robot's body down to ``foot``'s
        frame, hip first (Drake Joint objects); a foot that does not hang from
        the body raises FootfallError."""
        body = plant.GetFrameByName(foot.frame).body()
        root = plant.GetBodyByName(self.body).index()
        by_child = {
            plant.get_joint(j).child_body().index(): plant.get_joint(j)
            for j in plant.GetJointIndices()
        }
        chain = []
        while body.index() != root:
            if body.index() not in by_child:
                raise FootfallError(
                    f"robot {self.name!r}: foot {foot.name!r} (link {foot.frame!r}) does not "
                    f"hang from the body {self.body!r}"
                )
            joint = by_child[body.index()]
            chain.append(joint)
            body = joint.parent_body()
        return chain[::-1]

    @cached_property
    def _facts(self) -> dict:
        plant = self.make_plant()
        context = plant.CreateDefaultContext()
        actuators = [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices()]
        lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
        bent_lower, bent_upper = lower.copy(), upper.copy()
        home = self._home(list(plant.GetPositionNames(add_model_instance_prefix=False)))
        for foot in self.feet:
            for joint in self.leg_joints(plant, foot)[1:]:
                # a joint down the leg (a knee) sits along its parent link; a
                # hip's second axis (pitch after roll) only beside it
                offset = joint.frame_on_parent().GetFixedPoseInBodyFrame().translation()
                if np.hypot(offset[0], offset[2]) < 1e-6:
                    continue
                i = joint.position_start()
                if home[i] > 0:
                    bent_lower[i] = max(bent_lower[i], 0.0)
                elif home[i] < 0:
                    bent_upper[i] = min(bent_upper[i], 0.0)
        return {
            # a tuple, so that limits() (the URDF's own) does not list it
            "bend_limits": (bent_lower, bent_upper),
            "actuated": [(a.joint().name(), a.joint().velocity_start()) for a in actuators],
            "position_names": list(plant.GetPositionNames(add_model_instance_prefix=False)),
            "velocity_names": list(plant.GetVelocityNames(add_model_instance_prefix=False)),
            "mass": float(plant.CalcTotalMass(context)),
            "q_lower": lower,
            "q_upper": upper,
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
    def actuated_joints(self) -> list[tuple[str, int]]:
        """(joint name, velocity index) of each actuator, in actuator order."""
        return list(self._facts["actuated"])

    @property
    def mass(self) -> float:
        """Total mass [kg]."""
        return self._facts["mass"]

    def limits(self) -> dict[str, np.ndarray]:
        """Joint limits from the URDF: q [rad or m], v [rad/s or m/s], effort [N m]."""
        return {k: v.copy() for k, v in self._facts.items() if isinstance(v, np.ndarray)}

    def bend_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """The planners' position bounds: the URDF's limits, with every joint
        beyond a hip kept on the side of zero its standing angle is on (a knee
        bends one way, as when standing; the URDF's range lets it fold through
        straight to the other) [rad or m]."""
        lower, upper = self._facts["bend_limits"]
        return lower.copy(), upper.copy()

    def nominal_q(self) -> np.ndarray:
        """The standing pose as a position vector (the paper's q0)."""
        return self._home(self.position_names)

    def _home(self, names: list[str]) -> np.ndarray:
        q = np.zeros(len(names))
        for key, value in self.nominal.items():
            q[names.index(key)] = value
        return q

    def index(self, position_name: str) -> int:
        return self.position_names.index(position_name)

    def mirror(self) -> tuple[np.ndarray, np.ndarray, list[int]]:
        """The robot reflected left to right (world y -> -y): signed
        permutations Mq [nq, nq] and Mv [nv, nv], with Mq q and Mv v the
        mirrored state, and per foot the index of its mirror foot. A spatial
        robot's left and right parts are paired by name (:func:`mirror_name`);
        a planar robot, or parts that are not mirror images, raise FootfallError."""
        Mq, Mv, pairs = self._mirror
        return Mq.copy(), Mv.copy(), list(pairs)

    @cached_property
    def _mirror(self):
        from pydrake.multibody.tree import QuaternionFloatingJoint, RevoluteJoint

        plant = self.make_plant()
        base = plant.GetJointByName(self.base_joint)
        if self.planar or not isinstance(base, QuaternionFloatingJoint):
            raise FootfallError(
                f"robot {self.name!r} has no free body with a left and right to mirror"
            )
        Mq = np.zeros((plant.num_positions(), plant.num_positions()))
        Mv = np.zeros((plant.num_velocities(), plant.num_velocities()))
        a, b = base.position_start(), base.velocity_start()
        # the base: y -> -y; a reflection turns roll and yaw around, not pitch
        for k, sign in enumerate((1, -1, 1, -1, 1, -1, 1)):  # quaternion (w, x, y, z), x, y, z
            Mq[a + k, a + k] = sign
        for k, sign in enumerate((-1, 1, -1, 1, -1, 1)):  # angular, linear velocity
            Mv[b + k, b + k] = sign
        S = np.diag([1.0, -1.0, 1.0])
        for index in plant.GetJointIndices(self.model_instance(plant)):
            joint = plant.get_joint(index)
            if joint.index() == base.index() or joint.num_positions() == 0:
                continue
            other_name = mirror_name(joint.name())
            if not isinstance(joint, RevoluteJoint) or not plant.HasJointNamed(other_name):
                raise FootfallError(
                    f"robot {self.name!r}: joint {joint.name()!r} has no revolute mirror joint "
                    f"{other_name!r}; mirroring pairs left and right joints by name"
                )
            other = plant.GetJointByName(other_name)
            # reflecting a turn by t about the axis a gives a turn by t about -S a
            dot = float(np.asarray(other.revolute_axis()) @ S @ np.asarray(joint.revolute_axis()))
            if abs(abs(dot) - 1.0) > 1e-9:
                raise FootfallError(
                    f"robot {self.name!r}: joints {joint.name()!r} and {other_name!r} are not "
                    "mirror images (their axes do not reflect onto each other)"
                )
            Mq[other.position_start(), joint.position_start()] = -dot
            Mv[other.velocity_start(), joint.velocity_start()] = -dot
        pairs, missing = mirror_indices(self.foot_names)
        if missing:
            raise FootfallError(f"robot {self.name!r}: feet {missing} have no mirror feet")
        return Mq, Mv, pairs

    def body_corners(self) -> list[tuple[float, float, float]]:
        """The lower corners of the body's collision box in the body frame [m]
        (front, back; a spatial robot's left and right of each), which the
        planners keep above the ground."""
        bx, by, bz = self.body_box
        if self.planar:
            return [(bx, 0.0, -bz), (-bx, 0.0, -bz)]
        return [(x, y, -bz) for x in (bx, -bx) for y in (by, -by)]


PLANAR_LITTLEDOG = Robot(
    name="planar_littledog",
    description=(
        "the paper's model: 1.8 kg body, two straight 0.1 m legs of 0.47 kg with one "
        "hip actuator each (2 actuated joints), point feet"
    ),
    urdf="models/planar_littledog.urdf",
    body="body",
    base_joint="base",
    feet=(
        Foot("front", "front_leg", (0.0, 0.0, -0.1), "front_hip", 0.1, radius=0.01),
        Foot("back", "back_leg", (0.0, 0.0, -0.1), "back_hip", 0.1, radius=0.01),
    ),
    body_box=(0.165, 0.055, 0.025),
    nominal={"base_y": 0.1},
)

#: LittleDog's home pose (LITTLEDOG.md), in footfall's angle convention
_HOME = {
    "base_y": 0.1487,
    "front_hip_q": -1.0,
    "front_knee_q": 1.55,
    "back_hip_q": 1.0,
    "back_knee_q": -1.55,
}

SAGITTAL_LITTLEDOG = Robot(
    name="sagittal_littledog",
    description=(
        "LittleDog's real legs in the sagittal plane: 2.75 kg, hip and knee per leg "
        "(4 actuated joints), rolling 10.3 mm foot spheres"
    ),
    urdf="models/sagittal_littledog.urdf",
    body="body",
    base_joint="base",
    feet=(
        Foot("front", "front_lower_leg", (-0.0265, 0.0, -0.0985), "front_hip", 0.177, 0.0103, True),
        Foot("back", "back_lower_leg", (0.0265, 0.0, -0.0985), "back_hip", 0.177, 0.0103, True),
    ),
    body_box=(0.165, 0.055, 0.025),
    nominal=_HOME,
    # rigid contact (no push on a foot over the interval in which it lifts
    # off), landings at most 0.5 m/s, the body at least 0.11 m up and 20% of
    # each motor's torque left to the tracking controller
    # swing feet at most 0.7 m/s on average in the mixed-integer plan: at the
    # default 1 m/s its stepping_stones crossing takes 0.35 m steps that the
    # legs make only by folding a knee through straight (lab/notebook.md)
    miqp_options={"swing_speed": 0.7},
    nlp_options={
        "force_gating": "both",
        "touchdown_speed": 0.5,
        "min_com_height": 0.11,
        "effort_fraction": 0.8,
    },
    # the knee walk stays up under joint PD with the plan's torques; the LQR
    # and the QP let a shank hit the ground within a stride (lab/notebook.md)
    controller="pd",
)


_LEGS = ("front_left", "front_right", "back_left", "back_right")


def _littledog_foot(leg: str) -> Foot:
    """A 3D LittleDog foot: the bottom of its sphere, a point foot."""
    x = -0.0265 if leg.startswith("front") else 0.0265
    return Foot(leg, f"{leg}_lower_leg", (x, 0.0, -0.1088), f"{leg}_hip_roll", 0.177, 0.0103)


LITTLEDOG = Robot(
    name="littledog",
    description=(
        "LittleDog in 3D: 2.75 kg, hip roll, hip pitch and knee per leg (12 actuated "
        "joints), point feet at the bottom of its 10.3 mm foot spheres"
    ),
    urdf="models/littledog.urdf",
    body="body",
    base_joint="body",  # Drake's name for a free body's floating joint
    feet=tuple(_littledog_foot(leg) for leg in _LEGS),
    body_box=(0.165, 0.055, 0.025),
    # LittleDog's home pose (LITTLEDOG.md): feet on the ground
    nominal={
        "body_qw": 1.0,
        "body_z": 0.1457,
        **{f"{leg}_hip_roll_q": 0.1 if "left" in leg else -0.1 for leg in _LEGS},
        **{f"{leg}_hip_pitch_q": 1.0 if "front" in leg else -1.0 for leg in _LEGS},
        **{f"{leg}_knee_q": -1.55 if "front" in leg else 1.55 for leg in _LEGS},
    },
    planar=False,
    # rigid contact (no push on a foot over the interval in which it lifts
    # off), and the COM at least 0.11 m up, as on the sagittal LittleDog
    nlp_options={"force_gating": "both", "min_com_height": 0.11},
    # the knee robot's controller: feed-forward with the plan's forces + joint PD
    controller="pd",
)

ROBOTS: dict[str, Robot] = {r.name: r for r in (PLANAR_LITTLEDOG, SAGITTAL_LITTLEDOG, LITTLEDOG)}


def get_robot(name: str | Robot) -> Robot:
    """Look a robot up by name, or read a robot file (``*.json``, see
    :func:`load_robot`); an unknown name lists the known ones."""
    if isinstance(name, Robot):
        return name
    if str(name).endswith(".json"):
        return load_robot(name)
    try:
        return ROBOTS[name]
    except KeyError:
        raise UnknownNameError("robot", name, list(ROBOTS)) from None


def load_robot(path: str | Path) -> Robot:
    """A robot from a JSON file of :meth:`Robot.to_dict`'s fields; a relative
    ``urdf`` is read from the file's folder. ``footfall robots --json NAME``
    prints a shipped robot's file to start from."""
    import json

    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except OSError as e:
        raise FootfallError(f"cannot read robot file {path}: {e.strerror}") from None
    except UnicodeDecodeError:
        raise FootfallError(f"robot file {path} is not text (a JSON robot file is)") from None
    except json.JSONDecodeError as e:
        raise FootfallError(f"robot file {path} is not JSON: {e}") from None
    if not isinstance(data, dict):
        raise FootfallError(f"robot file {path}: expected a JSON object of robot fields")
    urdf = data.get("urdf")
    if isinstance(urdf, str) and not Path(urdf).is_absolute():
        local = path.parent / urdf
        if local.is_file():
            data = {**data, "urdf": str(local.resolve())}
    return Robot.from_dict(data, source=f"robot file {path}")
