"""Swing-foot trajectories and the SwingController LeafSystem.

Per leg, from the lift-off point p0 (latched while the leg is in stance) to
the foothold pf (re-planned every tick).  The horizontal path is the cubic
Hermite curve leaving p0 with the foot's lift-off velocity v0 and arriving
at pf with the support's velocity vf there; with v0 = vf = 0 (flat ground)
it is MIT Cheetah-Software's p0 + (pf - p0)(3 phi^2 - 2 phi^3).  On the ball
the support moves (README "Control design", 3): a foot that lands at rest
would hit a surface moving at up to twice the ball's speed, so with
`match_support` (the proposed controller) it leaves and lands moving with
it.
The height rises from p0_z to the apex max(p0_z, pf_z) + h over the first
half of the swing and descends to pf_z over the second half (as MIT).

The controller runs every 2 ms: the basis and the height profile are
computed on floats and each swing leg's position, velocity and acceleration
come from one product of the basis with its knots (numpy costs about a
microsecond per call at these sizes, most of the work otherwise).
"""

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_ballbot.control.robot_model import ROBOT_STATE_SIZE, RobotState
from drake_ballbot.control.ticks import counted, declare_staged_update

MAX_LIFTOFF_SPEED = 2.0  # m/s
_HORIZONTAL = np.array([1.0, 1.0, 0.0])


def smoothstep(phi):
    """s, ds/dphi, d2s/dphi2 of the cubic 3 phi^2 - 2 phi^3."""
    return (3 * phi**2 - 2 * phi**3, 6 * phi * (1 - phi), 6 - 12 * phi)


def hermite(phi):
    """Cubic Hermite basis (h00, h10, h01, h11) and its first and second
    derivatives in phi (tuples of floats)."""
    p2, p3 = phi * phi, phi * phi * phi
    value = (2 * p3 - 3 * p2 + 1, p3 - 2 * p2 + phi, -2 * p3 + 3 * p2,
             p3 - p2)
    first = (6 * p2 - 6 * phi, 3 * p2 - 4 * phi + 1, -6 * p2 + 6 * phi,
             3 * p2 - 2 * phi)
    second = (12 * phi - 6, 6 * phi - 4, -12 * phi + 6, 6 * phi - 2)
    return value, first, second


def swing_point(p0, pf, phi, duration, height, v0=None, vf=None):
    """Position, velocity, acceleration (3 each) of a swing at phase phi.

    v0, vf: horizontal velocities at lift-off and touch-down (default 0)."""
    T = duration
    v0 = np.zeros(3) if v0 is None else np.asarray(v0, float)
    vf = np.zeros(3) if vf is None else np.asarray(vf, float)
    p, v, a = _swing(np.array([p0, T * v0, pf, T * vf]), phi, duration,
                     height)
    return p, v, a


def _swing(knots, phi, duration, height):
    """Rows position, velocity, acceleration (3 x 3) of a swing at phase
    phi, from its Hermite knots (p0, T v0, pf, T vf) (4 x 3)."""
    phi = min(max(float(phi), 0.0), 1.0)
    T = duration
    h, dh, ddh = hermite(phi)
    # d/dt = (1 / T) d/dphi, folded into the basis.
    pva = np.array([h, [b / T for b in dh], [b / T**2 for b in ddh]]) @ knots
    z_0, z_f = float(knots[0, 2]), float(knots[2, 2])
    apex = max(z_0, z_f) + height
    if phi < 0.5:
        z0, z1, half_phase = z_0, apex, 2 * phi
    else:
        z0, z1, half_phase = apex, z_f, 2 * phi - 1
    s, ds, dds = smoothstep(half_phase)
    pva[:, 2] = (z0 + (z1 - z0) * s, (z1 - z0) * ds * 2 / duration,
                 (z1 - z0) * dds * 4 / duration**2)
    return pva


class SwingController(LeafSystem):
    """Swing-foot references from lift-off point to foothold.

    Input ports:
        robot_state (37): the robot's plant state.
        contact (4): scheduled stance legs.
        phase (4): progress through the current stance or swing.
        footholds (12): each leg's next touch-down point (W).
        foothold_velocities (12): the support's velocity at each foothold
            (W; zero on flat ground).
    State (discrete): lift-off points and velocities (24), tracking the
        feet while in stance, and the held output.
    Output ports (held, computed once per tick, control/ticks.py):
        swing_reference (36): position (12), velocity (12), acceleration
            (12) of each foot (W); stance feet get their lift-off point and
            zeros.
    """

    def __init__(self, gait, config, period, match_support=False):
        super().__init__()
        self._match_support = match_support
        self._swing_time = gait.swing_time
        self._swing_time_column = self._swing_time[:, None]
        self._height = config.height
        self._robot = self.DeclareVectorInputPort("robot_state",
                                                  ROBOT_STATE_SIZE)
        self._contact = self.DeclareVectorInputPort("contact", 4)
        self._phase = self.DeclareVectorInputPort("phase", 4)
        self._footholds = self.DeclareVectorInputPort("footholds", 12)
        self._foothold_velocities = self.DeclareVectorInputPort(
            "foothold_velocities", 12)
        self._liftoff = self.DeclareDiscreteState(24)
        self._reference = self.DeclareDiscreteState(36)
        declare_staged_update(self, period, "swing", self._update)
        self.DeclareStateOutputPort("swing_reference", self._reference)

    @counted
    def _update(self, context, discrete_state):
        stance = self._contact.Eval(context) > 0.5
        liftoff = self._latch(context, stance)
        discrete_state.set_value(self._liftoff, liftoff.ravel())
        discrete_state.set_value(
            self._reference, self._swing_reference(context, stance, liftoff))

    def _latch(self, context, stance):
        """Lift-off points and velocities (2 x 4 x 3), following the feet
        of the legs in `stance` (4, bool)."""
        state = RobotState.from_vector(self._robot.Eval(context))
        liftoff = context.get_discrete_state(self._liftoff).value().reshape(
            2, 4, 3).copy()
        # Row-wise selection (cheaper than boolean-mask assignment).
        in_stance = stance[:, None]
        np.copyto(liftoff[0], state.p_WF, where=in_stance)
        if self._match_support:
            # Horizontal lift-off velocity, bounded against impact spikes.
            v = np.minimum(np.maximum(state.v_WF * _HORIZONTAL,
                                      -MAX_LIFTOFF_SPEED), MAX_LIFTOFF_SPEED)
            np.copyto(liftoff[1], v, where=in_stance)
        return liftoff

    def _swing_reference(self, context, stance, liftoff):
        """Stance legs: their lift-off point at rest; swing legs: the swing
        from lift-off to foothold at their phase."""
        reference = np.zeros((3, 4, 3))
        np.copyto(reference[0], liftoff[0], where=stance[:, None])
        swinging = [i for i, leg in enumerate(stance.tolist()) if not leg]
        if not swinging:
            return reference.ravel()
        phase = self._phase.Eval(context)
        # Every leg's knots (p0, T v0, pf, T vf) at once: knots[:, i] are
        # leg i's (4 x 4 x 3; np.array costs less than np.stack).
        T = self._swing_time_column
        v_land = (T * self._foothold_velocities.Eval(context).reshape(4, 3)
                  if self._match_support else np.zeros((4, 3)))
        knots = np.array([liftoff[0], T * liftoff[1],
                          self._footholds.Eval(context).reshape(4, 3),
                          v_land])
        for i in swinging:
            reference[:, i] = _swing(knots[:, i], phase[i],
                                     self._swing_time[i], self._height)
        return reference.ravel()
