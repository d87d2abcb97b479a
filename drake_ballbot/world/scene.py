"""The simulated world: Mini Cheetah, the ball and the ground in one plant.

`add_scene(builder, scenario)` adds a discrete MultibodyPlant and SceneGraph
to a DiagramBuilder and returns a `Scene` describing what it built;
`stance.set_initial_state(scene, plant_context)` puts the robot in its
nominal stance, feet touching the sphere (or the ground), everything at
rest.  The ball's kinds and their physics are in balls/ (rigid.py,
inflated.py, deformable.py), the ground in ground.py.

Contact (docs/model.md): the rigid ball is compliant hydroelastic on a rigid
hydroelastic ground; the inflated ball is point contact (no hydroelastic
properties), its stiffness and dissipation, and the feet's, chosen so that
each pair gets inflated.py's (balls/inflated.py).  Feet are point contact
by default (no hydroelastic properties, so Drake falls back to point
contact against the ball and the ground); with
`plant.feet_contact: hydroelastic` the feet are rigid hydroelastic spheres
pressing into the compliant rigid ball (on flat ground, compliant spheres
on the rigid ground).

The deformable ball (`ball.kind: deformable`) is Drake's FEM sphere
(balls/deformable.py) on a box ground (a half-space does not touch
deformables); the robot's geometries touch it through Drake's deformable
contact whatever their own contact model, and its rigid-layout state comes
from a DeformableBallState system (`Scene.ball_state`).
"""

import dataclasses as dc

from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    CollisionFilterDeclaration,
    GeometrySet,
    ProximityProperties,
    RoleAssign,
)
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    CoulombFriction,
    MultibodyPlantConfig,
)

from drake_ballbot.core import robot
from drake_ballbot.world import ground
from drake_ballbot.world.balls import deformable, inflated
from drake_ballbot.world.balls.deformable_state import DeformableBallState
from drake_ballbot.world.balls.kinds import is_deformable, is_inflated
from drake_ballbot.world.balls.rigid import add_ball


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
    deformable_ball: object = None   # deformable.DeformableBall or None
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
        fem_ball = deformable.add_fem_ball(plant, scenario)
        deformable.add_box_ground(plant, scenario.ground.friction,
                                  dissipation=ground.GROUND_DISSIPATION,
                                  point_stiffness=ground.GROUND_STIFFNESS)
    else:
        if scenario.ball is not None:
            ball_instance, ball_body = add_ball(plant, scenario)
        ground.add_ground(plant, scenario.ground.friction)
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


def foot_properties(scenario):
    """The feet's proximity properties; on the inflated ball their point
    stiffness and dissipation are those that give the foot-ball pair
    inflated.py's (plant.foot_stiffness and foot_dissipation unused)."""
    p = scenario.plant
    friction = (scenario.ball.friction if scenario.ball is not None
                else scenario.ground.friction)
    stiffness, dissipation = p.foot_stiffness, p.foot_dissipation
    if is_inflated(scenario):
        contact = inflated.contact(scenario)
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
