"""Meshcat extras: the reference path, and the offline replay file.

The replay (`replay.html`, Meshcat's StaticHtml) opens with the camera
framing the robot and the ball, and follows the trunk while the recording
plays: a small script added to the page moves the camera and its orbit
target by the trunk's horizontal motion at every frame, so that the user
can still orbit and zoom around the robot.  The ball path is a flat ribbon
on the ground (WebGL draws lines one pixel wide whatever width they ask
for), and the ball's stripes (scene.py) show it turning.
"""

import json
from pathlib import Path

import numpy as np
from pydrake.geometry import Rgba

from drake_ballbot.scenario.names import waypoints_path

# Where MeshcatVisualizer draws the trunk: its prefix, the model instance
# (robot.add_mini_cheetah scopes the URDF's model "mini_cheetah" in
# "mini_cheetah") and the body.  The page falls back to the first body named
# "body" when this changes.
TRUNK_PATH = "/drake/visualizer/mini_cheetah/mini_cheetah/body"
PATH_COLOR = Rgba(0.1, 0.75, 0.25, 1.0)   # green
PATH_HEIGHT = 0.003    # above the ground (m)
# The camera's direction from its target (world frame): behind, to the
# right of and above the robot, which starts facing +x.
CAMERA_DIRECTION = np.array([-0.62, -0.68, 0.62])


def reference_path_points(scenario, duration, samples=400):
    """Ball reference path points (3 x n) on the ground, or None."""
    if scenario.ball is None:
        return None
    from drake_ballbot.control.paths import make_path, read_waypoints
    waypoints = (read_waypoints(waypoints_path(scenario))
                 if scenario.reference.kind == "waypoints" else None)
    path = make_path(scenario.reference, scenario.ball.initial_position,
                     scenario.initial.yaw, waypoints, duration=duration)
    points = np.array([path(t).p for t in np.linspace(0, duration, samples)])
    return np.vstack([points.T, np.full(samples, PATH_HEIGHT)])


def path_width(scenario):
    """The ribbon's width (m): visible from the replay's camera, which
    stands further back from a larger ball."""
    radius = scenario.ball.radius if scenario.ball else 0.3
    return max(0.03, 0.05 * radius)


def ribbon(points, width):
    """A flat strip of `width` along the polyline `points` (3 x n), as
    (vertices 3 x 2n, faces 3 x 2(n-1)) for Meshcat.SetTriangleMesh.
    Consecutive duplicate points (a path standing still) are dropped; None
    when fewer than two points are left."""
    points = np.asarray(points, dtype=float)
    keep = np.r_[True, np.linalg.norm(np.diff(points[:2], axis=1),
                                      axis=0) > 1e-9]
    points = points[:, keep]
    n = points.shape[1]
    if n < 2:
        return None
    tangent = np.gradient(points[:2], axis=1)
    tangent /= np.linalg.norm(tangent, axis=0)
    side = np.vstack([-tangent[1], tangent[0], np.zeros(n)]) * (width / 2)
    vertices = np.empty((3, 2 * n))
    vertices[:, 0::2] = points - side
    vertices[:, 1::2] = points + side
    k = np.arange(n - 1)
    faces = np.hstack([np.vstack([2 * k, 2 * k + 1, 2 * k + 2]),
                       np.vstack([2 * k + 1, 2 * k + 3, 2 * k + 2])])
    return vertices, faces.astype(np.int32)


def draw_reference(meshcat, scenario, duration):
    """The ball's reference path as a ribbon on the ground (ball scenes)."""
    points = reference_path_points(scenario, duration)
    if points is None:
        return
    strip = ribbon(points, path_width(scenario))
    if strip is None:   # holding the ball: the path is a point
        return
    meshcat.SetTriangleMesh("/reference/ball_path", *strip, PATH_COLOR)


# Where MeshcatVisualizer draws the FEM ball's surface (the deformable
# geometry "ball" of the default model instance), and the rigid stand-in
# the replay animates instead (record_fem_ball).
FEM_MESH_PATH = ("/drake/visualizer/deformable_geometries/"
                 "DefaultModelInstance/ball")
FEM_REPLAY_PATH = "/fem_ball_replay"


def record_fem_ball(meshcat, recording, radius, times, ball_states):
    """Puts the FEM ball's motion into the replay. Meshcat's animation
    holds transforms and properties, not vertices, so the recorded FEM mesh
    would stand still wherever it was last drawn; the replay hides it and
    animates a striped rigid sphere of the same radius at the extracted
    state (DeformableBallState: centroid, best-fit rotation) at every
    frame. The sag does not show in the replay; live Meshcat draws the
    mesh itself."""
    from pydrake.geometry import Cylinder, Sphere
    from pydrake.math import RigidTransform, RotationMatrix
    from pydrake.common.eigen_geometry import Quaternion
    from drake_ballbot import scene
    meshcat.SetObject(FEM_REPLAY_PATH + "/sphere", Sphere(radius),
                      Rgba(*scene.BALL_COLOR))
    stripe = Cylinder(scene.BALL_STRIPE_RADIUS * radius,
                      scene.BALL_STRIPE_WIDTH * radius)
    for i, R_BS in enumerate((RotationMatrix(),
                              RotationMatrix.MakeXRotation(np.pi / 2),
                              RotationMatrix.MakeYRotation(np.pi / 2))):
        path = f"{FEM_REPLAY_PATH}/stripe_{i}"
        meshcat.SetObject(path, stripe, Rgba(*scene.BALL_STRIPE_COLOR))
        meshcat.SetTransform(path, RigidTransform(R_BS))
    recording.SetProperty(0, FEM_MESH_PATH, "visible", False)
    fps = recording.frames_per_second()
    for frame in range(int(np.floor(times[-1] * fps + 1e-9)) + 1):
        k = min(int(np.searchsorted(times, frame / fps)), len(times) - 1)
        q = ball_states[k, :4]
        X_WB = RigidTransform(Quaternion(q / np.linalg.norm(q)),
                              ball_states[k, 4:7])
        recording.SetTransform(frame, FEM_REPLAY_PATH, X_WB)


def camera_pose(scenario):
    """(camera position, target) in the world frame framing the robot and
    the ball at the start."""
    from drake_ballbot.scene import nominal_stance
    X_WB, _ = nominal_stance(scenario)
    trunk = X_WB.translation()
    if scenario.ball is None:
        target = trunk - [0.0, 0.0, 0.1]
        distance = 1.4
    else:
        radius = scenario.ball.radius
        centre = np.array([*scenario.ball.initial_position, radius])
        # Between the ball's centre and the trunk, nearer the trunk: the
        # robot stays in the upper half of the picture.
        target = centre + 0.8 * (trunk - centre)
        distance = 1.3 * radius + 0.9
    direction = CAMERA_DIRECTION / np.linalg.norm(CAMERA_DIRECTION)
    return target + distance * direction, target


# Runs in the replay page after Meshcat's viewer is made.  Three.js's world
# is y-up: Drake's (x, y) ground plane is three's (x, -z).
FOLLOW_SCRIPT = """
<script>
(function () {
  const THREE = MeshCat.THREE;
  const trunkPath = %(trunk)s;
  function lookup(names) {
    let node = viewer.scene_tree;
    for (const name of names) {
      node = node.children[name];
      if (node === undefined) { return null; }
    }
    return node.object;
  }
  function findBody(node) {
    for (const [name, child] of Object.entries(node.children)) {
      if (name === "body") { return child.object; }
      const found = findBody(child);
      if (found) { return found; }
    }
    return null;
  }
  function trunk() {
    const exact = lookup(trunkPath);
    if (exact) { return exact; }
    const drake = lookup(["drake", "visualizer"]);
    return drake ? findBody(viewer.scene_tree.children["drake"]) : null;
  }
  let last = null;
  const position = new THREE.Vector3();
  const camera = new THREE.Vector3();
  // Moves the camera and its target by the trunk's horizontal motion since
  // the last frame: the camera follows, and the user can still orbit.
  function follow() {
    const body = trunk();
    if (!body) { return; }
    body.getWorldPosition(position);
    if (last === null) { last = position.clone(); return; }
    const dx = position.x - last.x, dz = position.z - last.z;
    last.copy(position);
    if (dx === 0 && dz === 0) { return; }
    viewer.controls.target.x += dx;
    viewer.controls.target.z += dz;
    viewer.camera.getWorldPosition(camera);
    camera.x += dx;
    camera.z += dz;
    viewer.camera.parent.worldToLocal(camera);
    viewer.camera.position.copy(camera);
  }
  const render = viewer.render.bind(viewer);
  viewer.render = function () { follow(); render(); };
  window.ballbotFollow = {trunk: trunk, follow: follow};
})();
</script>
"""


def follow_script(trunk_path=TRUNK_PATH):
    names = [n for n in trunk_path.split("/") if n]
    return FOLLOW_SCRIPT % {"trunk": json.dumps(names)}


def add_follow_camera(page, trunk_path=TRUNK_PATH):
    """The StaticHtml text with the camera-follow script added at the end
    of its body (after the viewer and its commands)."""
    marker = "</body>"
    at = page.rfind(marker)
    if at < 0:
        raise ValueError("not a Meshcat page: no </body>")
    return page[:at] + follow_script(trunk_path) + page[at:]


def write_replay(meshcat, path, scenario):
    """Writes Meshcat's StaticHtml (opens offline from disk), its camera
    framing the robot and the ball and following the trunk."""
    camera, target = camera_pose(scenario)
    meshcat.SetCameraPose(camera, target)
    Path(path).write_text(add_follow_camera(meshcat.StaticHtml()))
