"""Writes models/mini_cheetah.urdf from the published Mini Cheetah parameters.

Run `python models/generate_mini_cheetah.py` after changing a number here; the
test suite checks that the committed URDF matches this script's output.

Conventions (see docs/model.md):
  * Trunk frame B: x forward, y left, z up, origin at the trunk box centre.
  * Legs FR, FL, HR, HL; per leg the joints abad (about +x), hip and knee
    (both about -y, so a positive hip or knee angle swings the foot forward,
    matching the MIT sign convention).  The MIT model yaws the hip frame by
    pi and rotates about its +y; we keep every link frame aligned with the
    trunk at zero angles and flip the axis instead, re-expressing the thigh's
    centre of mass and inertia accordingly.
  * Rotors (0.055 kg each) are lumped into the link that carries them (abad
    rotors into the trunk, hip rotors into the abad link, knee rotors into
    the thigh); their spin inertia reaches the joints as Drake reflected
    inertia (rotor_inertia * gear_ratio^2) on each actuator.
  * Each foot is a massless frame at the end of the shank carrying a
    collision sphere of radius FOOT_RADIUS centred on the foot point of the
    closed-form leg kinematics.
  * The legs can touch the ball and the ground too: a capsule along each
    thigh (hip to knee), a sphere at each knee, and a capsule along each
    shank that stops SHANK_FOOT_GAP above the foot point, so that a foot
    standing on a surface does not make its own shank touch it (with this
    gap the shank clears the surface unless it lies within ~10 degrees of
    it).
"""

from pathlib import Path
import xml.etree.ElementTree as ET

import numpy as np

FOOT_RADIUS = 0.02  # m (docs/model.md); the foot point is its centre.
# Leg collision shapes (m), sized to the links' visual extent.
THIGH_CAPSULE_RADIUS = 0.018
KNEE_SPHERE_RADIUS = 0.022
SHANK_CAPSULE_RADIUS = 0.012
SHANK_FOOT_GAP = 0.035  # shank capsule's axis ends this far above the foot

# Lengths (m) and placements, left-front form.
ABAD_LOCATION = (0.19, 0.049, 0.0)
ABAD_LINK_LENGTH = 0.062
HIP_LINK_LENGTH = 0.209
KNEE_LINK_LENGTH = 0.195
KNEE_LINK_Y_OFFSET = 0.004
ABAD_ROTOR_LOCATION = (0.125, 0.049, 0.0)
HIP_ROTOR_LOCATION = (0.0, 0.04, 0.0)

# Masses (kg).
BODY_MASS = 3.3
ABAD_MASS = 0.54
HIP_MASS = 0.634
KNEE_MASS = 0.064
ROTOR_MASS = 0.055

# Inertias about the link COM (kg m^2), as published for left legs.
BODY_INERTIA = np.diag([0.011253, 0.036203, 0.042673])
ABAD_INERTIA_LEFT = 1e-6 * np.array(
    [[381.0, 58.0, 0.45], [58.0, 560.0, 0.95], [0.45, 0.95, 444.0]])
ABAD_COM_LEFT = np.array([0.0, 0.036, 0.0])
# Thigh values are published in the pi-yawed hip frame.  The published Izz,
# 408e-6, makes the principal moments violate the triangle inequality by
# about 1e-4 kg m^2 (no rigid body has them); it is raised to 520e-6, the
# smallest round value that makes the thigh physically valid.
HIP_INERTIA_LEFT_YAWED = 1e-6 * np.array(
    [[1983.0, 245.0, 13.0], [245.0, 2103.0, 1.5], [13.0, 1.5, 520.0]])
HIP_COM_LEFT_YAWED = np.array([0.0, 0.016, -0.02])
KNEE_INERTIA = 1e-6 * np.diag([245.0, 248.0, 6.0])
KNEE_COM = np.array([0.0, 0.0, -0.061])
ROTOR_SPIN_INERTIA = 63e-6
ROTOR_CROSS_INERTIA = 33e-6

# Actuation.
GEAR_RATIOS = {"abad": 6.0, "hip": 6.0, "knee": 9.33}
EFFORT_LIMITS = {"abad": 17.0, "hip": 17.0, "knee": 26.0}  # N m
# No-load joint speed at 24 V: V / (2 K_T N), K_T = 0.05.
VELOCITY_LIMITS = {"abad": 40.0, "hip": 40.0, "knee": 25.7}  # rad/s
POSITION_LIMITS = {
    "abad": (-1.5, 1.5),   # the MIT simulator's soft stops
    "hip": (-3.14, 3.14),
    "knee": (0.0, 2.8),    # knees bend backwards only
}
JOINT_DAMPING = 0.01  # N m s/rad, MIT simulator's viscous joint damping

LEGS = ("FR", "FL", "HR", "HL")
FORE_AFT_SIGN = {"FR": 1, "FL": 1, "HR": -1, "HL": -1}
SIDE_SIGN = {"FR": -1, "FL": 1, "HR": -1, "HL": 1}

YAW_PI = np.diag([-1.0, -1.0, 1.0])
FLIP_Y = np.diag([1.0, -1.0, 1.0])


def _rotor_inertia(spin_axis):
    inertia = np.full(3, ROTOR_CROSS_INERTIA)
    inertia["xyz".index(spin_axis)] = ROTOR_SPIN_INERTIA
    return np.diag(inertia)


def _lump(parts):
    """Combines (mass, com, inertia_about_com) parts into one rigid body."""
    mass = sum(m for m, _, _ in parts)
    com = sum(m * np.asarray(c) for m, c, _ in parts) / mass
    inertia = np.zeros((3, 3))
    for m, c, inertia_c in parts:
        d = np.asarray(c) - com
        inertia += inertia_c + m * (d @ d * np.eye(3) - np.outer(d, d))
    return mass, com, inertia


def _mirror(vector, leg):
    x, y, z = vector
    return (FORE_AFT_SIGN[leg] * x, SIDE_SIGN[leg] * y, z)


def _fmt(values):
    return " ".join(f"{v:.9g}" for v in values)


def _add_inertial(link, mass, com, inertia):
    inertial = ET.SubElement(link, "inertial")
    ET.SubElement(inertial, "origin", xyz=_fmt(com), rpy="0 0 0")
    ET.SubElement(inertial, "mass", value=f"{mass:.9g}")
    ET.SubElement(
        inertial, "inertia",
        ixx=f"{inertia[0, 0]:.9g}", ixy=f"{inertia[0, 1]:.9g}",
        ixz=f"{inertia[0, 2]:.9g}", iyy=f"{inertia[1, 1]:.9g}",
        iyz=f"{inertia[1, 2]:.9g}", izz=f"{inertia[2, 2]:.9g}")


def _add_visual(link, name, xyz, rpy, geometry, size, material):
    visual = ET.SubElement(link, "visual", name=name)
    ET.SubElement(visual, "origin", xyz=_fmt(xyz), rpy=_fmt(rpy))
    ET.SubElement(ET.SubElement(visual, "geometry"), geometry, **size)
    ET.SubElement(visual, "material", name=material)


def _add_collision(link, name, xyz, geometry, size):
    """A collision element; `geometry` is a URDF shape (box, sphere,
    capsule; Drake reads <capsule radius length> along the link's z)."""
    collision = ET.SubElement(link, "collision", name=name)
    ET.SubElement(collision, "origin", xyz=_fmt(xyz), rpy="0 0 0")
    ET.SubElement(ET.SubElement(collision, "geometry"), geometry, **size)


def _add_joint(robot, name, kind, parent, child, xyz, axis=None):
    joint = ET.SubElement(robot, "joint", name=name, type=kind)
    ET.SubElement(joint, "origin", xyz=_fmt(xyz), rpy="0 0 0")
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=child)
    if axis is not None:
        ET.SubElement(joint, "axis", xyz=_fmt(axis))
    return joint


def _add_actuated_joint(robot, leg, kind, parent, child, xyz, axis):
    name = f"{leg}_{kind}"
    joint = _add_joint(robot, name, "revolute", parent, child, xyz, axis)
    lower, upper = POSITION_LIMITS[kind]
    ET.SubElement(joint, "limit", lower=f"{lower}", upper=f"{upper}",
                  effort=f"{EFFORT_LIMITS[kind]}",
                  velocity=f"{VELOCITY_LIMITS[kind]}")
    ET.SubElement(joint, "dynamics", damping=f"{JOINT_DAMPING}")
    transmission = ET.SubElement(robot, "transmission", name=f"{name}_tr")
    ET.SubElement(transmission, "type").text = (
        "transmission_interface/SimpleTransmission")
    ET.SubElement(ET.SubElement(transmission, "joint", name=name),
                  "hardwareInterface").text = "EffortJointInterface"
    actuator = ET.SubElement(transmission, "actuator", name=name)
    ET.SubElement(actuator, "drake:rotor_inertia",
                  value=f"{ROTOR_SPIN_INERTIA:.9g}")
    ET.SubElement(actuator, "drake:gear_ratio",
                  value=f"{GEAR_RATIOS[kind]:.9g}")


def _trunk(robot):
    link = ET.SubElement(robot, "link", name="body")
    parts = [(BODY_MASS, np.zeros(3), BODY_INERTIA)]
    for leg in LEGS:
        parts.append((ROTOR_MASS, np.array(_mirror(ABAD_ROTOR_LOCATION, leg)),
                      _rotor_inertia("x")))
    _add_inertial(link, *_lump(parts))
    _add_visual(link, "body_box", (0, 0, 0), (0, 0, 0), "box",
                {"size": "0.38 0.098 0.1"}, "grey")
    _add_visual(link, "body_top", (0, 0, 0.045), (0, 0, 0), "box",
                {"size": "0.30 0.18 0.012"}, "dark")
    for leg in LEGS:
        _add_visual(link, f"{leg}_abad_motor",
                    _mirror((0.14, 0.049, 0.0), leg),
                    (0, np.pi / 2, 0), "cylinder",
                    {"radius": "0.045", "length": "0.07"}, "dark")
    _add_collision(link, "body_collision", (0, 0, 0), "box",
                   {"size": "0.38 0.20 0.10"})


def _leg(robot, leg):
    side = SIDE_SIGN[leg]
    right = side < 0

    abad = ET.SubElement(robot, "link", name=f"{leg}_abad")
    abad_com = ABAD_COM_LEFT * np.array([1, side, 1])
    abad_inertia = FLIP_Y @ ABAD_INERTIA_LEFT @ FLIP_Y if right else (
        ABAD_INERTIA_LEFT)
    hip_rotor = np.array(HIP_ROTOR_LOCATION) * np.array([1, side, 1])
    _add_inertial(abad, *_lump([(ABAD_MASS, abad_com, abad_inertia),
                                (ROTOR_MASS, hip_rotor, _rotor_inertia("y"))]))
    _add_visual(abad, f"{leg}_hip_motor", (0, side * 0.045, 0),
                (np.pi / 2, 0, 0), "cylinder",
                {"radius": "0.05", "length": "0.04"}, "dark")
    _add_actuated_joint(robot, leg, "abad", "body", f"{leg}_abad",
                        _mirror(ABAD_LOCATION, leg), (1, 0, 0))

    thigh = ET.SubElement(robot, "link", name=f"{leg}_thigh")
    hip_inertia_yawed = (FLIP_Y @ HIP_INERTIA_LEFT_YAWED @ FLIP_Y if right
                         else HIP_INERTIA_LEFT_YAWED)
    hip_com_yawed = HIP_COM_LEFT_YAWED * np.array([1, side, 1])
    thigh_com = YAW_PI @ hip_com_yawed
    thigh_inertia = YAW_PI @ hip_inertia_yawed @ YAW_PI.T
    _add_inertial(thigh, *_lump([(HIP_MASS, thigh_com, thigh_inertia),
                                 (ROTOR_MASS, np.zeros(3),
                                  _rotor_inertia("y"))]))
    _add_visual(thigh, f"{leg}_thigh_link", (0, 0, -HIP_LINK_LENGTH / 2),
                (0, 0, 0), "box", {"size": f"0.03 0.025 {HIP_LINK_LENGTH}"},
                "red")
    _add_collision(thigh, f"{leg}_thigh_collision",
                   (0, 0, -HIP_LINK_LENGTH / 2), "capsule",
                   {"radius": f"{THIGH_CAPSULE_RADIUS}",
                    "length": f"{HIP_LINK_LENGTH}"})
    _add_collision(thigh, f"{leg}_knee_collision", (0, 0, -HIP_LINK_LENGTH),
                   "sphere", {"radius": f"{KNEE_SPHERE_RADIUS}"})
    _add_actuated_joint(robot, leg, "hip", f"{leg}_abad", f"{leg}_thigh",
                        (0, side * ABAD_LINK_LENGTH, 0), (0, -1, 0))

    shank = ET.SubElement(robot, "link", name=f"{leg}_shank")
    _add_inertial(shank, KNEE_MASS, KNEE_COM, KNEE_INERTIA)
    _add_visual(shank, f"{leg}_shank_link", (0, side * KNEE_LINK_Y_OFFSET,
                                              -KNEE_LINK_LENGTH / 2),
                (0, 0, 0), "cylinder",
                {"radius": "0.01", "length": f"{KNEE_LINK_LENGTH}"}, "grey")
    shank_length = KNEE_LINK_LENGTH - SHANK_FOOT_GAP
    _add_collision(shank, f"{leg}_shank_collision",
                   (0, side * KNEE_LINK_Y_OFFSET, -shank_length / 2),
                   "capsule", {"radius": f"{SHANK_CAPSULE_RADIUS}",
                               "length": f"{shank_length:.9g}"})
    _add_actuated_joint(robot, leg, "knee", f"{leg}_thigh", f"{leg}_shank",
                        (0, 0, -HIP_LINK_LENGTH), (0, -1, 0))

    foot = ET.SubElement(robot, "link", name=f"{leg}_foot")
    _add_visual(foot, f"{leg}_foot_sphere", (0, 0, 0), (0, 0, 0), "sphere",
                {"radius": f"{FOOT_RADIUS}"}, "dark")
    _add_collision(foot, f"{leg}_foot_collision", (0, 0, 0), "sphere",
                   {"radius": f"{FOOT_RADIUS}"})
    _add_joint(robot, f"{leg}_foot_fixed", "fixed", f"{leg}_shank",
               f"{leg}_foot",
               (0, side * KNEE_LINK_Y_OFFSET, -KNEE_LINK_LENGTH))


def build_urdf_text():
    robot = ET.Element("robot", {"name": "mini_cheetah",
                                 "xmlns:drake": "http://drake.mit.edu"})
    robot.append(ET.Comment(
        " Generated by models/generate_mini_cheetah.py; do not edit by hand."
        " "))
    for name, rgba in (("grey", "0.6 0.6 0.65 1"),
                       ("dark", "0.15 0.15 0.18 1"),
                       ("red", "0.75 0.15 0.12 1")):
        ET.SubElement(ET.SubElement(robot, "material", name=name), "color",
                      rgba=rgba)
    _trunk(robot)
    for leg in LEGS:
        _leg(robot, leg)
    ET.indent(robot, space="  ")
    return ('<?xml version="1.0"?>\n'
            + ET.tostring(robot, encoding="unicode") + "\n")


URDF_PATH = Path(__file__).with_name("mini_cheetah.urdf")

if __name__ == "__main__":
    URDF_PATH.write_text(build_urdf_text())
    print(f"wrote {URDF_PATH}")
