"""Convex MPC (control/mpc/mpc.py): weight support at a standing state,
friction pyramids and swing feet, the condensed prediction against a
step-by-step rollout, the discretization against integration of the continuous
model, the ball-torque map against the cross products, and the ConvexMpc
LeafSystem driven through its input ports: on flat ground and on the ball,
and the R-MPC in a two-foot stance on a sphere, where a requested change of
tau_b_ref moves the planned ball torque by at least half of that change
and f_ref moves the planned horizontal forces.  The vectorized pieces
(B_d(k), the stacked prediction, the torque map, u_ref, x_ref, the
pyramids' placement, contact frames) are pinned against plain per-step,
per-foot constructions."""

import dataclasses as dc

import numpy as np
import pytest

from drake_ballbot.control.mpc.mpc import (
    GRAVITY,
    NU,
    NX,
    ConvexMpc,
    MpcProblem,
)
from drake_ballbot.control.robot_model import RobotState
from drake_ballbot.control.signals import BodyReference, MpcDiagnostics
from drake_ballbot.core import robot
from drake_ballbot.scenario import MpcConfig

from oracles.mpc import (
    SrbModel,
    ball_torque_map,
    condense,
    contact_frame,
    friction_pyramid_rows,
    last_prediction,
    loaded_feet_over_horizon,
    reference_trajectory,
    set_constraints,
)


FEET = np.array([[0.19, -0.115, 0.0], [0.19, 0.115, 0.0],
                 [-0.19, -0.115, 0.0], [-0.19, 0.115, 0.0]])
HEIGHT = 0.29
TROT = np.array([[1, 0, 0, 1]] * 5 + [[0, 1, 1, 0]] * 5, float)
# Friction/normal rows may be violated by about OSQP's tolerance (N).
FORCE_TOL = 1e-2


@pytest.fixture(scope="module")
def config():
    return MpcConfig()


@pytest.fixture(scope="module")
def problem(config):
    return MpcProblem(config)


def _standing(config, feet=FEET, normal=(0.0, 0.0, 1.0)):
    N = config.horizon
    x0 = np.zeros(NX)
    x0[5] = HEIGHT
    x_ref = np.tile(x0, (N, 1))
    r = np.tile(feet - x0[3:6], (N, 1, 1))
    normals = np.tile(np.asarray(normal, float), (N, 4, 1))
    return x0, x_ref, r, normals


def test_standing_state_supports_the_weight(problem, config):
    N = config.horizon
    x0, x_ref, r, normals = _standing(config)
    plan, result = problem.solve(x0, x_ref, r, np.ones((N, 4)), normals)
    assert plan is not None and result.is_success()
    assert plan.shape == (N, NU)
    f = plan[0].reshape(4, 3)
    weight = config.mass * GRAVITY
    total = f.sum(axis=0)
    assert total[2] == pytest.approx(weight, rel=0.01)
    np.testing.assert_allclose(total[:2], 0.0, atol=0.01 * weight)
    moment = np.cross(r[0], f).sum(axis=0)
    np.testing.assert_allclose(moment, 0.0, atol=0.01)
    # Symmetric stance: each foot carries a quarter.
    np.testing.assert_allclose(f[:, 2], weight / 4, rtol=0.02)
    # The whole plan holds the weight (no taper at the horizon's end).
    np.testing.assert_allclose(plan.reshape(N, 4, 3)[:, :, 2].sum(axis=1),
                               weight, rtol=0.01)
    # The predicted states stay at the reference.
    np.testing.assert_allclose(last_prediction(problem), x_ref, atol=1e-3)


def _check_forces(plan, contact, normals, mu, f_max):
    N = contact.shape[0]
    forces = plan.reshape(N, 4, 3)
    for k in range(N):
        for i in range(4):
            f = forces[k, i]
            if contact[k, i] == 0:
                np.testing.assert_allclose(f, 0.0, atol=FORCE_TOL,
                                           err_msg=f"swing foot {i} step {k}")
                continue
            t1, t2, n = contact_frame(normals[k, i])
            fn = f @ n
            assert fn >= -FORCE_TOL
            assert fn <= f_max + FORCE_TOL
            assert abs(f @ t1) <= mu * fn + FORCE_TOL, (k, i, f)
            assert abs(f @ t2) <= mu * fn + FORCE_TOL, (k, i, f)
    return forces


def test_trot_with_velocity_error_respects_pyramids(problem, config):
    x0, _, r, normals = _standing(config)
    ref = BodyReference(np.zeros(12))
    ref.z, ref.vx, ref.vy = HEIGHT, 0.6, -0.4
    x_ref = reference_trajectory(ref[:], x0, config.horizon, config.period)
    plan, _ = problem.solve(x0, x_ref, r, TROT, normals)
    assert plan is not None
    forces = _check_forces(plan, TROT, normals, config.mu, config.f_max)
    # The horizontal forces are non-trivial and push towards the command.
    horizontal = forces[0].sum(axis=0)[:2]
    assert horizontal[0] > 5.0 and horizontal[1] < -3.0
    # Some stance foot is at (or near) its friction limit.
    fn = forces[..., 2]
    ratio = np.linalg.norm(forces[..., :2], axis=2)[fn > 1] / fn[fn > 1]
    assert ratio.max() > 0.3


def test_tilted_normals_on_a_sphere(config):
    """Feet on a ball of radius 1 centred below the trunk; the pyramid is
    about each foot's own normal."""
    centre = np.array([0.0, 0.0, -1.0])
    feet = FEET.copy()
    feet[:, 2] = centre[2] + np.sqrt(1.02**2 - np.sum(feet[:, :2]**2, axis=1))
    N = config.horizon
    cfg = dc.replace(config, mu=0.3)
    problem = MpcProblem(cfg)
    x0 = np.zeros(NX)
    x0[5] = feet[:, 2].mean() + HEIGHT
    ref = BodyReference(np.zeros(12))
    ref.z, ref.vx, ref.vy = x0[5], -0.5, 0.5
    x_ref = reference_trajectory(ref[:], x0, N, cfg.period)
    r = np.tile(feet - x0[3:6], (N, 1, 1))
    n = (feet - centre) / np.linalg.norm(feet - centre, axis=1,
                                         keepdims=True)
    normals = np.tile(n, (N, 1, 1))
    assert np.all(n[:, 2] < 0.99)  # really tilted
    for contact in (np.ones((N, 4)), TROT):
        plan, _ = problem.solve(x0, x_ref, r, contact, normals)
        assert plan is not None
        forces = _check_forces(plan, contact, normals, cfg.mu, cfg.f_max)
        assert np.abs(forces[0, :, :2]).max() > 1.0
        rows = np.array([friction_pyramid_rows(normals[0, i], cfg.mu)
                         @ forces[0, i] for i in range(4)])
        assert rows.min() >= -FORCE_TOL


def test_f_max_bounds_the_normal_force(config):
    cfg = dc.replace(config, f_max=30.0)
    problem = MpcProblem(cfg)
    x0, x_ref, r, normals = _standing(cfg)
    plan, _ = problem.solve(x0, x_ref, r, TROT, normals)
    assert plan is not None
    forces = _check_forces(plan, TROT, normals, cfg.mu, cfg.f_max)
    assert forces[..., 2].max() <= 30.0 + FORCE_TOL


def test_contact_frame_is_orthonormal():
    rng = np.random.default_rng(5)
    for n in list(rng.normal(size=(20, 3))) + [np.array([1.0, 0, 0]),
                                                np.array([0, 0, 1.0])]:
        F = contact_frame(n)
        np.testing.assert_allclose(F @ F.T, np.eye(3), atol=1e-12)
        np.testing.assert_allclose(F[2], n / np.linalg.norm(n), atol=1e-12)
        assert np.linalg.det(F) == pytest.approx(1.0)


def test_friction_pyramid_rows():
    rows = friction_pyramid_rows(np.array([0.0, 0.0, 2.0]), 0.5)
    assert np.all(rows @ np.array([0.4, -0.4, 1.0]) >= 0)
    assert np.any(rows @ np.array([0.6, 0.0, 1.0]) < 0)
    assert np.any(rows @ np.array([0.0, 0.6, 1.0]) < 0)
    assert np.any(rows @ np.array([0.0, 0.0, -1.0]) < 0)


def test_condensed_prediction_matches_rollout(config):
    rng = np.random.default_rng(42)
    N = config.horizon
    model = SrbModel(config.mass, config.inertia, config.period)
    yaw = 0.7
    lever_arms = FEET[None] + rng.normal(scale=0.05, size=(N, 4, 3))
    lever_arms[..., 2] -= HEIGHT
    A_d, _, c_d = model.discrete(yaw, lever_arms[0])
    B_list = [model.discrete(yaw, lever_arms[k])[1] for k in range(N)]
    Aqp, Bqp, Cqp = condense(A_d, B_list, c_d)
    assert Aqp.shape == (NX * N, NX) and Bqp.shape == (NX * N, NU * N)
    for _ in range(5):
        x0 = rng.normal(size=NX)
        U = rng.normal(scale=20.0, size=(N, NU))
        x = x0.copy()
        rollout = []
        for k in range(N):
            x = A_d @ x + B_list[k] @ U[k] + c_d
            rollout.append(x)
        predicted = Aqp @ x0 + Bqp @ U.ravel() + Cqp
        np.testing.assert_allclose(predicted, np.ravel(rollout), rtol=1e-10,
                                   atol=1e-10)


def test_discretization_matches_integration(config):
    """A_d x + B_d u + c_d equals RK4 integration of the continuous model
    x_dot = A_c x + B_c u + g over one period (zero-order hold on u)."""
    rng = np.random.default_rng(8)
    model = SrbModel(config.mass, config.inertia, config.period)
    yaw = -0.4
    r = FEET - [0.0, 0.0, HEIGHT]
    A, B = model.continuous(yaw, r)
    A_d, B_d, c_d = model.discrete(yaw, r)
    gravity = np.zeros(NX)
    gravity[11] = -GRAVITY
    x0 = rng.normal(size=NX)
    u = rng.normal(scale=20.0, size=NU)

    def f(x):
        return A @ x + B @ u + gravity

    x, steps = x0.copy(), 200
    h = config.period / steps
    for _ in range(steps):
        k1 = f(x)
        k2 = f(x + h / 2 * k1)
        k3 = f(x + h / 2 * k2)
        k4 = f(x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    np.testing.assert_allclose(A_d @ x0 + B_d @ u + c_d, x, atol=1e-10)


def test_continuous_model_is_the_srb_dynamics(config):
    model = SrbModel(config.mass, config.inertia, config.period)
    yaw = 0.3
    r = FEET - [0.01, -0.02, HEIGHT]
    A, B = model.continuous(yaw, r)
    f = np.random.default_rng(2).normal(scale=10.0, size=(4, 3))
    xdot = B @ f.ravel()
    c, s = np.cos(yaw), np.sin(yaw)
    Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    I_W = Rz @ np.diag(config.inertia) @ Rz.T
    np.testing.assert_allclose(
        xdot[6:9], np.linalg.solve(I_W, np.cross(r, f).sum(axis=0)))
    np.testing.assert_allclose(xdot[9:12], f.sum(axis=0) / config.mass)
    x = np.arange(NX, dtype=float)
    np.testing.assert_allclose((A @ x)[3:6], x[9:12])
    np.testing.assert_allclose((A @ x)[0:3], Rz.T @ x[6:9])


def test_loaded_feet_over_horizon():
    p = np.arange(12, dtype=float).reshape(4, 3)
    footholds = -p
    contact = np.array([[1, 0, 1, 1], [0, 0, 1, 1], [1, 1, 1, 0]], float)
    feet = loaded_feet_over_horizon(p, footholds, contact)
    np.testing.assert_array_equal(feet[:, 0], [p[0], -p[0], -p[0]])
    np.testing.assert_array_equal(feet[:, 1], [-p[1]] * 3)
    np.testing.assert_array_equal(feet[:, 2], [p[2]] * 3)
    np.testing.assert_array_equal(feet[:, 3], [p[3], p[3], -p[3]])


def _standing_robot_state(z=None, v_noise=0.0, seed=0):
    q = np.zeros(19)
    q[0] = 1.0
    q[7:] = np.tile(robot.STAND_JOINT_ANGLES, 4)
    p_BF = robot.feet_in_trunk(q[7:])
    q[6] = -p_BF[:, 2].mean() + robot.FOOT_RADIUS if z is None else z
    v = np.random.default_rng(seed).normal(scale=v_noise, size=18)
    return np.concatenate([q, v])


def _make_convex_mpc(config, ball_radius):
    """ConvexMpc with or without a ball."""
    return ConvexMpc(config, ball_radius=ball_radius)


@pytest.mark.parametrize("has_ball", [False, True])
def test_convex_mpc_system(config, has_ball):
    N = config.horizon
    system = _make_convex_mpc(config, 1.0 if has_ball else None)
    context = system.CreateDefaultContext()
    x = _standing_robot_state(v_noise=0.02)
    state = RobotState.from_vector(x)
    ref = BodyReference(np.zeros(12))
    ref.x, ref.y, ref.z = state.p_WB
    ref.vx = 0.3
    table = TROT
    system.GetInputPort("robot_state").FixValue(context, x)
    system.GetInputPort("body_reference").FixValue(context, ref[:])
    system.GetInputPort("contact_table").FixValue(context, table.ravel())
    system.GetInputPort("footholds").FixValue(context, state.p_WF.ravel())
    system.GetInputPort("force_reference").FixValue(context, np.zeros(3))
    if has_ball:
        ball = np.zeros(13)
        ball[0] = 1.0
        ball[4:7] = [0.0, 0.0, state.p_WF[:, 2].mean() - 1.02]
        system.GetInputPort("ball_state").FixValue(context, ball)
    updated = system.EvalUniquePeriodicDiscreteUpdate(context)
    context.SetDiscreteState(updated)
    forces = system.GetOutputPort("forces").Eval(context)
    plan = system.GetOutputPort("force_plan").Eval(context)
    diag = MpcDiagnostics(system.GetOutputPort("diagnostics").Eval(context))
    assert forces.shape == (12,) and plan.shape == (12 * N,)
    assert np.all(np.isfinite(forces)) and np.all(np.isfinite(plan))
    np.testing.assert_array_equal(forces, plan[:12])
    assert diag.success == 1.0 and diag.solves == 1 and diag.failures == 0
    f = forces.reshape(4, 3)
    # Swing feet (FL, HR at step 0) carry nothing; stance feet the weight.
    np.testing.assert_allclose(f[[1, 2]], 0.0, atol=FORCE_TOL)
    assert f[:, 2].sum() == pytest.approx(config.mass * GRAVITY, rel=0.05)
    assert f[0, 2] > 0 and f[3, 2] > 0
    # The forward command asks for a forward push.
    assert f[:, 0].sum() > 5.0
    if has_ball:
        normals = state.p_WF - ball[4:7]
    else:
        normals = np.tile([0.0, 0.0, 1.0], (4, 1))
    _check_forces(forces, table[:1], normals[None], config.mu, config.f_max)


def test_ball_torque_map_is_the_cross_product():
    rng = np.random.default_rng(3)
    N = 4
    r_b = rng.normal(size=(N, 4, 3))
    u = rng.normal(size=(N, 4, 3))
    tau = (ball_torque_map(r_b) @ u.ravel()).reshape(N, 2)
    np.testing.assert_allclose(tau, np.cross(r_b, -u).sum(axis=1)[:, :2],
                               atol=1e-12)


def _rmpc_on_a_sphere(config, tau_ref, f_ref=(0.0, 0.0, 0.0),
                      horizontal_force_weight=True, use_force_reference=True):
    """First-step ball torque (xy) and total force of the R-MPC's plan for
    a robot standing on a 1 m ball with the diagonal pair FR, HL in stance
    over the whole horizon, driven through the system's ports."""
    N = config.horizon
    # The paper's ball: 2 kg, 1 m, solid: rho = m R + I / R = 2.8 kg m.
    system = ConvexMpc(config, ball_radius=1.0, ball_rolling_inertia=2.8,
                       use_force_reference=use_force_reference,
                       horizontal_force_weight=horizontal_force_weight,
                       track_ball_torque=True)
    context = system.CreateDefaultContext()
    x = _standing_robot_state()
    state = RobotState.from_vector(x)
    ball = np.zeros(13)
    ball[0] = 1.0
    ball[4:7] = [0.0, 0.0, state.p_WF[:, 2].mean() - 1.02]
    ref = BodyReference(np.zeros(12))
    ref.x, ref.y, ref.z = state.p_WB
    for name, value in (("robot_state", x), ("body_reference", ref[:]),
                        ("contact_table",
                         np.tile([1.0, 0.0, 0.0, 1.0], N)),
                        ("footholds", state.p_WF.ravel()),
                        ("force_reference", np.asarray(f_ref, float)),
                        ("ball_torque_reference", np.asarray(tau_ref, float)),
                        ("ball_state", ball)):
        system.GetInputPort(name).FixValue(context, value)
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    f = system.GetOutputPort("forces").Eval(context).reshape(4, 3)
    r_b = state.p_WF - (ball[4:7] - [0.0, 0.0, 1.0])
    return np.cross(r_b, -f).sum(axis=0)[:2], f.sum(axis=0)


@pytest.mark.parametrize("axis", [0, 1])
def test_rmpc_follows_the_ball_torque_reference(config, axis):
    config = dc.replace(config, mu=0.9)
    base, _ = _rmpc_on_a_sphere(config, [0.0, 0.0, 0.0])
    change = np.zeros(3)
    change[axis] = 2.0
    moved, _ = _rmpc_on_a_sphere(config, change)
    assert moved[axis] - base[axis] >= 0.5 * change[axis]
    # Without the torque term the plan does not listen.
    off = dc.replace(config, torque_weight=0.0)
    np.testing.assert_allclose(_rmpc_on_a_sphere(off, change)[0],
                               _rmpc_on_a_sphere(off, [0.0, 0.0, 0.0])[0],
                               atol=1e-3)


def test_rmpc_follows_the_force_reference(config):
    config = dc.replace(config, mu=0.9, horizontal_force_weight=1e-3,
                        torque_weight=0.0)
    _, base = _rmpc_on_a_sphere(config, [0.0, 0.0, 0.0])
    _, pushed = _rmpc_on_a_sphere(config, [0.0, 0.0, 0.0],
                                  f_ref=[4.0, -2.0, 0.0])
    moved = pushed[:2] - base[:2]
    assert moved @ np.array([4.0, -2.0]) > 0.5 * 20.0
    # With R = alpha I alone (MIT's 4e-5) the reference still pulls, far
    # less.
    _, alone = _rmpc_on_a_sphere(config, [0.0, 0.0, 0.0],
                                 f_ref=[4.0, -2.0, 0.0],
                                 horizontal_force_weight=False)
    _, alone_base = _rmpc_on_a_sphere(config, [0.0, 0.0, 0.0],
                                      horizontal_force_weight=False)
    pull = (alone[:2] - alone_base[:2]) @ np.array([4.0, -2.0])
    assert 0.0 < pull < moved @ np.array([4.0, -2.0])


def test_the_horizontal_weight_alone_pulls_horizontal_forces_to_zero(config):
    # Without the force reference, the extra weight is about zero: a plan
    # asked for a ball torque (which takes horizontal forces) plans
    # smaller horizontal forces with it than without.
    config = dc.replace(config, mu=0.9, horizontal_force_weight=3e-2)
    torque = [0.0, 3.0, 0.0]
    _, weighted = _rmpc_on_a_sphere(config, torque,
                                    use_force_reference=False)
    _, free = _rmpc_on_a_sphere(config, torque, use_force_reference=False,
                                horizontal_force_weight=False)
    assert np.linalg.norm(weighted[:2]) < np.linalg.norm(free[:2])


# --------------------------------------------------------------------------
# The vectorized constructions against plain per-step, per-foot formulas.

def _plain_continuous(config, yaw, r):
    """A_c, B_c written out foot by foot: w_dot = I_W^-1 (r_i x f_i),
    v_dot = f_i / m, rpy_dot = Rz^T w (yaw frozen), p_dot = v."""
    c, s = np.cos(yaw), np.sin(yaw)
    Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    I_W_inv = np.linalg.inv(Rz @ np.diag(config.inertia) @ Rz.T)
    A = np.zeros((NX, NX))
    A[0:3, 6:9] = Rz.T
    A[3:6, 9:12] = np.eye(3)
    B = np.zeros((NX, NU))
    for i in range(4):
        for j in range(3):
            e = np.eye(3)[j]
            B[6:9, 3 * i + j] = I_W_inv @ np.cross(r[i], e)
            B[9:12, 3 * i + j] = e / config.mass
    return A, B


def _plain_zero_order_hold(A, B, g, dt, terms=12):
    """exp([[A, B, g], [0, 0, 0]] dt) by its series (exact here: the
    augmented matrix is nilpotent), split into A_d, B_d, c_d."""
    n, m = B.shape
    M = np.zeros((n + m + 1, n + m + 1))
    M[:n, :n], M[:n, n:n + m], M[:n, -1] = A * dt, B * dt, g * dt
    E, term = np.eye(n + m + 1), np.eye(n + m + 1)
    for k in range(1, terms):
        term = term @ M / k
        E = E + term
    return E[:n, :n], E[:n, n:n + m], E[:n, -1]


def test_discrete_horizon_is_the_per_foot_zero_order_hold(config):
    rng = np.random.default_rng(11)
    N = config.horizon
    model = SrbModel(config.mass, config.inertia, config.period)
    gravity = np.zeros(NX)
    gravity[11] = -GRAVITY
    for yaw in (0.0, 2.4, -1.1):
        lever_arms = rng.normal(scale=0.2, size=(N, 4, 3))
        A_d, B_d, c_d = model.discrete_horizon(yaw, lever_arms)
        assert B_d.shape == (N, NX, NU)
        for k in range(N):
            A, B = _plain_continuous(config, yaw, lever_arms[k])
            A_ref, B_ref, c_ref = _plain_zero_order_hold(A, B, gravity,
                                                         config.period)
            np.testing.assert_allclose(A_d, A_ref, rtol=0, atol=1e-14)
            np.testing.assert_allclose(B_d[k], B_ref, rtol=1e-12,
                                       atol=1e-15)
            np.testing.assert_allclose(c_d, c_ref, rtol=0, atol=1e-15)
        # continuous() is the same model.
        A, B = model.continuous(yaw, lever_arms[0])
        A_ref, B_ref = _plain_continuous(config, yaw, lever_arms[0])
        np.testing.assert_allclose(A, A_ref, atol=1e-15)
        np.testing.assert_allclose(B, B_ref, rtol=1e-12, atol=1e-15)


def test_prediction_is_condense_of_the_discrete_horizon(config):
    """SrbModel.prediction (powers of A_d in closed form) against condense
    (powers by repeated products) and a block-by-block construction."""
    rng = np.random.default_rng(12)
    N = config.horizon
    model = SrbModel(config.mass, config.inertia, config.period)
    yaw = 0.9
    lever_arms = rng.normal(scale=0.2, size=(N, 4, 3))
    Aqp, Bqp, Cqp = model.prediction(yaw, lever_arms)
    A_d, B_d, c_d = model.discrete_horizon(yaw, lever_arms)
    for fast, slow in zip((Aqp, Bqp, Cqp), condense(A_d, B_d, c_d)):
        np.testing.assert_allclose(fast, slow, rtol=1e-12, atol=1e-15)
    for k in range(N):
        for j in range(N):
            block = Bqp[NX * k:NX * (k + 1), NU * j:NU * (j + 1)]
            expected = (np.linalg.matrix_power(A_d, k - j) @ B_d[j]
                        if j <= k else np.zeros((NX, NU)))
            np.testing.assert_allclose(block, expected, rtol=1e-12,
                                       atol=1e-15, err_msg=f"{k}, {j}")
        np.testing.assert_allclose(
            Aqp[NX * k:NX * (k + 1)], np.linalg.matrix_power(A_d, k + 1),
            atol=1e-14)


def test_ball_torque_map_blocks_are_the_per_foot_cross_product():
    rng = np.random.default_rng(13)
    N = 3
    r_b = rng.normal(size=(N, 4, 3))
    T = np.zeros((2 * N, NU * N))
    for k in range(N):
        for i in range(4):
            for j in range(3):
                # Column of u_ij: the xy of r_b x (-e_j).
                T[2 * k:2 * k + 2, NU * k + 3 * i + j] = np.cross(
                    r_b[k, i], -np.eye(3)[j])[:2]
    np.testing.assert_array_equal(ball_torque_map(r_b), T)


def test_force_reference_plan_shares_among_stance_feet(problem, config):
    contact = TROT.copy()
    contact[3] = 0.0                      # a flight step
    contact[7] = [1.0, 1.0, 1.0, 0.0]
    contact[8] = [0.0, 0.0, 1.0, 0.0]     # one foot carries it all
    f_ref = np.array([3.0, -2.0, 99.0])   # its z is ignored
    u_ref = problem.force_reference_plan(contact, f_ref).reshape(-1, 4, 3)
    for k in range(config.horizon):
        stance = np.flatnonzero(contact[k])
        for i in range(4):
            expected = (np.array([3.0, -2.0, config.mass * GRAVITY])
                        / len(stance) if i in stance else np.zeros(3))
            np.testing.assert_array_equal(u_ref[k, i], expected)
    baseline = problem.force_reference_plan(contact).reshape(-1, 4, 3)
    np.testing.assert_array_equal(baseline[..., :2], 0.0)


def test_reference_trajectory_per_step():
    from oracles.robot import rpy_to_rotation
    ref = BodyReference(np.zeros(12))
    ref.x, ref.y, ref.z = 0.3, -0.2, 0.31
    ref.roll, ref.pitch, ref.yaw = 0.05, -0.1, 3.0
    ref.vx, ref.vy, ref.vz, ref.wx, ref.wy, ref.wz = 0.4, 0.1, 0.0, 0.0, \
        0.02, 0.7
    p_BCm = np.array([-0.007, 0.001, -0.009])
    x0 = np.zeros(NX)
    x0[2] = -3.0             # the reference yaw is unwrapped near it
    N, dt = 6, 0.026
    x_ref = reference_trajectory(ref[:], x0, N, dt, p_BCm)
    for k in range(N):
        tau = (k + 1) * dt
        yaw = 3.0 - 2 * np.pi + ref.wz * tau
        offset = rpy_to_rotation([ref.roll, ref.pitch, yaw]) @ p_BCm
        expected = [ref.roll, ref.pitch, yaw,
                    ref.x + ref.vx * tau + offset[0],
                    ref.y + ref.vy * tau + offset[1], ref.z + offset[2],
                    ref.wx, ref.wy, ref.wz, ref.vx, ref.vy, ref.vz]
        np.testing.assert_allclose(x_ref[k], expected, rtol=1e-14,
                                   atol=1e-15)


def test_pattern_program_places_each_stance_foot_pyramid(config):
    from drake_ballbot.control.mpc.mpc_program import _PatternProgram
    rng = np.random.default_rng(14)
    contact = TROT.copy()
    contact[2] = [1.0, 1.0, 0.0, 1.0]
    qp = _PatternProgram(contact, config.mu)
    normals = rng.normal(size=(config.horizon, 4, 3))
    normals[4, 0] = [2.0, 0.0, 0.0]       # along x: the tangent is from y
    set_constraints(qp, normals, config.f_max)
    stance = [(k, i) for k in range(config.horizon) for i in range(4)
              if contact[k, i]]
    np.testing.assert_array_equal(
        qp.index, [NU * k + 3 * i + j for k, i in stance for j in range(3)])
    A = np.zeros((5 * len(stance), 3 * len(stance)))
    for m, (k, i) in enumerate(stance):
        A[5 * m:5 * m + 5, 3 * m:3 * m + 3] = friction_pyramid_rows(
            normals[k, i], config.mu)
    np.testing.assert_array_equal(qp.A, A)
    np.testing.assert_array_equal(qp.ub[4::5], config.f_max)
    np.testing.assert_array_equal(qp.constraint.evaluator().GetDenseA(), A)


def test_contact_frames_of_mixed_normals_are_each_normals_frame():
    from drake_ballbot.control.mpc.mpc import contact_frames
    normals = np.array([[0.0, 0.0, 1.0], [3.0, 0.0, 0.0], [0.2, -0.1, 1.0],
                        [-1.0, 1e-9, 0.0], [0.0, 0.5, 0.5]])
    frames = contact_frames(normals)
    for normal, frame in zip(normals, frames):
        n = normal / np.linalg.norm(normal)
        t1 = np.array([1.0, 0.0, 0.0]) - n[0] * n
        if np.linalg.norm(t1) < 1e-6:
            t1 = np.array([0.0, 1.0, 0.0]) - n[1] * n
        t1 /= np.linalg.norm(t1)
        np.testing.assert_allclose(frame, [t1, np.cross(n, t1), n],
                                   atol=1e-15)
