"""What the robot has: the IMU, the joint encoders, the ball tracker (pose
frames, or markers on the FEM ball), their reproducible noise and the
fault injector.  One LeafSystem per module."""
