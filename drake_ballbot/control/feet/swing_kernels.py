"""Kernels: the swing-foot curves and the SwingController's tick
(control/feet/swing.py) in one compiled call.

A swing's horizontal path is the cubic Hermite curve through its knots
(p0, T v0, pf, T vf) in the phase phi = t / T; its height rises by the
smoothstep 3 s^2 - 2 s^3 from p0_z to the apex max(p0_z, pf_z) + h over
the first half and descends to pf_z over the second.
"""

import numpy as np

from drake_ballbot.core import jit
from drake_ballbot.control.feet.feet_kernels import feet_in_world

MAX_LIFTOFF_SPEED = 2.0  # m/s


@jit.kernel(jit.F8_2D, jit.F8, jit.F8, jit.F8)
def swing_curve(knots, phi, duration, height):
    """Rows position, velocity, acceleration (3 x 3) of a swing at phase
    phi (clamped to [0, 1]), from its Hermite knots (p0, T v0, pf, T vf)
    (4 x 3) and its duration T."""
    phi = min(max(phi, 0.0), 1.0)
    T = duration
    p2, p3 = phi * phi, phi * phi * phi
    # The Hermite basis (h00, h10, h01, h11) and its first and second
    # derivatives in time (d/dt = (1 / T) d/dphi).
    basis = np.empty((3, 4))
    basis[0, 0] = 2 * p3 - 3 * p2 + 1
    basis[0, 1] = p3 - 2 * p2 + phi
    basis[0, 2] = -2 * p3 + 3 * p2
    basis[0, 3] = p3 - p2
    basis[1, 0] = (6 * p2 - 6 * phi) / T
    basis[1, 1] = (3 * p2 - 4 * phi + 1) / T
    basis[1, 2] = (-6 * p2 + 6 * phi) / T
    basis[1, 3] = (3 * p2 - 2 * phi) / T
    basis[2, 0] = (12 * phi - 6) / T**2
    basis[2, 1] = (6 * phi - 4) / T**2
    basis[2, 2] = (-12 * phi + 6) / T**2
    basis[2, 3] = (6 * phi - 2) / T**2
    pva = np.zeros((3, 3))
    for row in range(3):
        for k in range(4):
            for axis in range(2):
                pva[row, axis] += basis[row, k] * knots[k, axis]
    # The height: up to the apex over the first half, down after it.
    z_0, z_f = knots[0, 2], knots[2, 2]
    apex = max(z_0, z_f) + height
    if phi < 0.5:
        z0, z1, s = z_0, apex, 2 * phi
    else:
        z0, z1, s = apex, z_f, 2 * phi - 1
    rise = z1 - z0
    pva[0, 2] = z0 + rise * (3 * s**2 - 2 * s**3)
    pva[1, 2] = rise * (6 * s * (1 - s)) * 2 / duration
    pva[2, 2] = rise * (6 - 12 * s) * 4 / duration**2
    return pva


@jit.kernel(jit.F8_1D, jit.F8_1D, jit.F8_1D, jit.F8_1D, jit.F8_1D,
            jit.F8_1D, jit.F8_1D, jit.F8, jit.B1)
def swing_tick(x_robot, contact, phase, footholds, foothold_velocities,
               liftoff, swing_time, height, match_support):
    """(lift-off (24), swing reference (36)) of the tick.

    The lift-off points and velocities (2 x 4 x 3 in `liftoff`) follow the
    feet of the legs in stance (their horizontal velocity, bounded against
    impact spikes, with `match_support`); stance legs get their lift-off
    point at rest, swing legs the swing from it to their foothold (12) at
    their phase, landing with the support's velocity (12) with
    `match_support`.  The reference's rows: positions, velocities,
    accelerations (12 each)."""
    latched = liftoff.copy().reshape(2, 4, 3)
    reference = np.zeros((3, 4, 3))
    p_WF, v_WF = feet_in_world(x_robot)
    knots = np.zeros((4, 3))
    for i in range(4):
        # A leg whose gait has no swing (the stand gait) is held where it
        # stands even when the contact schedule briefly reads it unloaded.
        if contact[i] > 0.5 or swing_time[i] <= 0.0:
            for k in range(3):
                latched[0, i, k] = p_WF[i, k]
            if match_support:
                for k in range(2):
                    latched[1, i, k] = min(max(v_WF[i, k],
                                               -MAX_LIFTOFF_SPEED),
                                           MAX_LIFTOFF_SPEED)
                latched[1, i, 2] = 0.0
            for k in range(3):
                reference[0, i, k] = latched[0, i, k]
            continue
        T = swing_time[i]
        for k in range(3):
            knots[0, k] = latched[0, i, k]
            knots[1, k] = T * latched[1, i, k]
            knots[2, k] = footholds[3 * i + k]
            knots[3, k] = (T * foothold_velocities[3 * i + k]
                           if match_support else 0.0)
        reference[:, i, :] = swing_curve(knots, phase[i], T, height)
    return latched.ravel(), reference.ravel()
