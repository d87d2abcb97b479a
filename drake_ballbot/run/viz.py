"""Meshcat extras: the reference path, and the offline replay file.

The replay (`replay.html`, Meshcat's StaticHtml) opens with the camera
framing the robot and the ball, and follows the trunk while the recording
plays: a small script added to the page moves the camera and its orbit
target by the trunk's horizontal motion at every frame, so that the user
can still orbit and zoom around the robot.  On the FEM ball a second
script moves the ball's surface mesh to its recorded node positions
(record_fem_ball), so the replay shows the dimples and the sag.  The ball
path is a flat ribbon on the ground (WebGL draws lines one pixel wide
whatever width they ask for), and the ball's stripes (balls/rigid.py), or the
FEM ball's checkerboard, show it turning.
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
    from drake_ballbot.control.reference.paths import make_path
    from drake_ballbot.core.waypoints import read_waypoints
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
# geometry "ball" of the default model instance), and the surface the
# replay animates instead (record_fem_ball).
FEM_MESH_PATH = ("/drake/visualizer/deformable_geometries/"
                 "DefaultModelInstance/ball")
FEM_REPLAY_PATH = "/fem_ball_replay"
FEM_SURFACE_PATH = FEM_REPLAY_PATH + "/surface"
INT16_MAX = 32767


def surface_colours(reference, faces):
    """RGB (F, 3) per face: a beach ball's checkerboard of the octants
    (orange and the rigid ball's stripe blue) by the sign of each face's
    reference centroid's coordinates about the ball's centre, so that the
    replay shows the ball turning."""
    from drake_ballbot.world.colors import BALL_COLOR, BALL_STRIPE_COLOR
    reference = np.asarray(reference, dtype=float)
    centre = reference[np.unique(faces)].mean(axis=0)
    signs = np.sign(reference[faces].mean(axis=1) - centre).prod(axis=1)
    return np.where(signs[:, None] > 0,
                    srgb_to_linear(BALL_COLOR[:3]),
                    srgb_to_linear(BALL_STRIPE_COLOR[:3]))


def srgb_to_linear(rgb):
    """three.js takes vertex colours as linear and material colours as
    sRGB: the surface's corners get the linear values of the sRGB colours
    the rigid ball's materials have, so the two look alike."""
    rgb = np.asarray(rgb, dtype=float)
    return np.where(rgb <= 0.04045, rgb / 12.92,
                    ((rgb + 0.055) / 1.055) ** 2.4)


def surface_frames(times, node_positions, frames, fps, surface):
    """(frames, S, 3): the surface nodes' positions at each replay frame
    k / fps, from the logged (times, node_positions (n, 3N)): the first
    sample at or after the frame's time."""
    k = np.minimum(np.searchsorted(times, np.arange(frames) / fps - 1e-9),
                   len(times) - 1)
    nodes = np.asarray(node_positions)[k].reshape(frames, -1, 3)
    return nodes[:, surface]


def encode_surface(positions):
    """The surface's frames (K, S, 3) as the page's script reads them:
    each frame's centroid (K, 3) as float32 and the vertices about it as
    int16 steps of `scale` (the largest offset / 32767: 12 um on the
    65 cm ball); base64 of little-endian bytes."""
    import base64
    centres = positions.mean(axis=1)
    offsets = positions - centres[:, None]
    scale = max(float(np.abs(offsets).max()), 1e-9) / INT16_MAX
    steps = np.round(offsets / scale).astype("<i2")
    return {"centres": base64.b64encode(
                centres.astype("<f4").tobytes()).decode(),
            "offsets": base64.b64encode(steps.tobytes()).decode(),
            "scale": scale}


def record_fem_ball(meshcat, recording, fem_ball, times, node_positions):
    """Puts the FEM ball's deforming surface into the replay; returns the
    surface's animation (a dict, `fem_surface_script`'s data).

    Meshcat's animation holds transforms and properties, not vertices, so
    the recorded FEM mesh would stand still wherever it was last drawn.
    The replay hides it and draws the mesh's boundary (surface_triangles)
    at FEM_SURFACE_PATH, each triangle with its own three corners (flat
    colours: surface_colours); the surface nodes' positions at every
    replay frame go into the page, whose script (fem_surface_script) moves
    the corners to them as the animation plays or is scrubbed.

    Args:
        fem_ball: the scene's DeformableBall (reference nodes, tetrahedra).
        times, node_positions: DeformableBallState's node_positions port
            logged (n,) and (n, 3N), at the replay's frame rate.
    """
    from drake_ballbot.world.balls.deformable import surface_triangles
    reference = fem_ball.reference_positions
    faces = surface_triangles(reference, fem_ball.tetrahedra)
    surface, corners = np.unique(faces.ravel(), return_inverse=True)
    fps = recording.frames_per_second()
    frames = int(np.floor(times[-1] * fps + 1e-9)) + 1
    positions = surface_frames(times, node_positions, frames, fps, surface)
    colours = np.repeat(surface_colours(reference, faces), 3, axis=0)
    meshcat.SetTriangleColorMesh(
        FEM_SURFACE_PATH, positions[0][corners].T,
        np.arange(corners.size, dtype=np.int32).reshape(-1, 3).T,
        colours.T)
    recording.SetProperty(0, FEM_MESH_PATH, "visible", False)
    return {"path": [n for n in FEM_SURFACE_PATH.split("/") if n],
            "fps": fps, "frames": frames, "corners": corners.tolist(),
            **encode_surface(positions)}


def camera_pose(scenario):
    """(camera position, target) in the world frame framing the robot and
    the ball at the start."""
    from drake_ballbot.world.stance import nominal_stance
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


# Moves the FEM ball's replay surface (record_fem_ball) to the recorded
# frame at the animation's time before each render: the corners of the
# triangles take their surface nodes' positions, interpolated linearly
# between two frames. The mesh's object is Drake's world frame (its parent
# is not moved), so the positions go in unchanged.
FEM_SURFACE_SCRIPT = """
<script>
(function () {
  const data = %(data)s;
  function decode(text, Type) {
    const bytes = Uint8Array.from(atob(text), (c) => c.charCodeAt(0));
    return new Type(bytes.buffer);
  }
  const centres = decode(data.centres, Float32Array);
  const offsets = decode(data.offsets, Int16Array);
  const count = offsets.length / (3 * data.frames);   // surface nodes
  let mesh = null;
  function surface() {
    let node = viewer.scene_tree;
    for (const name of data.path) {
      node = node.children[name];
      if (node === undefined) { return null; }
    }
    let found = null;
    node.object.traverse((child) => { if (child.isMesh) { found = child; } });
    return found;
  }
  function position(k, i, axis) {
    return centres[3 * k + axis]
      + data.scale * offsets[3 * (k * count + i) + axis];
  }
  let shown = null;
  // The frame at the animation's time: the clips share the recording's
  // clock from 0, and each stops at its own last key (the hidden FEM
  // mesh's has one key, at 0), so the latest clip's time is the
  // animation's.
  function now() {
    let t = 0;
    for (const action of viewer.animator.actions) {
      t = Math.max(t, action.time);
    }
    return t;
  }
  function update() {
    mesh = mesh || surface();
    if (!mesh) { return; }
    const f = Math.min(Math.max(now() * data.fps, 0), data.frames - 1);
    if (f === shown) { return; }
    shown = f;
    const k = Math.floor(f), next = Math.min(k + 1, data.frames - 1);
    const a = f - k;
    const corners = mesh.geometry.attributes.position;
    for (let c = 0; c < data.corners.length; c++) {
      const i = data.corners[c];
      for (let axis = 0; axis < 3; axis++) {
        corners.array[3 * c + axis] = (1 - a) * position(k, i, axis)
          + a * position(next, i, axis);
      }
    }
    corners.needsUpdate = true;
    mesh.geometry.computeVertexNormals();
    mesh.geometry.computeBoundingSphere();
  }
  const render = viewer.render.bind(viewer);
  viewer.render = function () { update(); render(); };
  window.ballbotFemSurface = {update: update, frame: () => shown,
                              time: now};
})();
</script>
"""


def fem_surface_script(surface):
    """The page's script animating the FEM surface (record_fem_ball's
    data)."""
    return FEM_SURFACE_SCRIPT % {"data": json.dumps(surface)}


def add_script(page, script):
    """The StaticHtml text with `script` added at the end of its body
    (after the viewer and its commands)."""
    marker = "</body>"
    at = page.rfind(marker)
    if at < 0:
        raise ValueError("not a Meshcat page: no </body>")
    return page[:at] + script + page[at:]


def add_follow_camera(page, trunk_path=TRUNK_PATH):
    """The StaticHtml text with the camera-follow script added."""
    return add_script(page, follow_script(trunk_path))


def write_replay(meshcat, path, scenario, fem_surface=None):
    """Writes Meshcat's StaticHtml (opens offline from disk), its camera
    framing the robot and the ball and following the trunk; with
    `fem_surface` (record_fem_ball's), the FEM ball deforms as it plays."""
    camera, target = camera_pose(scenario)
    meshcat.SetCameraPose(camera, target)
    page = add_follow_camera(meshcat.StaticHtml())
    if fem_surface is not None:
        page = add_script(page, fem_surface_script(fem_surface))
    Path(path).write_text(page)
