"""Layouts of the vector ports that pass between the controller's systems.

Every quantity is in the world frame W.
"""

from pydrake.common.containers import namedview

# The robot's reference: trunk position, roll-pitch-yaw, linear and angular
# velocity.  Produced by the reference generators, read by MPC, WBIC and the
# foothold planner.
BodyReference = namedview("BodyReference", [
    "x", "y", "z", "roll", "pitch", "yaw",
    "vx", "vy", "vz", "wx", "wy", "wz"])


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
