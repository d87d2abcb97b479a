"""ContactForceReporter: what touches what, read from the plant's contact
results.

Turns the plant's abstract ContactResults into vectors that can be logged
and read by the fall monitor: the total force on each foot (on the robot, in
W), and flags for each kind of contact between the robot's parts (feet;
legs: thighs, knees, shanks; trunk) and the environment (ball, ground).
Point-pair, hydroelastic and deformable (the FEM ball's) contacts are all
attributed by geometry (by
the geometries' integer ids; a contact without a robot geometry, the ball
on the ground, is skipped without reading its force).
"""

import numpy as np
from pydrake.common.containers import namedview
from pydrake.common.value import Value
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import LeafSystem, ValueProducer

from drake_ballbot.core.ticks import counted

LEG_NAMES = ("FR", "FL", "HR", "HL")

# 1 where that contact exists.  foot_ball_* and foot_ground_* per foot.
ContactFlags = namedview("ContactFlags", [
    *(f"foot_ball_{leg}" for leg in LEG_NAMES),
    *(f"foot_ground_{leg}" for leg in LEG_NAMES),
    "leg_ball", "leg_ground", "trunk_ball", "trunk_ground"])

_FOOT, _LEG, _TRUNK = "foot", "leg", "trunk"
_BALL, _GROUND = "ball", "ground"
_FLAG = {name: index for index, name in enumerate(ContactFlags._fields)}
NUM_FORCES = 12


class ContactForceReporter(LeafSystem):
    """Input ports:
        contact_results (abstract ContactResults) from the plant.
    Output ports:
        foot_forces (12): force on each foot from whatever it touches (W).
        foot_on_ball (4): 1 where a foot touches the ball.
        contacts (12): ContactFlags.
    The outputs share one summary of the contact results, computed when a
    reader (the fall monitor, the loggers) asks for it after the plant
    stepped, never per plant step otherwise (counted: `evaluations`).
    """

    def __init__(self, plant, foot_bodies, ball_body=None, *, leg_bodies=(),
                 trunk_body=None, deformable_ball=None):
        """`deformable_ball`: the FEM ball's GeometryId (instead of
        ball_body): its contacts are ContactResults' deformable ones."""
        super().__init__()
        # geometry id -> (part, foot index or None) for the robot;
        # geometry id -> ball/ground for the environment.
        self._robot_part = {}
        for i, body in enumerate(foot_bodies):
            self._add(plant, body, (_FOOT, i))
        for body in leg_bodies:
            self._add(plant, body, (_LEG, None))
        if trunk_body is not None:
            self._add(plant, trunk_body, (_TRUNK, None))
        self._environment = {
            g.get_value(): _GROUND for g in
            plant.GetCollisionGeometriesForBody(plant.world_body())}
        if ball_body is not None:
            self._environment.update({
                g.get_value(): _BALL for g in
                plant.GetCollisionGeometriesForBody(ball_body)})
        if deformable_ball is not None:
            self._environment[deformable_ball.get_value()] = _BALL
        # (robot geometry id, environment geometry id or None) -> the
        # contact's flag index (None: no flag), and the foot index or None.
        self._flag = {}
        for robot_id, (kind, foot) in self._robot_part.items():
            for other_id, where in [*self._environment.items(),
                                    (None, None)]:
                name = (None if where is None else
                        f"foot_{where}_{LEG_NAMES[foot]}" if kind == _FOOT
                        else f"{kind}_{where}")
                self._flag[robot_id, other_id] = (_FLAG.get(name), foot)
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
            self._robot_part[geometry.get_value()] = part

    def summarize(self, results):
        """(4x3 forces on the feet, ContactFlags) of a ContactResults."""
        summary = self.summary_vector(results)
        return (summary[:NUM_FORCES].reshape(4, 3),
                ContactFlags(summary[NUM_FORCES:]))

    def summary_vector(self, results):
        """[forces on the feet (12), ContactFlags (12)] of a ContactResults.
        """
        summary = np.zeros(NUM_FORCES + len(ContactFlags._fields))
        robot = self._robot_part
        for k in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(k)
            pair = info.point_pair()
            id_A, id_B = pair.id_A.get_value(), pair.id_B.get_value()
            if id_A in robot or id_B in robot:
                # contact_force is the force on B.
                self._attribute(summary, id_A, id_B, info.contact_force())
        for k in range(results.num_hydroelastic_contacts()):
            info = results.hydroelastic_contact_info(k)
            surface = info.contact_surface()
            id_N, id_M = surface.id_N().get_value(), surface.id_M().get_value()
            if id_N in robot or id_M in robot:
                # F_Ac_W is the force on the body of geometry M; on N -F.
                self._attribute(summary, id_N, id_M,
                                info.F_Ac_W().translational())
        for k in range(results.num_deformable_contacts()):
            info = results.deformable_contact_info(k)
            id_A, id_B = info.id_A().get_value(), info.id_B().get_value()
            if id_B in robot:
                # F_Ac_W is the force on the deformable A; on B -F.
                self._attribute(summary, id_A, id_B,
                                -info.F_Ac_W().translational())
        return summary

    def _attribute(self, summary, id_A, id_B, f_on_B):
        """Adds a contact between geometries A and B (force f_on_B on B)
        to the summary: the force to a foot's, the contact's flag."""
        environment = self._environment
        for robot_id, other_id, sign in ((id_B, id_A, 1.0),
                                         (id_A, id_B, -1.0)):
            if robot_id not in self._robot_part:
                continue
            flag, foot = self._flag[
                robot_id, other_id if other_id in environment else None]
            if foot is not None:
                summary[3 * foot:3 * foot + 3] += sign * f_on_B
            if flag is not None:
                summary[NUM_FORCES + flag] = 1.0

    @counted
    def _calc_summary(self, context, value):
        value.set_value(self.summary_vector(self._input.Eval(context)))

    def _summary_of(self, context):
        return self._summary.Eval(context)

    def _calc_forces(self, context, output):
        output.SetFromVector(self._summary_of(context)[:12])

    def _calc_on_ball(self, context, output):
        output.SetFromVector(self._summary_of(context)[12:16])

    def _calc_contacts(self, context, output):
        output.SetFromVector(self._summary_of(context)[12:])
