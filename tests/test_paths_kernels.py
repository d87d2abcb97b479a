"""The path kernel (control/reference/paths_kernels.py, through
paths.make_path) against each path's closed form written out here, on random
paths and times: the ease-in's path time (integral of a rate rising linearly
over ramp_time), the line, circle, turn, ramp and hold; the sinusoid's point on
its curve, moving along it at the eased speed; the waypoint spline as the
Hermite form of its segment."""

import bisect
import dataclasses as dc
import math

import numpy as np
import pytest

from drake_ballbot.control.reference.paths import make_path
from drake_ballbot.control.reference.paths_kernels import eased_time
from drake_ballbot.scenario import ReferenceConfig


def _eased(tau, ramp):
    """(s, ds/dtau): the integral of min(tau / ramp, 1)."""
    if tau <= 0:
        return 0.0, 0.0
    if ramp <= 0 or tau >= ramp:
        return tau - ramp / 2 if ramp > 0 else tau, 1.0
    return tau**2 / (2 * ramp), tau / ramp


def _random(rng, kind):
    config = dc.replace(
        ReferenceConfig(), kind=kind, start_time=float(rng.uniform(0, 2)),
        ramp_time=float(rng.choice([0.0, rng.uniform(0.1, 3)])),
        speed=float(rng.uniform(0.05, 1.0)),
        heading=float(rng.uniform(-np.pi, np.pi)),
        radius=float(rng.uniform(0.2, 2.0)),
        amplitude=float(rng.uniform(0.1, 1.0)),
        wavelength=float(rng.uniform(1.0, 5.0)),
        yaw_rate=float(rng.uniform(-1, 1)),
        acceleration=float(rng.uniform(0.0, 0.3)),
        top_speed=float(rng.uniform(0.0, 1.5)))
    return config, rng.normal(size=2), float(rng.uniform(-np.pi, np.pi))


def test_eased_time_is_the_integral_of_its_rate():
    rng = np.random.default_rng(31)
    for _ in range(200):
        tau, ramp = rng.uniform(-1, 5), rng.choice([0.0, rng.uniform(0, 3)])
        np.testing.assert_allclose(eased_time(tau, ramp), _eased(tau, ramp),
                                   rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("kind", ["hold", "line", "circle", "turn", "ramp"])
def test_closed_form_paths(kind):
    rng = np.random.default_rng(32)
    for _ in range(10):
        config, start, yaw0 = _random(rng, kind)
        u = np.array([math.cos(config.heading), math.sin(config.heading)])
        path = make_path(config, start, yaw0)
        for t in rng.uniform(0.0, 20.0, size=20):
            tau = max(t - config.start_time, 0.0)
            s, rate = _eased(tau, config.ramp_time)
            p, v, yaw, yaw_rate = start, np.zeros(2), yaw0, 0.0
            if kind == "line":
                p, v = start + config.speed * s * u, config.speed * rate * u
            elif kind == "circle":
                r, w = config.radius, config.speed / config.radius
                theta = w * s
                p = start + r * np.array([np.sin(theta), -np.cos(theta)])
                v = config.speed * rate * np.array([np.cos(theta),
                                                    np.sin(theta)])
                yaw, yaw_rate = yaw0 + theta, w * rate
            elif kind == "turn":
                yaw, yaw_rate = (yaw0 + config.yaw_rate * s,
                                 config.yaw_rate * rate)
            elif kind == "ramp" and tau > 0:
                v0, a, top = (config.speed, config.acceleration,
                              config.top_speed)
                # Speed v0 + a tau up to max(top, v0) (a step to v0 when
                # a = 0), its integral the distance.
                cap = max(top, v0) if a > 0 else v0
                t_top = (cap - v0) / a if a > 0 else 0.0
                if tau < t_top:
                    speed, distance = v0 + a * tau, v0 * tau + a * tau**2 / 2
                else:
                    speed = cap
                    distance = (v0 * t_top + a * t_top**2 / 2
                                + cap * (tau - t_top))
                p, v = start + distance * u, speed * u
            point = path(t)
            np.testing.assert_allclose(point.p, p, rtol=1e-12, atol=1e-12)
            np.testing.assert_allclose(point.v, v, rtol=1e-12, atol=1e-12)
            assert point.yaw == pytest.approx(yaw, rel=1e-12, abs=1e-12)
            assert point.yaw_rate == pytest.approx(yaw_rate, abs=1e-12)


def test_sinusoid_point_on_its_curve_at_the_eased_speed():
    rng = np.random.default_rng(33)
    for _ in range(5):
        config, start, yaw0 = _random(rng, "sinusoid")
        u = np.array([math.cos(config.heading), math.sin(config.heading)])
        n = np.array([-u[1], u[0]])
        k = 2 * np.pi / config.wavelength
        path = make_path(config, start, yaw0, duration=30.0)
        for t in rng.uniform(0.0, 40.0, size=20):
            tau = max(t - config.start_time, 0.0)
            s, rate = _eased(tau, config.ramp_time)
            point = path(t)
            a, lateral = (point.p - start) @ u, (point.p - start) @ n
            assert lateral == pytest.approx(
                config.amplitude * np.sin(k * a), abs=1e-9)
            tangent = u + config.amplitude * k * np.cos(k * a) * n
            np.testing.assert_allclose(
                point.v, config.speed * rate * tangent
                / np.linalg.norm(tangent), atol=1e-12)
            # The arc length from the start is the eased distance (the
            # arc-length table is a trapezoid rule).
            along = np.linspace(0.0, a, 4001)
            arc = np.trapezoid(np.sqrt(1 + (config.amplitude * k * np.cos(
                k * along))**2), along)
            assert arc == pytest.approx(config.speed * s, rel=1e-3,
                                        abs=1e-4)
            assert point.yaw == yaw0


def test_waypoints_are_the_hermite_form_of_their_segment():
    rng = np.random.default_rng(34)
    times = np.cumsum(rng.uniform(0.5, 2.0, size=6)) - 0.5
    rows = np.column_stack([times, rng.normal(size=(6, 2))])
    config = dc.replace(ReferenceConfig(), kind="waypoints",
                        start_time=0.7)
    path = make_path(config, (0.0, 0.0), 0.2, waypoints=rows)
    t_w, p_w = rows[:, 0], rows[:, 1:]
    m = np.zeros_like(p_w)
    m[1:-1] = (p_w[2:] - p_w[:-2]) / (t_w[2:] - t_w[:-2])[:, None]
    for t in rng.uniform(-1.0, times[-1] + 2.0, size=200):
        tau = max(t - config.start_time, 0.0)
        if tau <= t_w[0]:
            p, v = p_w[0], np.zeros(2)
        elif tau >= t_w[-1]:
            p, v = p_w[-1], np.zeros(2)
        else:
            i = bisect.bisect_right(list(t_w), tau) - 1
            h = t_w[i + 1] - t_w[i]
            s = (tau - t_w[i]) / h
            p = ((2 * s**3 - 3 * s**2 + 1) * p_w[i]
                 + (s**3 - 2 * s**2 + s) * h * m[i]
                 + (-2 * s**3 + 3 * s**2) * p_w[i + 1]
                 + (s**3 - s**2) * h * m[i + 1])
            v = ((6 * s**2 - 6 * s) * p_w[i] / h
                 + (3 * s**2 - 4 * s + 1) * m[i]
                 + (-6 * s**2 + 6 * s) * p_w[i + 1] / h
                 + (3 * s**2 - 2 * s) * m[i + 1])
        point = path(t)
        np.testing.assert_allclose(point.p, p, atol=1e-12)
        np.testing.assert_allclose(point.v, v, atol=1e-12)
