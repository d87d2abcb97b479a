"""The ball reference's path acceleration by a central difference, as the
reference kernel takes it (control/reference/ball_reference_kernels.py)."""

from drake_ballbot.control.reference.ball_reference_kernels import (
    FINITE_DIFFERENCE_STEP,
)


def path_acceleration(system, t):
    """The path's acceleration at t (system: a BallReference), a central
    difference of its velocity (one-sided at t = 0)."""
    h = FINITE_DIFFERENCE_STEP
    t_before = max(t - h, 0.0)
    return (system.path(t + h).v - system.path(t_before).v) / (
        t + h - t_before)
