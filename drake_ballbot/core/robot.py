"""Mini Cheetah: the model file, its numbers, and closed-form leg kinematics.

Frames: W world (z up), B trunk (x forward, y left, z up, origin at the trunk
box centre), one "leg frame" per leg aligned with B with its origin at that
leg's ab/ad pivot.  Legs are ordered FR, FL, HR, HL; joints per leg are
(abad, hip, knee).  The foot point is the centre of the foot's collision
sphere (radius FOOT_RADIUS).
"""

import numpy as np
from pydrake.multibody.parsing import Parser

from drake_ballbot.core import resources

# The model ships as package data (drake_ballbot.models: the checkout's
# models/ folder in an editable install, a copy inside an installed wheel).
MODELS_DIR = resources.models_dir()
URDF_PATH = resources.model_file("mini_cheetah.urdf")

LEGS = ("FR", "FL", "HR", "HL")
JOINTS = ("abad", "hip", "knee")
SIDE_SIGN = np.array([-1.0, 1.0, -1.0, 1.0])
FORE_AFT_SIGN = np.array([1.0, 1.0, -1.0, -1.0])

ABAD_LINK_LENGTH = 0.062   # l1
HIP_LINK_LENGTH = 0.209    # l2
KNEE_LINK_LENGTH = 0.195   # l3
KNEE_LINK_Y_OFFSET = 0.004  # l4
FOOT_RADIUS = 0.02
TRUNK_COLLISION_BOX = (0.38, 0.20, 0.10)  # m, as in the model file
TOTAL_MASS = 8.912

# p_BA: each leg's ab/ad pivot in the trunk frame.
p_BA = np.array([[0.19 * fa, 0.049 * s, 0.0]
                 for fa, s in zip(FORE_AFT_SIGN, SIDE_SIGN)])
# Nominal foot under the hip joint (lateral offset l1 + l4 from the pivot).
p_BF_nominal_xy = p_BA[:, :2] + np.column_stack(
    [np.zeros(4), SIDE_SIGN * (ABAD_LINK_LENGTH + KNEE_LINK_Y_OFFSET)])

STAND_JOINT_ANGLES = np.array([0.0, -0.8, 1.6])  # MIT recovery-stand pose
# Per joint (12, the legs' abad, hip, knee): the gear ratios and the
# motors' effort limits at the joint (N m), MIT's.
GEAR_RATIOS = np.tile([6.0, 6.0, 9.33], 4)
EFFORT_LIMITS = np.tile([17.0, 17.0, 26.0], 4)


def add_mini_cheetah(plant, model_name="mini_cheetah"):
    """Adds the robot to `plant` and returns its model instance."""
    parser = Parser(plant, model_name)
    (instance,) = parser.AddModels(str(URDF_PATH))
    return instance


def check_state_layout(plant, instance):
    """The controllers read q = [quaternion, position, 12 joints in the
    order FR, FL, HR, HL x (abad, hip, knee)]; refuse any other layout."""
    names = plant.GetPositionNames(instance, add_model_instance_prefix=False)
    expected = (["body_qw", "body_qx", "body_qy", "body_qz", "body_x",
                 "body_y", "body_z"]
                + [f"{leg}_{joint}_q" for leg in LEGS for joint in JOINTS])
    if list(names) != expected:
        raise RuntimeError(f"unexpected robot position layout {names}")


def leg_forward_kinematics(q_leg, leg):
    """Foot point in the leg frame for joint angles (abad, hip, knee)."""
    p, _ = _leg_kinematics(np.asarray(q_leg, float).reshape(1, 3),
                           SIDE_SIGN[leg:leg + 1])
    return p[0]


def legs_forward_kinematics(q_joints):
    """Foot points in their leg frames (4x3) and the leg Jacobians (4x3x3)
    of all four legs at once."""
    return _leg_kinematics(np.asarray(q_joints, float).reshape(4, 3),
                           SIDE_SIGN)


def _leg_kinematics(q, side):
    """MIT's closed-form leg kinematics for n legs: q (n x 3) joint angles,
    side (n) side signs; returns foot points (n x 3) and Jacobians
    (n x 3 x 3) in the leg frames:

        p_x = l3 sin(q2 + q3) + l2 sin q2
        p_y = (l1 + l4) s cos q1 + sin q1 (l2 cos q2 + l3 cos(q2 + q3))
        p_z = (l1 + l4) s sin q1 - cos q1 (l2 cos q2 + l3 cos(q2 + q3))
    """
    q1, q2, q3 = q[:, 0], q[:, 1], q[:, 2]
    l1, l2, l3, l4 = (ABAD_LINK_LENGTH, HIP_LINK_LENGTH, KNEE_LINK_LENGTH,
                      KNEE_LINK_Y_OFFSET)
    d = (l1 + l4) * side
    s1, c1 = np.sin(q1), np.cos(q1)
    s2, c2 = np.sin(q2), np.cos(q2)
    s23, c23 = np.sin(q2 + q3), np.cos(q2 + q3)
    reach = l2 * c2 + l3 * c23
    dreach_dq2 = -l2 * s2 - l3 * s23
    dreach_dq3 = -l3 * s23
    p = np.column_stack([l3 * s23 + l2 * s2, d * c1 + s1 * reach,
                         d * s1 - c1 * reach])
    J = np.zeros((q.shape[0], 3, 3))
    J[:, 0, 1] = l3 * c23 + l2 * c2
    J[:, 0, 2] = l3 * c23
    J[:, 1, 0] = -d * s1 + c1 * reach
    J[:, 1, 1] = s1 * dreach_dq2
    J[:, 1, 2] = s1 * dreach_dq3
    J[:, 2, 0] = d * c1 + s1 * reach
    J[:, 2, 1] = -c1 * dreach_dq2
    J[:, 2, 2] = -c1 * dreach_dq3
    return p, J


def leg_inverse_kinematics(p_leg, leg):
    """Joint angles (abad, hip, knee >= 0) putting the foot at `p_leg`.

    Raises ValueError when the point is out of reach.
    """
    q, reachable = _inverse_kinematics(np.asarray(p_leg, float).reshape(1, 3),
                                       SIDE_SIGN[leg:leg + 1])
    if not reachable[0]:
        raise ValueError(f"{LEGS[leg]} foot target {p_leg} is out of reach")
    return q[0]


def _inverse_kinematics(p, side):
    """Closed-form leg inverse kinematics for n legs (knee >= 0)."""
    px, py, pz = p[:, 0], p[:, 1], p[:, 2]
    l2, l3 = HIP_LINK_LENGTH, KNEE_LINK_LENGTH
    d = (ABAD_LINK_LENGTH + KNEE_LINK_Y_OFFSET) * side
    reach_sq = py * py + pz * pz - d * d
    reach = np.sqrt(np.maximum(reach_sq, 0.0))
    # Solve [d, reach; -reach, d] [c1; s1] = [py; pz] for the abad angle.
    norm = d * d + reach * reach
    c1 = (d * py - reach * pz) / norm
    s1 = (reach * py + d * pz) / norm
    q1 = np.arctan2(s1, c1)
    cos_knee = (px * px + reach * reach - l2 * l2 - l3 * l3) / (2 * l2 * l3)
    reachable = (reach_sq > 0) & (np.abs(cos_knee) <= 1.0)
    q3 = np.arccos(np.clip(cos_knee, -1.0, 1.0))
    q2 = np.arctan2(px, reach) - np.arctan2(l3 * np.sin(q3),
                                             l2 + l3 * np.cos(q3))
    q = np.column_stack([q1, q2, q3])
    q[~reachable] = np.nan
    return q, reachable


def feet_in_trunk(q_joints):
    """p_BF for the four feet (4x3) from the 12 joint angles."""
    q = np.asarray(q_joints).reshape(4, 3)
    return np.array([p_BA[i] + leg_forward_kinematics(q[i], i)
                     for i in range(4)])


def stance_joint_angles(p_BF):
    """Joint angles (12) putting the feet (4x3, trunk frame) at p_BF."""
    return np.concatenate([leg_inverse_kinematics(p_BF[i] - p_BA[i], i)
                           for i in range(4)])
