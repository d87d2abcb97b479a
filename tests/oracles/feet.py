"""The swing foot's curve at one phase (control/feet/swing_kernels.py)."""

import numpy as np

from drake_ballbot.control.feet import swing_kernels


def smoothstep(phi):
    """s, ds/dphi, d2s/dphi2 of the cubic 3 phi^2 - 2 phi^3."""
    return (3 * phi**2 - 2 * phi**3, 6 * phi * (1 - phi), 6 - 12 * phi)


def swing_point(p0, pf, phi, duration, height, v0=None, vf=None):
    """Position, velocity, acceleration (3 each) of a swing at phase phi.

    v0, vf: horizontal velocities at lift-off and touch-down (default 0)."""
    T = float(duration)
    v0 = np.zeros(3) if v0 is None else np.asarray(v0, float)
    vf = np.zeros(3) if vf is None else np.asarray(vf, float)
    knots = np.array([p0, T * v0, pf, T * vf], dtype=float)
    p, v, a = swing_kernels.swing_curve(knots, float(phi), T, float(height))
    return p, v, a
