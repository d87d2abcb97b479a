"""The reference stage: the ball's path and the robot's reference on the
ball (ball_reference.py), the velocity reference on flat ground
(velocity_reference.py), the paths (paths.py), and their kernels."""
