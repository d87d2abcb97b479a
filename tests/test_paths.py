"""Ball reference paths (control/reference/paths.py make_path): the circle of
the paper, line, sinusoid, ramp, turn, hold and waypoints; their velocities are
the derivatives of their positions; read_waypoints rejects bad files."""

import dataclasses as dc

import numpy as np
import pytest

from drake_ballbot.control.reference.paths import make_path
from drake_ballbot.core.waypoints import read_waypoints
from drake_ballbot.scenario import ReferenceConfig

START = np.array([0.4, -0.3])
YAW0 = 0.25


def _config(**kwargs):
    return dc.replace(ReferenceConfig(), **kwargs)


def _check_velocity_is_derivative(path, times, h=1e-5, atol=1e-6):
    for t in times:
        fd = (path(t + h).p - path(t - h).p) / (2 * h)
        np.testing.assert_allclose(path(t).v, fd, atol=atol,
                                   err_msg=f"t = {t}")


def _check_yaw_rate_is_derivative(path, times, h=1e-5):
    for t in times:
        fd = (path(t + h).yaw - path(t - h).yaw) / (2 * h)
        assert path(t).yaw_rate == pytest.approx(fd, abs=1e-6)


def test_circle_matches_paper_equations():
    r, v, t0 = 0.7, 0.3, 1.0
    path = make_path(_config(kind="circle", radius=r, speed=v, start_time=t0,
                             ramp_time=0.0), START, YAW0)
    # The paper's equations relative to the ball's start point (the circle's
    # centre): the reference begins at start + (0, -r).
    origin = START
    np.testing.assert_allclose(path(t0).p, START + [0.0, -r], atol=1e-12)
    for t in np.linspace(t0 + 0.01, t0 + 20.0, 41):
        tau = t - t0
        theta = tau * v / r
        point = path(t)
        np.testing.assert_allclose(
            point.p - origin, [r * np.sin(theta), -r * np.cos(theta)],
            atol=1e-12)
        np.testing.assert_allclose(
            point.v, [v * np.cos(theta), v * np.sin(theta)], atol=1e-12)
        assert point.yaw == pytest.approx(YAW0 + theta, abs=1e-12)
        assert point.yaw_rate == pytest.approx(v / r, abs=1e-12)
    # Before the start: at rest.
    for t in (0.0, 0.5, t0 - 1e-9):
        np.testing.assert_allclose(path(t).p, path(t0).p, atol=1e-9)
        np.testing.assert_allclose(path(t).v, 0.0)
        assert path(t).yaw_rate == 0.0
    _check_velocity_is_derivative(path, np.linspace(t0 + 0.1, 20.0, 15))
    _check_yaw_rate_is_derivative(path, np.linspace(t0 + 0.1, 20.0, 15))


def test_circle_ease_in():
    r, v, t0, T = 0.7, 0.3, 1.0, 2.0
    path = make_path(_config(kind="circle", radius=r, speed=v, start_time=t0,
                             ramp_time=T), START, YAW0)
    # Rate rises linearly: speed v tau / T during the ramp, then v.
    for tau in (0.5, 1.0, 1.5):
        assert np.linalg.norm(path(t0 + tau).v) == pytest.approx(
            v * tau / T, abs=1e-12)
    for tau in (2.5, 6.0):
        assert np.linalg.norm(path(t0 + tau).v) == pytest.approx(v)
        assert path(t0 + tau).yaw == pytest.approx(
            YAW0 + (tau - T / 2) * v / r)
    _check_velocity_is_derivative(path, np.linspace(t0 + 0.1, 8.0, 15))


def test_line():
    v, t0, heading = 0.3, 1.0, 0.6
    u = np.array([np.cos(heading), np.sin(heading)])
    path = make_path(_config(kind="line", speed=v, start_time=t0,
                             heading=heading, ramp_time=0.0), START, YAW0)
    for t in (0.0, 0.7, 1.0):
        np.testing.assert_allclose(path(t).p, START, atol=1e-12)
    for t in (1.5, 4.0, 13.0):
        np.testing.assert_allclose(path(t).p, START + v * (t - t0) * u,
                                   atol=1e-12)
        np.testing.assert_allclose(path(t).v, v * u, atol=1e-12)
        assert path(t).yaw == YAW0 and path(t).yaw_rate == 0.0
    # With an ease-in of T: distance v tau^2 / (2T), then v (tau - T/2).
    T = 1.0
    eased = make_path(_config(kind="line", speed=v, start_time=t0,
                              heading=heading, ramp_time=T), START, YAW0)
    np.testing.assert_allclose(eased(t0 + 0.5).p,
                               START + v * 0.25 / 2 * u, atol=1e-12)
    np.testing.assert_allclose(eased(t0 + 3.0).p,
                               START + v * 2.5 * u, atol=1e-12)
    _check_velocity_is_derivative(eased, np.linspace(t0 + 0.05, 6.0, 12))


def test_sinusoid():
    v, t0, T, A, L, heading = 0.3, 1.0, 1.0, 0.5, 4.0, -0.4
    u = np.array([np.cos(heading), np.sin(heading)])
    n = np.array([-u[1], u[0]])
    path = make_path(_config(kind="sinusoid", speed=v, start_time=t0,
                             ramp_time=T, amplitude=A, wavelength=L,
                             heading=heading), START, YAW0, duration=60.0)
    np.testing.assert_allclose(path(0.0).p, START, atol=1e-12)
    times = np.linspace(t0 + T + 0.1, 40.0, 60)
    for t in times:
        point = path(t)
        d = point.p - START
        a, lateral = d @ u, d @ n
        # On the curve lateral = A sin(2 pi a / L) ...
        assert lateral == pytest.approx(A * np.sin(2 * np.pi * a / L),
                                        abs=1e-9)
        # ... moving along it at the commanded speed after the ease-in.
        assert np.linalg.norm(point.v) == pytest.approx(v, rel=1e-3)
    # Arc length travelled = v (tau - T/2).
    points = np.array([path(t).p for t in np.linspace(t0 + T, 30.0, 20001)])
    arc = np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1))
    assert arc == pytest.approx(v * (30.0 - t0 - T), rel=2e-3)
    _check_velocity_is_derivative(path, times[::6], atol=2e-3)


def test_sinusoid_runs_past_its_planned_duration():
    """A run longer than the duration the path was built for keeps moving
    along the curve at the commanded speed."""
    v, A, L = 0.3, 0.5, 4.0
    path = make_path(_config(kind="sinusoid", speed=v, start_time=0.0,
                             ramp_time=0.0, amplitude=A, wavelength=L),
                     START, YAW0, duration=5.0)
    for t in (20.0, 60.0, 200.0):
        point = path(t)
        assert np.linalg.norm(point.v) == pytest.approx(v, rel=1e-3)
        a, lateral = point.p - START
        assert lateral == pytest.approx(A * np.sin(2 * np.pi * a / L),
                                        abs=1e-9)
    later = path(200.0 + 1.0).p - path(200.0).p
    assert np.linalg.norm(later) == pytest.approx(v, rel=1e-2)


def test_ramp():
    v0, acc, top, t0 = 0.2, 0.05, 0.5, 1.0
    path = make_path(_config(kind="ramp", speed=v0, acceleration=acc,
                             top_speed=top, start_time=t0, heading=0.0),
                     START, YAW0)
    np.testing.assert_allclose(path(t0).v, 0.0)
    np.testing.assert_allclose(path(0.5).p, START)
    # A step to v0 just after the start ...
    assert path(t0 + 1e-6).v[0] == pytest.approx(v0, abs=1e-6)
    # ... then constant acceleration ...
    t_top = (top - v0) / acc
    for tau in (1.0, 3.0, 5.9):
        point = path(t0 + tau)
        assert point.v[0] == pytest.approx(v0 + acc * tau)
        assert point.p[0] - START[0] == pytest.approx(
            v0 * tau + 0.5 * acc * tau**2)
        np.testing.assert_allclose(point.p[1], START[1])
    # ... capped at the top speed.
    for tau in (t_top + 0.1, 20.0, 100.0):
        point = path(t0 + tau)
        assert point.v[0] == pytest.approx(top)
        assert point.p[0] - START[0] == pytest.approx(
            v0 * t_top + 0.5 * acc * t_top**2 + top * (tau - t_top))
    _check_velocity_is_derivative(path, t0 + np.array([0.5, 3.0, 7.0, 20.0]))


def test_turn():
    rate, t0 = 0.4, 1.0
    path = make_path(_config(kind="turn", yaw_rate=rate, start_time=t0,
                             ramp_time=0.0), START, YAW0)
    for t in (0.0, 1.0, 2.0, 7.5):
        np.testing.assert_allclose(path(t).p, START)
        np.testing.assert_allclose(path(t).v, 0.0)
        assert path(t).yaw == pytest.approx(YAW0 + rate * max(0.0, t - t0))
    assert path(3.0).yaw_rate == pytest.approx(rate)
    assert path(0.5).yaw_rate == 0.0
    eased = make_path(_config(kind="turn", yaw_rate=rate, start_time=t0,
                              ramp_time=2.0), START, YAW0)
    _check_yaw_rate_is_derivative(eased, np.linspace(1.1, 6.0, 10))


def test_hold():
    path = make_path(_config(kind="hold"), START, YAW0)
    for t in (0.0, 1.0, 50.0):
        point = path(t)
        np.testing.assert_allclose(point.p, START)
        np.testing.assert_allclose(point.v, 0.0)
        assert point.yaw == YAW0 and point.yaw_rate == 0.0
    # The returned point is a copy: changing it does not move the path.
    path(0.0).p[0] = 99.0
    np.testing.assert_allclose(path(1.0).p, START)


def test_unknown_kind():
    with pytest.raises(ValueError):
        make_path(_config(kind="spiral"), START, YAW0)


ROWS = [(0.0, 0.0, 0.0), (2.0, 0.5, 0.2), (3.0, 1.0, 1.0), (6.0, 0.0, 2.0)]


def _write(tmp_path, text, name="path.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_waypoints(tmp_path):
    csv = _write(tmp_path, "t, x, y\n" + "".join(
        f"{t}, {x}, {y}\n" for t, x, y in ROWS))
    rows = read_waypoints(csv)
    np.testing.assert_allclose(rows, ROWS)
    t0 = 1.0
    path = make_path(_config(kind="waypoints", start_time=t0), START, YAW0,
                     waypoints=rows)
    for t, x, y in ROWS:
        np.testing.assert_allclose(path(t0 + t).p, [x, y], atol=1e-12)
        assert path(t0 + t).yaw == YAW0
    # Zero velocity at the ends; held outside.
    np.testing.assert_allclose(path(t0).v, 0.0)
    np.testing.assert_allclose(path(t0 + 6.0).v, 0.0, atol=1e-12)
    np.testing.assert_allclose(path(0.0).p, ROWS[0][1:])
    np.testing.assert_allclose(path(t0 + 10.0).p, ROWS[-1][1:])
    np.testing.assert_allclose(path(t0 + 10.0).v, 0.0)
    inside = [t for t in np.linspace(t0 + 0.05, t0 + 5.95, 40)
              if min(abs(t - t0 - r[0]) for r in ROWS) > 1e-3]
    _check_velocity_is_derivative(path, inside, h=1e-6, atol=1e-5)
    # C1: velocity continuous across an interior waypoint.
    np.testing.assert_allclose(path(t0 + 2.0 - 1e-7).v,
                               path(t0 + 2.0 + 1e-7).v, atol=1e-5)


@pytest.mark.parametrize("text, message", [
    ("time,x,y\n0,0,0\n1,1,1\n", "header"),
    ("t,x\n0,0\n1,1\n", "header"),
    ("", "header"),
    ("t,x,y\n0,0,0\n0,1,1\n", "increase"),
    ("t,x,y\n0,0,0\n2,1,1\n1,2,2\n", "increase"),
    ("t,x,y\n0,0,0\n", "two"),
])
def test_read_waypoints_rejects_bad_files(tmp_path, text, message):
    with pytest.raises(ValueError) as error:
        read_waypoints(_write(tmp_path, text))
    assert message in str(error.value)


def test_waypoints_are_the_catmull_rom_hermite_curve(tmp_path):
    """The spline's tangents and a mid-segment point, by hand: tangent
    (p_i+1 - p_i-1) / (t_i+1 - t_i-1) at an interior waypoint, and at the
    middle of a segment of length h the Hermite value
    (p_i + p_i+1) / 2 + h (m_i - m_i+1) / 8."""
    rows = np.array(ROWS)
    path = make_path(_config(kind="waypoints", start_time=0.0), START, YAW0,
                     waypoints=rows)
    t, p = rows[:, 0], rows[:, 1:]
    m = np.zeros_like(p)
    m[1:-1] = (p[2:] - p[:-2]) / (t[2:] - t[:-2])[:, None]
    for i in (1, 2):
        np.testing.assert_allclose(path(t[i]).v, m[i], atol=1e-12)
    for i in range(len(t) - 1):
        h = t[i + 1] - t[i]
        mid = path(t[i] + h / 2)
        np.testing.assert_allclose(
            mid.p, (p[i] + p[i + 1]) / 2 + h * (m[i] - m[i + 1]) / 8,
            atol=1e-12)
        # dp/dt = 1.5 (p_i+1 - p_i) / h - (m_i + m_i+1) / 4 at the middle.
        np.testing.assert_allclose(
            mid.v, 1.5 * (p[i + 1] - p[i]) / h - (m[i] + m[i + 1]) / 4,
            atol=1e-12)
