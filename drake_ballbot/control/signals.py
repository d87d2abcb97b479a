"""Layouts of the vector ports that pass between the controller's systems.

Every quantity is in the world frame W.
"""

import numpy as np
from pydrake.common.containers import namedview

# The robot's reference: trunk position, roll-pitch-yaw, linear and angular
# velocity.  Produced by the reference generators, read by MPC, WBIC and the
# foothold planner.
BodyReference = namedview("BodyReference", [
    "x", "y", "z", "roll", "pitch", "yaw",
    "vx", "vy", "vz", "wx", "wy", "wz"])
_PLANAR_FIELDS = [BodyReference.get_fields().index(name)
                  for name in ("x", "y", "z", "yaw", "vx", "vy", "wz")]


def planar_body_reference(x, y, z, yaw, vx, vy, wz):
    """A BodyReference vector (12) for a level trunk (roll, pitch, vz, wx,
    wy zero), filled by index: the references write one every tick, and the
    namedview's per-attribute cost is more than the filling."""
    reference = np.zeros(12)
    reference[_PLANAR_FIELDS] = x, y, z, yaw, vx, vy, wz
    return reference

# The ball's reference path point (centre, xy) and velocity.
BallPath = namedview("BallPath", ["x", "y", "vx", "vy"])

# MPC diagnostics (the last solve).
MpcDiagnostics = namedview("MpcDiagnostics", [
    "solve_ms", "iterations", "failures", "solves", "success"])

# WBIC diagnostics (the last tick).
WbicDiagnostics = namedview("WbicDiagnostics", [
    "tick_ms", "qp_active", "ticks", "failures"])

# Foot placement QP diagnostics (the last solve): |tau_b - tau_b_ref| (xy) of
# the planned touch-down forces at the heuristic and at the adjusted
# footholds, and the number of solves.
FootPlacementDiagnostics = namedview("FootPlacementDiagnostics", [
    "heuristic_error", "adjusted_error", "solves"])
