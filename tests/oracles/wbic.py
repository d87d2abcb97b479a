"""Kim 2019's prioritized pass for a contact task and a list of tasks
(control/wbic/wbic_priority_kernels.py)."""

import numpy as np

from drake_ballbot.control.wbic import wbic_priority_kernels


def prioritized_accelerations(A, contact_J, contact_bias, tasks):
    """Kim 2019's acceleration pass (wbic_priority_kernels.py) for a
    contact task and a list of tasks, highest priority first.

    Args:
        A: generalized mass used for the projections (18x18, SPD).
        contact_J, contact_bias: contact task (rows may be 0); the task holds
            contact_J qdd + contact_bias = 0.
        tasks: list of (J, Jdot_v, xdd_cmd), highest priority first.
    Returns qdd (18).
    """
    J = np.vstack([contact_J, *(task[0] for task in tasks)]).astype(float)
    b = np.concatenate([-np.asarray(contact_bias, float),
                        *(xdd - Jdv for _, Jdv, xdd in tasks)])
    levels = np.array([len(contact_J), *(len(task[0]) for task in tasks)],
                      dtype=np.int64)
    A = np.array(A, dtype=float)
    qdd, solved = wbic_priority_kernels.prioritized_pass(A, J, b, levels)
    if solved:
        return qdd
    return wbic_priority_kernels.hierarchical_accelerations(A, J, b, levels)
