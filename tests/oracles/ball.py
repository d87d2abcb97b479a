"""The ball's models in numpy: the rolling ball's coupling to the stance
feet (control/ball_model.py's docstring; the WBIC's kernels compute it,
wbic_task_kernels.ball_coupling), the inflated ball's cap and Drake's
series combination of two geometries' point contact, the FEM ball's
inertia."""

import dataclasses as dc

import numpy as np

from drake_ballbot.core.rotations import cross_rows, skew
from drake_ballbot.world.balls.deformable import element_inertia

from oracles.robot import skews

# Singular values of J_b below this (relative) are treated as zero: one foot
# cannot turn the ball about the line through itself and p_G.
PINV_RCOND = 1e-6


def ball_generalized_mass(ball):
    """A_b (3x3) of a sphere rolling without slip."""
    r = skew(np.array([0.0, 0.0, ball.radius]))
    return ball.inertia * np.eye(3) + ball.mass * r.T @ r


def ground_contact_point(p_WC, radius):
    return np.array([p_WC[0], p_WC[1], p_WC[2] - radius])


def surface_jacobian(p_WF, p_WG):
    """J_b: stacked -[p_F - p_G]x (3 n x 3), so that v_F = J_b w_b."""
    return -skews(np.asarray(p_WF, float).reshape(-1, 3) - p_WG).reshape(
        -1, 3)


def surface_bias_acceleration(p_WF, v_WF, v_WC, w_WC):
    """Jdot_b w_b for each foot: w_b x (v_F - v_G), v_G = v_C, stacked."""
    return cross_rows(w_WC, np.asarray(v_WF, float).reshape(-1, 3)
                      - v_WC).ravel()


@dc.dataclass
class BallCoupling:
    """Everything the WBIC needs about the ball for one set of stance feet.

    Attributes:
        J_b: 3n x 3 surface Jacobian.
        J_b_pinv: its pseudo-inverse (3 x 3n).
        P: projector onto null(J_b^T), the complement of range(J_b): forces
            in it do not accelerate the ball, and foot accelerations in it
            are forbidden by the rolling contact.
        N: an orthonormal basis of null(J_b^T) (3n x (3n - rank)), P = N N^T.
        K: (J_b^T)^+ A_b J_b^+ (3n x 3n): foot accelerations -> the force
            the ball pushes back with, f_par = -K a_F.
        bias: Jdot_b w_b (3n).
        A_b: the ball's generalized mass (3x3).
    """
    J_b: np.ndarray
    J_b_pinv: np.ndarray
    P: np.ndarray
    N: np.ndarray
    K: np.ndarray
    bias: np.ndarray
    A_b: np.ndarray

    def ball_acceleration(self, f_on_robot):
        """alpha (3): how the feet's forces turn the ball (the forces on
        the robot are f_on_robot, so -f_on_robot on the ball):
        A_b alpha = -J_b^T f_on_robot."""
        return np.linalg.solve(self.A_b, -self.J_b.T @ f_on_robot)

    @classmethod
    def compute(cls, ball, p_WC, v_WC, w_WC, p_WF, v_WF):
        """The coupling for stance feet at p_WF, v_WF (n x 3)."""
        p_WG = ground_contact_point(p_WC, ball.radius)
        J_b = surface_jacobian(p_WF, p_WG)
        # One SVD of the small J_b gives its pseudo-inverse and the basis of
        # null(J_b^T).
        U, sigma, Vt = np.linalg.svd(J_b, full_matrices=True)
        rank = int(np.sum(sigma > PINV_RCOND * sigma[0])) if sigma.size else 0
        J_b_pinv = (Vt[:rank].T / sigma[:rank]) @ U[:, :rank].T
        N = U[:, rank:]
        A_b = ball_generalized_mass(ball)
        P = N @ N.T
        K = J_b_pinv.T @ A_b @ J_b_pinv
        bias = surface_bias_acceleration(p_WF, v_WF, v_WC, w_WC)
        return cls(J_b=J_b, J_b_pinv=J_b_pinv, P=P, N=N, K=K, bias=bias,
                   A_b=A_b)


def equivalent_generalized_mass(A_r, J_r, coupling):
    """A~ = A_r + J_r^T K J_r (the paper's equivalent generalized mass)."""
    return A_r + J_r.T @ coupling.K @ J_r


def cap_height(patch, radius):
    """delta = a^2 / (2 R) (m): how far the centre drops for the patch a."""
    return patch * patch / (2.0 * radius)


def series_stiffness(k1, k2):
    """Drake's combined point-contact stiffness of two geometries."""
    return k1 * k2 / (k1 + k2)


def series_dissipation(k1, d1, k2, d2):
    """Drake's combined Hunt-Crossley dissipation of two geometries."""
    return (k2 * d1 + k1 * d2) / (k1 + k2)


def rotational_inertia(fem):
    """I about the centre of mass (3x3, kg m^2) as Drake's FEM dynamics
    see a rigid rotation of the ball, for the rigid-ball consumers (the
    controller's I_b): Drake's one-point quadrature puts each element's
    mass at its centroid (its mass matrix, VolumetricElement::
    PrecomputeMassMatrix, and its CalcEffectiveAngularVelocity), so I
    is that of point masses rho V_e at the tetrahedra's centroids:
    0.915 (129 vertices) or 0.713 (25) times a solid sphere's
    2/5 m R^2 about x and y, 0.914 or 0.708 about z (Drake's refinement
    is not symmetric in z); 0.978 at 833."""
    return element_inertia(fem.reference_positions, fem.tetrahedra,
                           fem.element_masses)
