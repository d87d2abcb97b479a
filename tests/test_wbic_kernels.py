"""The WBIC's compiled kinematics and task stack
(control/wbic/wbic_kinematics_kernels.py, control/wbic/wbic_task_kernels.py)
against independent computations: Drake's own foot Jacobians, bias
accelerations and rotations, the numpy ball model, the leg kinematics of
robot.py, and the tasks' formulas written out here."""

import numpy as np
import pytest
from pydrake.common.eigen_geometry import AngleAxis, Quaternion
from pydrake.math import RollPitchYaw, RotationMatrix
from pydrake.multibody.tree import JacobianWrtVariable

from drake_ballbot.control import ball_model
from drake_ballbot.control.feet import feet_kernels as fk
from drake_ballbot.control.mpc.mpc import friction_pyramids
from drake_ballbot.control.wbic import (
    wbic_kinematics_kernels as wk,
    wbic_task_kernels as wt,
)
from drake_ballbot.control.wbic.wbic_qp_kernels import friction_rows
from drake_ballbot.core import robot
from drake_ballbot.core.rotations import skew

from oracles import ball as oracle_ball
from oracles.robot import RobotModel, leg_jacobian


NV = 18


@pytest.fixture(scope="module")
def model():
    return RobotModel()


def _random_state(rng):
    """A random robot state: any orientation, joints within their range
    (knee bent), velocities of a few rad/s and m/s."""
    q = np.zeros(19)
    quaternion = rng.normal(size=4)
    q[0:4] = quaternion / np.linalg.norm(quaternion)
    q[4:7] = rng.normal(scale=0.3, size=3)
    q[7:] = rng.uniform([-0.6, -1.5, 0.4], [0.6, 1.0, 2.5],
                        size=(4, 3)).ravel()
    v = rng.normal(scale=2.0, size=NV)
    return np.concatenate([q, v])


def test_constants_match_their_sources():
    assert wt.BALL_PINV_RCOND == oracle_ball.PINV_RCOND


def test_feet_kinematics_match_drake(model):
    plant, context = model.plant, model.context
    world = plant.world_frame()
    rng = np.random.default_rng(11)
    for _ in range(10):
        x = _random_state(rng)
        plant.SetPositionsAndVelocities(context, x)
        p_WF, v_WF, J, Jdv = fk.feet_kinematics(x)
        for leg, frame in enumerate(model.foot_frames):
            p = plant.CalcPointsPositions(context, frame, np.zeros(3),
                                          world)[:, 0]
            J_drake = plant.CalcJacobianTranslationalVelocity(
                context, JacobianWrtVariable.kV, frame, np.zeros(3), world,
                world)
            bias = plant.CalcBiasTranslationalAcceleration(
                context, JacobianWrtVariable.kV, frame, np.zeros(3), world,
                world)[:, 0]
            np.testing.assert_allclose(p_WF[leg], p, atol=1e-12)
            np.testing.assert_allclose(J[leg], J_drake, atol=1e-12)
            np.testing.assert_allclose(v_WF[leg], J_drake @ x[19:],
                                       atol=1e-11)
            np.testing.assert_allclose(Jdv[leg], bias, rtol=1e-10,
                                       atol=1e-10)


def test_leg_kinematics_match_robot_module():
    rng = np.random.default_rng(12)
    for _ in range(20):
        leg = int(rng.integers(4))
        q = rng.uniform([-1.0, -2.0, 0.1], [1.0, 2.0, 2.7])
        qd = rng.normal(size=3)
        p, J, Jdot_qd = fk.leg_kinematics(q, qd, robot.SIDE_SIGN[leg])
        np.testing.assert_allclose(p, robot.leg_forward_kinematics(q, leg),
                                   atol=1e-14)
        np.testing.assert_allclose(J, leg_jacobian(q, leg),
                                   atol=1e-14)
        # Jdot qd: the derivative of J qd along qd, by central differences.
        h = 1e-6
        J_plus = leg_jacobian(q + h * qd, leg)
        J_minus = leg_jacobian(q - h * qd, leg)
        np.testing.assert_allclose(Jdot_qd, (J_plus - J_minus) @ qd / (2 * h),
                                   atol=1e-7)


def test_rotations_match_drake():
    rng = np.random.default_rng(13)
    for _ in range(10):
        wxyz = rng.normal(size=4)
        unit = wxyz / np.linalg.norm(wxyz)
        np.testing.assert_allclose(
            fk.quaternion_rotation(wxyz),
            RotationMatrix(Quaternion(unit)).matrix(), atol=1e-14)
        rpy = rng.uniform(-3.0, 3.0, size=3)
        rpy[1] = rng.uniform(-1.5, 1.5)
        np.testing.assert_allclose(
            wk.rpy_rotation(rpy),
            RollPitchYaw(rpy).ToRotationMatrix().matrix(), atol=1e-14)


@pytest.mark.parametrize("angle", [0.0, 1e-8, 0.3, 2.0, np.pi - 1e-4])
def test_rotation_error_is_the_rotation_vector(angle):
    rng = np.random.default_rng(14)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    R = RotationMatrix(RollPitchYaw(rng.uniform(-1, 1, size=3))).matrix()
    turn = RotationMatrix(AngleAxis(angle, axis)).matrix()
    e = wk.rotation_error(turn @ R, R)
    if angle < 3.0:
        np.testing.assert_allclose(e, angle * axis, atol=1e-9)
    else:
        # Near a half turn the axis comes from R_err + I, to ~1e-4 (and
        # either sign: turns by +-pi are the same).
        norm = np.linalg.norm(e)
        exp_e = RotationMatrix(AngleAxis(norm, e / norm)).matrix()
        np.testing.assert_allclose(exp_e @ R, turn @ R, atol=1e-3)


def test_leg_inverse_kinematics_round_trip():
    rng = np.random.default_rng(15)
    for _ in range(30):
        leg = int(rng.integers(4))
        q = rng.uniform([-0.8, -1.5, 0.2], [0.8, 1.5, 2.6])
        p = robot.leg_forward_kinematics(q, leg)
        q_ik, reachable = wk.leg_inverse_kinematics(p, robot.SIDE_SIGN[leg])
        assert reachable
        assert q_ik[2] >= 0.0
        np.testing.assert_allclose(robot.leg_forward_kinematics(q_ik, leg),
                                   p, atol=1e-12)
        # The rates that move the foot at v (leg frame) at those angles.
        v = rng.normal(size=3)
        qd, solvable = wk.leg_joint_velocities(q_ik, v, robot.SIDE_SIGN[leg])
        assert solvable
        np.testing.assert_allclose(leg_jacobian(q_ik, leg) @ qd, v,
                                   atol=1e-9)
    _, reachable = wk.leg_inverse_kinematics(np.array([0.0, 0.0, -1.0]), 1.0)
    assert not reachable
    qd, solvable = wk.leg_joint_velocities(np.array([0.0, -0.5, 0.0]),
                                           np.ones(3), 1.0)
    assert not solvable and not qd.any()


def test_joint_targets_put_the_feet_on_their_targets():
    rng = np.random.default_rng(16)
    x = _random_state(rng)
    x[7:19] = np.tile(robot.STAND_JOINT_ANGLES, 4)
    p_WF, v_WF, _, _ = fk.feet_kinematics(x)
    rpy = RollPitchYaw(Quaternion(x[0:4])).vector()
    reference = np.concatenate([x[4:7] + rng.normal(scale=0.01, size=3),
                                rpy + rng.normal(scale=0.05, size=3),
                                rng.normal(size=6)])
    R_des = RollPitchYaw(reference[3:6]).ToRotationMatrix().matrix()
    swing = np.concatenate([(p_WF + rng.normal(scale=0.02, size=(4, 3)))
                            .ravel(), rng.normal(size=24)])
    contact = np.array([1.0, 0.0, 1.0, 0.0])
    swing[9:12] = reference[0:3] + [0.0, 0.0, -2.0]  # HL out of reach
    targets = wk.joint_targets(x, reference, swing, contact, p_WF, v_WF)
    q_des, v_des = targets[:12].reshape(4, 3), targets[12:].reshape(4, 3)
    for leg in range(3):
        p_W = p_WF[leg] if contact[leg] else swing[3 * leg:3 * leg + 3]
        v_W = v_WF[leg] if contact[leg] else swing[12 + 3 * leg:15 + 3 * leg]
        r = p_W - reference[0:3]
        p_B = robot.p_BA[leg] + robot.leg_forward_kinematics(q_des[leg], leg)
        np.testing.assert_allclose(R_des @ p_B + reference[0:3], p_W,
                                   atol=1e-12)
        # The foot's velocity with the trunk moving as the reference.
        v_B = leg_jacobian(q_des[leg], leg) @ v_des[leg]
        np.testing.assert_allclose(
            reference[6:9] + np.cross(reference[9:12], r) + R_des @ v_B,
            v_W, atol=1e-9)
    np.testing.assert_array_equal(q_des[3], x[16:19])
    np.testing.assert_array_equal(v_des[3], 0.0)


def test_thin_svd_and_complement_basis():
    rng = np.random.default_rng(17)
    for M in (rng.normal(size=(12, 3)), rng.normal(size=(6, 3)),
              skew(rng.normal(size=3)),  # rank 2
              np.outer(rng.normal(size=9), rng.normal(size=3))):  # rank 1
        U, sigma, V = wt.thin_svd(M)
        np.testing.assert_allclose(sigma, np.linalg.svd(M)[1], atol=1e-13)
        np.testing.assert_allclose(U * sigma @ V.T, M, atol=1e-13)
        np.testing.assert_allclose(V.T @ V, np.eye(3), atol=1e-14)
        rank = int(np.sum(sigma > 1e-6 * sigma[0]))
        np.testing.assert_allclose(U[:, :rank].T @ U[:, :rank],
                                   np.eye(rank), atol=1e-13)
        N = wt.complement_basis(U, rank)
        assert N.shape == (M.shape[0], M.shape[0] - rank)
        np.testing.assert_allclose(N.T @ N, np.eye(N.shape[1]), atol=1e-13)
        np.testing.assert_allclose(N.T @ M, 0.0, atol=1e-12)


@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_ball_coupling_matches_the_numpy_model(n):
    rng = np.random.default_rng(18 + n)
    ball = ball_model.BallParameters(radius=0.3, mass=2.5, inertia=0.12)
    p_WC = np.array([0.1, -0.2, 0.3])
    v_WC, w_WC = rng.normal(size=3), rng.normal(size=3)
    p_WF = ball_model.drop_onto_sphere(
        p_WC + rng.uniform(-0.2, 0.2, size=(n, 3)), p_WC, ball.radius)
    v_WF = rng.normal(size=(n, 3))
    expected = oracle_ball.BallCoupling.compute(ball, p_WC, v_WC, w_WC,
                                               p_WF, v_WF)
    J_b, J_b_pinv, N, P, K, bias, A_b = wt.ball_coupling(
        p_WF, v_WF, p_WC, v_WC, w_WC, ball.radius, ball.mass, ball.inertia)
    np.testing.assert_allclose(J_b, expected.J_b, atol=1e-14)
    np.testing.assert_allclose(J_b_pinv, expected.J_b_pinv, atol=1e-10)
    np.testing.assert_allclose(P, expected.P, atol=1e-12)
    np.testing.assert_allclose(K, expected.K, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(bias, expected.bias, atol=1e-14)
    np.testing.assert_allclose(np.diag(A_b), expected.A_b, atol=1e-15)
    np.testing.assert_allclose(N @ N.T, P, atol=1e-14)
    assert N.shape[1] == expected.N.shape[1]


def test_friction_rows_are_the_mpc_pyramids_with_an_upper_bound():
    rng = np.random.default_rng(19)
    normals = rng.normal(size=(4, 3))
    normals[0] = [1.0, 0.0, 0.0]  # t1 from world y
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    rows = friction_rows(normals, 0.6)
    np.testing.assert_allclose(rows[:, :5], friction_pyramids(normals, 0.6),
                               atol=1e-15)
    np.testing.assert_array_equal(rows[:, 5], -rows[:, 4])


def _tasks_written_out(model, x, contact, forces, reference, swing, ball,
                       gains, params, parts):
    """The task stack from Drake's foot Jacobians and the formulas of
    wbic.py's docstring, level by level: (J, b) of each level, the contact
    level as P J_c and -P a_c with rolling_contact (P from the numpy
    model).  parts: (equivalent_mass, rolling_contact, force_split,
    ball_task, zero_torque_projection, ball_bias), wbic_task_kernels'
    BALL_PARTS.  The a_c returned is the ball's reaction's velocity term:
    a_c less the ball's bias with ball_bias, zero without."""
    rolling, with_ball_task, with_bias = parts[1], parts[3], parts[5]
    plant, context = model.plant, model.context
    plant.SetPositionsAndVelocities(context, x)
    J_feet = np.array([model.foot_jacobian(i) for i in range(4)])
    Jdv = np.array([model.foot_bias_acceleration(i) for i in range(4)])
    p_WF = model.foot_positions()
    v_WF = J_feet @ x[19:]
    stance = np.flatnonzero(contact > 0.5)
    swing_legs = np.flatnonzero(contact <= 0.5)
    J_c = J_feet[stance].reshape(-1, NV)
    a_c = Jdv[stance].ravel()
    levels = []
    coupling = None
    if ball is not None and any(parts) and stance.size:
        radius, mass, inertia = params
        coupling = oracle_ball.BallCoupling.compute(
            ball_model.BallParameters(radius, mass, inertia), ball[4:7],
            ball[10:13], ball[7:10], p_WF[stance], v_WF[stance])
        pinned = (J_c, -a_c)
        a_c = a_c - coupling.bias
        levels.append((coupling.P @ J_c, -coupling.P @ a_c) if rolling
                      else pinned)
    else:
        levels.append((J_c, -a_c))
    R = RotationMatrix(Quaternion(x[0:4] / np.linalg.norm(x[0:4])))
    R_des = RollPitchYaw(reference[3:6]).ToRotationMatrix()
    e_R = (R_des @ R.inverse()).ToAngleAxis()
    e_R = e_R.angle() * e_R.axis()
    eye = np.eye(3)
    levels.append((np.hstack([eye, np.zeros((3, 15))]),
                   gains[0] * e_R + gains[1] * (reference[9:12] - x[19:22])))
    levels.append((np.hstack([np.zeros((3, 3)), eye, np.zeros((3, 12))]),
                   gains[2] * (reference[0:3] - x[4:7])
                   + gains[3] * (reference[6:9] - x[22:25])))
    if swing_legs.size:
        s = swing.reshape(3, 4, 3)[:, swing_legs]
        levels.append((
            J_feet[swing_legs].reshape(-1, NV),
            (gains[4] * (s[0] - p_WF[swing_legs])
             + gains[5] * (s[1] - v_WF[swing_legs]) + s[2]
             - Jdv[swing_legs]).ravel()))
    if coupling is not None and with_ball_task:
        f_mpc = forces.reshape(4, 3)[stance].ravel()
        levels.append((coupling.J_b_pinv @ J_c,
                       coupling.ball_acceleration(f_mpc)
                       - coupling.J_b_pinv @ a_c))
    a_reaction = a_c if coupling is not None and with_bias else 0 * a_c
    return levels, J_c, a_reaction, coupling, p_WF


ALL_PARTS, NO_PARTS = (True,) * 6, (False,) * 6


def _parts(mass=False, rolling=False, split=False, task=False,
           projection=False, bias=False):
    return (mass, rolling, split, task, projection, bias)


@pytest.mark.parametrize("contact, with_ball, parts", [
    ([1, 1, 1, 1], False, NO_PARTS), ([1, 0, 0, 1], False, NO_PARTS),
    ([0, 0, 0, 0], False, NO_PARTS), ([1, 0, 0, 1], True, ALL_PARTS),
    ([1, 1, 1, 1], True, _parts(True, True, True, False, True, True)),
    ([0, 1, 0, 0], True, ALL_PARTS), ([0, 0, 0, 0], True, ALL_PARTS),
    ([1, 0, 0, 1], True, NO_PARTS),
    # The paper's WBIC: A~ and no other change.
    ([1, 0, 0, 1], True, _parts(mass=True)),
    ([1, 1, 1, 1], True, _parts(rolling=True)),
    ([0, 1, 1, 0], True, _parts(mass=True, split=True)),
    ([1, 1, 0, 1], True, _parts(task=True)),
    ([1, 0, 1, 1], True, _parts(projection=True)),
    ([1, 1, 1, 0], True, _parts(mass=True, bias=True))])
def test_tick_tasks_match_the_written_out_stack(model, contact, with_ball,
                                                parts):
    rng = np.random.default_rng(20 + sum(contact) + 5 * with_ball)
    contact = np.asarray(contact, float)
    x = _random_state(rng)
    x[7:19] = np.tile(robot.STAND_JOINT_ANGLES, 4)
    forces = rng.normal(scale=20.0, size=12)
    reference = np.concatenate([x[4:7] + rng.normal(scale=0.05, size=3),
                                rng.normal(scale=0.3, size=3),
                                rng.normal(size=6)])
    swing = rng.normal(scale=0.5, size=36)
    gains = rng.uniform(1.0, 500.0, size=(6, 3))
    params = np.array([0.3, 2.5, 0.12])
    ball = None
    if with_ball:
        ball = np.zeros(13)
        ball[0] = 1.0
        ball[4:7] = x[4:7] + [0.0, 0.0, -0.6]
        ball[7:13] = rng.normal(size=6)
    p_WF, v_WF, J_feet, Jdv_feet, e_R, targets = wk.tick_kinematics(
        x, reference, swing, contact)
    (J, b, levels, J_c, a_c, P, K, with_mass, with_split, f_mpc,
     normals) = wt.tick_tasks(
        x, (contact, forces, reference, swing,
            np.zeros(13) if ball is None else ball), gains,
        wt.make_settings(on_ball=ball is not None, ball_radius=params[0],
                         ball_mass=params[1], ball_inertia=params[2], mu=0.0,
                         f_max=0.0, floating_base_weight=0.0,
                         reaction_force_weight=0.0),
        np.array(parts), (p_WF, v_WF, J_feet, Jdv_feet, e_R))
    expected, J_c_ref, a_c_ref, coupling, p_WF = _tasks_written_out(
        model, x, contact, forces, reference, swing, ball, gains, params,
        parts)
    np.testing.assert_allclose(J_c, J_c_ref, atol=1e-12)
    np.testing.assert_allclose(a_c, a_c_ref, rtol=1e-10, atol=1e-10)
    assert len(levels) == len(expected)
    starts = np.concatenate([[0], np.cumsum(levels)])
    for k, (J_k, b_k) in enumerate(expected):
        rows = slice(starts[k], starts[k + 1])
        if k == 0 and coupling is not None and parts[1]:
            # An orthonormal basis N^T of P's range: the same projector.
            assert levels[0] == coupling.N.shape[1]
            np.testing.assert_allclose(J[rows].T @ J[rows], J_k.T @ J_k,
                                       atol=1e-10)
            np.testing.assert_allclose(J[rows].T @ b[rows], J_k.T @ b_k,
                                       rtol=1e-9, atol=1e-9)
        else:
            np.testing.assert_allclose(J[rows], J_k, atol=1e-11)
            np.testing.assert_allclose(b[rows], b_k, rtol=1e-9, atol=1e-9)
    stance = np.flatnonzero(contact)
    np.testing.assert_array_equal(f_mpc, forces.reshape(4, 3)[stance].ravel())
    assert with_mass == (coupling is not None and parts[0])
    assert with_split == (coupling is not None and parts[2])
    if coupling is not None and parts[4]:
        np.testing.assert_allclose(P, coupling.P, atol=1e-12)
    else:
        np.testing.assert_array_equal(P, np.eye(P.shape[0]))
    if coupling is not None:
        np.testing.assert_allclose(K, coupling.K, rtol=1e-9, atol=1e-9)
    if ball is not None:
        n = p_WF[stance] - ball[4:7]
        np.testing.assert_allclose(
            normals, n / np.linalg.norm(n, axis=1, keepdims=True),
            atol=1e-14)
    else:
        np.testing.assert_array_equal(normals, np.tile([0, 0, 1.0],
                                                       (stance.size, 1)))
    np.testing.assert_allclose(
        targets, wk.joint_targets(x, reference, swing, contact, p_WF, v_WF),
        rtol=1e-12, atol=1e-12)


# -- MIT's stance-leg Cartesian damping ---------------------------------------

def test_stance_damping_is_mits_cartesian_damping_in_the_body_frame(model):
    # LocomotionControlStep: tau_leg += J_leg^T Kd (v_des,leg - v_leg), in
    # the leg's (body) frame, v_des,leg = R_WB^T (0 - v_B), v_leg = J_leg
    # qd_leg; written here from Drake's foot Jacobian in the body frame.
    from drake_ballbot.control.wbic import wbic_kernels as wkern
    rng = np.random.default_rng(71)
    x = _random_state(rng)
    contact = np.array([1.0, 0.0, 1.0, 1.0])
    kd = 7.0
    tau = rng.normal(scale=2.0, size=12)
    limits = np.full(12, 1e3)
    _, _, J_feet, _, _, _ = wk.tick_kinematics(
        x, np.zeros(12), np.zeros(36), contact)
    out = wkern.add_stance_damping(x, contact, J_feet, kd, tau, limits)
    plant, context = model.plant, model.context
    plant.SetPositionsAndVelocities(context, x)
    R_WB = RotationMatrix(Quaternion(x[0:4] / np.linalg.norm(x[0:4])))
    expected = tau.copy()
    for leg in np.flatnonzero(contact):
        J_W = model.foot_jacobian(leg)
        joints = slice(6 + 3 * leg, 9 + 3 * leg)
        J_leg_B = R_WB.inverse().matrix() @ J_W[:, joints]
        v_leg = J_leg_B @ x[19:][joints]
        v_des = R_WB.inverse().matrix() @ (-x[22:25])
        expected[3 * leg:3 * leg + 3] += J_leg_B.T @ (kd * (v_des - v_leg))
    np.testing.assert_allclose(out, expected, rtol=1e-9, atol=1e-9)
    # The swing leg is untouched; no damping adds nothing; the limits clip.
    np.testing.assert_array_equal(out[3:6], tau[3:6])
    np.testing.assert_array_equal(
        wkern.add_stance_damping(x, contact, J_feet, 0.0, tau, limits), tau)
    tight = np.full(12, 0.5)
    clipped = wkern.add_stance_damping(x, contact, J_feet, kd, tau, tight)
    np.testing.assert_allclose(clipped, np.clip(expected, -0.5, 0.5),
                               atol=1e-12)
