"""The MPC stage: the convex MPC system (mpc.py), its condensed QP
(mpc_program.py) and their kernels."""
