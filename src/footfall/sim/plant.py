"""The simulated world: the robot's URDF in a discrete MultibodyPlant, plus the
ground the plan was made for.

Ground: the plan's :class:`~footfall.terrain.Terrain` (horizontal contact
segments). A single segment wider than :data:`HALF_SPACE_WIDTH` becomes a
half-space at its height; anything else (gaps, steps) becomes one box per
segment, top face at the segment's height, 1 m deep and 1 m wide in y.

Contact models (Drake's names in brackets):

* ``"point"`` [``point``]: compliant point contact everywhere.
* ``"hydroelastic"`` [``hydroelastic_with_fallback``]: the ground is *rigid*
  hydroelastic and the two foot spheres are *compliant* hydroelastic, the pair
  Drake can make a contact surface for. The body box has no hydroelastic
  properties, so a body-ground touch falls back to point contact. Whether
  hydroelastic contact really happened is counted during the run from
  ``ContactResults.num_hydroelastic_contacts()`` and reported, never assumed.

The plant is discrete (``time_step`` 1e-3 s by default) with the ``lagged``
(or ``sap``) contact approximation: both honour actuator PD gains, unlike
TAMSI, which silently ignores them.
"""

from __future__ import annotations

import contextlib
import logging
from dataclasses import dataclass, field

import numpy as np

from footfall.errors import ParameterError
from footfall.robot import Robot
from footfall.terrain import Terrain

CONTACT_MODELS = {"point": "point", "hydroelastic": "hydroelastic_with_fallback"}
DISCRETE_APPROXIMATIONS = ("lagged", "sap", "similar")
HALF_SPACE_WIDTH = 50.0  # [m] a segment at least this wide is "the whole ground"
GROUND_DEPTH = 1.0  # [m] depth of a ground box below its top face
GROUND_WIDTH_Y = 1.0  # [m] y extent of a ground box

# Compliant foot material for hydroelastic contact. With a 0.01 m sphere,
# 1e7 Pa sinks about 1-2 mm under the robot's whole weight on one foot.
FOOT_HYDROELASTIC_MODULUS = 1.0e7  # [Pa]
FOOT_RESOLUTION_HINT = 0.004  # [m] mesh size of the compliant sphere
HUNT_CROSSLEY_DISSIPATION = 2.0  # [s/m]


@dataclass
class World:
    """Handles into a built (not yet simulated) diagram."""

    diagram: object
    plant: object
    scene_graph: object
    robot_instance: object
    contact: str  # "point" | "hydroelastic" as asked
    drake_contact_model: str  # the plant's contact model name
    friction: float  # Coulomb mu of every contact pair [-]
    terrain: Terrain  # the ground it was built from
    foot_geometries: dict[str, object] = field(default_factory=dict)  # foot name -> GeometryId
    body_geometries: list = field(default_factory=list)  # non-foot robot geometries
    ground_geometries: list = field(default_factory=list)
    mass_scale: float = 1.0
    extras: dict = field(default_factory=dict)  # named systems added by the caller


@contextlib.contextmanager
def quiet_drake(level: int = logging.ERROR):
    """Silence Drake's Python-logged chatter (e.g. "rigid half spaces are not
    supported for deformable contact", which does not concern us, or
    Meshcat's "listening for connections") inside the block."""
    logger = logging.getLogger("drake")
    old = logger.level
    logger.setLevel(level)
    try:
        yield
    finally:
        logger.setLevel(old)


def build_world(
    robot: Robot,
    terrain: Terrain,
    *,
    contact: str = "point",
    friction: float = 1.0,
    time_step: float = 1e-3,
    discrete_approximation: str = "lagged",
    pd_gains: tuple[float, float] | None = None,
    builder=None,
    before_finalize=None,
) -> World:
    """Add plant + scene graph with the robot and ground to ``builder``.

    Args:
        robot: the robot (its URDF is parsed as is).
        terrain: the ground (the plan's terrain).
        contact: "point" or "hydroelastic".
        friction: Coulomb coefficient mu for every pair [-] (both static and
            dynamic; the same mu on both geometries, so Drake's combination
            rule gives exactly mu).
        time_step: discrete plant step [s].
        discrete_approximation: "lagged" or "sap" ("similar" also honours gains).
        pd_gains: (kp [N m/rad], kd [N m s/rad]) to give every actuator an
            implicit PD controller (then the plant's desired-state input port
            must be connected); None for torque-only actuators.
        builder: a DiagramBuilder to add to (a new one if None).
        before_finalize: optional ``callable(plant)`` run just before
            ``Finalize`` (e.g. to add more models); its return value is kept in
            ``World.extras["before_finalize"]``.

    Returns a :class:`World` whose ``diagram`` is None: the caller adds its
    controller and builds the diagram.
    """
    from pydrake.multibody.plant import (
        AddMultibodyPlant,
        CoulombFriction,
        MultibodyPlantConfig,
    )
    from pydrake.systems.framework import DiagramBuilder

    if contact not in CONTACT_MODELS:
        raise ParameterError(
            f"unknown contact model {contact!r}; choose one of: {', '.join(CONTACT_MODELS)}"
        )
    if discrete_approximation not in DISCRETE_APPROXIMATIONS:
        raise ParameterError(
            f"discrete contact approximation {discrete_approximation!r} is not allowed; use one of "
            f"{', '.join(DISCRETE_APPROXIMATIONS)} (TAMSI would silently ignore the PD gains)"
        )
    if not np.isfinite(friction) or friction <= 0:
        raise ParameterError(f"friction mu must be positive, got {friction}")
    if not np.isfinite(time_step) or not 1e-5 <= time_step <= 1e-2:
        raise ParameterError(f"time step must be within [1e-5, 1e-2] s, got {time_step}")

    builder = builder or DiagramBuilder()
    config = MultibodyPlantConfig(
        time_step=time_step,
        contact_model=CONTACT_MODELS[contact],
        discrete_contact_approximation=discrete_approximation,
    )
    with quiet_drake():
        plant, scene_graph = AddMultibodyPlant(config, builder)
    instance = robot.add_to(plant)
    mu = CoulombFriction(friction, friction)
    foot_geoms, body_geoms = _robot_contact(plant, scene_graph, robot, instance, contact, mu)
    _legs_pass_the_body(plant, scene_graph, robot, instance)
    ground_geoms = _add_ground(plant, terrain, contact, mu)
    if pd_gains is not None:
        from pydrake.multibody.tree import PdControllerGains

        # (The per-instance index list is only filled in by Finalize.)
        for index in plant.GetJointActuatorIndices():
            if plant.get_joint_actuator(index).model_instance() != instance:
                continue
            plant.get_mutable_joint_actuator(index).set_controller_gains(
                PdControllerGains(p=float(pd_gains[0]), d=float(pd_gains[1]))
            )
    extras = {}
    if before_finalize is not None:
        extras["before_finalize"] = before_finalize(plant)
    with quiet_drake():
        plant.Finalize()
    return World(
        diagram=None,
        plant=plant,
        scene_graph=scene_graph,
        robot_instance=instance,
        contact=contact,
        drake_contact_model=CONTACT_MODELS[contact],
        friction=float(friction),
        terrain=terrain,
        foot_geometries=foot_geoms,
        body_geometries=body_geoms,
        ground_geometries=ground_geoms,
        extras=extras,
    )


def _robot_contact(plant, scene_graph, robot: Robot, instance, contact: str, mu):
    """Give every collision geometry of the robot friction ``mu`` (and the
    feet compliant hydroelastic properties for ``contact="hydroelastic"``);
    return (foot name -> geometry id, the other geometry ids)."""
    from pydrake.geometry import AddCompliantHydroelasticProperties, ProximityProperties

    inspector = scene_graph.model_inspector()
    source = plant.get_source_id()

    foot_frames = {f.frame: f.name for f in robot.feet}
    foot_geoms: dict[str, object] = {}
    body_geoms = []
    for index in plant.GetBodyIndices(instance):
        body = plant.get_body(index)
        for gid in plant.GetCollisionGeometriesForBody(body):
            props = ProximityProperties(inspector.GetProximityProperties(gid))
            _set(props, "material", "coulomb_friction", mu)
            _set(props, "material", "hunt_crossley_dissipation", HUNT_CROSSLEY_DISSIPATION)
            if body.name() in foot_frames and _is_foot_sphere(
                inspector, gid, robot.foot(foot_frames[body.name()])
            ):
                foot_geoms[foot_frames[body.name()]] = gid
                if contact == "hydroelastic":
                    AddCompliantHydroelasticProperties(
                        FOOT_RESOLUTION_HINT, FOOT_HYDROELASTIC_MODULUS, props
                    )
            else:
                body_geoms.append(gid)
            scene_graph.AssignRole(source, gid, props, _replace())
    missing = [f.name for f in robot.feet if f.name not in foot_geoms]
    if missing:
        raise ParameterError(
            f"robot {robot.name}: no collision geometry on the frames of feet {missing}; "
            "the URDF needs a <collision> on each foot link"
        )
    return foot_geoms, body_geoms


def _add_ground(plant, terrain: Terrain, contact: str, mu) -> list:
    """The ground on the world body: a half-space for one wide flat region,
    else one box per terrain region (rigid hydroelastic for
    ``contact="hydroelastic"``); returns the collision geometry ids."""
    from pydrake.geometry import AddRigidHydroelasticProperties, Box, HalfSpace, ProximityProperties
    from pydrake.math import RigidTransform

    ground_props = ProximityProperties()
    ground_props.AddProperty("material", "coulomb_friction", mu)
    ground_props.AddProperty("material", "hunt_crossley_dissipation", HUNT_CROSSLEY_DISSIPATION)
    if contact == "hydroelastic":
        AddRigidHydroelasticProperties(ground_props)
    world = plant.world_body()
    ground_geoms = []
    colour = np.array([0.55, 0.6, 0.5, 1.0])
    regions = terrain.regions
    if len(regions) == 1 and regions[0].width >= HALF_SPACE_WIDTH:
        h = regions[0].height
        X = RigidTransform([0.0, 0.0, h])
        with quiet_drake():
            ground_geoms.append(
                plant.RegisterCollisionGeometry(world, X, HalfSpace(), "ground", ground_props)
            )
        plant.RegisterVisualGeometry(
            world,
            RigidTransform([0.0, 0.0, h - 0.005]),
            Box(min(regions[0].width, 20.0), GROUND_WIDTH_Y, 0.01),
            "ground_visual",
            colour,
        )
    else:
        for k, r in enumerate(regions):
            X = RigidTransform([0.5 * (r.x_min + r.x_max), 0.0, r.height - 0.5 * GROUND_DEPTH])
            shape = Box(r.width, GROUND_WIDTH_Y, GROUND_DEPTH)
            ground_geoms.append(
                plant.RegisterCollisionGeometry(world, X, shape, f"ground_{k}", ground_props)
            )
            plant.RegisterVisualGeometry(world, X, shape, f"ground_visual_{k}", colour)
    return ground_geoms


def scale_masses(plant, context, scale: float) -> None:
    """Scale every robot body's mass and inertia by ``scale`` in ``context``
    (the centre of mass of each body stays where it is)."""
    from pydrake.multibody.tree import SpatialInertia

    if not np.isfinite(scale) or scale <= 0:
        raise ParameterError(f"mass scale must be positive, got {scale}")
    for i in range(1, plant.num_bodies()):
        body = plant.get_body(_body_index(i))
        M = body.CalcSpatialInertiaInBodyFrame(context)
        if M.get_mass() <= 0:
            continue
        scaled = SpatialInertia(
            M.get_mass() * scale, M.get_com(), M.get_unit_inertia(), skip_validity_check=False
        )
        body.SetSpatialInertiaInBodyFrame(context, scaled)


def _body_index(i: int):
    from pydrake.multibody.tree import BodyIndex

    return BodyIndex(i)


def _set(props, group: str, name: str, value) -> None:
    if props.HasProperty(group, name):
        props.UpdateProperty(group, name, value)
    else:
        props.AddProperty(group, name, value)


def _replace():
    from pydrake.geometry import RoleAssign

    return RoleAssign.kReplace


def _is_foot_sphere(inspector, gid, foot) -> bool:
    """Whether collision geometry `gid` is `foot`'s sphere (the shank on the
    same link is not a foot)."""
    from pydrake.geometry import Sphere

    shape = inspector.GetShape(gid)
    centre = inspector.GetPoseInFrame(gid).translation()
    return isinstance(shape, Sphere) and np.allclose(centre, foot.centre, atol=1e-6)


def _legs_pass_the_body(plant, scene_graph, robot, instance) -> None:
    """The legs of a sagittal model hang beside the body (a real quadruped's
    do): their collision geometry does not collide with the body's. Nor do
    two legs' with each other: the shank capsules are ground-clearance
    envelopes (LittleDog's stand upright under the foot, 26.5 mm off the rod
    at the knee), and against each other they touch where the rods are still
    apart (in the 3D walking trot's plan the same-side capsules come within
    5 mm, the rods no closer than 31 mm)."""
    from pydrake.geometry import CollisionFilterDeclaration, GeometrySet

    main = plant.GetBodyByName(robot.body, instance)
    legs = [
        plant.get_body(i)
        for i in plant.GetBodyIndices(instance)
        if plant.get_body(i).index() != main.index()
    ]
    body_set = GeometrySet(plant.GetCollisionGeometriesForBody(main))
    leg_set = GeometrySet([g for b in legs for g in plant.GetCollisionGeometriesForBody(b)])
    declaration = CollisionFilterDeclaration().ExcludeBetween(body_set, leg_set)
    per_leg = [
        GeometrySet(
            [
                g
                for joint in robot.leg_joints(plant, foot)
                for g in plant.GetCollisionGeometriesForBody(joint.child_body())
            ]
        )
        for foot in robot.feet
    ]
    for i, a in enumerate(per_leg):
        for b in per_leg[i + 1 :]:
            declaration.ExcludeBetween(a, b)
    scene_graph.collision_filter_manager().Apply(declaration)
