"""The ball as the controller sees it: a sphere rolling without slip.

The ball's generalized velocity is its angular velocity w_b (3, in W); its
centre moves with v_c = w_b x (R z) and a surface point P with
v_P = w_b x (p_P - p_G), p_G the ground contact point.  Stacking that for the
stance feet gives J_b (3 n_c x 3), and the rolling ball's kinetic energy
gives its generalized mass

    A_b = I_b I + m_b [R z]x^T [R z]x.

The paper's equivalent generalized mass of the robot standing on the ball is

    A~ = A_r + J_r^T (J_b^T)^+ A_b J_b^+ J_r,

with J_r the robot's stance-foot Jacobian.  Forces whose torque about p_G
vanishes (J_b^T f = 0) are carried by the ground through the ball; the rest
is what accelerates the ball.  The WBIC's kernels compute J_b, A_b and A~
(wbic_task_kernels.ball_coupling, wbic_priority_kernels.task_mass); the
same in numpy, by these definitions, is tests/oracles/ball.py.
"""

import dataclasses as dc

import numpy as np

from drake_ballbot.core.rotations import cross_rows


@dc.dataclass
class BallParameters:
    """The ball the controller plans with.

    radius is the rolling radius r_g, the centre's height above the ground
    point p_G (rolling, A_b, rho); surface_radius r_f the sphere about the
    centre that the stance feet sink to, less FOOT_RADIUS (the estimator's
    stance feet, the Raibert foothold's surface point); unloaded_radius R,
    where a swing foot first touches the ball (footholds landed) and what
    the trunk's stance height is measured from (the support's height, the
    centre of mass's), so that the knees, far above a foot's dimple, keep
    the clearance they have on a rigid ball.  All three are R on a rigid
    ball; on the loaded inflated ball r_g = R - delta_g and
    r_f = R - delta_f (simulation.ball_parameters).  centre_height, when
    given, is the height the support's height is taken from instead of
    the measured centre's (the loaded ball's r_g: the trunk holds its
    height while the ball bounces on the ground under it).  foothold_scale
    pulls the footholds toward the ball's axis (xy): on the loaded ball
    (r_f + r_foot) / (R + r_foot), so that a foot sunk to r_f meets the
    wall at the angle from the vertical, and so within the friction cone,
    that it has on the rigid ball."""
    radius: float
    mass: float
    inertia: float  # I_b about the centre (isotropic), kg m^2
    surface_radius: float = None  # None: radius
    unloaded_radius: float = None  # None: radius
    centre_height: float = None    # None: the measured centre's
    foothold_scale: float = 1.0

    def __post_init__(self):
        if self.surface_radius is None:
            self.surface_radius = self.radius
        if self.unloaded_radius is None:
            self.unloaded_radius = self.radius


def drop_onto_sphere(points, centres, radius):
    """Points (n x 3) moved vertically onto the upper half of the sphere(s)
    of `radius` about `centres` (3, or n x 3), as a foot is put down under
    its hip; points beyond a sphere's horizontal extent go to the nearest
    point of its equator."""
    points = np.array(points, dtype=float, copy=True)
    centres = np.asarray(centres, dtype=float)
    d_xy = points[:, :2] - centres[..., :2]
    d_sq = np.einsum("ij,ij->i", d_xy, d_xy)
    r_sq = radius * radius
    points[:, 2] = centres[..., 2] + np.sqrt(np.maximum(r_sq - d_sq, 0.0))
    outside = d_sq >= r_sq
    if outside.any():
        c_xy = np.broadcast_to(centres[..., :2], d_xy.shape)[outside]
        points[outside, :2] = c_xy + d_xy[outside] * (
            radius / np.sqrt(d_sq[outside]))[:, None]
    return points


def surface_velocity(points, p_WC, w_WC, radius):
    """Velocity of the points (... x 3) on the surface of a ball rolling
    without slip: w_b x (p - p_G), p_G the ground point under the centre
    p_WC (one centre, or one per point)."""
    p_WG = np.asarray(p_WC, dtype=float) - np.array([0.0, 0.0, radius])
    return cross_rows(w_WC, np.asarray(points, dtype=float) - p_WG)


