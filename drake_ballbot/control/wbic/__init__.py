"""The WBIC stage: the whole-body impulse controller (wbic.py) and its
kernels, one a part of the tick (kinematics, tasks, priorities, QP)."""
