"""ContactForceReporter: the simulated contact force at each foot.

Turns the plant's abstract ContactResults into a vector that can be logged:
the total force on each foot (on the robot, in W), and which feet touch the
ball.  Point-pair and hydroelastic contacts are both attributed by the
geometry's body.
"""

import numpy as np
from pydrake.common.value import Value
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import LeafSystem


class ContactForceReporter(LeafSystem):
    """Input ports:
        contact_results (abstract ContactResults) from the plant.
    Output ports:
        foot_forces (12): force on each foot from whatever it touches (W).
        foot_on_ball (4): 1 where a foot touches the ball.
    """

    def __init__(self, plant, foot_bodies, ball_body=None):
        super().__init__()
        self._foot_of_body = {body.index(): i
                              for i, body in enumerate(foot_bodies)}
        self._ball_index = ball_body.index() if ball_body is not None else None
        self._foot_geometries = {}
        for i, body in enumerate(foot_bodies):
            for geometry in plant.GetCollisionGeometriesForBody(body):
                self._foot_geometries[geometry] = i
        self._ball_geometries = (
            set(plant.GetCollisionGeometriesForBody(ball_body))
            if ball_body is not None else set())
        self._input = self.DeclareAbstractInputPort(
            "contact_results", Value(ContactResults()))
        self.DeclareVectorOutputPort("foot_forces", 12, self._calc_forces)
        self.DeclareVectorOutputPort("foot_on_ball", 4, self._calc_on_ball)

    def forces(self, results):
        """(4x3 forces on the feet, 4 bools: touching the ball)."""
        forces = np.zeros((4, 3))
        on_ball = np.zeros(4)
        for k in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(k)
            a, b = info.bodyA_index(), info.bodyB_index()
            f_on_B = info.contact_force()
            for body, other, sign in ((b, a, 1.0), (a, b, -1.0)):
                leg = self._foot_of_body.get(body)
                if leg is not None:
                    forces[leg] += sign * f_on_B
                    if other == self._ball_index:
                        on_ball[leg] = 1.0
        for k in range(results.num_hydroelastic_contacts()):
            info = results.hydroelastic_contact_info(k)
            surface = info.contact_surface()
            f_on_M = info.F_Ac_W().translational()
            for geometry, other, sign in ((surface.id_M(), surface.id_N(), 1.0),
                                          (surface.id_N(), surface.id_M(),
                                           -1.0)):
                leg = self._foot_geometries.get(geometry)
                if leg is not None:
                    forces[leg] += sign * f_on_M
                    if other in self._ball_geometries:
                        on_ball[leg] = 1.0
        return forces, on_ball

    def _calc_forces(self, context, output):
        output.SetFromVector(self.forces(self._input.Eval(context))[0].ravel())

    def _calc_on_ball(self, context, output):
        output.SetFromVector(self.forces(self._input.Eval(context))[1])
