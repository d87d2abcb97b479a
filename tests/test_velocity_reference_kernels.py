"""The velocity reference's kernels
(control/reference/velocity_reference_kernels.py) against the command written
out here on random states and times: the profile interpolated column by column
(np.interp) or the constant command ramped; rotated into W by the measured yaw
(Drake's rotation); the desired pose integrated and held on its leash; the body
reference level at the given height."""

import numpy as np
import pytest
from pydrake.math import RollPitchYaw, RotationMatrix

from drake_ballbot.control.reference import (
    velocity_reference_kernels as kernels,
)


def _state(rng):
    x = np.zeros(37)
    rpy = [*rng.normal(scale=0.1, size=2), rng.uniform(-np.pi, np.pi)]
    x[:4] = RotationMatrix(RollPitchYaw(rpy)).ToQuaternion().wxyz()
    x[4:7] = rng.normal(size=3)
    x[19:] = rng.normal(size=18)
    return x, RollPitchYaw(RotationMatrix(RollPitchYaw(rpy))).yaw_angle()


@pytest.mark.parametrize("with_profile", [False, True])
def test_tick_is_the_rotated_integrated_command(with_profile):
    rng = np.random.default_rng(71)
    command = rng.normal(size=3)
    profile = (np.column_stack([np.sort(rng.uniform(0, 5, size=6)),
                                rng.normal(size=(6, 3))])
               if with_profile else np.zeros((0, 4)))
    for _ in range(50):
        x, yaw = _state(rng)
        t, step = float(rng.uniform(0, 6)), float(rng.choice([0.0, 0.002]))
        pose = np.r_[x[4:6] + rng.normal(scale=0.15, size=2),
                     rng.normal()]
        from_state = bool(rng.integers(0, 2))
        if with_profile:
            vx, vy, wz = (np.interp(t, profile[:, 0], profile[:, j])
                          for j in (1, 2, 3))
        else:
            vx, vy, wz = min(1.0, t / 0.7) * command
        v_W = np.array([[np.cos(yaw), -np.sin(yaw)],
                        [np.sin(yaw), np.cos(yaw)]]) @ [vx, vy]
        start = np.r_[x[4:6], yaw] if from_state else pose
        xy = np.clip(start[:2] + step * v_W, x[4:6] - kernels.POSITION_LEASH,
                     x[4:6] + kernels.POSITION_LEASH)
        yaw_ref = start[2] + step * wz
        reference = np.zeros(12)
        reference[[0, 1, 2, 5, 6, 7, 11]] = [*xy, 0.3, yaw_ref, *v_W, wz]
        got = kernels.velocity_reference_tick(t, step, pose, from_state, x,
                                              command, 0.7, profile, 0.3)
        np.testing.assert_allclose(got, np.r_[xy, yaw_ref, reference],
                                   atol=1e-12)
        np.testing.assert_allclose(
            kernels.velocity_command(t, command, 0.7, profile),
            [vx, vy, wz], atol=1e-12)
