"""Whole-body impulse control (control/wbic/wbic.py), driven through its input
ports: the torques it outputs, applied with the contact forces it commands,
give (through the robot's full dynamics M qdd + nle = B tau + J^T f) the
task accelerations: stance feet still, floating base as commanded up to the
QP relaxation, swing feet as commanded; torques within the effort limits;
and, on the ball, forces and accelerations consistent with the rigid
rolling-ball model of control/ball_model.py."""

import numpy as np
import pytest

from drake_ballbot.control.ball_model import BallParameters
from drake_ballbot.control.mpc.mpc import GRAVITY
from drake_ballbot.control.robot_model import RobotState
from drake_ballbot.control.signals import BodyReference, WbicDiagnostics
from drake_ballbot.control.wbic.wbic import EFFORT_LIMITS, Wbic, rotation_error
from drake_ballbot.control.wbic.wbic_task_kernels import BALL_PARTS
from drake_ballbot.core import robot
from drake_ballbot.core.rotations import skew
from drake_ballbot.scenario import WbicConfig, scenario_from_data
from drake_ballbot.world import stance as stance_module
from drake_ballbot.world.balls import kinds

from oracles.mpc import contact_frame
from oracles.robot import RobotModel, rpy_to_rotation


MU = 0.4
LIMITS = np.tile([17.0, 17.0, 26.0], 4)


@pytest.fixture(scope="module")
def model():
    return RobotModel()


def _stand_state(rng, v_scale=0.05):
    """Trunk level at the stance height over flat ground, stand angles."""
    q = np.zeros(19)
    q[0] = 1.0
    q[7:] = np.tile(robot.STAND_JOINT_ANGLES, 4)
    q[6] = robot.FOOT_RADIUS - robot.feet_in_trunk(q[7:])[:, 2].mean()
    v = rng.normal(scale=v_scale, size=18)
    return np.concatenate([q, v])


def _ball_state(rng, v_scale=0.05):
    """The robot in the scene's nominal stance on the default ball, with
    small velocities; the ball rolling slowly."""
    scenario = scenario_from_data({"ball": {}})
    X_WB, q_joints = stance_module.nominal_stance(scenario)
    q = np.zeros(19)
    q[0] = 1.0
    q[4:7] = X_WB.translation()
    q[7:] = q_joints
    v = rng.normal(scale=v_scale, size=18)
    radius = scenario.ball.radius
    w_ball = np.array([0.05, -0.1, 0.0])
    ball = np.zeros(13)
    ball[0] = 1.0
    ball[4:7] = [0.0, 0.0, radius]
    ball[7:10] = w_ball
    ball[10:13] = np.cross(w_ball, [0.0, 0.0, radius])
    return np.concatenate([q, v]), ball, scenario


def _reference(state, rng, scale=0.01):
    ref = BodyReference(np.zeros(12))
    ref.x, ref.y, ref.z = state.p_WB + rng.normal(scale=scale, size=3)
    ref.roll, ref.pitch, ref.yaw = state.rpy + rng.normal(scale=scale,
                                                          size=3)
    ref.vx, ref.vy, ref.vz = rng.normal(scale=scale, size=3)
    ref.wx, ref.wy, ref.wz = rng.normal(scale=scale, size=3)
    return ref


def _run_wbic(system, x, contact, forces, ref, swing, ball=None):
    context = system.CreateDefaultContext()
    system.GetInputPort("robot_state").FixValue(context, x)
    system.GetInputPort("contact").FixValue(context, contact)
    system.GetInputPort("forces").FixValue(context, forces.ravel())
    system.GetInputPort("body_reference").FixValue(context, ref[:])
    system.GetInputPort("swing_reference").FixValue(context, swing.ravel())
    if ball is not None:
        system.GetInputPort("ball_state").FixValue(context, ball)
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    tau = system.GetOutputPort("actuation").Eval(context).copy()
    f = system.GetOutputPort("forces").Eval(context).reshape(4, 3).copy()
    desired = system.GetOutputPort("desired_state").Eval(context).copy()
    diag = WbicDiagnostics(system.GetOutputPort("diagnostics").Eval(context))
    return tau, f, desired, diag


def _dynamics(model, x, tau, f, stance):
    """qdd of the robot under tau and the stance forces f (4x3)."""
    model.update(x[:19], x[19:])
    M = model.mass_matrix()
    nle = model.nonlinear_terms()
    generalized = model.B @ tau - nle
    for i in stance:
        generalized += model.foot_jacobian(i).T @ f[i]
    return np.linalg.solve(M, generalized), M, nle


def _task_accelerations(config, state, ref):
    """The body tasks' commanded accelerations (angular, linear; in W)."""
    R_des = rpy_to_rotation([ref.roll, ref.pitch, ref.yaw])
    alpha = (np.asarray(config.kp_orientation)
             * rotation_error(R_des, state.R_WB)
             + np.asarray(config.kd_orientation)
             * (np.array([ref.wx, ref.wy, ref.wz]) - state.w_WB))
    accel = (np.asarray(config.kp_position)
             * (np.array([ref.x, ref.y, ref.z]) - state.p_WB)
             + np.asarray(config.kd_position)
             * (np.array([ref.vx, ref.vy, ref.vz]) - state.v_WB))
    return np.concatenate([alpha, accel])


def _swing_accelerations(config, state, swing, legs):
    return {i: (np.asarray(config.kp_foot) * (swing[0, i] - state.p_WF[i])
                + np.asarray(config.kd_foot) * (swing[1, i] - state.v_WF[i])
                + swing[2, i]) for i in legs}


def _task_consistent_qdd(model, x, a_base, foot_accel):
    """The unique qdd with base acceleration a_base and each foot i at
    acceleration foot_accel[i] (every leg constrained: 4 x 3 + 6 = 18)."""
    model.update(x[:19], x[19:])
    qdd = np.zeros(18)
    qdd[:6] = a_base
    for i in range(4):
        J = model.foot_jacobian(i)
        Jdv = model.foot_bias_acceleration(i)
        cols = slice(6 + 3 * i, 9 + 3 * i)
        qdd[cols] = np.linalg.solve(J[:, cols],
                                    foot_accel[i] - Jdv - J[:, :6] @ a_base)
    return qdd


def _foot_accelerations(model, x, qdd):
    model.update(x[:19], x[19:])
    return np.array([model.foot_jacobian(i) @ qdd
                     + model.foot_bias_acceleration(i) for i in range(4)])


def _consistent_forces(model, x, qdd, stance):
    """Minimum-norm stance forces balancing the floating-base rows of the
    dynamics at qdd: J_fb^T f = M_fb qdd + nle_fb."""
    model.update(x[:19], x[19:])
    M = model.mass_matrix()
    nle = model.nonlinear_terms()
    J_fb_T = np.hstack([model.foot_jacobian(i)[:, :6].T for i in stance])
    f = np.linalg.lstsq(J_fb_T, M[:6] @ qdd + nle[:6], rcond=None)[0]
    forces = np.zeros((4, 3))
    forces[stance] = f.reshape(-1, 3)
    return forces


def _check_pyramids(f, normals, stance, mu, f_max):
    for i, n in zip(stance, normals):
        t1, t2, n = contact_frame(n)
        fn = f[i] @ n
        assert 0.0 <= fn <= f_max + 1e-6
        assert abs(f[i] @ t1) <= mu * fn + 1e-6
        assert abs(f[i] @ t2) <= mu * fn + 1e-6


def test_effort_limits_constant():
    np.testing.assert_array_equal(EFFORT_LIMITS, LIMITS)


def test_four_stance_consistent_forces_are_reproduced(model):
    """MPC forces exactly consistent with the task accelerations: the QP
    needs no relaxation, the WBIC passes them on, and the torques give the
    commanded base acceleration with the stance feet still."""
    config = WbicConfig()
    system = Wbic(config, mu=MU)
    rng = np.random.default_rng(0)
    for trial in range(5):
        x = _stand_state(rng)
        state = RobotState(x)
        ref = _reference(state, rng)
        a_task = _task_accelerations(config, state, ref)
        qdd_star = _task_consistent_qdd(model, x, a_task, np.zeros((4, 3)))
        stance = np.arange(4)
        f_mpc = _consistent_forces(model, x, qdd_star, stance)
        # Sanity: these forces hold the weight.
        assert f_mpc[:, 2].sum() == pytest.approx(
            model.total_mass * GRAVITY, rel=0.5)
        tau, f, desired, diag = _run_wbic(system, x, np.ones(4), f_mpc, ref,
                                          np.zeros((3, 4, 3)))
        assert np.all(np.abs(tau) < LIMITS)  # nothing clipped here
        np.testing.assert_allclose(f, f_mpc, atol=1e-6)
        qdd, _, _ = _dynamics(model, x, tau, f, stance)
        np.testing.assert_allclose(qdd[:6], a_task, atol=1e-6)
        np.testing.assert_allclose(_foot_accelerations(model, x, qdd), 0.0,
                                   atol=1e-6)
        np.testing.assert_allclose(qdd, qdd_star, atol=1e-5)
        assert diag.ticks == 1 and diag.qp_active == 0.0
        _check_pyramids(f, np.tile([0, 0, 1.0], (4, 1)), stance, MU,
                        config.f_max)


def _relaxation_checks(model, config, x, state, ref, f_mpc, contact,
                       swing, tau, f):
    """Checks that hold for any MPC forces (inside the friction cone)."""
    stance = np.flatnonzero(contact)
    swing_legs = np.flatnonzero(contact == 0)
    a_task = _task_accelerations(config, state, ref)
    targets = np.zeros((4, 3))
    for i, a in _swing_accelerations(config, state, swing,
                                     swing_legs).items():
        targets[i] = a
    qdd_star = _task_consistent_qdd(model, x, a_task, targets)
    qdd, M, nle = _dynamics(model, x, tau, f, stance)
    # The joints accelerate as every task asks; only the floating base is
    # relaxed, by d_fb.
    np.testing.assert_allclose(qdd[6:], qdd_star[6:], atol=1e-5)
    d_fb = qdd[:6] - a_task
    # Stance feet: still, except through the relaxation; swing feet: as
    # commanded, except through the relaxation.
    feet = _foot_accelerations(model, x, qdd)
    model.update(x[:19], x[19:])
    for i in range(4):
        J_base = model.foot_jacobian(i)[:, :6]
        np.testing.assert_allclose(feet[i] - targets[i], J_base @ d_fb,
                                   atol=1e-5)
    # The QP's optimum costs no more than keeping f = f_mpc (d_f = 0) and
    # absorbing the mismatch in the floating base (feasible: f_mpc is in
    # the friction cone).
    J_fb_T = np.hstack([model.foot_jacobian(i)[:, :6].T for i in stance])
    residual = J_fb_T @ f_mpc[stance].ravel() - M[:6] @ qdd_star - nle[:6]
    d_fb0 = np.linalg.solve(M[:6, :6], residual)
    cost = (config.floating_base_weight * d_fb @ d_fb
            + config.reaction_force_weight * np.sum((f - f_mpc)[stance]**2))
    cost0 = config.floating_base_weight * d_fb0 @ d_fb0
    assert cost <= cost0 * (1 + 1e-6) + 1e-9
    assert np.linalg.norm(d_fb) <= np.linalg.norm(d_fb0) * (1 + 1e-6) + 1e-9
    # Swing feet get no force.
    np.testing.assert_array_equal(f[swing_legs], 0.0)
    _check_pyramids(f, np.tile([0, 0, 1.0], (len(stance), 1)), stance, MU,
                    config.f_max)
    assert np.all(np.abs(tau) <= LIMITS + 1e-12)
    return d_fb, d_fb0, cost, cost0


def test_four_stance_mismatched_forces_within_relaxation(model):
    config = WbicConfig()
    system = Wbic(config, mu=MU)
    rng = np.random.default_rng(1)
    for trial in range(5):
        x = _stand_state(rng)
        state = RobotState(x)
        ref = _reference(state, rng)
        weight = model.total_mass * GRAVITY
        shares = rng.uniform(0.15, 0.35, size=4)
        f_mpc = np.zeros((4, 3))
        f_mpc[:, 2] = 0.9 * weight * shares / shares.sum()
        f_mpc[:, :2] = rng.uniform(-0.1, 0.1, size=(4, 2)) * f_mpc[:, 2:]
        tau, f, _, _ = _run_wbic(system, x, np.ones(4), f_mpc, ref,
                                 np.zeros((3, 4, 3)))
        d_fb, d_fb0, cost, cost0 = _relaxation_checks(
            model, config, x, state, ref, f_mpc, np.ones(4),
            np.zeros((3, 4, 3)), tau, f)
        assert np.linalg.norm(d_fb0) > 0.1  # the forces really mismatch
        # The QP shares the mismatch between both relaxations, which is
        # strictly cheaper than relaxing the floating base alone.
        assert cost < 0.99 * cost0
        assert np.linalg.norm(f - f_mpc) > 1e-3


def test_trot_stance_and_swing(model):
    """FR + HL in stance, FL + HR swinging towards their references."""
    config = WbicConfig()
    system = Wbic(config, mu=MU)
    rng = np.random.default_rng(2)
    contact = np.array([1.0, 0.0, 0.0, 1.0])
    for trial in range(5):
        x = _stand_state(rng)
        state = RobotState(x)
        ref = _reference(state, rng)
        swing = np.zeros((3, 4, 3))
        swing[0] = state.p_WF + rng.normal(scale=0.01, size=(4, 3))
        swing[0, :, 2] += 0.03
        swing[1] = rng.normal(scale=0.1, size=(4, 3))
        swing[2] = rng.normal(scale=1.0, size=(4, 3))
        f_mpc = np.zeros((4, 3))
        f_mpc[[0, 3], 2] = 0.5 * model.total_mass * GRAVITY
        tau, f, desired, _ = _run_wbic(system, x, contact, f_mpc, ref, swing)
        _relaxation_checks(model, config, x, state, ref, f_mpc, contact,
                           swing, tau, f)
        # The joint targets of the swing legs put the feet on their
        # reference relative to the desired trunk pose.
        R_des = rpy_to_rotation([ref.roll, ref.pitch, ref.yaw])
        p_des = np.array([ref.x, ref.y, ref.z])
        q_des = desired[:12].reshape(4, 3)
        for i in (1, 2):
            p_B = robot.p_BA[i] + robot.leg_forward_kinematics(q_des[i], i)
            np.testing.assert_allclose(R_des @ p_B + p_des, swing[0, i],
                                       atol=1e-9)


def test_torques_clipped_at_effort_limits(model):
    config = WbicConfig()
    system = Wbic(config, mu=MU)
    rng = np.random.default_rng(3)
    x = _stand_state(rng)
    state = RobotState(x)
    ref = _reference(state, rng)
    ref.z += 0.5  # a violent upward command
    ref.pitch += 0.5
    f_mpc = np.zeros((4, 3))
    f_mpc[:, 2] = 400.0
    tau, f, _, _ = _run_wbic(system, x, np.ones(4), f_mpc, ref,
                             np.zeros((3, 4, 3)))
    assert np.all(np.abs(tau) <= LIMITS + 1e-12)
    assert np.any(np.isclose(np.abs(tau), LIMITS))  # some are saturated


def _ball_coupling_parts(p_WF, p_WC, v_WF, v_WC, w_WC, radius):
    """J_b, its bias and the projector P, computed here from the rolling
    contact model: v_F = w_b x (p_F - p_G)."""
    p_G = p_WC - [0.0, 0.0, radius]
    J_b = np.vstack([-skew(p - p_G) for p in p_WF])
    bias = np.concatenate([np.cross(w_WC, v - v_WC) for v in v_WF])
    P = np.eye(J_b.shape[0]) - J_b @ np.linalg.pinv(J_b)
    return J_b, bias, P


@pytest.mark.parametrize("contact", [[1, 1, 1, 1], [1, 0, 0, 1]],
                         ids=["four_stance", "trot"])
def test_ball_variant_consistent_with_rolling_ball(model, contact):
    rng = np.random.default_rng(4)
    config = WbicConfig()
    contact = np.asarray(contact, float)
    stance = np.flatnonzero(contact)
    for trial in range(3):
        x, ball_x, scenario = _ball_state(rng)
        radius = scenario.ball.radius
        params = BallParameters(
            radius=radius, mass=scenario.ball.mass,
            inertia=kinds.ball_rotational_inertia(scenario.ball))
        system = Wbic(config, mu=MU, ball=params,
                      parts=dict.fromkeys(BALL_PARTS, True))
        state = RobotState(x)
        p_WC, w_WC, v_WC = ball_x[4:7], ball_x[7:10], ball_x[10:13]
        ref = _reference(state, rng)
        normals = (state.p_WF - p_WC) / np.linalg.norm(state.p_WF - p_WC,
                                                       axis=1, keepdims=True)
        f_mpc = np.zeros((4, 3))
        f_mpc[stance] = (normals[stance] * model.total_mass * GRAVITY
                         / len(stance))
        swing = np.zeros((3, 4, 3))
        swing[0] = state.p_WF + [0.0, 0.0, 0.03]
        tau, f, _, _ = _run_wbic(system, x, contact, f_mpc, ref, swing,
                                 ball=ball_x)
        assert np.all(np.isfinite(tau)) and np.all(np.isfinite(f))
        assert np.all(np.abs(tau) <= LIMITS + 1e-12)
        np.testing.assert_array_equal(f[contact == 0], 0.0)
        _check_pyramids(f, normals[stance], stance, MU, config.f_max)
        qdd, _, _ = _dynamics(model, x, tau, f, stance)
        a_F = _foot_accelerations(model, x, qdd)[stance].ravel()
        J_b, bias, P = _ball_coupling_parts(
            state.p_WF[stance], p_WC, state.v_WF[stance], v_WC, w_WC,
            radius)
        A_b = params.inertia * np.eye(3) + params.mass * (
            skew([0, 0, radius]).T @ skew([0, 0, radius]))
        # The ball's acceleration under the forces the feet put on it.
        w_dot = np.linalg.solve(A_b, -J_b.T @ f[stance].ravel())
        residual = a_F - (J_b @ w_dot + bias)
        # In range(J_b) the feet accelerate exactly with the ball ...
        np.testing.assert_allclose((np.eye(len(residual)) - P) @ residual,
                                   0.0, atol=1e-6)
        # ... and across it only by what the floating-base relaxation adds.
        a_task = _task_accelerations(config, state, ref)
        d_fb = qdd[:6] - a_task
        model.update(x[:19], x[19:])
        J_c_base = np.vstack([model.foot_jacobian(i)[:, :6] for i in stance])
        np.testing.assert_allclose(P @ residual, P @ J_c_base @ d_fb,
                                   atol=1e-5)
        # The swing feet follow their task, up to the same relaxation.
        targets = _swing_accelerations(config, state, swing,
                                       np.flatnonzero(contact == 0))
        feet = _foot_accelerations(model, x, qdd)
        for i, a in targets.items():
            np.testing.assert_allclose(
                feet[i] - a, model.foot_jacobian(i)[:, :6] @ d_fb, atol=1e-5)
