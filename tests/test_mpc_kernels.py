"""The MPC's kernels (control/mpc/mpc_kernels.py, mpc_horizon_kernels.py)
against independent computations on random inputs: the zero-order hold
against
scipy.linalg.expm of the continuous model written foot by foot, the
condensed prediction against a step-by-step rollout, the QP's cost against
the sum of squares evaluated directly along that rollout (with the ball
torque as sum (p_i - p_G) x (-u_i)), the pyramids' compressed columns
against per-foot rows, the horizon's data against plain per-step
formulas."""

import numpy as np
import pytest
import scipy.linalg
import scipy.sparse

from drake_ballbot.control.mpc import (
    mpc_horizon_kernels,
    mpc_kernels as kernels,
)
from drake_ballbot.control.robot_model import RobotState
from drake_ballbot.core.rotations import (
    quaternion_to_rotation,
    rotation_to_rpy,
    rotation_z,
)

from oracles.mpc import condensed_prediction, discrete_horizon

GRAVITY = 9.81
NX = 12


def _continuous(yaw, r, mass, inertia):
    """A_c, B_c and the gravity drift, written out foot by foot."""
    c, s = np.cos(yaw), np.sin(yaw)
    Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    I_W = Rz @ np.diag(inertia) @ Rz.T
    A = np.zeros((NX, NX))
    A[0:3, 6:9] = Rz.T
    A[3:6, 9:12] = np.eye(3)
    B = np.zeros((NX, 12))
    for i in range(4):
        for j in range(3):
            e = np.eye(3)[j]
            B[6:9, 3 * i + j] = np.linalg.solve(I_W, np.cross(r[i], e))
            B[9:12, 3 * i + j] = e / mass
    drift = np.zeros(NX)
    drift[11] = -GRAVITY
    return A, B, drift


def _expm_hold(A, B, drift, dt):
    """Zero-order hold by scipy's matrix exponential of [[A, B, d], 0]."""
    M = np.zeros((NX + 13, NX + 13))
    M[:NX, :NX], M[:NX, NX:NX + 12], M[:NX, -1] = A, B, drift
    E = scipy.linalg.expm(M * dt)
    return E[:NX, :NX], E[:NX, NX:NX + 12], E[:NX, -1]


def _random_model(rng):
    return (rng.uniform(-3, 3), rng.uniform(0.01, 0.04),
            rng.uniform(5.0, 15.0), rng.uniform(0.05, 0.4, size=3))


def test_yaw_rotation():
    for yaw in np.random.default_rng(20).uniform(-7, 7, size=5):
        np.testing.assert_allclose(kernels.yaw_rotation(yaw),
                                   rotation_z(yaw), atol=1e-15)


def test_discrete_horizon_is_the_matrix_exponential():
    rng = np.random.default_rng(21)
    for _ in range(4):
        yaw, dt, mass, inertia = _random_model(rng)
        lever_arms = rng.normal(scale=0.3, size=(6, 4, 3))
        A_d, B_d, c_d = discrete_horizon(yaw, lever_arms, dt, mass,
                                                 inertia)
        for k in range(6):
            A_e, B_e, c_e = _expm_hold(
                *_continuous(yaw, lever_arms[k], mass, inertia), dt)
            np.testing.assert_allclose(A_d, A_e, rtol=0, atol=1e-13)
            np.testing.assert_allclose(B_d[k], B_e, rtol=1e-10, atol=1e-15)
            np.testing.assert_allclose(c_d, c_e, rtol=1e-12, atol=1e-15)


def _rollout(x0, U, yaw, lever_arms, dt, mass, inertia):
    """x(1..N) stepping x(k+1) = A x(k) + B(k) u(k) + c, from expm."""
    x, states = x0.copy(), []
    for k in range(len(lever_arms)):
        A, B, c = _expm_hold(*_continuous(yaw, lever_arms[k], mass, inertia),
                             dt)
        x = A @ x + B @ U[k] + c
        states.append(x)
    return np.array(states)


def test_condensed_prediction_is_the_rollout():
    rng = np.random.default_rng(22)
    for N in (1, 4, 10):
        yaw, dt, mass, inertia = _random_model(rng)
        lever_arms = rng.normal(scale=0.3, size=(N, 4, 3))
        Aqp, Bqp, Cqp = condensed_prediction(yaw, lever_arms, dt,
                                                     mass, inertia)
        for _ in range(3):
            x0 = rng.normal(size=NX)
            U = rng.normal(scale=30.0, size=(N, 12))
            expected = _rollout(x0, U, yaw, lever_arms, dt, mass, inertia)
            np.testing.assert_allclose(
                (Aqp @ x0 + Bqp @ U.ravel() + Cqp).reshape(N, NX), expected,
                rtol=1e-9, atol=1e-11)


def _random_qp(rng, N=5):
    """A random condensed QP: state, references, feet, contact pattern
    (each step with at least one stance foot), weights and a ball."""
    yaw, dt, mass, inertia = _random_model(rng)
    contact = (rng.random((N, 4)) < 0.6).astype(float)
    contact[np.arange(N), rng.integers(0, 4, size=N)] = 1.0
    return dict(
        x0=rng.normal(size=NX) + [0, 0, yaw, 0, 0, 0.3, 0, 0, 0, 0, 0, 0],
        x_ref=rng.normal(scale=0.2, size=(N, NX)),
        lever_arms=rng.normal(scale=0.3, size=(N, 4, 3)), contact=contact,
        weights=rng.uniform(0.0, 20.0, size=NX), dt=dt, mass=mass,
        inertia=inertia, force_weight=rng.uniform(1e-5, 1e-3),
        force_reference_weight=rng.uniform(0.0, 1e-3),
        total=np.array([rng.normal(scale=5.0), rng.normal(scale=5.0),
                        mass * GRAVITY]),
        p_WF=rng.normal(scale=0.3, size=(N, 4, 3)),
        p_WG=rng.normal(scale=0.3, size=(N, 3)),
        tau_ref=rng.normal(size=3), torque_weight=rng.uniform(0.0, 0.1))


def _direct_cost(q, U):
    """The QP's objective summed directly along the rollout: states off
    their reference, forces off u_ref (the total shared among each step's
    stance feet), and the ball torque sum_i (p_i - p_G) x (-u_i) off its
    reference, per step."""
    N = len(q["contact"])
    X = _rollout(q["x0"], U, q["x0"][2], q["lever_arms"], q["dt"], q["mass"],
                 q["inertia"])
    cost = np.sum(q["weights"] * (X - q["x_ref"]) ** 2)
    for k in range(N):
        stance = np.flatnonzero(q["contact"][k])
        tau = np.zeros(3)
        for i in stance:
            u = U[k, 3 * i:3 * i + 3]
            u_ref = q["total"] / len(stance)
            R = q["force_weight"] + np.array(
                [q["force_reference_weight"]] * 2 + [0.0])
            cost += np.sum(R * (u - u_ref) ** 2)
            tau += np.cross(q["p_WF"][k, i] - q["p_WG"][k], -u)
        cost += q["torque_weight"] * np.sum((tau - q["tau_ref"])[:2] ** 2)
    return cost


def _stance_index(contact):
    k, i = np.nonzero(contact)
    return (12 * k[:, None] + 3 * i[:, None] + np.arange(3)).ravel()


def test_qp_cost_is_the_sum_of_squares_along_the_rollout():
    rng = np.random.default_rng(23)
    for trial in range(4):
        q = _random_qp(rng)
        if trial == 0:
            q["torque_weight"] = 0.0
        index = _stance_index(q["contact"])
        r_b = q["p_WF"] - q["p_WG"][:, None]
        settings = kernels.make_settings(
            dt=q["dt"], mass=q["mass"], inertia=q["inertia"],
            force_weight=q["force_weight"], mu=0.6)
        force_reference = (q["total"], q["force_reference_weight"])
        ball_torque = (r_b, q["tau_ref"], q["torque_weight"])
        H, g = kernels.qp_cost(
            q["x0"], q["x_ref"], q["lever_arms"], q["contact"], index,
            q["weights"], settings, force_reference, ball_torque)
        n = index.size
        np.testing.assert_array_equal(H, H.T)
        # qp_data is the same cost with the pyramids of these normals.
        normals = rng.normal(size=q["lever_arms"].shape)
        fused = kernels.qp_data(
            q["x0"], q["x_ref"], q["lever_arms"], normals, q["contact"],
            index, q["weights"], settings, force_reference, ball_torque)
        for got, expected in zip(fused, (H, g) + kernels.pyramid_columns(
                normals, index, 0.6)):
            np.testing.assert_array_equal(got, expected)
        assert np.trace(H) == pytest.approx(n, rel=1e-12)

        def J(u_active):
            U = np.zeros(12 * len(q["contact"]))
            U[index] = u_active
            return _direct_cost(q, U.reshape(-1, 12))

        # The objective's Hessian diagonal by central differences (exact
        # for a quadratic, up to rounding), for the kernel's scale.
        J0, step = J(np.zeros(n)), 50.0
        diagonal = [(J(step * e) + J(-step * e) - 2 * J0) / step**2
                    for e in np.eye(n)]
        scale = n / np.sum(diagonal)
        for _ in range(4):
            u = rng.normal(scale=40.0, size=n)
            assert 0.5 * u @ H @ u + g @ u == pytest.approx(
                scale * (J(u) - J0), rel=1e-7)


def test_pyramid_columns_hold_each_stance_foot_pyramid():
    rng = np.random.default_rng(24)
    contact = (rng.random((6, 4)) < 0.6).astype(float)
    normals = rng.normal(size=(6, 4, 3))
    normals[1] = [0.0, 0.0, 1.0]           # flat: exact zeros left out
    normals[2, :] = [5.0, 0.0, 0.0]        # along x: the tangent from y
    contact[1:3] = 1.0
    mu = 0.7
    index = _stance_index(contact)
    data, rows, starts = kernels.pyramid_columns(normals, index, mu)
    feet = np.argwhere(contact > 0)
    A = scipy.sparse.csc_matrix((data, rows, starts),
                                shape=(5 * len(feet), index.size)).toarray()
    assert np.all(data != 0.0)
    for m, (k, i) in enumerate(feet):
        n = normals[k, i] / np.linalg.norm(normals[k, i])
        t1 = np.array([1.0, 0.0, 0.0]) - n[0] * n
        if np.linalg.norm(t1) < 1e-6:
            t1 = np.array([0.0, 1.0, 0.0]) - n[1] * n
        t1 /= np.linalg.norm(t1)
        t2 = np.cross(n, t1)
        expected = np.array([mu * n - t1, mu * n + t1, mu * n - t2,
                             mu * n + t2, n])
        block = A[5 * m:5 * m + 5]
        np.testing.assert_allclose(block[:, 3 * m:3 * m + 3], expected,
                                   atol=1e-15)
        block[:, 3 * m:3 * m + 3] = 0.0
        np.testing.assert_array_equal(block, 0.0)


def test_horizon_data_is_the_per_step_construction():
    rng = np.random.default_rng(25)
    N, dt, radius = 6, 0.026, 0.8
    for moving in (False, True):
        q = rng.normal(size=4)
        x_robot = np.concatenate([q, rng.normal(size=3),
                                  rng.normal(size=12), rng.normal(size=18)])
        x_ball = rng.normal(size=13)
        p_BCm = rng.normal(scale=0.02, size=3)
        reference = rng.normal(size=12)
        footholds = rng.normal(size=(4, 3))
        contact = (rng.random((N, 4)) < 0.6).astype(float)
        x0, x_ref, r, normals, r_b = mpc_horizon_kernels.horizon_data(
            x_robot, p_BCm, reference, footholds, contact, dt, x_ball,
            radius, moving)
        flat = mpc_horizon_kernels.horizon_data(
            x_robot, p_BCm, reference, footholds, contact, dt, x_ball, 0.0,
            moving)
        p_WF = RobotState(x_robot).p_WF
        # The state from robot_model's own unpacking.
        R_WB = quaternion_to_rotation(q)
        w_WB, v_WB = x_robot[19:22], x_robot[22:25]
        expected_x0 = np.concatenate([
            rotation_to_rpy(R_WB), x_robot[4:7] + R_WB @ p_BCm, w_WB,
            v_WB + np.cross(w_WB, R_WB @ p_BCm)])
        np.testing.assert_allclose(x0, expected_x0, atol=1e-14)
        p_WC, w_WC, v_WC = x_ball[4:7], x_ball[7:10], x_ball[10:13]
        p_WG = p_WC - [0.0, 0.0, radius]
        for i in range(4):
            swing = np.flatnonzero(contact[:, i] == 0)
            for k in range(N):
                t_mid = (k + 0.5) * dt
                if len(swing) and k >= swing[0]:
                    landed = [s for s in range(swing[0], N)
                              if contact[s, i] > 0]
                    t_on = landed[0] * dt if landed else N * dt
                    foot = footholds[i] + moving * np.cross(
                        w_WC, footholds[i] - p_WG) * max(t_mid - t_on, 0.0)
                else:
                    foot = p_WF[i] + moving * np.cross(
                        w_WC, p_WF[i] - p_WG) * t_mid
                np.testing.assert_allclose(r[k, i], foot - x_ref[k, 3:6],
                                           atol=1e-14)
                n = (foot - p_WC) / np.linalg.norm(foot - p_WC)
                np.testing.assert_allclose(normals[k, i], n, atol=1e-14)
                np.testing.assert_allclose(
                    r_b[k, i], foot - (p_WG + t_mid * v_WC), atol=1e-14)
                # Without a ball: world z, no torque arms, feet that stay.
                still = (footholds[i] if len(swing) and k >= swing[0]
                         else p_WF[i])
                np.testing.assert_allclose(flat[2][k, i],
                                           still - x_ref[k, 3:6], atol=1e-14)
        np.testing.assert_array_equal(flat[3], np.tile([0.0, 0.0, 1.0],
                                                       (N, 4, 1)))
        np.testing.assert_array_equal(flat[4], 0.0)
