"""The fall monitor's reasons one condition at a time (run/monitor.py,
run/monitor_kernels.py) and the replay's surface decoder (run/viz.py's
encode_surface, as the page decodes it)."""

import base64

import numpy as np

from drake_ballbot.run import monitor_kernels as kernels
from drake_ballbot.run.monitor import _FOOT_BALL


def geometric_fall_reason(state, p_WC, ball_radius, config):
    """Index into FALL_REASONS of the first condition read from the state
    (a RobotState) alone (trunk clearance, tilt), 0 if none.  p_WC: ball
    centre or None."""
    on_ball = p_WC is not None
    return kernels.geometric_reason(
        np.concatenate([state.q, state.v]),
        np.array(p_WC if on_ball else np.zeros(3), dtype=float), on_ball,
        float(ball_radius) if on_ball else 0.0,
        float(config.trunk_clearance), float(config.max_tilt))


def contact_fall_reason(flags, on_ball_scene):
    """Index into FALL_REASONS of the first fall read from the contact
    flags (ContactFlags), 0 if none."""
    return kernels.contact_reason(np.array(flags, dtype=float),
                                  bool(on_ball_scene))


def feet_on_ball(flags):
    """Which feet (4 bools) touch the ball in the contact flags."""
    return np.asarray(flags)[_FOOT_BALL] > 0.5


def decode_surface(data):
    """The inverse of encode_surface, (K, S, 3), as the page computes it
    (for tests)."""
    centres = np.frombuffer(base64.b64decode(data["centres"]), "<f4")
    steps = np.frombuffer(base64.b64decode(data["offsets"]), "<i2")
    frames = data["frames"]
    return (centres.reshape(frames, 1, 3).astype(float)
            + data["scale"] * steps.reshape(frames, -1, 3))
