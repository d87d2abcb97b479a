"""Ball reference paths: functions of time giving the ball centre's
reference position and velocity (xy, W) and the robot's yaw reference.

`make_path(reference_config, start_xy, start_yaw, waypoints)` returns a
callable path(t) -> PathPoint.  Paths start moving at
`reference.start_time`; line, sinusoid and circle ease in over
`reference.ramp_time` (their time runs at a rate rising linearly from 0 to 1),
the ramp path steps to its speed as in the paper's speed experiment.

The reference evaluates its path three times per control tick (the point
and a central difference for the acceleration), so the paths do their
scalar arithmetic on floats (math) and build each returned vector once:
numpy costs about a microsecond per call on these 2-vectors.
"""

import bisect
import dataclasses as dc
import csv
import math

import numpy as np


@dc.dataclass
class PathPoint:
    p: np.ndarray        # ball centre xy (2)
    v: np.ndarray        # ball centre velocity xy (2)
    yaw: float           # robot yaw reference
    yaw_rate: float


def _eased_time(tau, ramp_time):
    """Path time and its rate for a rate rising linearly over ramp_time."""
    if tau <= 0:
        return 0.0, 0.0
    if ramp_time <= 0 or tau >= ramp_time:
        return tau - 0.5 * max(ramp_time, 0.0), 1.0
    return tau * tau / (2 * ramp_time), tau / ramp_time


def read_waypoints(path):
    """Rows (t, x, y) of a CSV file with a header naming t, x, y (x, y in
    the world frame, t from the path's start time).  Raises ValueError with
    a one-line reason for anything else."""
    try:
        with open(path, newline="") as f:
            reader = csv.reader(f)
            header = [name.strip() for name in next(reader, [])]
            if not {"t", "x", "y"} <= set(header):
                raise ValueError(f"{path}: the header must name columns "
                                 "t,x,y")
            columns = [header.index(name) for name in ("t", "x", "y")]
            rows = []
            for line, row in enumerate(reader, start=2):
                if not any(cell.strip() for cell in row):
                    continue
                if len(row) != len(header):
                    raise ValueError(f"{path}: line {line} has {len(row)} "
                                     f"values, the header {len(header)}")
                try:
                    values = [float(row[c]) for c in columns]
                except ValueError:
                    raise ValueError(f"{path}: line {line}: not numbers: "
                                     f"{','.join(row)}") from None
                if not all(np.isfinite(values)):
                    raise ValueError(f"{path}: line {line}: values must be "
                                     "finite")
                rows.append(values)
    except (OSError, UnicodeDecodeError) as e:
        raise ValueError(f"{path}: cannot be read ({e})") from None
    rows = np.array(rows).reshape(-1, 3)
    if rows.shape[0] < 2:
        raise ValueError(f"{path}: needs at least two waypoints")
    if np.any(np.diff(rows[:, 0]) <= 0):
        raise ValueError(f"{path}: waypoint times must increase")
    return rows


class WaypointSpline:
    """C1 cubic Hermite (Catmull-Rom on non-uniform times) through (t, x, y)
    with zero velocity at both ends; holds the end points outside."""

    def __init__(self, rows):
        self.t = rows[:, 0]
        self.p = rows[:, 1:3]
        n = len(self.t)
        self.m = np.zeros_like(self.p)
        for i in range(1, n - 1):
            self.m[i] = ((self.p[i + 1] - self.p[i - 1])
                         / (self.t[i + 1] - self.t[i - 1]))
        self._times = self.t.tolist()  # for bisect, as floats
        # Segment i's knots (p_i, h m_i, p_i+1, h m_i+1), rows of a (4, 2)
        # matrix that the Hermite basis multiplies.
        self._knots = [np.array([self.p[i], (self.t[i + 1] - self.t[i])
                                 * self.m[i], self.p[i + 1],
                                 (self.t[i + 1] - self.t[i]) * self.m[i + 1]])
                       for i in range(n - 1)]

    def __call__(self, t):
        times = self._times
        if t <= times[0]:
            return self.p[0].copy(), np.zeros(2)
        if t >= times[-1]:
            return self.p[-1].copy(), np.zeros(2)
        # The segment [t_i, t_i+1) holding t.
        i = bisect.bisect_right(times, t) - 1
        h = times[i + 1] - times[i]
        s = (t - times[i]) / h
        s2, s3 = s**2, s**3
        # Rows: the basis (h00, h10, h01, h11) and its derivative in time.
        basis = np.array([
            [2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s, -2 * s3 + 3 * s2,
             s3 - s2],
            [(6 * s2 - 6 * s) / h, (3 * s2 - 4 * s + 1) / h,
             (-6 * s2 + 6 * s) / h, (3 * s2 - 2 * s) / h]])
        p, v = basis @ self._knots[i]
        return p, v


def _sinusoid_table(amplitude, wavelength, length):
    """Along-axis coordinate a as a function of arc length s (tables)."""
    a = np.linspace(0.0, length, max(200, int(length * 200)))
    slope = amplitude * 2 * np.pi / wavelength * np.cos(2 * np.pi * a
                                                        / wavelength)
    ds = np.sqrt(1 + slope**2)
    s = np.concatenate([[0.0], np.cumsum(0.5 * (ds[1:] + ds[:-1])
                                         * np.diff(a))])
    return s, a


def make_path(config, start_xy, start_yaw, waypoints=None, duration=600.0):
    """The path of `config.kind` starting at the ball's start point."""
    start = np.asarray(start_xy, dtype=float)
    x0, y0 = start.tolist()
    kind = config.kind
    u = np.array([np.cos(config.heading), np.sin(config.heading)])
    n = np.array([-u[1], u[0]])
    (ux, uy), (nx, ny) = u.tolist(), n.tolist()

    def timed(t):
        return max(0.0, t - config.start_time)

    if kind == "hold":
        return lambda t: PathPoint(start.copy(), np.zeros(2), start_yaw, 0.0)
    if kind == "line":
        def line(t):
            s, rate = _eased_time(timed(t), config.ramp_time)
            distance, speed = config.speed * s, config.speed * rate
            return PathPoint(np.array([x0 + distance * ux,
                                       y0 + distance * uy]),
                             np.array([speed * ux, speed * uy]), start_yaw,
                             0.0)
        return line
    if kind == "sinusoid":
        k = 2 * np.pi / config.wavelength
        # Arc length -> along-axis coordinate, extended whenever a run goes
        # further than the table.
        table = [_sinusoid_table(config.amplitude, config.wavelength,
                                 config.speed * duration + config.wavelength)]

        def along_axis(s):
            while s > table[0][0][-1]:
                length = 2 * table[0][1][-1] + config.wavelength
                table[0] = _sinusoid_table(config.amplitude,
                                           config.wavelength, length)
            return float(np.interp(s, *table[0]))

        def sinusoid(t):
            tau, rate = _eased_time(timed(t), config.ramp_time)
            a = along_axis(config.speed * tau)
            slope = config.amplitude * k * math.cos(k * a)
            da = config.speed * rate / math.sqrt(1 + slope**2)
            # p = start + a u + amplitude sin(k a) n, v = da (u + slope n).
            offset = config.amplitude * math.sin(k * a)
            p = np.array([x0 + a * ux + offset * nx, y0 + a * uy + offset * ny])
            v = np.array([da * (ux + slope * nx), da * (uy + slope * ny)])
            return PathPoint(p, v, start_yaw, 0.0)
        return sinusoid
    if kind == "circle":
        r, v = config.radius, config.speed

        def circle(t):
            tau, rate = _eased_time(timed(t), config.ramp_time)
            theta = tau * v / r
            c, s = math.cos(theta), math.sin(theta)
            # p = start + r (sin, -cos), v = speed (cos, sin).
            speed = v * rate
            return PathPoint(np.array([x0 + r * s, y0 - r * c]),
                             np.array([speed * c, speed * s]),
                             start_yaw + theta, rate * v / r)
        return circle
    if kind == "turn":
        def turn(t):
            tau, rate = _eased_time(timed(t), config.ramp_time)
            return PathPoint(start.copy(), np.zeros(2),
                             start_yaw + config.yaw_rate * tau,
                             config.yaw_rate * rate)
        return turn
    if kind == "ramp":
        v0, acc, top = config.speed, config.acceleration, config.top_speed

        def ramp(t):
            tau = timed(t)
            if tau <= 0:
                return PathPoint(start.copy(), np.zeros(2), start_yaw, 0.0)
            t_top = (top - v0) / acc if acc > 0 and top > v0 else 0.0
            if tau < t_top:
                speed = v0 + acc * tau
                s = v0 * tau + 0.5 * acc * tau**2
            else:
                speed = max(top, v0) if acc > 0 else v0
                s = v0 * t_top + 0.5 * acc * t_top**2 + speed * (tau - t_top)
            return PathPoint(start + s * u, speed * u, start_yaw, 0.0)
        return ramp
    if kind == "waypoints":
        spline = WaypointSpline(waypoints)

        def through_waypoints(t):
            p, v = spline(timed(t))
            return PathPoint(p, v, start_yaw, 0.0)
        return through_waypoints
    raise ValueError(f"unknown ball path {kind!r}")
