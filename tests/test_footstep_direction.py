"""The foot placement QP's displacement goes the right way (control/
footstep.py, footstep_kernels.py): through the FootholdPlanner's ports, a
trotting robot at rest on the ball asks for a ball torque the heuristic
footholds do not give; the footholds the planner then outputs (what the
swing lands on) change the touch-down torque on the ball,

    tau_b = sum_i (r_bi + dp_i) x (-f_i),  a change of sum_i dp_i x (-f_i),

in the direction of the error tau_b_ref - tau_b being corrected, and
shrink that error.  A displacement applied with the wrong sign (the
footholds moved by -dp) turns the change against the error."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_ballbot.core import robot
from drake_ballbot.control.ball_model import BallParameters, drop_onto_sphere
from drake_ballbot.control.feet.footstep import FootholdPlanner
from drake_ballbot.control.feet.gait import Gait
from drake_ballbot.control.signals import BodyReference
from drake_ballbot.scenario import FootPlacementConfig, MpcConfig, SwingConfig

RADIUS = 1.0
CENTRE = np.array([0.1, -0.2, RADIUS])
GROUND = CENTRE - [0.0, 0.0, RADIUS]
SWING = [1, 2]           # FL and HR swing first in a trot started at 0
STANCE = [0, 3]
# The next stance's planned forces on the robot at FL and HR: the weight
# shared between two feet, and a horizontal part.
FORCES = np.array([[1.5, -1.0, 44.0], [-0.5, 2.0, 44.0]])


def _touchdown_torque(footholds, forces):
    """xy of sum (p_i - p_G) x (-f_i)."""
    return np.cross(footholds - GROUND, -forces).sum(axis=0)[:2]


def _planner():
    gait = Gait.named("trot", 0.26, start=0.0)
    ball = BallParameters(radius=RADIUS, mass=2.0, inertia=0.8)
    mpc = MpcConfig()
    planner = FootholdPlanner(gait, SwingConfig(), period=0.002, ball=ball,
                              mpc_config=mpc,
                              foot_placement=FootPlacementConfig(),
                              surface_raibert=True, landing_velocity=True)
    context = planner.CreateDefaultContext()
    q = np.zeros(19)
    q[0] = 1.0
    q[7:] = np.tile(robot.STAND_JOINT_ANGLES, 4)
    hips = np.column_stack([robot.p_BF_nominal_xy + CENTRE[:2],
                            np.full(4, 3.0)])
    feet = drop_onto_sphere(hips, CENTRE, RADIUS + robot.FOOT_RADIUS)
    q[4:7] = [*CENTRE[:2], feet[:, 2].mean() + 0.28]
    ball_state = np.zeros(13)
    ball_state[0] = 1.0
    ball_state[4:7] = CENTRE
    ref = BodyReference(np.zeros(12))
    ref.x, ref.y, ref.z = q[4:7]
    plan = np.zeros((mpc.horizon, 4, 3))
    plan[:, STANCE, 2] = 44.0
    plan[:, SWING] = FORCES
    for name, value in (("robot_state", np.concatenate([q, np.zeros(18)])),
                        ("body_reference", ref[:]),
                        ("ball_state", ball_state),
                        ("force_plan", plan.ravel()),
                        ("ball_torque_reference", np.zeros(3))):
        planner.GetInputPort(name).FixValue(context, value)
    return planner, context


def _footholds(planner, context):
    return planner.GetOutputPort("footholds").Eval(context).reshape(4, 3)


@pytest.mark.parametrize("error", [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0),
                                   (0.0, -1.0), (0.7, -0.7)])
def test_displaced_footholds_move_the_ball_torque_towards_the_request(error):
    planner, context = _planner()
    simulator = Simulator(planner, context)
    simulator.AdvanceTo(0.0001)
    before = _footholds(planner, context)          # the heuristic's
    tau_before = _touchdown_torque(before[SWING], FORCES)
    error = np.asarray(error)
    planner.GetInputPort("ball_torque_reference").FixValue(
        context, np.append(tau_before + error, 0.0))
    simulator.AdvanceTo(0.0041)       # QP at 2 ms, held at the 4 ms tick
    after = _footholds(planner, context)
    np.testing.assert_allclose(after[STANCE], before[STANCE], atol=1e-9)
    dp = after[SWING] - before[SWING]
    assert np.linalg.norm(dp, axis=1).min() > 0.005     # about 1 cm
    # The paper's change of torque, sum dp_i x (-f_i), points along the
    # error (measured: within a degree) ...
    change = np.cross(dp, -FORCES).sum(axis=0)[:2]
    cosine = change @ error / (np.linalg.norm(change)
                               * np.linalg.norm(error))
    assert cosine > np.cos(np.radians(30)), (change, error)
    # ... and corrects most of it (measured 88 %: the displacement's
    # weight keeps the rest), not more: the QP's other terms only hold
    # the feet back.
    assert 0.5 * error @ error < change @ error <= error @ error + 1e-9, (
        change, error)
    tau_after = _touchdown_torque(after[SWING], FORCES)
    assert np.linalg.norm(tau_before + error - tau_after) < 0.5 * (
        np.linalg.norm(error))
