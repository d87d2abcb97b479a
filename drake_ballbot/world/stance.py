"""The starting stance: where the robot stands on the ball (or the
ground) at the start, and the state that puts robot and ball there."""

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix

from drake_ballbot.core import robot
from drake_ballbot.core.layouts import Q_JOINTS, Q_POSITION, Q_QUATERNION
from drake_ballbot.world.balls import deformable
from drake_ballbot.world.balls.kinds import is_deformable, loaded_radii


def nominal_stance(scenario):
    """Trunk pose X_WB and the 12 joint angles of the starting stance.

    On the ball the trunk is level above the apex (shifted by
    `initial.robot_offset`), and each foot sits under its hip on the sphere of
    radius r_f + FOOT_RADIUS about the centre at r_g (loaded_radii: R and R
    on a rigid ball, so that the foot sphere touches it; on the inflated
    ball where the standing robot's weight puts feet and ball).  The trunk
    is `initial.stance_height` above the feet on the unloaded sphere
    (R + FOOT_RADIUS), as the controller holds it (ball_model.py).  On flat
    ground the feet stand on z = 0.
    """
    init = scenario.initial
    yaw = init.yaw
    R_WB = RotationMatrix.MakeZRotation(yaw)
    xy = np.asarray(init.robot_offset, dtype=float)
    p_WF = np.zeros((4, 3))
    if scenario.ball is not None:
        xy = xy + np.asarray(scenario.ball.initial_position, dtype=float)
    for i in range(4):
        p_WF[i, :2] = xy + R_WB.matrix()[:2, :2] @ robot.p_BF_nominal_xy[i]
    if scenario.ball is None:
        p_WF[:, 2] = robot.FOOT_RADIUS
        support = p_WF[:, 2].mean()
    elif is_deformable(scenario):
        p_WF[:, 2], support = _stance_on_fem_mesh(scenario, p_WF[:, :2])
    else:
        r_g, r_f = loaded_radii(scenario)
        centre = np.array([*scenario.ball.initial_position, r_g])
        reach = r_f + robot.FOOT_RADIUS
        d_sq = _squared_distances_within(p_WF[:, :2], centre, reach)
        p_WF[:, 2] = centre[2] + np.sqrt(reach**2 - d_sq)
        unloaded = scenario.ball.radius + robot.FOOT_RADIUS
        support = np.mean(centre[2] + np.sqrt(unloaded**2 - d_sq))
    z = support + init.stance_height
    X_WB = RigidTransform(R_WB, [xy[0], xy[1], z])
    p_BF = np.array([X_WB.inverse() @ p for p in p_WF])
    return X_WB, robot.stance_joint_angles(p_BF)


def _squared_distances_within(xy_feet, centre, reach):
    """The feet's squared horizontal distances from the ball's centre,
    refused when one is beyond the sphere of radius `reach`."""
    d_sq = np.sum((xy_feet - centre[:2])**2, axis=1)
    if np.any(d_sq >= reach**2):
        raise ValueError("initial.robot_offset puts a foot beyond the "
                         "ball's edge")
    return d_sq


# A foot starts this far above the FEM mesh: a rigid geometry started
# inside a deformable is not pushed out (deformable_ball.py).
FEM_FOOT_CLEARANCE = 0.001   # m


def _stance_on_fem_mesh(scenario, xy_feet):
    """(feet centres' heights (4), support height) on the unloaded FEM ball
    (centre at z = R): each foot sphere rests on the mesh's facet under it
    (the facets lie up to 1.4 cm inside the sphere at 129 vertices), the
    robot's weight not yet on it (it sags the ball when the run starts);
    the support is the feet's mean on the sphere R + FOOT_RADIUS, as on
    the rigid ball, so the trunk stands where the controller holds it."""
    ball = scenario.ball
    vertices, facets = deformable.reference_surface(
        ball.radius, deformable.fem_resolution_hint(ball))
    centre = np.array([*ball.initial_position, ball.radius])
    reach = ball.radius + robot.FOOT_RADIUS
    d_sq = _squared_distances_within(xy_feet, centre, reach)
    z = np.array([centre[2] + deformable.sphere_on_surface(
        vertices, facets, xy - centre[:2], robot.FOOT_RADIUS,
        FEM_FOOT_CLEARANCE) for xy in xy_feet])
    return z, np.mean(centre[2] + np.sqrt(reach**2 - d_sq))


def set_initial_state(scene, plant_context):
    """Writes the starting state of robot and ball into `plant_context`."""
    plant = scene.plant
    X_WB, q_joints = nominal_stance(scene.scenario)
    q = np.zeros(plant.num_positions(scene.robot))
    q[Q_JOINTS] = q_joints
    q[Q_QUATERNION] = RollPitchYaw(X_WB.rotation()).ToQuaternion().wxyz()
    q[Q_POSITION] = X_WB.translation()
    plant.SetPositions(plant_context, scene.robot, q)
    plant.SetVelocities(plant_context, scene.robot,
                        np.zeros(plant.num_velocities(scene.robot)))
    if scene.ball_body is not None:   # the FEM ball starts at its mesh
        ball = scene.scenario.ball
        r_g, _ = loaded_radii(scene.scenario)
        plant.SetFreeBodyPose(
            plant_context, scene.ball_body,
            RigidTransform([*ball.initial_position, r_g]))
        plant.SetVelocities(plant_context, scene.ball, np.zeros(6))
