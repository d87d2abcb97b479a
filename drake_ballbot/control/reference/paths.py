"""Ball reference paths: functions of time giving the ball centre's
reference position and velocity (xy, W) and the robot's yaw reference.

`make_path(reference_config, start_xy, start_yaw, waypoints)` returns a
callable path(t) -> PathPoint.  Paths start moving at
`reference.start_time`; line, sinusoid and circle ease in over
`reference.ramp_time` (their time runs at a rate rising linearly from 0 to 1),
the ramp path steps to its speed as in the paper's speed experiment.

A path is evaluated by a kernel (paths_kernels.py): the reference
evaluates it three times per control tick (the point and a central
difference for the acceleration) inside its own compiled tick
(ball_reference_kernels.py), from the Path's arrays.
"""

import dataclasses as dc
import math

import numpy as np

from drake_ballbot.control.reference import paths_kernels


@dc.dataclass
class PathPoint:
    p: np.ndarray        # ball centre xy (2)
    v: np.ndarray        # ball centre velocity xy (2)
    yaw: float           # robot yaw reference
    yaw_rate: float


class WaypointSpline:
    """C1 cubic Hermite (Catmull-Rom on non-uniform times) through (t, x, y)
    with zero velocity at both ends; holds the end points outside.  Its
    knots are what paths_kernels.spline_point evaluates."""

    def __init__(self, rows):
        self.t = np.array(rows[:, 0], dtype=float)
        self.p = np.array(rows[:, 1:3], dtype=float)
        n = len(self.t)
        self.m = np.zeros_like(self.p)
        for i in range(1, n - 1):
            self.m[i] = ((self.p[i + 1] - self.p[i - 1])
                         / (self.t[i + 1] - self.t[i - 1]))
        # Segment i's knots (p_i, h m_i, p_i+1, h m_i+1), (n - 1, 4, 2).
        h = np.diff(self.t)[:, None]
        self.knots = np.ascontiguousarray(np.stack(
            [self.p[:-1], h * self.m[:-1], self.p[1:], h * self.m[1:]],
            axis=1))

    def __call__(self, t):
        x, y, vx, vy = paths_kernels.spline_point(float(t), self.t,
                                                  self.knots)
        return np.array([x, y]), np.array([vx, vy])


def _sinusoid_table(amplitude, wavelength, length):
    """Along-axis coordinate a as a function of arc length s (tables)."""
    a = np.linspace(0.0, length, max(200, int(length * 200)))
    slope = amplitude * 2 * np.pi / wavelength * np.cos(2 * np.pi * a
                                                        / wavelength)
    ds = np.sqrt(1 + slope**2)
    s = np.concatenate([[0.0], np.cumsum(0.5 * (ds[1:] + ds[:-1])
                                         * np.diff(a))])
    return s, a


class Path:
    """A ball reference path: path(t) -> PathPoint, evaluated by
    paths_kernels.path_point from the path's kind, numbers and tables
    (which the ball reference's kernel reads directly)."""

    def __init__(self, kind, parameters, table=None, spline=None,
                 extend=None):
        self.kind = kind
        self.code = paths_kernels.KINDS.index(kind)
        self.parameters = np.array(
            [parameters.get(name, 0.0) for name in paths_kernels.PARAMETERS],
            dtype=float)
        self.table_s, self.table_a = (
            table if table is not None else (np.zeros(1), np.zeros(1)))
        self.knot_times, self.knots = (
            (spline.t, spline.knots) if spline is not None
            else (np.zeros(1), np.zeros((1, 4, 2))))
        # extend(t) -> the longer sinusoid table when t goes beyond it.
        self._extend = extend

    def cover(self, t):
        """Makes the tables hold the path up to time t (the sinusoid's arc
        length table grows when a run goes further than planned)."""
        if self._extend is not None:
            table = self._extend(t, self.table_s, self.table_a)
            if table is not None:
                self.table_s, self.table_a = table

    def arrays(self):
        """The path as the kernels take it (paths_kernels.PATH): (kind,
        parameters, table_s, table_a, knot_times, knots)."""
        return (self.code, self.parameters, self.table_s, self.table_a,
                self.knot_times, self.knots)

    def __call__(self, t):
        t = float(t)
        self.cover(t)
        point = paths_kernels.path_point(self.arrays(), t)
        return PathPoint(point[0:2].copy(), point[2:4].copy(),
                         float(point[4]), float(point[5]))


def make_path(config, start_xy, start_yaw, waypoints=None, duration=600.0):
    """The path of `config.kind` starting at the ball's start point."""
    x0, y0 = np.asarray(start_xy, dtype=float).tolist()
    kind = config.kind
    if kind not in paths_kernels.KINDS:
        raise ValueError(f"unknown ball path {kind!r}")
    ux, uy = math.cos(config.heading), math.sin(config.heading)
    parameters = dict(
        x0=x0, y0=y0, yaw0=float(start_yaw),
        start_time=config.start_time, ramp_time=config.ramp_time,
        speed=config.speed, ux=ux, uy=uy, nx=-uy, ny=ux,
        radius=config.radius, amplitude=config.amplitude,
        wavenumber=2 * np.pi / config.wavelength, yaw_rate=config.yaw_rate,
        acceleration=config.acceleration, top_speed=config.top_speed)
    if kind == "sinusoid":
        # Arc length -> along-axis coordinate, extended whenever a run goes
        # further than the table.
        table = _sinusoid_table(config.amplitude, config.wavelength,
                                config.speed * duration + config.wavelength)

        def extend(t, table_s, table_a):
            tau, _ = paths_kernels.eased_time(
                max(0.0, t - config.start_time), config.ramp_time)
            s = config.speed * tau
            if s <= table_s[-1]:
                return None
            while s > table_s[-1]:
                length = 2 * table_a[-1] + config.wavelength
                table_s, table_a = _sinusoid_table(
                    config.amplitude, config.wavelength, length)
            return table_s, table_a
        return Path(kind, parameters, table=table, extend=extend)
    if kind == "waypoints":
        return Path(kind, parameters, spline=WaypointSpline(waypoints))
    return Path(kind, parameters)
