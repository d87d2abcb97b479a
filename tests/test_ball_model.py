"""The rolling-ball model (control/ball_model.py): the equivalent generalized
mass A~ is symmetric PSD (A~ - A_r too), reduces to A_r for a massless ball,
and one foot on the apex feels the ball's rolling inertia horizontally and
nothing vertically."""

import numpy as np
import pytest

from drake_ballbot.control import ball_model as bm
from drake_ballbot.scenario import scenario_from_data
from drake_ballbot.world import stance as stance_module
from drake_ballbot.world.balls import kinds

from oracles import ball as oracle_ball
from oracles.robot import RobotModel


def _is_psd(A, tol):
    return np.linalg.eigvalsh(0.5 * (A + A.T)).min() >= -tol


def _coupling(ball, p_WC, p_WF, v_WF=None, v_WC=None, w_WC=None):
    n = len(p_WF)
    return oracle_ball.BallCoupling.compute(
        ball, p_WC, np.zeros(3) if v_WC is None else v_WC,
        np.zeros(3) if w_WC is None else w_WC, p_WF,
        np.zeros((n, 3)) if v_WF is None else v_WF)


@pytest.fixture(scope="module")
def robot_on_ball():
    scenario = scenario_from_data({"ball": {}})
    X_WB, q_joints = stance_module.nominal_stance(scenario)
    model = RobotModel()
    q = np.zeros(19)
    q[0] = 1.0
    q[4:7] = X_WB.translation()
    q[7:] = q_joints
    model.update(q, np.zeros(18))
    A_r = model.mass_matrix()
    J = [model.foot_jacobian(i) for i in range(4)]
    p_WF = np.array([
        model.plant.CalcPointsPositions(model.context, frame, np.zeros(3),
                                        model.world).ravel()
        for frame in model.foot_frames])
    return scenario, A_r, J, p_WF


def _params(scenario, scale=1.0):
    ball = scenario.ball
    return bm.BallParameters(
        radius=ball.radius, mass=scale * ball.mass,
        inertia=scale * kinds.ball_rotational_inertia(ball))


def test_ball_generalized_mass():
    ball = bm.BallParameters(radius=0.5, mass=2.0, inertia=0.2)
    A_b = oracle_ball.ball_generalized_mass(ball)
    # Rolling: kinetic energy 1/2 (I |w|^2 + m |w x R z|^2).
    w = np.array([0.3, -0.7, 0.2])
    v = np.cross(w, [0, 0, 0.5])
    assert 0.5 * w @ A_b @ w == pytest.approx(
        0.5 * (0.2 * w @ w + 2.0 * v @ v))
    np.testing.assert_allclose(np.diag(A_b), [0.2 + 2.0 * 0.25,
                                              0.2 + 2.0 * 0.25, 0.2])


def test_surface_jacobian_is_rolling_velocity():
    rng = np.random.default_rng(0)
    p_WC = np.array([0.3, -0.2, 1.0])
    p_WG = oracle_ball.ground_contact_point(p_WC, 1.0)
    np.testing.assert_allclose(p_WG, [0.3, -0.2, 0.0])
    feet = p_WC + rng.normal(size=(3, 3))
    w = rng.normal(size=3)
    J_b = oracle_ball.surface_jacobian(feet, p_WG)
    np.testing.assert_allclose(J_b @ w, np.concatenate(
        [np.cross(w, p - p_WG) for p in feet]))


def test_surface_velocity_of_a_rolling_ball():
    """Rolling without slip at v_C = (0.4, -0.1): the ground point is at
    rest, the top moves at 2 v_C, the equator point ahead in x at v_C plus
    its spin about x; points may carry their own (moved) centres."""
    radius, v_C = 0.8, np.array([0.4, -0.1, 0.0])
    w = np.array([-v_C[1], v_C[0], 0.0]) / radius
    p_WC = np.array([0.3, -0.2, radius])
    points = p_WC + radius * np.array([[0, 0, -1], [0, 0, 1], [1, 0, 0]])
    v = bm.surface_velocity(points, p_WC, w, radius)
    np.testing.assert_allclose(v[0], 0.0, atol=1e-15)
    np.testing.assert_allclose(v[1], 2 * v_C, atol=1e-15)
    np.testing.assert_allclose(v[2], v_C + np.cross(w, [radius, 0, 0]),
                               atol=1e-15)
    moved = p_WC + np.array([[0.5, 0, 0], [0, 0.2, 0], [0, 0, 0]])
    np.testing.assert_allclose(
        bm.surface_velocity(points + moved - p_WC, moved, w, radius), v,
        atol=1e-15)


@pytest.mark.parametrize("stance", [[0, 1, 2, 3], [0, 3], [1, 2, 3], [2]])
def test_equivalent_mass_symmetric_psd(robot_on_ball, stance):
    scenario, A_r, J, p_WF = robot_on_ball
    ball = _params(scenario)
    p_WC = np.array([0.0, 0.0, scenario.ball.radius])
    J_r = np.vstack([J[i] for i in stance])
    coupling = _coupling(ball, p_WC, p_WF[stance])
    A_eq = oracle_ball.equivalent_generalized_mass(A_r, J_r, coupling)
    scale = np.abs(A_r).max()
    np.testing.assert_allclose(A_eq, A_eq.T, atol=1e-12 * scale)
    assert _is_psd(A_eq, 1e-10 * scale)
    added = A_eq - A_r
    assert _is_psd(added, 1e-10 * scale)
    assert np.abs(added).max() > 1e-3  # the ball really adds inertia
    # K is symmetric PSD and lives in range(J_b): P K = 0.
    np.testing.assert_allclose(coupling.K, coupling.K.T, atol=1e-12)
    np.testing.assert_allclose(coupling.P @ coupling.K, 0.0, atol=1e-10)
    np.testing.assert_allclose(coupling.P @ coupling.J_b, 0.0, atol=1e-10)
    np.testing.assert_allclose(coupling.P @ coupling.P, coupling.P,
                               atol=1e-10)


def test_massless_ball_adds_nothing(robot_on_ball):
    scenario, A_r, J, p_WF = robot_on_ball
    p_WC = np.array([0.0, 0.0, scenario.ball.radius])
    J_r = np.vstack(J)
    added = {}
    for scale in (1.0, 1e-3, 1e-6, 0.0):
        coupling = _coupling(_params(scenario, scale), p_WC, p_WF)
        added[scale] = (oracle_ball.equivalent_generalized_mass(
            A_r, J_r, coupling) - A_r)
    # A~ - A_r is linear in (m_b, I_b), so it vanishes with them ...
    np.testing.assert_allclose(added[1e-3] * 1e3, added[1.0], rtol=1e-6,
                               atol=1e-12)
    np.testing.assert_allclose(added[1e-6] * 1e6, added[1.0], rtol=1e-6,
                               atol=1e-12)
    assert np.abs(added[1.0]).max() > 1e-2
    # ... and A~ = A_r exactly for a massless ball.
    np.testing.assert_array_equal(added[0.0], 0.0)


@pytest.mark.parametrize("radius, mass, inertia", [
    (1.0, 2.0, 0.8), (0.5, 3.0, 0.5), (1.2, 1.0, 2.0 / 3.0 * 1.44)])
def test_point_foot_on_apex(radius, mass, inertia):
    """A point-mass foot (J_r = I) on the apex: pushing it horizontally rolls
    the ball, whose effective mass at the apex is (m_b + I_b/R^2)/4 (the apex
    moves at twice the centre's speed); vertically the ground holds it."""
    ball = bm.BallParameters(radius=radius, mass=mass, inertia=inertia)
    p_WC = np.array([0.2, -0.1, radius])
    p_F = p_WC + [0.0, 0.0, radius]
    coupling = _coupling(ball, p_WC, p_F[None])
    A_eq = oracle_ball.equivalent_generalized_mass(np.zeros((3, 3)), np.eye(3),
                                          coupling)
    expected = (mass + inertia / radius**2) / 4
    np.testing.assert_allclose(A_eq, np.diag([expected, expected, 0.0]),
                               atol=1e-12)
    # Vertical force is carried by the ground (P keeps the z direction).
    np.testing.assert_allclose(coupling.P, np.diag([0.0, 0.0, 1.0]),
                               atol=1e-12)


def test_bias_acceleration_of_rolling_ball():
    """Jdot_b w for a foot fixed on the rolling surface: the surface point's
    acceleration minus J_b w_dot (w constant), by finite differences."""
    radius = 1.0
    w = np.array([0.4, -0.3, 0.2])
    p_C0 = np.array([0.0, 0.0, radius])
    r0 = np.array([0.3, 0.1, 0.9])  # foot relative to the centre
    v_C = np.cross(w, [0, 0, radius])

    def point(t):
        # Rotate r0 about w by |w| t (Rodrigues), centre moving at v_C.
        angle = np.linalg.norm(w) * t
        k = w / np.linalg.norm(w)
        r = (r0 * np.cos(angle) + np.cross(k, r0) * np.sin(angle)
             + k * (k @ r0) * (1 - np.cos(angle)))
        return p_C0 + v_C * t + r

    h = 1e-4
    accel = (point(h) - 2 * point(0.0) + point(-h)) / h**2
    v_F = (point(h) - point(-h)) / (2 * h)
    bias = oracle_ball.surface_bias_acceleration(point(0.0)[None], v_F[None],
                                                 v_C, w)
    np.testing.assert_allclose(bias, accel, atol=1e-5)
