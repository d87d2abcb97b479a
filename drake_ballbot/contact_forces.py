"""ContactForceReporter: what touches what, read from the plant's contact
results.

Turns the plant's abstract ContactResults into vectors that can be logged
and read by the fall monitor: the total force on each foot (on the robot, in
W), and flags for each kind of contact between the robot's parts (feet;
legs: thighs, knees, shanks; trunk) and the environment (ball, ground).
Point-pair and hydroelastic contacts are both attributed by geometry.
"""

import numpy as np
from pydrake.common.containers import namedview
from pydrake.common.value import Value
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import LeafSystem, ValueProducer

LEG_NAMES = ("FR", "FL", "HR", "HL")

# 1 where that contact exists.  foot_ball_* and foot_ground_* per foot.
ContactFlags = namedview("ContactFlags", [
    *(f"foot_ball_{leg}" for leg in LEG_NAMES),
    *(f"foot_ground_{leg}" for leg in LEG_NAMES),
    "leg_ball", "leg_ground", "trunk_ball", "trunk_ground"])

_FOOT, _LEG, _TRUNK = "foot", "leg", "trunk"
_BALL, _GROUND = "ball", "ground"


class ContactForceReporter(LeafSystem):
    """Input ports:
        contact_results (abstract ContactResults) from the plant.
    Output ports:
        foot_forces (12): force on each foot from whatever it touches (W).
        foot_on_ball (4): 1 where a foot touches the ball.
        contacts (12): ContactFlags.
    """

    def __init__(self, plant, foot_bodies, ball_body=None, *, leg_bodies=(),
                 trunk_body=None):
        super().__init__()
        # geometry -> (part, foot index or None) for the robot;
        # geometry -> ball/ground for the environment.
        self._robot_part = {}
        for i, body in enumerate(foot_bodies):
            self._add(plant, body, (_FOOT, i))
        for body in leg_bodies:
            self._add(plant, body, (_LEG, None))
        if trunk_body is not None:
            self._add(plant, trunk_body, (_TRUNK, None))
        self._environment = {
            g: _GROUND for g in plant.GetCollisionGeometriesForBody(
                plant.world_body())}
        if ball_body is not None:
            self._environment.update({
                g: _BALL for g in plant.GetCollisionGeometriesForBody(
                    ball_body)})
        self._input = self.DeclareAbstractInputPort(
            "contact_results", Value(ContactResults()))
        # One pass over the contact results per context serves all outputs.
        self._summary = self.DeclareCacheEntry(
            description="contact summary",
            value_producer=ValueProducer(
                allocate=lambda: Value(
                    np.zeros(12 + len(ContactFlags._fields))),
                calc=self._calc_summary),
            prerequisites_of_calc={self._input.ticket()})
        self.DeclareVectorOutputPort("foot_forces", 12, self._calc_forces)
        self.DeclareVectorOutputPort("foot_on_ball", 4, self._calc_on_ball)
        self.DeclareVectorOutputPort("contacts", len(ContactFlags._fields),
                                     self._calc_contacts)

    def _add(self, plant, body, part):
        for geometry in plant.GetCollisionGeometriesForBody(body):
            self._robot_part[geometry] = part

    def summarize(self, results):
        """(4x3 forces on the feet, ContactFlags) of a ContactResults."""
        forces = np.zeros((4, 3))
        flags = ContactFlags(np.zeros(len(ContactFlags._fields)))
        pairs = []
        for k in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(k)
            pairs.append((info.point_pair().id_A, info.point_pair().id_B,
                          info.contact_force()))   # force on B
        for k in range(results.num_hydroelastic_contacts()):
            info = results.hydroelastic_contact_info(k)
            surface = info.contact_surface()
            # F_Ac_W is the force on the body of geometry M; on N it is -F.
            pairs.append((surface.id_N(), surface.id_M(),
                          info.F_Ac_W().translational()))
        for id_A, id_B, f_on_B in pairs:
            for robot_id, other_id, sign in ((id_B, id_A, 1.0),
                                             (id_A, id_B, -1.0)):
                part = self._robot_part.get(robot_id)
                if part is None:
                    continue
                where = self._environment.get(other_id)
                kind, foot = part
                if kind == _FOOT:
                    forces[foot] += sign * f_on_B
                    if where is not None:
                        setattr(flags, f"foot_{where}_{LEG_NAMES[foot]}", 1.0)
                elif where is not None:
                    setattr(flags, f"{kind}_{where}", 1.0)
        return forces, flags

    def _calc_summary(self, context, value):
        forces, flags = self.summarize(self._input.Eval(context))
        value.set_value(np.concatenate([forces.ravel(), flags[:]]))

    def _summary_of(self, context):
        return self._summary.Eval(context)

    def _calc_forces(self, context, output):
        output.SetFromVector(self._summary_of(context)[:12])

    def _calc_on_ball(self, context, output):
        output.SetFromVector(self._summary_of(context)[12:16])

    def _calc_contacts(self, context, output):
        output.SetFromVector(self._summary_of(context)[12:])
