"""The vectors every floor passes around, and where each part of them is.

Each layout's parts are module-level slices (numba kernels read them as
globals, as constants compiled in) and its size; a numeric slice into one
of these vectors stands nowhere else.

Robot state x (ROBOT_STATE_SIZE = 37) = [q (NQ = 19), v (NV = 18)], Drake's
floating base (no body-frame conversion anywhere):

    q = [quaternion wxyz of R_WB (4), p_WBo (3), joint angles (12)]
    v = [w_WB in W (3), v_WBo in W (3), joint rates (12)]

joints ordered FR, FL, HR, HL x (abad, hip, knee).  The Q_ and V_ slices
index q and v; the X_ slices the same parts in x.

Ball state (BALL_STATE_SIZE = 13) = [quaternion wxyz (4), p_WC (3),
w_WC (3), v_WC (3)], as `plant.get_state_output_port(ball)` gives a free
body's (the FEM ball's DeformableBallState writes the same).

The sensors' messages, which the robot's side writes and the estimator
reads: the IMU's (IMU_SIZE = 6) = [w_B (3), f_B (3)] in the trunk frame;
the ball tracker's frame (FRAME_SIZE = 9) = [valid, capture time,
p_WC (3), quaternion wxyz (4)].
"""

NQ = 19
NV = 18
NJ = 12                      # joints
ROBOT_STATE_SIZE = NQ + NV
BALL_STATE_SIZE = 13

# q and v.
Q_QUATERNION = slice(0, 4)
Q_POSITION = slice(4, 7)
Q_JOINTS = slice(7, NQ)
V_ANGULAR = slice(0, 3)
V_LINEAR = slice(3, 6)
V_JOINTS = slice(6, NV)
V_FLOATING = slice(0, 6)     # the floating base's rows of v

# The robot state x = [q, v].
X_Q = slice(0, NQ)
X_V = slice(NQ, NQ + NV)
X_QUATERNION = Q_QUATERNION
X_POSITION = Q_POSITION
X_JOINTS = Q_JOINTS
X_ANGULAR = slice(NQ + V_ANGULAR.start, NQ + V_ANGULAR.stop)
X_LINEAR = slice(NQ + V_LINEAR.start, NQ + V_LINEAR.stop)
X_JOINT_RATES = slice(NQ + V_JOINTS.start, NQ + V_JOINTS.stop)
X_TWIST = slice(X_ANGULAR.start, X_LINEAR.stop)   # [w_WB, v_WBo]

# The ball state.
BALL_QUATERNION = slice(0, 4)
BALL_POSITION = slice(4, 7)
BALL_SPIN = slice(7, 10)
BALL_VELOCITY = slice(10, 13)
BALL_RATES = slice(7, 13)    # [w_WC, v_WC]
BALL_POSITION_XY = slice(4, 6)
BALL_VELOCITY_XY = slice(10, 12)

# Single entries: the trunk's and the ball's horizontal position and
# velocity, in x and in the ball state.
TRUNK_X = X_POSITION.start
TRUNK_Y = TRUNK_X + 1
TRUNK_VX = X_LINEAR.start
TRUNK_VY = TRUNK_VX + 1
BALL_X = BALL_POSITION.start
BALL_Y = BALL_X + 1
BALL_VX = BALL_VELOCITY.start
BALL_VY = BALL_VX + 1

# The IMU's sample.
IMU_SIZE = 6
IMU_GYRO = slice(0, 3)
IMU_ACCEL = slice(3, 6)

# The ball tracker's frame.
FRAME_SIZE = 9
FRAME_VALID, FRAME_STAMP = 0, 1
FRAME_POSITION = slice(2, 5)
FRAME_QUATERNION = slice(5, 9)
