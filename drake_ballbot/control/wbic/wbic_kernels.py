"""The WBIC tick in one compiled call (control/wbic/wbic.py): the kinematics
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

from drake_ballbot.control.wbic import (
    wbic_kinematics_kernels,
    wbic_priority_kernels,
    wbic_qp_kernels,
    wbic_task_kernels,
)
from drake_ballbot.core import jit
from drake_ballbot.core.layouts import NQ, X_LINEAR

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


@jit.kernel(jit.F8_1D, jit.F8_2D, jit.F8_2D, jit.F8_1D, jit.B1, jit.B1)
def dynamics_bias(nle, J_c, K, a_reaction, with_mass, with_split):
    """The bias of the QP's floating-base rows and of the torques: with A~
    in the dynamics (equivalent_mass without the force split) b + g +
    J_c^T K a_c, the velocity-product term of the ball's reaction
    (a_reaction: zero without ball_bias, so b + g as the paper writes
    it); the split carries it in its forces instead."""
    if not (with_mass and not with_split):
        return nle
    out = nle.copy()
    K_a = np.zeros(K.shape[0])
    for i in range(K.shape[0]):
        for k in range(K.shape[1]):
            K_a[i] += K[i, k] * a_reaction[k]
    for j in range(out.size):
        for i in range(K_a.size):
            out[j] += J_c[i, j] * K_a[i]
    return out


@jit.kernel(jit.F8_1D, jit.F8_1D, jit.F8_3D, jit.F8, jit.F8_1D, jit.F8_1D)
def add_stance_damping(x, contact, J_feet, kd, tau, limits):
    """tau (12) plus MIT's stance-leg Cartesian damping, clipped to
    +-limits: for each stance leg, J_leg^T F with F = kd (v_des - v_leg),
    v_leg the foot's velocity from its own joints and v_des = -v_B, the
    foot at rest in world (LocomotionControlStep's Kd_cartesian toward
    rBody (v_foot,des - v_body), v_foot,des = 0 in stance).  Both in W: an
    isotropic kd is the same in the body frame.  J_feet (4 x 3 x 18): the
    feet's world Jacobians (their leg columns are R_WB J_leg); x (37): the
    robot's state, v_B at x[X_LINEAR].  Nothing is added when kd is 0."""
    out = tau.copy()
    if kd <= 0.0:
        return out
    for leg in range(4):
        if contact[leg] <= 0.5:
            continue
        first = 6 + 3 * leg
        F = np.empty(3)
        for i in range(3):
            v_leg = 0.0
            for j in range(3):
                v_leg += J_feet[leg, i, first + j] * x[NQ + first + j]
            F[i] = -kd * (x[X_LINEAR.start + i] + v_leg)
        for j in range(3):
            extra = 0.0
            for i in range(3):
                extra += J_feet[leg, i, first + j] * F[i]
            out[3 * leg + j] += extra
    for joint in range(12):
        if out[joint] > limits[joint]:
            out[joint] = limits[joint]
        elif out[joint] < -limits[joint]:
            out[joint] = -limits[joint]
    return out


@jit.kernel(jit.F8_1D, jit.F8_2D, jit.F8_1D, wbic_task_kernels.INPUTS,
            jit.F8_2D, jit.F8_1D, jit.B1_1D, jit.F8_1D)
def wbic_tick(x, A, nle, inputs, gains, settings, ball_parts, limits):
    """One WBIC tick: x, inputs, gains, settings and ball_parts as
    tick_tasks takes them, A and nle from the controller's plant, settings
    and limits as relaxation takes them; settings' stance_kd is MIT's
    stance-leg Cartesian damping (add_stance_damping; 0: none).

    Returns the command (36: torques, joint position and velocity
    targets), the forces (12), the status and qdd.  SOLVED: that is
    the tick.  BOUND_VIOLATED: a bound is violated at the QP's
    equality-only optimum (the torques and forces are that optimum's),
    the caller solves the QP in full.  DEGENERATE: a level of the task
    stack is degenerate; only the targets are set, the caller takes
    the level-by-level pass and the rest."""
    contact, _, reference, swing, _ = inputs
    p_WF, v_WF, J_feet, Jdv_feet, e_R, targets = (
        wbic_kinematics_kernels.tick_kinematics(x, reference, swing,
                                                contact))
    (J, b, levels, J_c, a_c, P, K, with_mass, with_split, f_mpc,
     normals) = wbic_task_kernels.tick_tasks(
        x, inputs, gains, settings, ball_parts,
        (p_WF, v_WF, J_feet, Jdv_feet, e_R))
    command = np.zeros(36)
    for i in range(24):
        command[12 + i] = targets[i]
    A_task = wbic_priority_kernels.task_mass(A, J_c, K, with_mass)
    qdd, solved = wbic_priority_kernels.prioritized_pass(A_task, J, b,
                                                         levels)
    if not solved:
        return command, np.zeros(12), DEGENERATE, qdd
    tau, wbic_forces, violated, _ = wbic_qp_kernels.relaxation(
        dynamics_mass(A, A_task, with_mass, with_split),
        dynamics_bias(nle, J_c, K, a_c, with_mass, with_split), contact,
        qdd, J_c, a_c, P, K, with_split, f_mpc, normals, settings, limits)
    tau = add_stance_damping(x, contact, J_feet,
                             settings[wbic_task_kernels.STANCE_KD], tau,
                             limits)
    for i in range(12):
        command[i] = tau[i]
    return (command, wbic_forces, BOUND_VIOLATED if violated else SOLVED,
            qdd)
