"""The feet's stages: the gait schedule (gait.py), the footholds
(footstep.py), the swing trajectories (swing.py), and their kernels
(feet_kernels.py holds what they share)."""
