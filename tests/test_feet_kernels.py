"""The plant-state kernels (control/feet/feet_kernels.py) against Drake: on
random robot states (random trunk pose, joint angles and velocities, a
quaternion not of unit length), trunk_rotation is Drake's rotation of the
normalized quaternion, and feet_in_world's foot points and velocities are
the controller-side MultibodyPlant's foot positions and its translational
Jacobians times v."""

import numpy as np
import pytest
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RotationMatrix

from drake_ballbot.core import robot
from drake_ballbot.control.feet.feet_kernels import (
    feet_in_world,
    trunk_rotation,
)

from oracles.robot import RobotModel


@pytest.fixture(scope="module")
def model():
    return RobotModel()


def _random_state(rng):
    q = np.zeros(19)
    q[:4] = rng.normal(size=4) * rng.uniform(0.5, 2.0)
    q[4:7] = rng.normal(scale=0.5, size=3) + [0.0, 0.0, 1.0]
    q[7:] = (np.tile(robot.STAND_JOINT_ANGLES, 4)
             + rng.normal(scale=0.5, size=12))
    v = rng.normal(size=18)
    return np.concatenate([q, v])


def test_trunk_rotation_is_drakes():
    rng = np.random.default_rng(11)
    for _ in range(50):
        x = _random_state(rng)
        wxyz = x[:4] / np.linalg.norm(x[:4])
        R = RotationMatrix(Quaternion(wxyz)).matrix()
        np.testing.assert_allclose(trunk_rotation(x), R, atol=1e-14)


def test_feet_are_the_plants(model):
    rng = np.random.default_rng(12)
    for _ in range(50):
        x = _random_state(rng)
        q, v = x[:19].copy(), x[19:].copy()
        q[:4] /= np.linalg.norm(q[:4])   # Drake's plant wants a unit one
        model.update(q, v)
        p_WF, v_WF = feet_in_world(x)
        np.testing.assert_allclose(p_WF, model.foot_positions(), atol=1e-12)
        for leg in range(4):
            np.testing.assert_allclose(v_WF[leg],
                                       model.foot_jacobian(leg) @ v,
                                       atol=1e-12)


def test_a_strided_state_is_read_as_it_is():
    """The any-layout signature: a column of a matrix (strided) gives the
    same feet as a contiguous copy."""
    rng = np.random.default_rng(13)
    states = np.column_stack([_random_state(rng) for _ in range(3)])
    for k in range(3):
        for got, expected in zip(feet_in_world(states[:, k]),
                                 feet_in_world(states[:, k].copy())):
            np.testing.assert_array_equal(got, expected)
