"""Kernels of the convex MPC (control/mpc/mpc.py): the horizon's data from the
MPC's inputs (the robot's and the ball's plant states, the body reference,
the feet, footholds and contact table) in one compiled call.

Notation as in mpc.py and mpc_kernels.py.
"""

import math

import numpy as np

from drake_ballbot.control.feet.feet_kernels import (
    feet_in_world,
    trunk_rotation,
)
from drake_ballbot.control.mpc.mpc_kernels import NX
from drake_ballbot.core import jit
from drake_ballbot.core.layouts import (
    BALL_POSITION,
    BALL_SPIN,
    BALL_VELOCITY,
    X_POSITION,
    X_TWIST,
)


@jit.kernel(jit.F8_1D, jit.F8, jit.I8, jit.F8, jit.F8_1D)
def reference_states(reference, yaw_now, horizon, dt, p_BCm):
    """x_ref(1..N) (N, 12) extrapolated from a BodyReference (12: x, y, z,
    roll, pitch, yaw, vx, vy, vz, wx, wy, wz) of the trunk origin, for the
    centre of mass at p_BCm in the trunk; its yaw unwrapped within pi of
    yaw_now."""
    roll, pitch, wz = reference[3], reference[4], reference[11]
    yaw_ref = yaw_now + (reference[5] - yaw_now + math.pi) % (
        2 * math.pi) - math.pi
    # R_WB p_BCm = Rz(yaw) (Ry(pitch) Rx(roll) p_BCm): only yaw moves along
    # the horizon.
    cr, sr, cp, sp = (math.cos(roll), math.sin(roll), math.cos(pitch),
                      math.sin(pitch))
    qx = cp * p_BCm[0] + sp * sr * p_BCm[1] + sp * cr * p_BCm[2]
    qy = cr * p_BCm[1] - sr * p_BCm[2]
    qz = -sp * p_BCm[0] + cp * sr * p_BCm[1] + cp * cr * p_BCm[2]
    x_ref = np.empty((horizon, NX))
    for k in range(horizon):
        tau = (k + 1) * dt
        yaw = yaw_ref + wz * tau
        c, s = math.cos(yaw), math.sin(yaw)
        x_ref[k, 0], x_ref[k, 1], x_ref[k, 2] = roll, pitch, yaw
        x_ref[k, 3] = reference[0] + reference[6] * tau + (c * qx - s * qy)
        x_ref[k, 4] = reference[1] + reference[7] * tau + (s * qx + c * qy)
        x_ref[k, 5] = reference[2] + qz
        x_ref[k, 6], x_ref[k, 7], x_ref[k, 8] = (reference[9], reference[10],
                                                 wz)
        x_ref[k, 9], x_ref[k, 10], x_ref[k, 11] = (reference[6], reference[7],
                                                   reference[8])
    return x_ref


@jit.kernel(jit.F8_2D, jit.F8_2D, jit.F8_2D, jit.F8, jit.F8_1D, jit.F8_1D,
            jit.F8)
def loaded_feet(p_WF, footholds, contact, dt, p_WC, w_WC, radius):
    """Where each foot bears load at each step (N, 4, 3).

    A leg in stance now keeps its current foot until its first scheduled
    swing inside the horizon; after that (or if it swings now) it is at its
    planned foothold.  On a rolling ball (radius > 0, centre p_WC, angular
    velocity w_WC) each loaded foot is carried along at the surface's
    velocity w x (p - p_G) from the time it is on the ball: the current
    feet from now, the footholds from their touch-down step."""
    N = contact.shape[0]
    feet = np.empty((N, 4, 3))
    v_now = np.zeros((4, 3))
    v_next = np.zeros((4, 3))
    if radius > 0:
        p_WG = p_WC.copy()
        p_WG[2] -= radius
        for i in range(4):
            for a in range(3):
                b, c = (a + 1) % 3, (a + 2) % 3    # w x (p - p_G)
                v_now[i, a] = (w_WC[b] * (p_WF[i, c] - p_WG[c])
                               - w_WC[c] * (p_WF[i, b] - p_WG[b]))
                v_next[i, a] = (w_WC[b] * (footholds[i, c] - p_WG[c])
                                - w_WC[c] * (footholds[i, b] - p_WG[b]))
    for i in range(4):
        swung = False
        touchdown = N     # step of the first stance after a swing
        for k in range(N):
            if contact[k, i] == 0:
                swung = True
            elif swung and touchdown == N:
                touchdown = k
        swung = False
        for k in range(N):
            swung = swung or contact[k, i] == 0
            t_mid = (k + 0.5) * dt
            if swung:
                carried = max(t_mid - touchdown * dt, 0.0)
                for a in range(3):
                    feet[k, i, a] = footholds[i, a] + v_next[i, a] * carried
            else:
                for a in range(3):
                    feet[k, i, a] = p_WF[i, a] + v_now[i, a] * t_mid
    return feet


@jit.kernel(jit.F8_1D)
def srb_state(x_robot):
    """(R_WB, x) of the robot's plant state (37: q = [quaternion wxyz,
    p_WB, joints], v = [w_WB, v_WB, joint rates], W): the trunk's rotation
    and the 12-vector [roll, pitch, yaw (ZYX), p_WB, w_WB, v_WB] of its
    origin."""
    R_WB = trunk_rotation(x_robot)
    state = np.empty(NX)
    state[0] = math.atan2(R_WB[2, 1], R_WB[2, 2])
    state[1] = math.asin(min(max(-R_WB[2, 0], -1.0), 1.0))
    state[2] = math.atan2(R_WB[1, 0], R_WB[0, 0])
    state[3:6] = x_robot[X_POSITION]
    state[6:12] = x_robot[X_TWIST]
    return R_WB, state


@jit.kernel(jit.F8_1D, jit.F8_1D, jit.F8_1D, jit.F8_2D, jit.F8_2D, jit.F8,
            jit.F8_1D, jit.F8, jit.B1)
def horizon_data(x_robot, p_BCm, reference, footholds, contact, dt, x_ball,
                 radius, moving_support):
    """ConvexMpc's inputs to the QP, from the robot's plant state (37), the
    body reference (12), the footholds (4, 3) and the contact table (N, 4);
    on a ball (radius > 0, its plant state x_ball (13: q = [quaternion,
    p_WC], v = [w_WC, v_WC])), with moving_support the loaded feet roll
    with it.  Returns

        x0 (12): orientation, centre of mass (at p_BCm in the trunk)
            position, angular velocity, centre of mass velocity;
        x_ref (N, 12): reference_states;
        r (N, 4, 3): the loaded feet (loaded_feet, from the feet now,
            feet_kernels.feet_in_world) from the reference centre of mass;
        normals (N, 4, 3): world z, or from the ball centre through each
            loaded foot;
        r_b (N, 4, 3): the loaded feet from the ball's ground point at each
            step's middle, carried along at the ball's velocity (zero
            without a ball)."""
    N = contact.shape[0]
    R_WB, x0 = srb_state(x_robot)
    # The centre of mass: p_WCm = p_WB + R_WB p_BCm, v_WCm = v_WB + w x
    # (R_WB p_BCm).
    p_BCm_W = np.zeros(3)
    for a in range(3):
        for b in range(3):
            p_BCm_W[a] += R_WB[a, b] * p_BCm[b]
    w_WB = x0[6:9]
    for a in range(3):
        b, c = (a + 1) % 3, (a + 2) % 3
        x0[3 + a] += p_BCm_W[a]
        x0[9 + a] += w_WB[b] * p_BCm_W[c] - w_WB[c] * p_BCm_W[b]
    x_ref = reference_states(reference, x0[2], N, dt, p_BCm)
    p_WC, w_WC, v_WC = (x_ball[BALL_POSITION], x_ball[BALL_SPIN],
                         x_ball[BALL_VELOCITY])
    feet = loaded_feet(feet_in_world(x_robot)[0], footholds, contact, dt,
                       p_WC, w_WC, radius if moving_support else 0.0)
    r = np.empty((N, 4, 3))
    normals = np.zeros((N, 4, 3))
    r_b = np.zeros((N, 4, 3))
    for k in range(N):
        t_mid = (k + 0.5) * dt
        for i in range(4):
            for a in range(3):
                r[k, i, a] = feet[k, i, a] - x_ref[k, 3 + a]
            if radius > 0:
                nx = feet[k, i, 0] - p_WC[0]
                ny = feet[k, i, 1] - p_WC[1]
                nz = feet[k, i, 2] - p_WC[2]
                norm = math.sqrt(nx * nx + ny * ny + nz * nz)
                normals[k, i, 0] = nx / norm
                normals[k, i, 1] = ny / norm
                normals[k, i, 2] = nz / norm
                r_b[k, i, 0] = nx - v_WC[0] * t_mid
                r_b[k, i, 1] = ny - v_WC[1] * t_mid
                r_b[k, i, 2] = nz + radius - v_WC[2] * t_mid
            else:
                normals[k, i, 2] = 1.0
    return x0, x_ref, r, normals, r_b
