"""Small rotation helpers (numpy) shared by the sensors and the estimator."""

import numpy as np

from drake_ballbot.control.robot_model import skew


def exp_so3(phi):
    """exp([phi]x): the rotation by angle |phi| about phi (Rodrigues)."""
    angle = np.linalg.norm(phi)
    K = skew(phi)
    if angle < 1e-8:
        return np.eye(3) + K + 0.5 * K @ K
    return (np.eye(3) + np.sin(angle) / angle * K
            + (1.0 - np.cos(angle)) / angle**2 * K @ K)


def log_so3(R):
    """The rotation vector phi with exp([phi]x) = R (|phi| <= pi)."""
    cos_angle = np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)
    angle = np.arccos(cos_angle)
    axis = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if angle < 1e-6:
        return 0.5 * axis
    if angle > np.pi - 1e-4:
        k = int(np.argmax(np.diag(R)))
        column = (R + np.eye(3))[:, k]
        return angle * column / np.linalg.norm(column)
    return angle / (2.0 * np.sin(angle)) * axis


def rotation_to_quaternion(R):
    """Unit quaternion (w, x, y, z), w >= 0, of rotation matrix R."""
    trace = np.trace(R)
    if trace > 0.0:
        s = 2.0 * np.sqrt(trace + 1.0)
        q = np.array([0.25 * s, (R[2, 1] - R[1, 2]) / s,
                      (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s])
    else:
        i = int(np.argmax(np.diag(R)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(max(1.0 + R[i, i] - R[j, j] - R[k, k], 1e-12))
        q = np.zeros(4)
        q[0] = (R[k, j] - R[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (R[j, i] + R[i, j]) / s
        q[1 + k] = (R[k, i] + R[i, k]) / s
    q /= np.linalg.norm(q)
    return q if q[0] >= 0.0 else -q
