"""The WBIC's compiled solve (control/wbic/wbic_priority_kernels.py,
control/wbic/wbic_qp_kernels.py) and the fused tick
(control/wbic/wbic_kernels.py) against independent computations: numpy's
factorizations, Kim 2019's recursion written out level by level, the relaxation
QP's definition evaluated at random points; and the WBIC system's rare paths
and NaN guard."""

import numpy as np
import pytest

from drake_ballbot.control import ball_model
from drake_ballbot.control.robot_model import RobotState
from drake_ballbot.control.signals import WbicDiagnostics
from drake_ballbot.control.wbic import (
    wbic_kernels,
    wbic_priority_kernels as wp,
    wbic_qp_kernels as wq,
)
from drake_ballbot.control.wbic.wbic import Wbic
from drake_ballbot.control.wbic import wbic_task_kernels
from drake_ballbot.control.wbic.wbic_task_kernels import BALL_PARTS
from drake_ballbot.scenario import WbicConfig, scenario_from_data
from drake_ballbot.world import stance
from drake_ballbot.world.balls import kinds

from oracles import ball as oracle_ball

ALL_WBIC_PARTS = dict.fromkeys(BALL_PARTS, True)

NV = 18


def _settings(mu, f_max, w_fb, w_rf):
    """The relaxation's numbers as the kernels take them."""
    return wbic_task_kernels.make_settings(on_ball=False, mu=mu, f_max=f_max,
                                           floating_base_weight=w_fb,
                                           reaction_force_weight=w_rf)


def _spd(rng, n):
    X = rng.normal(size=(n, n))
    return X @ X.T + n * np.eye(n)


def test_small_factorizations_match_numpy():
    rng = np.random.default_rng(30)
    M = _spd(rng, 18)
    L, positive = wp.cholesky(M)
    assert positive
    np.testing.assert_allclose(L, np.linalg.cholesky(M), atol=1e-12)
    B = rng.normal(size=(18, 5))
    np.testing.assert_allclose(wp.solve_triangular(L, B, False),
                               np.linalg.solve(L, B), atol=1e-12)
    np.testing.assert_allclose(wp.solve_triangular(L, B, True),
                               np.linalg.solve(L.T, B), atol=1e-12)
    y = rng.normal(size=18)
    np.testing.assert_allclose(wp.solve_triangular_vector(L, y, False),
                               np.linalg.solve(L, y), atol=1e-12)
    general = rng.normal(size=(24, 24))
    x, regular = wq.lu_solve(general, y.repeat(2)[:24])
    assert regular
    np.testing.assert_allclose(general @ x, y.repeat(2)[:24], atol=1e-10)
    # Exactly singular: no solution, as LAPACK's gesv says.
    general[:, 3] = 0.0
    assert not wq.lu_solve(general, np.ones(24))[1]
    # Positive semidefinite (a repeated row) and indefinite: not PD.
    J = rng.normal(size=(4, 6))
    J[3] = J[1]
    assert not wp.cholesky(J @ J.T)[1]
    assert not wp.cholesky(np.diag([1.0, -1.0]))[1]


def _kim_recursion(A, J, b, levels):
    """Kim et al. 2019, eq. (10)-(13), with the tasks J qdd = b stacked
    level by level: dynamically consistent pseudo-inverses (directions of
    J A^-1 J^T below 1e-8 of its largest dropped) and null-space
    projectors, one level at a time."""
    A_inv = np.linalg.inv(A)

    def bar(J_k):
        return A_inv @ J_k.T @ np.linalg.pinv(J_k @ A_inv @ J_k.T,
                                              rcond=1e-8)

    qdd = np.zeros(NV)
    N = np.eye(NV)
    start = 0
    for size in levels:
        J_k, b_k = J[start:start + size], b[start:start + size]
        start += size
        if size == 0:
            continue
        J_pre = J_k @ N
        J_pre_bar = bar(J_pre)
        qdd = qdd + J_pre_bar @ (b_k - J_k @ qdd)
        N = N @ (np.eye(NV) - J_pre_bar @ J_pre)
    return qdd


def _stack(rng, levels):
    J = rng.normal(size=(sum(levels), NV))
    return J, rng.normal(size=J.shape[0]), np.array(levels, np.int64)


@pytest.mark.parametrize("levels", [(3, 3, 3, 6, 3), (9, 3, 3, 3),
                                    (0, 3, 3, 12), (6, 3, 3)])
def test_both_passes_match_kims_recursion(levels):
    rng = np.random.default_rng(sum(levels) + len(levels))
    A = _spd(rng, NV)
    J, b, levels = _stack(rng, levels)
    expected = _kim_recursion(A, J, b, levels)
    qdd, solved = wp.prioritized_pass(A, J, b, levels)
    assert solved
    np.testing.assert_allclose(qdd, expected, rtol=1e-8, atol=1e-8)
    # The level-by-level path alone (the fallback) gives the same.
    np.testing.assert_allclose(
        wp.hierarchical_accelerations(A, J, b, levels), expected, rtol=1e-8,
        atol=1e-8)


def test_a_level_with_a_redundant_row_is_met_in_least_squares():
    """Level 2 has a row that is the sum of two others, asking for
    something else: the fast path cannot take it, the level-by-level path
    meets it in least squares as well as Kim's pseudo-inverse does, the
    levels above exactly and the one below too (it has directions enough;
    it does not get the one the redundant row leaves, so its qdd is not
    Kim's minimum-norm one)."""
    rng = np.random.default_rng(31)
    A = _spd(rng, NV)
    J, b, levels = _stack(rng, (3, 3, 3, 3))
    J[8] = J[6] + J[7]
    b[8] = b[6] + b[7] + 1.0
    expected = _kim_recursion(A, J, b, levels)
    assert not wp.prioritized_pass(A, J, b, levels)[1]
    qdd = wp.hierarchical_accelerations(A, J, b, levels)
    np.testing.assert_allclose(J[:6] @ qdd, b[:6], atol=1e-9)
    np.testing.assert_allclose(J[6:9] @ qdd - b[6:9],
                               J[6:9] @ expected - b[6:9], atol=1e-9)
    assert np.linalg.norm(J[6:9] @ qdd - b[6:9]) > 0.1
    np.testing.assert_allclose(J[9:] @ qdd, b[9:], atol=1e-8)


def test_a_matrix_that_is_not_positive_definite_gives_nan():
    rng = np.random.default_rng(32)
    J, b, levels = _stack(rng, (3, 3))
    A = -np.eye(NV)
    assert np.isnan(wp.prioritized_pass(A, J, b, levels)[0]).all()
    assert np.isnan(wp.hierarchical_accelerations(A, J, b, levels)).all()


def _qp_inputs(rng, n, coupled, projected=None):
    """The relaxation's inputs; P the ball's projector when coupled or
    `projected` (the zero-torque projection without the split), else the
    identity; K the ball's reaction when coupled."""
    projected = coupled if projected is None else projected
    A = _spd(rng, NV)
    nle = rng.normal(size=NV)
    qdd = rng.normal(size=NV)
    J_c = rng.normal(size=(3 * n, NV))
    a_c = rng.normal(size=3 * n)
    P, K = np.eye(3 * n), np.zeros((3 * n, 3 * n))
    if coupled or projected:
        ball = ball_model.BallParameters(radius=0.3, mass=2.0, inertia=0.1)
        p_WF = ball_model.drop_onto_sphere(
            rng.uniform(-0.2, 0.2, size=(n, 3)), np.zeros(3), ball.radius)
        coupling = oracle_ball.BallCoupling.compute(
            ball, np.zeros(3), np.zeros(3), np.zeros(3), p_WF,
            np.zeros((n, 3)))
        P = coupling.P if projected else P
        K = coupling.K if coupled else K
    normals = rng.normal(size=(n, 3)) + [0.0, 0.0, 3.0]
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    f_mpc = rng.normal(scale=10.0, size=3 * n)
    return A, nle, qdd, J_c, a_c, P, K, f_mpc, normals


@pytest.mark.parametrize("n, coupled, projected", [
    (4, False, False), (2, False, False), (3, False, True), (1, True, True),
    (3, True, True), (2, True, False)])
def test_force_qp_is_the_relaxation_it_describes(n, coupled, projected):
    rng = np.random.default_rng(33 + n)
    A, nle, qdd, J_c, a_c, P, K, f_mpc, normals = _qp_inputs(
        rng, n, coupled, projected)
    mu, f_max, w_fb, w_rf = 0.5, 200.0, 1.5, 0.7
    H, g, E, e, C, c, f0, F = wq.force_qp(
        A, nle, qdd, J_c, a_c, P, K, coupled, f_mpc, normals,
        _settings(mu, f_max, w_fb, w_rf))
    # The forces as a function of z: P (f_mpc + d_f), and with the split
    # less K a_F(qdd + [d_fb; 0]).
    def forces(z):
        if not coupled:
            return P @ (f_mpc + z[6:])
        qdd_z = qdd.copy()
        qdd_z[:6] += z[:6]
        return P @ (f_mpc + z[6:]) - K @ (J_c @ qdd_z + a_c)

    def cost(z):
        return (w_fb * z[:6] @ z[:6]
                + w_rf * np.sum((forces(z) - f_mpc) ** 2)
                + 0.5e-9 * z @ z)

    base = cost(np.zeros(6 + 3 * n))
    for _ in range(5):
        z = rng.normal(size=6 + 3 * n)
        np.testing.assert_allclose(f0 + F @ z, forces(z), atol=1e-9)
        np.testing.assert_allclose(0.5 * z @ H @ z + g @ z,
                                   cost(z) - base, rtol=1e-9, atol=1e-9)
        # Floating-base rows of the dynamics with the relaxed qdd.
        qdd_z = qdd.copy()
        qdd_z[:6] += z[:6]
        residual = A[:6] @ qdd_z + nle[:6] - J_c[:, :6].T @ forces(z)
        np.testing.assert_allclose(E @ z - e, residual, atol=1e-8)
        # Friction pyramid (4 rows), f.n >= 0 and f.n <= f_max per foot.
        f = forces(z).reshape(n, 3)
        slack = (C @ z - c).reshape(n, 6)
        for k in range(n):
            normal = normals[k]
            t1 = np.array([1.0, 0, 0]) - normal[0] * normal
            t1 /= np.linalg.norm(t1)
            t2 = np.cross(normal, t1)
            fn, f1, f2 = f[k] @ normal, f[k] @ t1, f[k] @ t2
            np.testing.assert_allclose(
                slack[k], [mu * fn - f1, mu * fn + f1, mu * fn - f2,
                           mu * fn + f2, fn, f_max - fn], atol=1e-9)


def test_equality_optimum_meets_the_kkt_conditions():
    rng = np.random.default_rng(34)
    A, nle, qdd, J_c, a_c, P, K, f_mpc, normals = _qp_inputs(rng, 2, False)
    H, g, E, e, C, c, f0, F = wq.force_qp(
        A, nle, qdd, J_c, a_c, P, K, False, f_mpc, normals,
        _settings(0.5, 200.0, 1.0, 1.0))
    z, regular = wq.equality_optimum(H, g, E, e)
    assert regular
    np.testing.assert_allclose(E @ z, e, atol=1e-9)
    # H z + g in the range of E^T.
    multipliers = np.linalg.lstsq(E.T, H @ z + g, rcond=None)[0]
    np.testing.assert_allclose(E.T @ multipliers, H @ z + g, atol=1e-8)


def test_relaxed_command_and_flight():
    rng = np.random.default_rng(35)
    A, nle, qdd, J_c, a_c, P, K, f_mpc, normals = _qp_inputs(rng, 2, False)
    contact = np.array([0.0, 1.0, 0.0, 1.0])
    z = rng.normal(size=12)
    f0, F = rng.normal(size=6), rng.normal(size=(6, 12))
    limits = np.full(12, 5.0)
    tau, forces = wq.relaxed_command(A, nle, contact, qdd, J_c, f0, F, z,
                                     limits)
    qdd_cmd = qdd + np.concatenate([z[:6], np.zeros(12)])
    f = f0 + F @ z
    expected = (A @ qdd_cmd + nle - J_c.T @ f)[6:]
    np.testing.assert_allclose(tau, np.clip(expected, -5.0, 5.0),
                               atol=1e-10)
    np.testing.assert_array_equal(forces.reshape(4, 3)[[0, 2]], 0.0)
    np.testing.assert_allclose(forces.reshape(4, 3)[[1, 3]],
                               f.reshape(2, 3), atol=1e-12)
    # Flight: the floating base as the dynamics make it, no forces.
    none = np.zeros((0, NV))
    tau, forces, violated, z = wq.relaxation(
        A, nle, np.zeros(4), qdd, none, np.zeros(0), np.zeros((0, 0)),
        np.zeros((0, 0)), False, np.zeros(0), np.zeros((0, 3)),
        _settings(0.5, 200.0, 1.0, 1.0), np.full(12, 1e3))
    assert not violated and not forces.any()
    qdd_cmd = qdd + np.concatenate([z, np.zeros(12)])
    np.testing.assert_allclose(A[:6] @ qdd_cmd + nle[:6], 0.0, atol=1e-9)
    np.testing.assert_allclose(tau, (A @ qdd_cmd + nle)[6:], atol=1e-9)


def test_the_task_mass_is_the_equivalent_generalized_mass():
    rng = np.random.default_rng(36)
    A, _, _, J_c, _, P, K, _, _ = _qp_inputs(rng, 3, True)
    coupling = oracle_ball.BallCoupling(J_b=None, J_b_pinv=None, P=P, N=None,
                                       K=K, bias=None, A_b=None)
    np.testing.assert_allclose(
        wp.task_mass(A, J_c, K, True),
        oracle_ball.equivalent_generalized_mass(A, J_c, coupling), atol=1e-12)
    np.testing.assert_array_equal(wp.task_mass(A, J_c, K, False), A)


def _tick(system, inputs):
    context = system.CreateDefaultContext()
    for name, value in inputs.items():
        system.GetInputPort(name).FixValue(context, value)
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    return [system.GetOutputPort(name).Eval(context).copy()
            for name in ("actuation", "desired_state", "forces",
                         "diagnostics")]


def _ball_inputs(rng):
    """A trot on the ball: FR and HL in stance on the default ball, the
    trunk above it, forces along the normals carrying the weight."""
    scenario = scenario_from_data({"ball": {}})
    X_WB, q_joints = stance.nominal_stance(scenario)
    x = np.zeros(37)
    x[0] = 1.0
    x[4:7] = X_WB.translation()
    x[7:19] = q_joints
    x[19:] = rng.normal(scale=0.05, size=18)
    ball = np.zeros(13)
    ball[0] = 1.0
    ball[4:7] = [0.0, 0.0, scenario.ball.radius]
    ball[7:10] = [0.05, -0.1, 0.0]
    params = ball_model.BallParameters(
        radius=scenario.ball.radius, mass=scenario.ball.mass,
        inertia=kinds.ball_rotational_inertia(scenario.ball))
    p_WF = RobotState(x).p_WF
    normals = (p_WF - ball[4:7]) / np.linalg.norm(p_WF - ball[4:7], axis=1,
                                                   keepdims=True)
    contact = np.array([1.0, 0.0, 0.0, 1.0])
    forces = (normals * 45.0 * contact[:, None]).ravel()
    swing = np.zeros(36)
    swing[:12] = (p_WF + [0.0, 0.0, 0.03]).ravel()
    reference = np.concatenate([x[4:7] + 0.01, [0.02, -0.01, 0.0],
                                np.zeros(6)])
    inputs = {"robot_state": x, "contact": contact, "forces": forces,
              "body_reference": reference, "swing_reference": swing,
              "ball_state": ball}
    return inputs, params


@pytest.mark.parametrize("status", [wbic_kernels.BOUND_VIOLATED,
                                    wbic_kernels.DEGENERATE])
def test_the_rare_paths_give_the_fast_paths_outputs(monkeypatch, status):
    """The tick told that its stack is degenerate, or that a bound is
    violated, when neither is so: the level-by-level pass and quadprog then
    find what the fast path found."""
    inputs, params = _ball_inputs(np.random.default_rng(37))
    system = Wbic(WbicConfig(), mu=0.5, ball=params, parts=ALL_WBIC_PARTS,
                  planned_ball_contact=True)
    expected = _tick(system, inputs)
    assert expected[3][1] == 0.0  # no bound active
    fast = wbic_kernels.wbic_tick

    def told(*args):
        command, forces, _, qdd = fast(*args)
        if status == wbic_kernels.DEGENERATE:
            command[:12], forces = 0.0, 0.0
        return command, forces, status, qdd

    monkeypatch.setattr(wbic_kernels, "wbic_tick", told)
    actuation, desired, forces, diagnostics = _tick(system, inputs)
    np.testing.assert_allclose(actuation, expected[0], rtol=1e-7, atol=1e-7)
    np.testing.assert_array_equal(desired, expected[1])
    np.testing.assert_allclose(forces, expected[2], rtol=1e-7, atol=1e-7)
    assert diagnostics[1] == float(status == wbic_kernels.BOUND_VIOLATED)


@pytest.mark.parametrize("port", ["forces", "body_reference"])
def test_non_finite_inputs_hold_the_joints_and_count_a_failure(port):
    system = Wbic(WbicConfig(), mu=0.5)
    context = system.CreateDefaultContext()
    x = np.zeros(37)
    x[0] = 1.0
    x[6] = 0.3
    x[7:19] = np.tile([0.0, -0.8, 1.6], 4)
    inputs = {"robot_state": x, "contact": np.ones(4),
              "forces": np.tile([0.0, 0.0, 20.0], 4),
              "body_reference": np.concatenate([x[4:7], np.zeros(9)]),
              "swing_reference": np.zeros(36)}
    inputs[port] = inputs[port].copy()
    inputs[port][2] = np.nan
    for name, value in inputs.items():
        system.GetInputPort(name).FixValue(context, value)
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    diag = WbicDiagnostics(system.GetOutputPort("diagnostics").Eval(context))
    assert diag.failures == 1 and diag.ticks == 1
    np.testing.assert_array_equal(
        system.GetOutputPort("actuation").Eval(context), 0.0)
    np.testing.assert_array_equal(
        system.GetOutputPort("desired_state").Eval(context),
        np.concatenate([x[7:19], np.zeros(12)]))
    np.testing.assert_array_equal(
        system.GetOutputPort("forces").Eval(context), 0.0)


def test_householder_qr_and_truncated_pinv_match_numpy():
    rng = np.random.default_rng(38)
    for shape in ((18, 12), (18, 24), (5, 5)):
        M = rng.normal(size=shape)
        Q, R = wp.householder_qr(M)
        k = min(shape)
        assert Q.shape == (shape[0], k) and R.shape == (k, shape[1])
        np.testing.assert_allclose(Q @ R, M, atol=1e-12)
        np.testing.assert_allclose(Q.T @ Q, np.eye(k), atol=1e-13)
        np.testing.assert_array_equal(np.tril(R, -1), 0.0)
        np.testing.assert_allclose(np.abs(np.diag(R)),
                                   np.abs(np.diag(np.linalg.qr(M)[1])),
                                   rtol=1e-10)
    for shape in ((6, 4), (4, 6), (3, 3)):
        B = rng.normal(size=shape)
        np.testing.assert_allclose(wp.truncated_pinv(B, 0.0),
                                   np.linalg.pinv(B), atol=1e-12)
    # A rank-1 direction below the cut is dropped, as pinv's rcond does.
    U = np.linalg.qr(rng.normal(size=(5, 5)))[0]
    B = U[:, :3] * [2.0, 1.0, 1e-3] @ np.linalg.qr(rng.normal(size=(3, 3)))[0]
    np.testing.assert_allclose(wp.truncated_pinv(B, 0.0),
                               np.linalg.pinv(B, rcond=1e-2), atol=1e-10)
