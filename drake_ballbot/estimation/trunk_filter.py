"""Trunk (and ball) position and velocity: MIT's Kalman filter with
stance-foot kinematics, on a support that may move.

State x = [p_WB (3), v_WB (3), p_WF (4 x 3)], the trunk origin, its
velocity and the four foot points, all in W; on the ball also
[p_WC (3), v_WC (3)], the ball's centre and its velocity; on a soft ball
also u (1), the stance feet's creep over its surface along the trunk's
heading (below).  Every tick:

  predict   p += v dt + a dt^2 / 2,  v += a dt  (a = R_WB f_B + g, the IMU);
            a stance foot is carried by its support: p_F += v_S(p_F) dt;
            the ball's centre moves at constant velocity (white
            acceleration noise);
  measure   per leg i, from the joint encoders and the orientation:
            p_F,i - p = R_WB p_BF,i(q)                 (3, foot relative)
            v - v_S(p_F,i) = -(w x R_WB p_BF,i + R_WB J_i qdot_i)  (3)
            support contact: on flat ground the foot's height is its
            radius; on the ball the foot is on the sphere,
            n_i . (p_F,i - p_C) = R + r_foot - d_i     (1)
            (d_i its depth in a soft ball, 0 on a rigid one)
            and, when a tracker frame has arrived, the ball's centre at its
            capture time, p_C - age v_C                (3).

v_S is the support's velocity at a point.  Flat ground: 0 (MIT's filter).
On the ball rolling without slip on the ground it is the surface velocity

    v_S(p) = v_Cz z + w_b x (p - p_G),   w_b = (z x v_C) / h + w_z z,

p_G the ball's ground contact point (on the ground under the centre), h the
centre's height, the rolling radius (the estimated centre's: r_g on the
loaded ball), and w_z the ball's spin about the vertical (from the
tracker's orientations).  At the apex v_S is about twice the ball's
velocity: a filter that takes the feet as fixed (v_S = 0) reads the
trunk's velocity wrong by that much.  With the ball in the state the
stance legs also measure the ball's velocity between the tracker's frames
(the IMU carries the trunk's velocity, the legs its difference to the
surface's); v_S is bilinear in the state, so this part is an extended
Kalman filter (linearized at the prediction).

A stance foot sphere rolls on its support (foot_rolling) and, in a soft
ball, sinks into it: the depth d_i and its rate come from the schedule's
share of the weight with the contact's lag (sinkage.py), the foot's
centre moves at v_S - d_i' n_i, and it turns about its pair's contact
point, which in a deep dimple lies above its centre.  The dimple's rate
is only as good as the even share of the load: its error along n_i is
the velocity rows' extra noise (TrunkNoise.sink_rate); the depth's error
(about 1 cm RMS on the yoga ball) is well within the support row's.

A foot landing on a soft ball also skids over it before its dimple holds
it: on the yoga ball the hind feet slide back at 0.3-0.5 m/s over the
first 20 ms of stance (the front feet do not), -0.11 m/s over a stance,
and the rows read that as the trunk moving forward (+0.035 m/s of bias
in a 10 s hold, enough to roll the held ball 0.15 m off: the controller
damps the robot-ball velocity).  The state's creep u is the feet's mean
slide along the heading e (horizontal): a stance foot moves at
v_S + u e, its velocity rows measure v - v_S - u e.  The IMU and the
support's geometry (two feet on the sphere fix the trunk's place over it
but along one horizontal line, the other diagonal's pair fixes that
line) tell u from the trunk's velocity; u is a random walk
(TrunkNoise.creep).  Along the heading only: the sideways slides of the
two diagonals cancel, and a lateral creep only added noise (the hold fell
on two of three seeds).

Contact comes from the gait schedule (no contact sensing, as MIT): a leg's
trust ramps from 0 to 1 over the first and last 20 % of its stance and is 0
in swing; an untrusted leg's noises are inflated by 1 + 100 (1 - trust) and
its velocity and support rows measure the prediction (MIT's scheme).

Noise values are MIT's (`mini-cheetah-defaults.yaml`), used as variances as
MIT does, except the foot velocity's (MIT 0.1, here 0.01: the legs carry
the ball's velocity too, and the rolling model's error, measured in closed
loop, is a few cm/s).
"""

import dataclasses as dc

import numpy as np

from drake_ballbot.core.rotations import skew

NX_TRUNK = NX_FLAT = 18
NX_BALL = 24
NX_SOFT = 25
P_B, V_B, P_C, V_C = slice(0, 3), slice(3, 6), slice(18, 21), slice(21, 24)
CREEP = 24
SUSPECT = 100.0     # MIT's high_suspect_number
TRUST_WINDOW = 0.2  # fraction of stance ramped in and out
_Z = np.array([0.0, 0.0, 1.0])
_XY = np.diag([1.0, 1.0, 0.0])


def foot_slice(i):
    return slice(6 + 3 * i, 9 + 3 * i)


@dc.dataclass(frozen=True)
class TrunkNoise:
    """The filter's noises (variances per tick, scaled as MIT does).

    process_ball is the ball centre's acceleration spectral density
    (m^2/s^3); tracker is the tracker's position variance (m^2).
    sink_rate is the variance of a stance foot's sinking rate into a soft
    ball about the dimple model's ((m/s)^2, along the ball's normal).  On
    the yoga ball the model's error is 0.3-0.45 m/s RMS and biased by
    -0.06 (front) to -0.19 m/s (hind feet) in trusted stance: the feet's
    loads and their dynamics are not the schedule's even shares.  Weighted
    at 1 (m/s)^2 the rows' tangential components carry the velocity (at
    0.1 the trunk's velocity was biased by 0.045 m/s forward, at 1 by
    0.037).
    creep is the spectral density of the feet's creep u, a random walk
    ((m/s)^2/s; its prior variance is initial_variance): picked from 10 s
    yoga holds, where 1e-4, 1e-3 and 1e-2 all held (0.048, 0.050, 0.041 m
    RMSE)."""
    process_position: float = 0.02
    process_velocity: float = 0.02
    process_foot: float = 0.002
    foot_position: float = 0.001
    foot_velocity: float = 0.01
    foot_height: float = 0.001
    process_ball: float = 1.0
    tracker: float = 1e-6
    initial_variance: float = 0.01
    sink_rate: float = 1.0
    creep: float = 1e-3


@dc.dataclass
class Support:
    """What a stance foot stands on.

    has_ball False: flat ground at z = 0.  Otherwise the ball of radius
    `radius` in the filter's state, spinning at w_z about the vertical;
    `moving` False takes its surface as fixed (the flat-ground assumption,
    for comparison).  On a soft ball `depth` (4) is how far each stance
    foot has sunk into it and `sink_rate` (4) how fast it sinks (m, m/s;
    sinkage.py); None on a rigid one.  The foot's contact point then lies
    `contact_fraction` of the depth outward of the foot sphere's deepest
    point (sinkage.FootSinkage).  `creep_axis` (3, W, horizontal) is the
    direction of the feet's creep u when the state has it (the trunk's
    heading; NX_SOFT)."""
    foot_radius: float
    has_ball: bool = False
    radius: float = 0.0
    w_z: float = 0.0
    moving: bool = True
    depth: np.ndarray = None
    sink_rate: np.ndarray = None
    contact_fraction: float = 0.0
    creep_axis: np.ndarray = None


def state_size(support, creep=False):
    """The state's size: flat ground, the ball, or a soft ball with the
    feet's creep."""
    if not support.has_ball:
        return NX_FLAT
    return NX_SOFT if creep else NX_BALL


def heading_axis(R_WB):
    """The trunk's heading as a horizontal unit vector (W)."""
    heading = np.array([R_WB[0, 0], R_WB[1, 0], 0.0])
    return heading / max(np.linalg.norm(heading), 1e-9)


def ball_spin(p_WC, v_WC, w_z, min_height=0.1):
    """w_b of a ball rolling without slip: (z x v_C) / h + w_z z."""
    h = max(p_WC[2], min_height)
    return np.array([-v_WC[1] / h, v_WC[0] / h, w_z])


def surface_velocity(p, p_WC, v_WC, w_z, min_height=0.1):
    """v_S at points p (n x 3) and its Jacobians with respect to p, p_C
    and v_C (n x 3 x 3 each)."""
    p = np.atleast_2d(p)
    n = p.shape[0]
    h = max(p_WC[2], min_height)
    d = p - np.array([p_WC[0], p_WC[1], 0.0])
    w = ball_spin(p_WC, v_WC, w_z, min_height)
    v = v_WC[2] * _Z + np.cross(w, d)
    # With w x d = (v_C d_z - z (v_C . d)) / h + w_z z x d (horizontal
    # v_C): d/dd = [w]x, d/dv_C below; h is held at its current value.
    dv_dp = np.broadcast_to(skew(w), (n, 3, 3))
    dv_dpc = -dv_dp @ _XY
    dv_dvc = np.zeros((n, 3, 3))
    dv_dvc[:, 0, 0] = dv_dvc[:, 1, 1] = d[:, 2] / h
    dv_dvc[:, 2, 0] = -d[:, 0] / h
    dv_dvc[:, 2, 1] = -d[:, 1] / h
    dv_dvc[:, 2, 2] = 1.0
    return v, dv_dp, dv_dpc, dv_dvc


def stance_trust(contact, phase):
    """MIT's trust per leg: ramps over the first and last 20 % of stance,
    0 in swing."""
    contact = np.asarray(contact) > 0.5
    phase = np.asarray(phase, float)
    trust = np.minimum(1.0, np.minimum(phase, 1.0 - phase) / TRUST_WINDOW)
    return np.where(contact, np.clip(trust, 0.0, 1.0), 0.0)


def initial_covariance(noise, n=NX_FLAT):
    return np.eye(n) * noise.initial_variance


def _support_velocity(x, support):
    """v_S at the four feet (4 x 3) and its Jacobian rows (4 x 3 x NX)
    with respect to the state; zero on fixed ground."""
    J = np.zeros((4, 3, x.size))
    if not (support.has_ball and support.moving):
        return np.zeros((4, 3)), J
    v, dv_dp, dv_dpc, dv_dvc = surface_velocity(
        x[6:18].reshape(4, 3), x[P_C], x[V_C], support.w_z)
    for i in range(4):
        J[i][:, foot_slice(i)] = dv_dp[i]
    J[:, :, P_C] = dv_dpc
    J[:, :, V_C] = dv_dvc
    return v, J


def ball_normals(x):
    """The ball's outward unit normal at each foot point of the state
    (4 x 3, W)."""
    n = x[6:18].reshape(4, 3) - x[P_C]
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def foot_rolling(x, support, w_WS):
    """The foot sphere rolling on its support: its centre moves relative
    to the support's point under it at (w_shank - w_b) x (l n), n the
    support's normal, w_b its angular velocity and l the contact point's
    depth below the foot's centre: r_foot, less the depth's share above
    the deepest point in a soft ball (negative when sunk deep) (4 x 3,
    W)."""
    w_relative = np.asarray(w_WS, float)
    if support.has_ball:
        n = ball_normals(x)
        if support.moving:
            w_relative = w_relative - ball_spin(x[P_C], x[V_C], support.w_z)
    else:
        n = np.tile(_Z, (4, 1))
    if support.depth is None:
        return np.cross(w_relative, support.foot_radius * n)
    lever = contact_lever(support.foot_radius, support.contact_fraction,
                          support.depth)
    return np.cross(w_relative, lever[:, None] * n)


def contact_lever(foot_radius, contact_fraction, depth):
    """How far the contact point lies below each foot sphere's centre
    along the ball's normal (4): r_foot less the depth's share above the
    deepest point (sinkage.FootSinkage.contact_fraction); negative when
    sunk deep."""
    return foot_radius - contact_fraction * np.asarray(depth, float)


def foot_sinking(x, support):
    """A stance foot's centre moving into a soft ball as its dimple
    deepens: -sink_rate n, n the ball's normal at the foot (4 x 3, W)."""
    return -np.asarray(support.sink_rate, float)[:, None] * ball_normals(x)


def trunk_step(x, P, *, dt, a_W, r_WF, rdot_WF, contact, trust, support,
               w_WS=None, noise=TrunkNoise()):
    """One predict + update step (without tracker frames).

    Args:
        x, P: state (18, or 24 with the ball) and its covariance.
        dt: time step (s); a_W: trunk acceleration from the IMU (W).
        r_WF (4 x 3): feet relative to the trunk origin, R_WB p_BF (W).
        rdot_WF (4 x 3): their rates of change, w x r + R_WB J qdot (W).
        contact (4): legs scheduled in stance; trust (4): 0..1.
        support: the Support under the feet.
        w_WS (4 x 3): the shanks' angular velocities (W), for the foot
            spheres' rolling (None: not accounted for).
    Returns (x, P).
    """
    n = x.size
    trust = np.asarray(trust, float)
    stance = np.flatnonzero(np.asarray(contact) > 0.5)
    # v_S and its Jacobian at the prior; the prediction's v_S follows
    # linearly (it moves by dt).  A stance foot's centre moves at v_S plus
    # its rolling and, on a soft ball, its sinking (held as known over the
    # tick).
    v_S, J_S = _support_velocity(x, support)
    if w_WS is not None:
        v_S = v_S + foot_rolling(x, support, w_WS)
    if support.sink_rate is not None:
        v_S = v_S + foot_sinking(x, support)
    # Prediction (the stance feet ride the support).
    F = np.eye(n)
    F[P_B, V_B] = dt * np.eye(3)
    x_prior = x
    x = x.copy()
    x[P_B] += dt * x_prior[V_B] + 0.5 * dt * dt * a_W
    x[V_B] += dt * a_W
    if support.has_ball:
        F[P_C, V_C] = dt * np.eye(3)
        x[P_C] += dt * x_prior[V_C]
    creeps = n == NX_SOFT
    for i in stance:
        x[foot_slice(i)] += dt * v_S[i]
        F[foot_slice(i)] += dt * J_S[i]
        if creeps:
            x[foot_slice(i)] += dt * x_prior[CREEP] * support.creep_axis
            F[foot_slice(i), CREEP] += dt * support.creep_axis
    v_S = v_S + J_S @ (x - x_prior)
    inflation = 1.0 + SUSPECT * (1.0 - trust)
    q = np.zeros(n)
    q[P_B] = dt / 20.0 * noise.process_position
    q[V_B] = dt * 9.8 / 20.0 * noise.process_velocity
    q[6:18] = dt * noise.process_foot * np.repeat(inflation, 3)
    if creeps:
        q[CREEP] = dt * noise.creep
    P = F @ P @ F.T
    P[np.diag_indices(n)] += q
    if support.has_ball:
        qb = noise.process_ball
        for k in range(3):
            i, j = 18 + k, 21 + k
            P[i, i] += qb * dt**3 / 3.0
            P[i, j] += qb * dt**2 / 2.0
            P[j, i] += qb * dt**2 / 2.0
            P[j, j] += qb * dt

    # Measurements: 12 relative positions, 12 velocities, 4 support rows.
    H = np.zeros((28, n))
    H[:12] = _H_RELATIVE[:, :n]
    H[12:24, V_B] = np.tile(np.eye(3), (4, 1))
    H[12:24] -= J_S.reshape(12, n)
    feet = x[6:18].reshape(4, 3)
    z = np.empty(28)
    h = np.empty(28)
    z[:12] = np.asarray(r_WF).ravel()
    h[:12] = (feet - x[P_B]).ravel()
    h[12:24] = (x[V_B] - v_S).ravel()
    if creeps:
        H[12:24, CREEP] = -np.tile(support.creep_axis, 4)
        h[12:24] -= np.tile(x[CREEP] * support.creep_axis, 4)
    z_vel = -np.asarray(rdot_WF).ravel()
    if support.has_ball:
        offsets = feet - x[P_C]
        distance = np.linalg.norm(offsets, axis=1)
        normals = offsets / distance[:, None]
        h_support = distance
        z_support = np.full(4, support.radius + support.foot_radius)
        if support.depth is not None:
            z_support = z_support - support.depth
        for i in range(4):
            H[24 + i, foot_slice(i)] = normals[i]
        H[24:28, P_C] = -normals
    else:
        h_support = feet[:, 2]
        z_support = np.full(4, support.foot_radius)
        for i in range(4):
            H[24 + i, 8 + 3 * i] = 1.0
    h[24:] = h_support
    # Untrusted legs: their velocity and support rows measure the
    # prediction (MIT's scheme); all their noises are inflated.
    trust_vel = np.repeat(trust, 3)
    z[12:24] = trust_vel * z_vel + (1.0 - trust_vel) * h[12:24]
    z[24:] = trust * z_support + (1.0 - trust) * h_support
    r = np.concatenate([np.repeat(noise.foot_position * inflation, 3),
                        np.repeat(noise.foot_velocity * inflation, 3),
                        noise.foot_height * inflation])
    if support.sink_rate is None:
        return _update(x, P, H, z - h, r)
    return _update(x, P, H, z - h, r,
                   _sinking_noise(x, noise.sink_rate * inflation))


def _sinking_noise(x, variance):
    """The velocity rows' extra covariance on a soft ball (28 x 28): each
    foot's sinking rate is uncertain along the ball's normal n,
    variance n n^T."""
    n = ball_normals(x)
    extra = np.zeros((28, 28))
    for i in range(4):
        rows = slice(12 + 3 * i, 15 + 3 * i)
        extra[rows, rows] = variance[i] * np.outer(n[i], n[i])
    return extra


# Rows of the relative foot positions: p_F,i - p.
_H_RELATIVE = np.zeros((12, NX_SOFT))
for _i in range(4):
    _H_RELATIVE[3 * _i:3 * _i + 3, P_B] = -np.eye(3)
    _H_RELATIVE[3 * _i:3 * _i + 3, foot_slice(_i)] = np.eye(3)


def tracker_update(x, P, p_WC_measured, age, noise=TrunkNoise()):
    """Update with a tracker frame of the ball's centre captured `age`
    seconds ago: it measured p_C - age v_C (constant velocity over the
    latency)."""
    H = np.zeros((3, x.size))
    H[:, P_C] = np.eye(3)
    H[:, V_C] = -age * np.eye(3)
    return _update(x, P, H, np.asarray(p_WC_measured) - H @ x,
                   np.full(3, noise.tracker))


def _update(x, P, H, innovation, r, extra_noise=None):
    PHt = P @ H.T
    S = H @ PHt
    S[np.diag_indices(len(r))] += r
    if extra_noise is not None:
        S += extra_noise
    K = np.linalg.solve(S, PHt.T).T
    x = x + K @ innovation
    P = P - K @ PHt.T
    return x, 0.5 * (P + P.T)
