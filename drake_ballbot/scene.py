"""The simulated world: Mini Cheetah, the ball and the ground in one plant.

`add_scene(builder, scenario)` adds a discrete MultibodyPlant and SceneGraph
to a DiagramBuilder and returns a `Scene` describing what it built;
`set_initial_state(scene, plant_context)` puts the robot in its nominal
stance, feet touching the sphere (or the ground), everything at rest.

Contact (docs/model.md): the ball is compliant hydroelastic on a rigid
hydroelastic ground.  Feet are point contact by default (no hydroelastic
properties, so Drake falls back to point contact against the ball and the
ground); with `plant.feet_contact: hydroelastic` the feet are rigid
hydroelastic spheres pressing into the compliant ball (on flat ground,
compliant spheres on the rigid ground).
"""

import dataclasses as dc

import numpy as np
from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    Box,
    CollisionFilterDeclaration,
    Cylinder,
    GeometrySet,
    HalfSpace,
    ProximityProperties,
    RoleAssign,
    Sphere,
)
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    CoulombFriction,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import SpatialInertia

from drake_ballbot import robot

GROUND_SIZE = 60.0  # visual box edge (m); Meshcat does not draw half-spaces.
BALL_COLOR = np.array([0.95, 0.55, 0.15, 1.0])         # orange
BALL_STRIPE_COLOR = np.array([0.12, 0.25, 0.75, 1.0])  # blue
BALL_STRIPE_RADIUS = 1.004   # of the ball's radius: the rim stands out
BALL_STRIPE_WIDTH = 0.08     # of the ball's radius


@dc.dataclass
class Scene:
    """Handles to what `add_scene` built."""
    scenario: object
    plant: object
    scene_graph: object
    robot: object            # ModelInstanceIndex
    ball: object             # ModelInstanceIndex or None (flat ground)
    trunk_body: object
    ball_body: object        # RigidBody or None
    foot_bodies: list
    leg_bodies: list         # thighs and shanks (collision: capsules, knees)

    @property
    def has_ball(self):
        return self.ball is not None

    @property
    def ball_radius(self):
        return self.scenario.ball.radius if self.has_ball else 0.0


def add_scene(builder, scenario, before_finalize=None):
    """Adds plant + SceneGraph for `scenario` to `builder`; returns a Scene.

    `before_finalize(plant, robot_instance)`, when given, runs just before
    the plant is finalized (e.g. to set joint PD gains).
    """
    p = scenario.plant
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(
            time_step=p.time_step,
            contact_model="hydroelastic_with_fallback",
            discrete_contact_approximation=p.discrete_contact_approximation),
        builder)
    robot_instance = robot.add_mini_cheetah(plant)
    trunk = plant.GetBodyByName("body", robot_instance)
    feet = [plant.GetBodyByName(f"{leg}_foot", robot_instance)
            for leg in robot.LEGS]
    legs = [plant.GetBodyByName(f"{leg}_{link}", robot_instance)
            for leg in robot.LEGS for link in ("thigh", "shank")]
    ball_instance = ball_body = None
    if scenario.ball is not None:
        ball_instance, ball_body = _add_ball(plant, scenario.ball)
    _add_ground(plant, scenario.ground.friction)
    _set_robot_contact(plant, scene_graph, trunk, legs, feet, scenario)
    if before_finalize is not None:
        before_finalize(plant, robot_instance)
    plant.Finalize()
    robot.check_state_layout(plant, robot_instance)
    return Scene(scenario=scenario, plant=plant, scene_graph=scene_graph,
                 robot=robot_instance, ball=ball_instance, trunk_body=trunk,
                 ball_body=ball_body, foot_bodies=feet, leg_bodies=legs)


def ball_rotational_inertia(ball):
    """I_b about the centre (scalar, isotropic) for a solid or shell ball."""
    factor = 2.0 / 3.0 if ball.shell else 2.0 / 5.0
    return factor * ball.mass * ball.radius**2


def ball_resolution_hint(ball):
    return ball.resolution_hint or 0.1 * ball.radius


def _add_ball(plant, ball):
    instance = plant.AddModelInstance("ball")
    if ball.shell:
        inertia = SpatialInertia.HollowSphereWithMass(ball.mass, ball.radius)
    else:
        inertia = SpatialInertia.SolidSphereWithMass(ball.mass, ball.radius)
    body = plant.AddRigidBody("ball", instance, inertia)
    props = ProximityProperties()
    AddContactMaterial(dissipation=ball.dissipation,
                       point_stiffness=1e6,
                       friction=CoulombFriction(ball.friction, ball.friction),
                       properties=props)
    AddCompliantHydroelasticProperties(ball_resolution_hint(ball),
                                       ball.hydroelastic_modulus, props)
    plant.RegisterCollisionGeometry(body, RigidTransform(),
                                    Sphere(ball.radius), "ball_collision",
                                    props)
    plant.RegisterVisualGeometry(body, RigidTransform(), Sphere(ball.radius),
                                 "ball_visual", BALL_COLOR)
    # Three stripes along great circles, so that the ball's rotation can be
    # seen: thin discs a little wider than the sphere, whose rims alone
    # show (visual geometry only; the collision sphere is the one above).
    stripe = Cylinder(BALL_STRIPE_RADIUS * ball.radius,
                      BALL_STRIPE_WIDTH * ball.radius)
    for i, R_BS in enumerate((RotationMatrix(),
                              RotationMatrix.MakeXRotation(np.pi / 2),
                              RotationMatrix.MakeYRotation(np.pi / 2))):
        plant.RegisterVisualGeometry(body, RigidTransform(R_BS), stripe,
                                     f"ball_stripe_{i}", BALL_STRIPE_COLOR)
    return instance, body


def _add_ground(plant, friction):
    props = ProximityProperties()
    AddContactMaterial(dissipation=5.0, point_stiffness=1e6,
                       friction=CoulombFriction(friction, friction),
                       properties=props)
    AddRigidHydroelasticProperties(props)
    plant.RegisterCollisionGeometry(plant.world_body(), RigidTransform(),
                                    HalfSpace(), "ground_collision", props)
    plant.RegisterVisualGeometry(
        plant.world_body(), RigidTransform([0, 0, -0.01]),
        Box(GROUND_SIZE, GROUND_SIZE, 0.02), "ground_visual",
        np.array([0.55, 0.6, 0.55, 1.0]))


def _foot_properties(scenario):
    p = scenario.plant
    friction = (scenario.ball.friction if scenario.ball is not None
                else scenario.ground.friction)
    props = ProximityProperties()
    AddContactMaterial(dissipation=p.foot_dissipation,
                       point_stiffness=p.foot_stiffness,
                       friction=CoulombFriction(friction, friction),
                       properties=props)
    if p.feet_contact == "hydroelastic":
        if scenario.ball is not None:
            AddRigidHydroelasticProperties(robot.FOOT_RADIUS, props)
        else:
            AddCompliantHydroelasticProperties(
                robot.FOOT_RADIUS, p.foot_hydroelastic_modulus, props)
    return props


def _set_robot_contact(plant, scene_graph, trunk, legs, feet, scenario):
    """Gives feet, legs and trunk their contact properties; no self-contact.

    Legs and trunk are point contact (no hydroelastic properties) against
    the ball and the ground: they are there so that a leg or the trunk that
    touches either is simulated, and seen by the fall monitor."""
    source = plant.get_source_id()

    def assign(bodies, props):
        for body in bodies:
            for geometry in plant.GetCollisionGeometriesForBody(body):
                scene_graph.AssignRole(source, geometry, props,
                                       RoleAssign.kReplace)

    assign(feet, _foot_properties(scenario))
    body_props = ProximityProperties()
    AddContactMaterial(dissipation=5.0, point_stiffness=1e5,
                       friction=CoulombFriction(0.5, 0.5),
                       properties=body_props)
    assign([trunk] + legs, body_props)
    robot_geometries = GeometrySet()
    for index in plant.GetBodyIndices(trunk.model_instance()):
        robot_geometries.Add(
            plant.GetCollisionGeometriesForBody(plant.get_body(index)))
    scene_graph.collision_filter_manager().Apply(
        CollisionFilterDeclaration().ExcludeWithin(robot_geometries))


# --------------------------------------------------------------------------
# Initial state.


def nominal_stance(scenario):
    """Trunk pose X_WB and the 12 joint angles of the starting stance.

    On the ball the trunk is level above the apex (shifted by
    `initial.robot_offset`), and each foot sits under its hip on the sphere of
    radius R + FOOT_RADIUS, so that the foot sphere touches the ball.  On
    flat ground the feet stand on z = 0.
    """
    init = scenario.initial
    yaw = init.yaw
    R_WB = RotationMatrix.MakeZRotation(yaw)
    xy = np.asarray(init.robot_offset, dtype=float)
    p_WF = np.zeros((4, 3))
    if scenario.ball is not None:
        xy = xy + np.asarray(scenario.ball.initial_position, dtype=float)
    for i in range(4):
        p_WF[i, :2] = xy + R_WB.matrix()[:2, :2] @ robot.p_BF_nominal_xy[i]
    if scenario.ball is None:
        p_WF[:, 2] = robot.FOOT_RADIUS
    else:
        R = scenario.ball.radius
        centre = np.array([*scenario.ball.initial_position, R])
        reach = R + robot.FOOT_RADIUS
        d_sq = np.sum((p_WF[:, :2] - centre[:2])**2, axis=1)
        if np.any(d_sq >= reach**2):
            raise ValueError("initial.robot_offset puts a foot beyond the "
                             "ball's edge")
        p_WF[:, 2] = centre[2] + np.sqrt(reach**2 - d_sq)
    z = p_WF[:, 2].mean() + init.stance_height
    X_WB = RigidTransform(R_WB, [xy[0], xy[1], z])
    p_BF = np.array([X_WB.inverse() @ p for p in p_WF])
    return X_WB, robot.stance_joint_angles(p_BF)


def set_initial_state(scene, plant_context):
    """Writes the starting state of robot and ball into `plant_context`."""
    plant = scene.plant
    X_WB, q_joints = nominal_stance(scene.scenario)
    q = np.zeros(plant.num_positions(scene.robot))
    q[7:] = q_joints
    q[:4] = RollPitchYaw(X_WB.rotation()).ToQuaternion().wxyz()
    q[4:7] = X_WB.translation()
    plant.SetPositions(plant_context, scene.robot, q)
    plant.SetVelocities(plant_context, scene.robot,
                        np.zeros(plant.num_velocities(scene.robot)))
    if scene.has_ball:
        ball = scene.scenario.ball
        plant.SetFreeBodyPose(
            plant_context, scene.ball_body,
            RigidTransform([*ball.initial_position, ball.radius]))
        plant.SetVelocities(plant_context, scene.ball, np.zeros(6))



