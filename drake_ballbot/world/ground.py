"""The ground: a rigid half-space (a box under the FEM ball,
deformable.add_box_ground, since a half-space does not touch deformables)
and its point-contact parameters, which the ball's and the feet's pairs are
chosen in series with."""

from pydrake.geometry import (
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    Box,
    HalfSpace,
    ProximityProperties,
)
from pydrake.math import RigidTransform
from pydrake.multibody.plant import CoulombFriction

from drake_ballbot.world.colors import GROUND_COLOR

# The visual box's edge (m); Meshcat does not draw half-spaces.  The FEM
# ball's box ground has the same.
GROUND_SIZE = 60.0
# The ground's point-contact parameters (pairs in series with them).
GROUND_STIFFNESS = 1e6   # N/m
GROUND_DISSIPATION = 5.0  # s/m


def add_ground(plant, friction):
    """The rigid hydroelastic half-space z <= 0 with the ground's point
    contact, and its visual box."""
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
        GROUND_COLOR)
