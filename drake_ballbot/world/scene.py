"""The simulated world: Mini Cheetah, the ball and the ground in one plant.

`add_scene(builder, scenario)` adds a discrete MultibodyPlant and SceneGraph
to a DiagramBuilder and returns a `Scene` describing what it built;
`set_initial_state(scene, plant_context)` puts the robot in its nominal
stance, feet touching the sphere (or the ground), everything at rest.

Contact (docs/model.md): the rigid ball is compliant hydroelastic on a rigid
hydroelastic ground; the inflated ball is point contact (no hydroelastic
properties), its stiffness and dissipation, and the feet's, chosen so that
each pair gets inflated.py's (drake_ballbot/world/balls/inflated.py).  Feet are
point contact by default (no hydroelastic properties, so Drake falls back to
point contact against the ball and the ground); with
`plant.feet_contact: hydroelastic` the feet are rigid hydroelastic spheres
pressing into the compliant rigid ball (on flat ground, compliant spheres
on the rigid ground).

The deformable ball (`ball.kind: deformable`) is Drake's FEM sphere
(deformable_ball.py) on a box ground (a half-space does not touch
deformables); the robot's geometries touch it through Drake's deformable
contact whatever their own contact model, and its rigid-layout state comes
from a DeformableBallState system (`Scene.ball_state`).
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

from drake_ballbot.core import robot
from drake_ballbot.core.layouts import Q_JOINTS, Q_POSITION, Q_QUATERNION
from drake_ballbot.core.physics import GRAVITY
from drake_ballbot.world.balls import deformable as deformable_ball, inflated
from drake_ballbot.world.balls.deformable_state import DeformableBallState

GROUND_SIZE = 60.0  # visual box edge (m); Meshcat does not draw half-spaces.
BALL_COLOR = np.array([0.95, 0.55, 0.15, 1.0])         # orange
BALL_STRIPE_COLOR = np.array([0.12, 0.25, 0.75, 1.0])  # blue
BALL_STRIPE_RADIUS = 1.004   # of the ball's radius: the rim stands out
BALL_STRIPE_WIDTH = 0.08     # of the ball's radius
# The ground's point-contact parameters (pairs in series with them).
GROUND_STIFFNESS = 1e6   # N/m
GROUND_DISSIPATION = 5.0  # s/m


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
    # The ball's state in the rigid layout (13: quat wxyz, p_WC, w_WC, v_WC)
    # whatever its kind, and its column names; None on flat ground.
    ball_state: object = None        # OutputPort
    ball_state_names: list = None
    deformable_ball: object = None   # deformable_ball.DeformableBall or None
    # The FEM ball's node positions in world (3N; DeformableBallState's
    # node_positions): the marker tracker's and the replay's input.
    ball_nodes: object = None        # OutputPort, deformable ball only

    @property
    def has_ball(self):
        return self.scenario.ball is not None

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
    ball_instance = ball_body = fem_ball = None
    if is_deformable(scenario):
        fem_ball = add_fem_ball(plant, scenario)
        deformable_ball.add_box_ground(plant, scenario.ground.friction,
                                       dissipation=GROUND_DISSIPATION,
                                       point_stiffness=GROUND_STIFFNESS)
    else:
        if scenario.ball is not None:
            ball_instance, ball_body = add_ball(plant, scenario)
        add_ground(plant, scenario.ground.friction)
    _set_robot_contact(plant, scene_graph, trunk, legs, feet, scenario)
    # Not on the FEM ball: its dimples are simulated, so a shank's contact
    # with it is real.
    if is_inflated(scenario):
        _let_shanks_into_dimples(plant, scene_graph, legs, ball_body)
    if before_finalize is not None:
        before_finalize(plant, robot_instance)
    plant.Finalize()
    robot.check_state_layout(plant, robot_instance)
    scene = Scene(scenario=scenario, plant=plant, scene_graph=scene_graph,
                  robot=robot_instance, ball=ball_instance, trunk_body=trunk,
                  ball_body=ball_body, foot_bodies=feet, leg_bodies=legs,
                  deformable_ball=fem_ball)
    if ball_instance is not None:
        scene.ball_state = plant.get_state_output_port(ball_instance)
        scene.ball_state_names = plant.GetStateNames(ball_instance, False)
    elif fem_ball is not None:
        state = _add_fem_ball_state(builder, plant, fem_ball)
        scene.ball_state = state.GetOutputPort("ball_state")
        scene.ball_nodes = state.GetOutputPort("node_positions")
        scene.ball_state_names = BALL_STATE_NAMES
    return scene


# The rigid ball's plant state names, for the FEM ball's rigid-layout state.
BALL_STATE_NAMES = [f"ball_{n}" for n in (
    "qw", "qx", "qy", "qz", "x", "y", "z", "wx", "wy", "wz", "vx", "vy",
    "vz")]


def _add_fem_ball_state(builder, plant, fem_ball):
    """The DeformableBallState fed by the plant's node positions."""
    state = builder.AddNamedSystem("ball_state", DeformableBallState(
        fem_ball.geometry_id, fem_ball.reference_positions,
        fem_ball.vertex_masses, plant.time_step()))
    builder.Connect(plant.get_deformable_body_configuration_output_port(),
                    state.GetInputPort("deformable_body_configuration"))
    return state


def ball_rotational_inertia(ball):
    """I_b about the centre (scalar) for a solid or shell ball; for the FEM
    ball its mesh's, as Drake's dynamics see a rigid rotation, about the
    rolling (x, y) axes."""
    if ball.kind == "deformable":
        I_B = deformable_ball.mesh_rotational_inertia(
            ball.radius, ball.mass, fem_resolution_hint(ball))
        return 0.5 * (I_B[0, 0] + I_B[1, 1])
    factor = 2.0 / 3.0 if ball.shell else 2.0 / 5.0
    return factor * ball.mass * ball.radius**2


def ball_resolution_hint(ball):
    return ball.resolution_hint or 0.1 * ball.radius


def is_inflated(scenario):
    return scenario.ball is not None and scenario.ball.kind == "inflated"


def is_deformable(scenario):
    return scenario.ball is not None and scenario.ball.kind == "deformable"


def fem_resolution_hint(ball):
    """The FEM mesh's hint: ball.resolution_hint, 0 meaning 0.5 R."""
    return (ball.resolution_hint
            or deformable_ball.default_resolution_hint(ball.radius))


def ball_load(scenario):
    """W = (robot + ball) g (N): what the ball's ground contact carries."""
    return (robot.TOTAL_MASS + scenario.ball.mass) * GRAVITY


def fem_youngs_modulus(scenario):
    """E (Pa): ball.youngs_modulus, or (0) the E whose Hertz sag under W
    equals the inflated ball's ground sag W / (2 pi R p) at ball.pressure
    (deformable_ball.modulus_for_sag, inflated.ground_stiffness)."""
    ball = scenario.ball
    if ball.youngs_modulus > 0.0:
        return ball.youngs_modulus
    load = ball_load(scenario)
    sag = load / inflated.ground_stiffness(ball.radius, ball.pressure)
    return deformable_ball.modulus_for_sag(load, ball.radius, sag,
                                           ball.poissons_ratio)


def fem_sags(scenario, stance_feet=inflated.STANDING_FEET):
    """(ground sag, foot sag) (m) of the FEM ball by Hertz: the centre's
    drop under W on the ground, and a rigid foot sphere's (radius r_f,
    effective radius R r_f / (R + r_f)) under the robot's weight shared
    by `stance_feet` feet."""
    ball = scenario.ball
    E, nu, R, r = (fem_youngs_modulus(scenario), ball.poissons_ratio,
                   ball.radius, robot.FOOT_RADIUS)
    ground = deformable_ball.hertz_sag(ball_load(scenario), R, E, nu)
    foot = deformable_ball.hertz_sag(
        robot.TOTAL_MASS * GRAVITY / stance_feet, R * r / (R + r),
        E, nu)
    return ground, foot


def add_fem_ball(plant, scenario):
    """The FEM ball of `scenario` (deformable_ball.add_deformable_ball),
    resting undeformed on the ground: centre at z = R."""
    ball = scenario.ball
    return deformable_ball.add_deformable_ball(
        plant, ball.radius, ball.mass, fem_youngs_modulus(scenario),
        ball.poissons_ratio, fem_resolution_hint(ball), ball.friction,
        [*ball.initial_position, ball.radius])


def inflated_contact(scenario, stance_feet=inflated.STANDING_FEET):
    """inflated.InflatedContact of the scenario's inflated ball under the
    Mini Cheetah, its feet's sag on `stance_feet` feet."""
    return inflated.inflated_contact(
        scenario.ball, robot_mass=robot.TOTAL_MASS, stance_feet=stance_feet,
        foot_radius=robot.FOOT_RADIUS,
        ground_stiffness_own=GROUND_STIFFNESS,
        ground_dissipation_own=GROUND_DISSIPATION)


def _ball_properties(scenario):
    ball = scenario.ball
    props = ProximityProperties()
    friction = CoulombFriction(ball.friction, ball.friction)
    if is_inflated(scenario):
        # Point contact: no hydroelastic properties, so that the fallback
        # pairs the ball with ground and feet at a stiffness linear in the
        # penetration, as a membrane gives.
        contact = inflated_contact(scenario)
        AddContactMaterial(dissipation=contact.ball_dissipation,
                           point_stiffness=contact.ball_stiffness,
                           friction=friction, properties=props)
        return props
    AddContactMaterial(dissipation=ball.dissipation,
                       point_stiffness=1e6, friction=friction,
                       properties=props)
    AddCompliantHydroelasticProperties(ball_resolution_hint(ball),
                                       ball.hydroelastic_modulus, props)
    return props


def add_ball(plant, scenario):
    """The ball of `scenario` as a free body in its own model instance;
    returns (instance, body)."""
    ball = scenario.ball
    instance = plant.AddModelInstance("ball")
    if ball.shell:
        inertia = SpatialInertia.HollowSphereWithMass(ball.mass, ball.radius)
    else:
        inertia = SpatialInertia.SolidSphereWithMass(ball.mass, ball.radius)
    body = plant.AddRigidBody("ball", instance, inertia)
    props = _ball_properties(scenario)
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


def add_ground(plant, friction):
    props = ProximityProperties()
    AddContactMaterial(dissipation=GROUND_DISSIPATION,
                       point_stiffness=GROUND_STIFFNESS,
                       friction=CoulombFriction(friction, friction),
                       properties=props)
    AddRigidHydroelasticProperties(props)
    plant.RegisterCollisionGeometry(plant.world_body(), RigidTransform(),
                                    HalfSpace(), "ground_collision", props)
    plant.RegisterVisualGeometry(
        plant.world_body(), RigidTransform([0, 0, -0.01]),
        Box(GROUND_SIZE, GROUND_SIZE, 0.02), "ground_visual",
        np.array([0.55, 0.6, 0.55, 1.0]))


def foot_properties(scenario):
    """The feet's proximity properties; on the inflated ball their point
    stiffness and dissipation are those that give the foot-ball pair
    inflated.py's (plant.foot_stiffness and foot_dissipation unused)."""
    p = scenario.plant
    friction = (scenario.ball.friction if scenario.ball is not None
                else scenario.ground.friction)
    stiffness, dissipation = p.foot_stiffness, p.foot_dissipation
    if is_inflated(scenario):
        contact = inflated_contact(scenario)
        stiffness = contact.feet_stiffness
        dissipation = contact.feet_dissipation
    props = ProximityProperties()
    AddContactMaterial(dissipation=dissipation,
                       point_stiffness=stiffness,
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

    assign(feet, foot_properties(scenario))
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


def _let_shanks_into_dimples(plant, scene_graph, legs, ball_body):
    """No shank-ball contact on the inflated ball.  A foot sinks delta_f
    (3.7 cm standing, 7.5 cm on two feet) into a dimple the rigid sphere
    does not have; the shank's lower end, 2.3 cm above the foot's centre,
    enters it without touching the wall (depth delta_f ln(b/r) / ln(b/r_f)
    at r from the foot's axis), where it would touch the undeformed
    sphere.  Knees and thighs still touch the ball."""
    shanks = GeometrySet()
    for body in legs:
        if body.name().endswith("_shank"):
            shanks.Add(plant.GetCollisionGeometriesForBody(body))
    scene_graph.collision_filter_manager().Apply(
        CollisionFilterDeclaration().ExcludeBetween(
            shanks, GeometrySet(plant.GetCollisionGeometriesForBody(
                ball_body))))


# --------------------------------------------------------------------------
# Initial state.


def loaded_radii(scenario, stance_feet=inflated.STANDING_FEET):
    """(rolling radius, feet's surface radius): the ball centre's height
    above the ground and the feet's distance from the centre less
    FOOT_RADIUS, under the robot on `stance_feet` feet; (R, R) for a rigid
    ball; Hertz's sags for the deformable one (fem_sags)."""
    R = scenario.ball.radius
    if is_deformable(scenario):
        ground, foot = fem_sags(scenario, stance_feet)
        return R - ground, R - foot
    if not is_inflated(scenario):
        return R, R
    contact = inflated_contact(scenario, stance_feet)
    return R - contact.ground_sag, R - contact.foot_sag


def nominal_stance(scenario):
    """Trunk pose X_WB and the 12 joint angles of the starting stance.

    On the ball the trunk is level above the apex (shifted by
    `initial.robot_offset`), and each foot sits under its hip on the sphere of
    radius r_f + FOOT_RADIUS about the centre at r_g (loaded_radii: R and R
    on a rigid ball, so that the foot sphere touches it; on the inflated
    ball where the standing robot's weight puts feet and ball).  The trunk
    is `initial.stance_height` above the feet on the unloaded sphere
    (R + FOOT_RADIUS), as the controller holds it (ball_model.py).  On flat
    ground the feet stand on z = 0.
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
        support = p_WF[:, 2].mean()
    elif is_deformable(scenario):
        p_WF[:, 2], support = _stance_on_fem_mesh(scenario, p_WF[:, :2])
    else:
        r_g, r_f = loaded_radii(scenario)
        centre = np.array([*scenario.ball.initial_position, r_g])
        reach = r_f + robot.FOOT_RADIUS
        d_sq = _squared_distances_within(p_WF[:, :2], centre, reach)
        p_WF[:, 2] = centre[2] + np.sqrt(reach**2 - d_sq)
        unloaded = scenario.ball.radius + robot.FOOT_RADIUS
        support = np.mean(centre[2] + np.sqrt(unloaded**2 - d_sq))
    z = support + init.stance_height
    X_WB = RigidTransform(R_WB, [xy[0], xy[1], z])
    p_BF = np.array([X_WB.inverse() @ p for p in p_WF])
    return X_WB, robot.stance_joint_angles(p_BF)


def _squared_distances_within(xy_feet, centre, reach):
    """The feet's squared horizontal distances from the ball's centre,
    refused when one is beyond the sphere of radius `reach`."""
    d_sq = np.sum((xy_feet - centre[:2])**2, axis=1)
    if np.any(d_sq >= reach**2):
        raise ValueError("initial.robot_offset puts a foot beyond the "
                         "ball's edge")
    return d_sq


# A foot starts this far above the FEM mesh: a rigid geometry started
# inside a deformable is not pushed out (deformable_ball.py).
FEM_FOOT_CLEARANCE = 0.001   # m


def _stance_on_fem_mesh(scenario, xy_feet):
    """(feet centres' heights (4), support height) on the unloaded FEM ball
    (centre at z = R): each foot sphere rests on the mesh's facet under it
    (the facets lie up to 1.4 cm inside the sphere at 129 vertices), the
    robot's weight not yet on it (it sags the ball when the run starts);
    the support is the feet's mean on the sphere R + FOOT_RADIUS, as on
    the rigid ball, so the trunk stands where the controller holds it."""
    ball = scenario.ball
    vertices, facets = deformable_ball.reference_surface(
        ball.radius, fem_resolution_hint(ball))
    centre = np.array([*ball.initial_position, ball.radius])
    reach = ball.radius + robot.FOOT_RADIUS
    d_sq = _squared_distances_within(xy_feet, centre, reach)
    z = np.array([centre[2] + deformable_ball.sphere_on_surface(
        vertices, facets, xy - centre[:2], robot.FOOT_RADIUS,
        FEM_FOOT_CLEARANCE) for xy in xy_feet])
    return z, np.mean(centre[2] + np.sqrt(reach**2 - d_sq))


def set_initial_state(scene, plant_context):
    """Writes the starting state of robot and ball into `plant_context`."""
    plant = scene.plant
    X_WB, q_joints = nominal_stance(scene.scenario)
    q = np.zeros(plant.num_positions(scene.robot))
    q[Q_JOINTS] = q_joints
    q[Q_QUATERNION] = RollPitchYaw(X_WB.rotation()).ToQuaternion().wxyz()
    q[Q_POSITION] = X_WB.translation()
    plant.SetPositions(plant_context, scene.robot, q)
    plant.SetVelocities(plant_context, scene.robot,
                        np.zeros(plant.num_velocities(scene.robot)))
    if scene.ball_body is not None:   # the FEM ball starts at its mesh
        ball = scene.scenario.ball
        r_g, _ = loaded_radii(scene.scenario)
        plant.SetFreeBodyPose(
            plant_context, scene.ball_body,
            RigidTransform([*ball.initial_position, r_g]))
        plant.SetVelocities(plant_context, scene.ball, np.zeros(6))



