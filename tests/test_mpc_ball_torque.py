"""The R-MPC's ball-torque term (control/mpc/mpc.py, ConvexMpc with
track_ball_torque on a ball) driven through its ports: a requested torque
about one horizontal axis moves the planned torque on the ball (the plan's
forces about the ball's ground point, sum (p_i - p_G) x (-f_i), at every
step of the horizon) towards the request, closer with a heavier weight,
but never past it; the other horizontal axis stays where it is without a
request (near zero).

The term is w_tau |tau_b - tau_b_ref|^2 beside the state and force terms,
which hold the plan near the weight support: its optimum lies between the
torque without a request and the request.  Measured on the paper's ball
(1 m, rho = 2.8 kg m), four feet in stance, a 2 N m request about x or y
(either sign): 1.46-1.83 N m over the horizon at the default weight,
1.993-1.998 N m at 100 times it, so never above 2 N m.  TOLERANCE, 25
times that closest approach's 2 mN m, allows for OSQP's residuals and is
a twelfth of the smallest overshoot issue 19 reports (2.6-3.6 N m for
2 N m)."""

import dataclasses as dc

import numpy as np
import pytest

from drake_ballbot.core import robot
from drake_ballbot.control.mpc.mpc import ConvexMpc
from drake_ballbot.control.robot_model import RobotState
from drake_ballbot.control.signals import BodyReference
from drake_ballbot.scenario import MpcConfig

RADIUS = 1.0
ROLLING_INERTIA = 2.8     # the paper's ball: 2 kg, 1 m, solid (m R + I / R)
REQUEST = 2.0             # N m
TOLERANCE = 0.05          # N m, beyond the request
STANCES = {"four feet": (1.0, 1.0, 1.0, 1.0), "FR+HL": (1.0, 0.0, 0.0, 1.0),
           "FL+HR": (0.0, 1.0, 1.0, 0.0)}


@pytest.fixture(scope="module")
def config():
    return dc.replace(MpcConfig(), mu=0.9)


def _standing_state():
    q = np.zeros(19)
    q[0] = 1.0
    q[7:] = np.tile(robot.STAND_JOINT_ANGLES, 4)
    q[6] = -robot.feet_in_trunk(q[7:])[:, 2].mean() + robot.FOOT_RADIUS
    return np.concatenate([q, np.zeros(18)])


def planned_ball_torque(config, tau_ref, stance=STANCES["four feet"]):
    """(N, 2) xy torque on the ball of the R-MPC's whole plan for a robot
    standing at rest on the ball at rest, `stance` loaded over the whole
    horizon, tau_b_ref = tau_ref; the loaded feet stay where they are, so
    each step's lever arms are the feet from the ball's ground point."""
    N = config.horizon
    system = ConvexMpc(config, ball_radius=RADIUS,
                       ball_rolling_inertia=ROLLING_INERTIA,
                       use_force_reference=True, track_ball_torque=True)
    context = system.CreateDefaultContext()
    x = _standing_state()
    state = RobotState.from_vector(x)
    ball = np.zeros(13)
    ball[0] = 1.0
    ball[4:7] = [0.0, 0.0, state.p_WF[:, 2].mean() - RADIUS
                 - robot.FOOT_RADIUS]
    ref = BodyReference(np.zeros(12))
    ref.x, ref.y, ref.z = state.p_WB
    for name, value in (("robot_state", x), ("body_reference", ref[:]),
                        ("contact_table", np.tile(stance, N)),
                        ("footholds", state.p_WF.ravel()),
                        ("force_reference", np.zeros(3)),
                        ("ball_torque_reference", np.asarray(tau_ref, float)),
                        ("ball_state", ball)):
        system.GetInputPort(name).FixValue(context, value)
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    plan = system.GetOutputPort("force_plan").Eval(context).reshape(N, 4, 3)
    r_b = state.p_WF - (ball[4:7] - [0.0, 0.0, RADIUS])
    return np.cross(r_b[None], -plan).sum(axis=1)[:, :2]


def _request(axis, sign):
    tau_ref = np.zeros(3)
    tau_ref[axis] = sign * REQUEST
    return tau_ref


@pytest.mark.parametrize("sign", [1.0, -1.0])
@pytest.mark.parametrize("axis", [0, 1])
def test_planned_torque_moves_towards_the_request_not_past_it(config, axis,
                                                              sign):
    """Four feet in stance: along the requested axis, more than half of
    the way from the torque without a request to the request, and not
    beyond it, at every step; the other axis does not move."""
    other = 1 - axis
    base = planned_ball_torque(config, np.zeros(3))
    tau = planned_ball_torque(config, _request(axis, sign))
    # Without a request: the centre of mass 7 mm behind the trunk origin
    # loads the hind feet more, about 0.15 N m about y; nothing about x.
    assert np.abs(base).max() < 0.2
    along = sign * tau[:, axis]
    gap = REQUEST - sign * base[:, axis]
    assert np.all(along - sign * base[:, axis] > 0.5 * gap), along
    assert np.all(along <= REQUEST + TOLERANCE), along
    np.testing.assert_allclose(tau[:, other], base[:, other], atol=0.02)
    assert np.abs(tau[:, other]).max() < 0.2


@pytest.mark.parametrize("stance", list(STANCES))
def test_a_heavier_weight_comes_closer_never_past(config, stance):
    """The default weight, 10 and 100 times it: along each requested axis
    and sign the planned torque comes closer to the request with the
    weight, and stays below it (also with two feet, where the axes
    couple)."""
    for axis in (0, 1):
        for sign in (1.0, -1.0):
            closest = []
            for scale in (1.0, 10.0, 100.0):
                weighted = dc.replace(
                    config, torque_weight=config.torque_weight * scale)
                tau = planned_ball_torque(weighted, _request(axis, sign),
                                          STANCES[stance])
                along = sign * tau[:, axis]
                assert np.all(along <= REQUEST + TOLERANCE), (
                    axis, sign, scale, along)
                closest.append(REQUEST - along.max())
            assert closest[0] > closest[1] > closest[2], (axis, sign,
                                                          closest)
            assert closest[2] < 0.1, (axis, sign, closest)
