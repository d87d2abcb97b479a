"""The WBIC tick in one compiled call (control/wbic.py): the kinematics
(wbic_kinematics_kernels), the task stack (wbic_task_kernels), the
prioritized pass (wbic_priority_kernels) and the force relaxation at its
equality-only optimum (wbic_qp_kernels).  The rare cases, a degenerate task
stack or an active bound, end the call early or are flagged, and the caller
finishes them stage by stage.

One call rather than one per stage because a call's price is mostly its
boundary: each array numba hands back to Python costs ~2 us, and the stages
pass a dozen between them.

A change to a stage module compiles `wbic_tick` again: jit.kernel stamps
its cache with the stage modules' sources too.
"""

import numpy as np

from drake_ballbot import jit
from drake_ballbot.control import (
    wbic_kinematics_kernels,
    wbic_priority_kernels,
    wbic_qp_kernels,
    wbic_task_kernels,
)

# wbic_tick's status.
SOLVED, BOUND_VIOLATED, DEGENERATE = 0, 1, 2


@jit.kernel(jit.F8_2D, jit.F8_2D, jit.B1, jit.B1)
def dynamics_mass(A, A_task, with_mass, with_split):
    """The mass matrix of the QP's floating-base rows and of the torques:
    A~ where the paper puts it (the equivalent mass without the force
    split: S_f (A~ qdd + b + g) = S_f J^T f), else A (the force split
    already adds the ball's reaction -K a_F to the forces, which with A is
    the same equation)."""
    if with_mass and not with_split:
        return A_task
    return A


@jit.kernel(jit.F8_1D, jit.F8_2D, jit.F8_1D, jit.F8_1D, jit.F8_1D, jit.F8_1D,
            jit.F8_1D, jit.F8_1D, jit.F8_2D, jit.F8_1D, jit.B1, jit.B1_1D,
            jit.F8, jit.F8, jit.F8, jit.F8, jit.F8_1D)
def wbic_tick(x, A, nle, contact, forces, reference, swing, ball, gains,
              ball_parameters, on_ball, ball_parts, mu, f_max, w_fb, w_rf,
              limits):
    """One WBIC tick: x ... ball_parts as tick_tasks takes
    them, A and nle from the controller's plant, mu ... limits as
    relaxation takes them.

    Returns the command (36: torques, joint position and velocity
    targets), the forces (12), the status and qdd.  SOLVED: that is
    the tick.  BOUND_VIOLATED: a bound is violated at the QP's
    equality-only optimum (the torques and forces are that optimum's),
    the caller solves the QP in full.  DEGENERATE: a level of the task
    stack is degenerate; only the targets are set, the caller takes
    the level-by-level pass and the rest."""
    p_WF, v_WF, J_feet, Jdv_feet, e_R, targets = (
        wbic_kinematics_kernels.tick_kinematics(x, reference, swing,
                                                contact))
    (J, b, levels, J_c, a_c, P, K, with_mass, with_split, f_mpc,
     normals) = wbic_task_kernels.tick_tasks(
        x, contact, forces, reference, swing, ball, gains,
        ball_parameters, on_ball, ball_parts, p_WF, v_WF, J_feet, Jdv_feet,
        e_R)
    command = np.zeros(36)
    for i in range(24):
        command[12 + i] = targets[i]
    A_task = wbic_priority_kernels.task_mass(A, J_c, K, with_mass)
    qdd, solved = wbic_priority_kernels.prioritized_pass(A_task, J, b,
                                                         levels)
    if not solved:
        return command, np.zeros(12), DEGENERATE, qdd
    tau, wbic_forces, violated, _ = wbic_qp_kernels.relaxation(
        dynamics_mass(A, A_task, with_mass, with_split), nle, contact, qdd,
        J_c, a_c, P, K, with_split, f_mpc, normals, mu, f_max, w_fb, w_rf,
        limits)
    for i in range(12):
        command[i] = tau[i]
    return (command, wbic_forces, BOUND_VIOLATED if violated else SOLVED,
            qdd)
