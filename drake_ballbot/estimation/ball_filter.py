"""The ball's spin about the vertical, and the bookkeeping of the
tracker's frames.

The centre's position and velocity are in the trunk filter's state
(trunk_filter.py), where the tracker's frames and the stance legs both
measure them; the horizontal spin follows from rolling without slip,
w_x = -v_y / h, w_y = v_x / h.  The vertical spin w_z does not move the
centre; it comes from the frames' orientations: the increments of rotation
about world z between frames add up to a spin angle, which a
constant-rate Kalman filter follows (a frame `age` seconds old measures the
angle then, psi - age w_z).
"""

import numpy as np

from drake_ballbot.core.rotations import log_so3

# [spin angle, spin rate, their 2 x 2 covariance, the accumulated measured
# angle, the last frame's time stamp (-1: none yet), its orientation (9)].
N_STATE = 2 + 4 + 1 + 1 + 9


class SpinState:
    """The spin filter's numbers, packed to and from one vector."""

    def __init__(self, vector):
        v = np.asarray(vector, float)
        self.x = v[0:2].copy()
        self.P = v[2:6].reshape(2, 2).copy()
        self.measured = float(v[6])
        self.last_stamp = float(v[7])
        self.last_R = v[8:17].reshape(3, 3).copy()

    @classmethod
    def initial(cls, rate_variance=1e-2):
        v = np.zeros(N_STATE)
        v[2:6] = np.diag([1e-4, rate_variance]).ravel()
        v[7] = -1.0
        v[8:17] = np.eye(3).ravel()
        return cls(v)

    def vector(self):
        return np.concatenate([self.x, self.P.ravel(),
                               [self.measured, self.last_stamp],
                               self.last_R.ravel()])

    @property
    def w_z(self):
        return float(self.x[1])


def cv_predict(x, P, dt, q):
    """Constant-rate prediction of [angle, rate] and its 2x2 P."""
    F = np.array([[1.0, dt], [0.0, 1.0]])
    Q = q * np.array([[dt**3 / 3.0, dt**2 / 2.0], [dt**2 / 2.0, dt]])
    return F @ x, F @ P @ F.T + Q


def cv_update(x, P, z, age, variance):
    """Update with an angle measured `age` seconds ago."""
    H = np.array([1.0, -age])
    s = H @ P @ H + variance
    K = P @ H / s
    x = x + K * (z - H @ x)
    P = P - np.outer(K, H @ P)
    return x, 0.5 * (P + P.T)


def new_frame(state, frame):
    """Whether `frame` (valid, stamp, p_WC, R_WC) is one not used yet."""
    valid, stamp, _, _ = frame
    return bool(valid) and stamp > state.last_stamp


def spin_step(state, *, dt, t, frame, process_noise, orientation_variance):
    """Predicts the spin by dt, then uses `frame` if it is new.

    Args:
        state: SpinState (changed in place and returned).
        t: the tick's time; frame: (valid, stamp, p_WC, R_WC) or None.
        process_noise: the spin's angular acceleration spectral density
            (rad^2/s^3).
        orientation_variance: the frames' orientation noise variance.
    """
    state.x, state.P = cv_predict(state.x, state.P, dt, process_noise)
    if frame is None or not new_frame(state, frame):
        return state
    _, stamp, _, R_WC = frame
    if state.last_stamp >= 0.0:
        state.measured += log_so3(R_WC @ state.last_R.T)[2]
        # Two frames' noises enter each measured angle.
        state.x, state.P = cv_update(state.x, state.P, state.measured,
                                     max(t - stamp, 0.0),
                                     2.0 * orientation_variance)
    state.last_stamp = stamp
    state.last_R = R_WC
    return state
