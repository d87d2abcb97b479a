"""The ball as a rigid body: a free sphere in its own model instance, for
the rigid ball (compliant hydroelastic, `ball.kind: rigid`) and the
inflated one (point contact whose stiffness and dissipation come from the
pressure, inflated.py).  Three stripes along great circles show its
rotation."""

import numpy as np
from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    AddContactMaterial,
    Cylinder,
    ProximityProperties,
    Sphere,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import CoulombFriction
from pydrake.multibody.tree import SpatialInertia

from drake_ballbot.world.balls import inflated
from drake_ballbot.world.balls.kinds import is_inflated
from drake_ballbot.world.colors import BALL_COLOR, BALL_STRIPE_COLOR

BALL_STRIPE_RADIUS = 1.004   # of the ball's radius: the rim stands out
BALL_STRIPE_WIDTH = 0.08     # of the ball's radius


def ball_resolution_hint(ball):
    return ball.resolution_hint or 0.1 * ball.radius


def _ball_properties(scenario):
    ball = scenario.ball
    props = ProximityProperties()
    friction = CoulombFriction(ball.friction, ball.friction)
    if is_inflated(scenario):
        # Point contact: no hydroelastic properties, so that the fallback
        # pairs the ball with ground and feet at a stiffness linear in the
        # penetration, as a membrane gives.
        contact = inflated.contact(scenario)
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
