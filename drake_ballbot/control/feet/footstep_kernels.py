"""Kernels: the foothold planner's numerics (control/feet/footstep.py).

Per tick, `footholds_tick` fuses the gait's schedule, the moving-support
Raibert heuristic, the foot placement QP's displacement, the landing on the
support and the support's velocity at each foothold; per R-MPC solve,
`foot_placement_qp_data` builds the paper's foot placement QP for quadprog.
The formulas are those of footstep.py's docstring.
"""

import math

import numpy as np

from drake_ballbot.control.feet.feet_kernels import (
    feet_in_world,
    trunk_rotation,
)
from drake_ballbot.control.feet.gait_kernels import schedule
from drake_ballbot.core import jit, robot
from drake_ballbot.core.layouts import (
    BALL_POSITION,
    BALL_SPIN,
    BALL_VELOCITY,
    TRUNK_VX,
    TRUNK_VY,
    X_POSITION,
)
from drake_ballbot.core.physics import GRAVITY

# Footholds aim this far into the support so that the foot really lands.
TOUCHDOWN_DEPTH = 0.003
MIN_HEIGHT = 0.05  # m, the height the centrifugal term uses at least

_FOOT_RADIUS = robot.FOOT_RADIUS
_NOMINAL_HIPS = np.ascontiguousarray(robot.p_BF_nominal_xy, dtype=float)


@jit.kernel(jit.F8_2D, jit.F8_2D, jit.F8)
def drop_onto_sphere(points, centres, radius):
    """Points (n x 3) moved vertically onto the upper half of the spheres
    of `radius` about `centres` (n x 3, one per point), as a foot is put
    down under its hip; points beyond a sphere's horizontal extent go to
    the nearest point of its equator.  Returns a new array."""
    n = points.shape[0]
    dropped = np.empty((n, 3))
    r_sq = radius * radius
    for i in range(n):
        dx, dy = points[i, 0] - centres[i, 0], points[i, 1] - centres[i, 1]
        d_sq = dx * dx + dy * dy
        dropped[i, 0], dropped[i, 1] = points[i, 0], points[i, 1]
        dropped[i, 2] = centres[i, 2] + math.sqrt(max(r_sq - d_sq, 0.0))
        if d_sq >= r_sq:
            scale = radius / math.sqrt(d_sq)
            dropped[i, 0] = centres[i, 0] + dx * scale
            dropped[i, 1] = centres[i, 1] + dy * scale
    return dropped


@jit.kernel(jit.F8_2D, jit.F8_2D, jit.F8_1D, jit.F8)
def surface_velocity(points, centres, w_WC, radius):
    """Velocity (n x 3) of the points on the surface of a ball rolling
    without slip, w_b x (p - p_G), p_G the ground point under each point's
    ball centre (n x 3)."""
    n = points.shape[0]
    v = np.empty((n, 3))
    for i in range(n):
        rx = points[i, 0] - centres[i, 0]
        ry = points[i, 1] - centres[i, 1]
        rz = points[i, 2] - (centres[i, 2] - radius)
        v[i, 0] = w_WC[1] * rz - w_WC[2] * ry
        v[i, 1] = w_WC[2] * rx - w_WC[0] * rz
        v[i, 2] = w_WC[0] * ry - w_WC[1] * rx
    return v


@jit.kernel(jit.F8_1D, jit.F8_1D)
def ball_at_touchdown(x_ball, time_to_touchdown):
    """The ball's centre at each leg's next touch-down (4 x 3), carried
    along with its velocity."""
    centres = np.empty((4, 3))
    for i in range(4):
        for k in range(3):
            centres[i, k] = (x_ball[BALL_POSITION.start + k]
                             + time_to_touchdown[i]
                             * x_ball[BALL_VELOCITY.start + k])
    return centres


@jit.kernel(jit.F8_2D, jit.F8_1D, jit.F8_1D, jit.B1, jit.F8)
def land(footholds, x_ball, time_to_touchdown, on_ball, radius):
    """The footholds (4 x 3) put on the support, TOUCHDOWN_DEPTH into it:
    on flat ground at that height, on the ball (the sphere of `radius`
    + FOOT_RADIUS) dropped onto it where it will be at each leg's
    touch-down."""
    if not on_ball:
        landed = footholds.copy()
        landed[:, 2] = _FOOT_RADIUS - TOUCHDOWN_DEPTH
        return landed
    return drop_onto_sphere(
        footholds, ball_at_touchdown(x_ball, time_to_touchdown),
        radius + _FOOT_RADIUS - TOUCHDOWN_DEPTH)


@jit.kernel(jit.F8_1D, jit.F8_1D, jit.F8_1D, jit.F8_1D, jit.F8_1D,
            jit.F8_1D, jit.F8_1D, jit.F8_1D, jit.B1, jit.B1, jit.F8, jit.F8,
            jit.F8, jit.F8)
def heuristic_footholds(x_robot, reference, x_ball, contact, phase,
                        time_to_touchdown, stance_time, swing_time, on_ball,
                        moving_support, radius, surface_radius, velocity_gain,
                        max_offset):
    """Footholds (4 x 3) of the moving-support Raibert heuristic.

    x_robot (37), reference (12, BodyReference), x_ball (13; ignored off
    the ball); the schedule (contact, phase, time to touch-down, 4 each)
    and the gait's stance and swing durations (4 each); the ball's rolling
    radius (its centre above the ground) and the feet's surface radius
    (the sphere the feet stand on less FOOT_RADIUS, ball_model.py)."""
    R_WB = trunk_rotation(x_robot)
    yaw = math.atan2(R_WB[1, 0], R_WB[0, 0])
    p_WB = x_robot[X_POSITION]
    vx, vy = x_robot[TRUNK_VX], x_robot[TRUNK_VY]  # v_WB (xy)
    vx_ref, vy_ref, wz_ref = reference[6], reference[7], reference[11]
    support = _FOOT_RADIUS
    if on_ball:
        p_WF, _ = feet_in_world(x_robot)
        support = (p_WF[0, 2] + p_WF[1, 2] + p_WF[2, 2] + p_WF[3, 2]) / 4
    height = max(p_WB[2] - support, MIN_HEIGHT)
    # 1/2 sqrt(h / g) v x w_ref (v and w_ref: horizontal, vertical).
    centrifugal = 0.5 * math.sqrt(height / GRAVITY)
    centrifugal_x, centrifugal_y = centrifugal * (vy * wz_ref), centrifugal * (
        -(vx * wz_ref))
    # Time to the next touch-down; a leg in stance lands again after the
    # rest of its stance and a swing.
    t_td = np.empty(4)
    for i in range(4):
        t_td[i] = ((1.0 - phase[i]) * stance_time[i] + swing_time[i]
                   if contact[i] > 0 else time_to_touchdown[i])
    # Under the trunk along the reference's vertical axis z_B (straight
    # down for a level reference; reference.lean trunk tilts it,
    # ball_reference.py): height z_B,xy / z_B,z behind the trunk.
    cr, sr = math.cos(reference[3]), math.sin(reference[3])
    cp, sp = math.cos(reference[4]), math.sin(reference[4])
    cy, sy = math.cos(reference[5]), math.sin(reference[5])
    tilt = height / (cp * cr)
    under_x = p_WB[0] - tilt * (cy * sp * cr + sy * sr)
    under_y = p_WB[1] - tilt * (sy * sp * cr - cy * sr)
    # Hips at touch-down, turned by the reference yaw rate so that each
    # foot is under its hip at mid-stance.
    p_hip = np.empty((4, 3))
    for i in range(4):
        turn = yaw + wz_ref * (t_td[i] + stance_time[i] / 2)
        c, s = math.cos(turn), math.sin(turn)
        hx, hy = _NOMINAL_HIPS[i, 0], _NOMINAL_HIPS[i, 1]
        p_hip[i, 0] = under_x + t_td[i] * vx_ref + (c * hx - s * hy)
        p_hip[i, 1] = under_y + t_td[i] * vy_ref + (s * hx + c * hy)
        p_hip[i, 2] = p_WB[2]
    v_support = np.zeros((4, 3))
    if on_ball and moving_support:
        # The surface velocity at the point under each hip.
        centres = ball_at_touchdown(x_ball, t_td)
        v_support = surface_velocity(
            drop_onto_sphere(p_hip, centres, surface_radius + _FOOT_RADIUS),
            centres, x_ball[BALL_SPIN], radius)
    footholds = p_hip
    for i in range(4):
        half_stance = stance_time[i] / 2
        offset_x = ((vx - v_support[i, 0]) * half_stance
                    + velocity_gain * (vx - vx_ref) + centrifugal_x)
        offset_y = ((vy - v_support[i, 1]) * half_stance
                    + velocity_gain * (vy - vy_ref) + centrifugal_y)
        footholds[i, 0] += max(min(offset_x, max_offset), -max_offset)
        footholds[i, 1] += max(min(offset_y, max_offset), -max_offset)
    return footholds


@jit.kernel(jit.F8, jit.F8, jit.F8, jit.F8_1D, jit.F8_1D, jit.F8_1D,
            jit.F8_1D, jit.F8_1D, jit.F8_1D, jit.F8_1D, jit.F8_1D, jit.B1,
            jit.B1, jit.B1, jit.F8, jit.F8, jit.F8, jit.F8, jit.F8, jit.F8)
def footholds_tick(t, gait_start, gait_cycle, offsets, durations,
                   swing_fractions, swing_time, x_robot, reference, x_ball,
                   displacements, on_ball, surface_raibert, landing_velocity,
                   radius, surface_radius, landing_radius, foothold_scale,
                   velocity_gain, max_offset):
    """(footholds, foothold velocities) (12 each, W) at the tick t: the
    gait's schedule (gait_kernels.schedule, from the gait's arrays), the
    heuristic footholds (relative to the surface with surface_raibert) plus
    the QP's displacements (12), landed on the support, and the support's
    velocity there at touch-down (zero without landing_velocity); on the
    ball pulled toward the ball's axis by foothold_scale (xy, about the
    ball's centre at touch-down; 1 on a rigid ball) and landed on the
    sphere of landing_radius (+ FOOT_RADIUS), where a foot first touches
    the ball."""
    contact, phase, time_to_touchdown = schedule(
        t, gait_start, gait_cycle, offsets, durations, swing_fractions,
        swing_time)
    stance_time = durations * gait_cycle
    footholds = heuristic_footholds(
        x_robot, reference, x_ball, contact, phase, time_to_touchdown,
        stance_time, swing_time, on_ball, surface_raibert, radius,
        surface_radius, velocity_gain, max_offset)
    for i in range(4):
        for k in range(3):
            footholds[i, k] += displacements[3 * i + k]
    if on_ball and foothold_scale != 1.0:
        centres = ball_at_touchdown(x_ball, time_to_touchdown)
        for i in range(4):
            for k in range(2):
                footholds[i, k] = centres[i, k] + foothold_scale * (
                    footholds[i, k] - centres[i, k])
    landed = land(footholds, x_ball, time_to_touchdown, on_ball,
                  landing_radius)
    velocities = np.zeros((4, 3))
    if on_ball and landing_velocity:
        velocities = surface_velocity(
            landed, ball_at_touchdown(x_ball, time_to_touchdown),
            x_ball[BALL_SPIN], radius)
    return landed.ravel(), velocities.ravel()


@jit.kernel(jit.F8_2D, jit.F8_2D)
def touchdown_ball_torque(f, r_b):
    """Torque (3) the forces f (n x 3, on the robot) at points r_b (n x 3,
    relative to the ball's ground point) put on the ball: sum r_b x (-f)."""
    tau = np.zeros(3)
    for i in range(f.shape[0]):
        tau[0] -= r_b[i, 1] * f[i, 2] - r_b[i, 2] * f[i, 1]
        tau[1] -= r_b[i, 2] * f[i, 0] - r_b[i, 0] * f[i, 2]
        tau[2] -= r_b[i, 0] * f[i, 1] - r_b[i, 1] * f[i, 0]
    return tau


@jit.kernel(jit.F8_1D, jit.F8_2D, jit.I8)
def _skew_into(v, M, column):
    """Writes [v]x into the 3 columns of M from `column` (rows 0..2)."""
    M[0, column + 1], M[0, column + 2] = -v[2], v[1]
    M[1, column], M[1, column + 2] = v[2], -v[0]
    M[2, column], M[2, column + 1] = -v[1], v[0]
    M[0, column] = M[1, column + 1] = M[2, column + 2] = 0.0


@jit.kernel(jit.F8_2D, jit.F8_2D, jit.F8_2D, jit.F8_2D, jit.F8_1D, jit.F8,
            jit.F8, jit.F8, jit.F8, jit.F8)
def foot_placement_qp_data(f, r, r_b, p_b, tau_ref, robot_torque_weight,
                           ball_torque_weight, displacement_weight,
                           force_weight, max_displacement):
    """(H, g, C, b) of the paper's foot placement QP for n feet, in
    quadprog's form: minimize 1/2 z^T H z + g^T z subject to C^T z >= b,
    the first n rows equalities; z = [dp_1..dp_n, df_1..df_n].

    Each objective term is |M z - m|^2: d tau_r = dp x f + r x df (blocks
    -[f_i]x, then [r_i]x); the xy change of tau_b = dp x (-f) + r_b x (-df)
    (the first two rows of [f_i]x, then of -[r_b,i]x), against the xy error
    tau_ref - tau_b at the heuristic footholds.  The constraints: tangency
    dp_i . p_bi = 0, then the box |dp| <= max_displacement."""
    n = f.shape[0]
    m = 6 * n
    M_robot = np.zeros((3, m))
    M_ball = np.zeros((3, m))     # its first two rows are the xy terms
    minus_f = np.empty(3)
    minus_r_b = np.empty(3)
    for i in range(n):
        for k in range(3):
            minus_f[k], minus_r_b[k] = -f[i, k], -r_b[i, k]
        _skew_into(minus_f, M_robot, 3 * i)
        _skew_into(r[i], M_robot, 3 * (n + i))
        _skew_into(f[i], M_ball, 3 * i)
        _skew_into(minus_r_b, M_ball, 3 * (n + i))
    M_ball_xy = np.ascontiguousarray(M_ball[:2])
    error = (tau_ref - touchdown_ball_torque(f, r_b))[:2].copy()
    H = 2.0 * (robot_torque_weight * (M_robot.T @ M_robot)
               + ball_torque_weight * (M_ball_xy.T @ M_ball_xy))
    for j in range(3 * n):
        H[j, j] += 2.0 * displacement_weight
        H[3 * n + j, 3 * n + j] += 2.0 * force_weight
    g = -2.0 * ball_torque_weight * (M_ball_xy.T @ error)
    C = np.zeros((m, 7 * n))
    b = np.zeros(7 * n)
    for i in range(n):
        for k in range(3):
            C[3 * i + k, i] = p_b[i, k]
    for j in range(3 * n):
        C[j, n + j] = 1.0               # dp >= -max
        C[j, 4 * n + j] = -1.0          # -dp >= -max
        b[n + j] = b[4 * n + j] = -max_displacement
    return H, g, C, b


@jit.kernel(jit.F8_1D, jit.F8_3D, jit.F8_1D, jit.F8_2D, jit.F8_1D, jit.F8_1D,
            jit.F8, jit.F8, jit.F8_1D)
def foot_placement_problem(x_robot, plan, contact, heuristic, x_ball,
                           time_to_touchdown, radius, landing_radius, p_BCm):
    """The foot placement QP's legs and data (footstep.py docstring).

    The legs: those in swing (contact 0) with a loaded step in the force
    plan (horizon x 4 x 3; swing steps carry exactly zero), each with its
    force at its first loaded step.  For them, at their heuristic
    footholds (4 x 3) landed on the ball where it will be at their
    touch-down: (legs (n, int), forces f, r (from the robot's centre of
    mass p_WB + R_WB p_BCm), r_b (from the ball's ground point, `radius`
    under the centre), p_b (from the ball's centre), the ground points
    p_WG; n x 3 each)."""
    horizon = plan.shape[0]
    first = np.full(4, -1)
    for i in range(4):
        if contact[i] > 0.5:
            continue
        for k in range(horizon):
            if (abs(plan[k, i, 0]) + abs(plan[k, i, 1])
                    + abs(plan[k, i, 2])) > 0.0:
                first[i] = k
                break
    legs = np.flatnonzero(first >= 0)
    n = legs.shape[0]
    landed = land(heuristic, x_ball, time_to_touchdown, True, landing_radius)
    centres = ball_at_touchdown(x_ball, time_to_touchdown)
    R_WB = trunk_rotation(x_robot)
    p_WCm = x_robot[X_POSITION].copy()
    for k in range(3):
        for c in range(3):
            p_WCm[k] += R_WB[k, c] * p_BCm[c]
    f, r, r_b = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
    p_b, p_WG = np.empty((n, 3)), np.empty((n, 3))
    for j in range(n):
        i = legs[j]
        for k in range(3):
            f[j, k] = plan[first[i], i, k]
            p_WG[j, k] = centres[i, k]
        p_WG[j, 2] -= radius
        for k in range(3):
            r[j, k] = landed[i, k] - p_WCm[k]
            r_b[j, k] = landed[i, k] - p_WG[j, k]
            p_b[j, k] = landed[i, k] - centres[i, k]
    return legs, f, r, r_b, p_b, p_WG


@jit.kernel(jit.F8_2D, jit.I8_1D, jit.F8_2D, jit.F8_1D, jit.F8_1D, jit.F8,
            jit.F8_2D, jit.F8_2D, jit.F8_1D)
def foot_placement_result(heuristic, legs, dp, x_ball, time_to_touchdown,
                          radius, forces, p_WG, tau_ref):
    """(displacements of all four legs (12, zero for legs without),
    |tau_b - tau_b_ref| (xy) of the touch-down forces at the heuristic
    footholds and at the adjusted ones) after the QP's displacements dp
    (n x 3) of `legs`; `radius` the landing radius."""
    displacements = np.zeros((4, 3))
    for j in range(legs.shape[0]):
        displacements[legs[j]] = dp[j]
    landed = land(heuristic, x_ball, time_to_touchdown, True, radius)
    adjusted = land(heuristic + displacements, x_ball, time_to_touchdown,
                    True, radius)
    errors = np.zeros(2)
    for e, footholds in enumerate((landed, adjusted)):
        r_b = np.empty((legs.shape[0], 3))
        for j in range(legs.shape[0]):
            r_b[j] = footholds[legs[j]] - p_WG[j]
        tau = touchdown_ball_torque(forces, r_b)
        errors[e] = math.hypot(tau[0] - tau_ref[0], tau[1] - tau_ref[1])
    return displacements.ravel(), errors[0], errors[1]
