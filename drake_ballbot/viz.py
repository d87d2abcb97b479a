"""Meshcat extras: the reference path, and the offline replay file."""

from pathlib import Path

import numpy as np
from pydrake.geometry import Rgba

from drake_ballbot.scenario import waypoints_path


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
    return np.vstack([points.T, np.full(samples, 0.005)])


def draw_reference(meshcat, scenario, duration):
    points = reference_path_points(scenario, duration)
    if points is not None:
        meshcat.SetLine("/reference/ball_path", points, 4.0,
                        Rgba(0.1, 0.3, 0.9, 1.0))


def write_replay(meshcat, path, scenario):
    """Writes Meshcat's StaticHtml (opens offline from disk)."""
    height = 2 * scenario.ball.radius + 0.4 if scenario.ball else 0.3
    meshcat.SetCameraPose(np.array([-3.0, -3.5, height + 1.5]),
                          np.array([0.0, 0.0, height * 0.6]))
    Path(path).write_text(meshcat.StaticHtml())
