"""Kernels: the ball reference paths (control/reference/paths.py) evaluated in
compiled code, so that the ball reference's tick (ball_reference_kernels.py)
evaluates its path in the same call as the rest of its numerics.

A path is its kind (an index into KINDS), a vector of numbers (PARAMETERS,
indexed by the names below) and two tables: the sinusoid's arc length ->
along-axis coordinate (table_s, table_a), and the waypoint spline's knot
times (n) and Hermite knots (n - 1 x 4 x 2: p_i, h m_i, p_i+1, h m_i+1 of
segment i).  Kinds without a table get one-element dummies.
"""

import math

import numpy as np
from numba import types

from drake_ballbot.core import jit

KINDS = ("hold", "line", "sinusoid", "circle", "turn", "ramp", "waypoints")
HOLD, LINE, SINUSOID, CIRCLE, TURN, RAMP, WAYPOINTS = range(len(KINDS))

PARAMETERS = ("x0", "y0", "yaw0", "start_time", "ramp_time", "speed", "ux",
              "uy", "nx", "ny", "radius", "amplitude", "wavenumber",
              "yaw_rate", "acceleration", "top_speed")
(X0, Y0, YAW0, START_TIME, RAMP_TIME, SPEED, UX, UY, NX, NY, RADIUS,
 AMPLITUDE, WAVENUMBER, YAW_RATE, ACCELERATION, TOP_SPEED) = range(
    len(PARAMETERS))

# Layout of a path point: ball centre (x, y), its velocity, yaw, yaw rate.
POINT_SIZE = 6


@jit.kernel(jit.F8, jit.F8)
def eased_time(tau, ramp_time):
    """(path time, its rate) for a time rate rising linearly from 0 to 1
    over ramp_time, tau seconds after the start."""
    if tau <= 0:
        return 0.0, 0.0
    if ramp_time <= 0 or tau >= ramp_time:
        return tau - 0.5 * max(ramp_time, 0.0), 1.0
    return tau * tau / (2 * ramp_time), tau / ramp_time


@jit.kernel(jit.F8, jit.F8_1D, jit.F8_3D)
def spline_point(t, knot_times, knots):
    """(x, y, vx, vy) of the C1 cubic Hermite spline at t; the end points
    (at rest) outside its times."""
    n = knot_times.shape[0]
    if t <= knot_times[0]:
        return knots[0, 0, 0], knots[0, 0, 1], 0.0, 0.0
    if t >= knot_times[n - 1]:
        return knots[n - 2, 2, 0], knots[n - 2, 2, 1], 0.0, 0.0
    # The segment [t_i, t_i+1) holding t.
    i = np.searchsorted(knot_times, t, side="right") - 1
    h = knot_times[i + 1] - knot_times[i]
    s = (t - knot_times[i]) / h
    s2, s3 = s * s, s * s * s
    # The Hermite basis (h00, h10, h01, h11) and its derivative in time.
    basis = (2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s, -2 * s3 + 3 * s2,
             s3 - s2)
    rate = ((6 * s2 - 6 * s) / h, (3 * s2 - 4 * s + 1) / h,
            (-6 * s2 + 6 * s) / h, (3 * s2 - 2 * s) / h)
    x = y = vx = vy = 0.0
    for k in range(4):
        x += basis[k] * knots[i, k, 0]
        y += basis[k] * knots[i, k, 1]
        vx += rate[k] * knots[i, k, 0]
        vy += rate[k] * knots[i, k, 1]
    return x, y, vx, vy


# A path as the kernels take it (paths.Path.arrays): its kind, parameters,
# arc-length tables and waypoint knots.
PATH = types.Tuple((jit.I8, jit.F8_1D, jit.F8_1D, jit.F8_1D, jit.F8_1D,
                    jit.F8_3D))


@jit.kernel(PATH, jit.F8)
def path_point(path, t):
    """The path's point at t (POINT_SIZE): ball centre xy, its velocity,
    the robot's yaw and yaw rate."""
    kind, parameters, table_s, table_a, knot_times, knots = path
    P = parameters
    x0, y0, yaw0 = P[X0], P[Y0], P[YAW0]
    ux, uy, nx, ny = P[UX], P[UY], P[NX], P[NY]
    out = np.empty(POINT_SIZE)
    out[0], out[1], out[2], out[3] = x0, y0, 0.0, 0.0
    out[4], out[5] = yaw0, 0.0
    # Seconds since the path's start (0 before it).
    tau = max(0.0, t - P[START_TIME])
    if kind == LINE:
        s, rate = eased_time(tau, P[RAMP_TIME])
        distance, speed = P[SPEED] * s, P[SPEED] * rate
        out[0], out[1] = x0 + distance * ux, y0 + distance * uy
        out[2], out[3] = speed * ux, speed * uy
    elif kind == SINUSOID:
        eased, rate = eased_time(tau, P[RAMP_TIME])
        k, amplitude = P[WAVENUMBER], P[AMPLITUDE]
        # The along-axis coordinate a at the arc length travelled.
        a = np.interp(P[SPEED] * eased, table_s, table_a)
        slope = amplitude * k * math.cos(k * a)
        da = P[SPEED] * rate / math.sqrt(1 + slope**2)
        # p = start + a u + amplitude sin(k a) n, v = da (u + slope n).
        offset = amplitude * math.sin(k * a)
        out[0], out[1] = x0 + a * ux + offset * nx, y0 + a * uy + offset * ny
        out[2], out[3] = da * (ux + slope * nx), da * (uy + slope * ny)
    elif kind == CIRCLE:
        eased, rate = eased_time(tau, P[RAMP_TIME])
        r, v = P[RADIUS], P[SPEED]
        theta = eased * v / r
        c, s = math.cos(theta), math.sin(theta)
        # p = start + r (sin, -cos), v = speed (cos, sin).
        speed = v * rate
        out[0], out[1] = x0 + r * s, y0 - r * c
        out[2], out[3] = speed * c, speed * s
        out[4], out[5] = yaw0 + theta, rate * v / r
    elif kind == TURN:
        eased, rate = eased_time(tau, P[RAMP_TIME])
        out[4], out[5] = yaw0 + P[YAW_RATE] * eased, P[YAW_RATE] * rate
    elif kind == RAMP and tau > 0:
        v0, acc, top = P[SPEED], P[ACCELERATION], P[TOP_SPEED]
        t_top = (top - v0) / acc if acc > 0 and top > v0 else 0.0
        if tau < t_top:
            speed = v0 + acc * tau
            s = v0 * tau + 0.5 * acc * tau**2
        else:
            speed = max(top, v0) if acc > 0 else v0
            s = v0 * t_top + 0.5 * acc * t_top**2 + speed * (tau - t_top)
        out[0], out[1] = x0 + s * ux, y0 + s * uy
        out[2], out[3] = speed * ux, speed * uy
    elif kind == WAYPOINTS:
        out[0], out[1], out[2], out[3] = spline_point(tau, knot_times, knots)
    return out
