"""Swing-foot trajectories (control/feet/swing.py swing_point): end points with
zero velocity, apex height at mid-swing, and velocity/acceleration that are
the time derivatives of the position."""

import numpy as np
import pytest

from oracles.feet import smoothstep, swing_point


CASES = [
    (np.array([0.1, -0.2, 0.02]), np.array([0.25, -0.15, 0.02]), 0.13, 0.06),
    (np.array([0.0, 0.0, 1.05]), np.array([0.1, 0.05, 1.01]), 0.2, 0.05),
    (np.array([0.3, 0.1, 0.9]), np.array([0.2, 0.12, 0.97]), 0.1, 0.08),
]


@pytest.mark.parametrize("p0, pf, T, h", CASES)
def test_end_points_and_zero_velocity(p0, pf, T, h):
    p, v, _ = swing_point(p0, pf, 0.0, T, h)
    np.testing.assert_allclose(p, p0, atol=1e-12)
    np.testing.assert_allclose(v, 0.0, atol=1e-12)
    p, v, _ = swing_point(p0, pf, 1.0, T, h)
    np.testing.assert_allclose(p, pf, atol=1e-12)
    np.testing.assert_allclose(v, 0.0, atol=1e-12)
    # Phases outside [0, 1] clamp to the ends.
    np.testing.assert_allclose(swing_point(p0, pf, -0.3, T, h)[0], p0)
    np.testing.assert_allclose(swing_point(p0, pf, 1.4, T, h)[0], pf)


@pytest.mark.parametrize("p0, pf, T, h", CASES)
def test_apex_at_half_phase(p0, pf, T, h):
    p, v, _ = swing_point(p0, pf, 0.5, T, h)
    apex = max(p0[2], pf[2]) + h
    assert p[2] == pytest.approx(apex, abs=1e-12)
    assert v[2] == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(p[:2], 0.5 * (p0[:2] + pf[:2]), atol=1e-12)
    # The apex is the highest point of the swing.
    heights = [swing_point(p0, pf, s, T, h)[0][2]
               for s in np.linspace(0, 1, 101)]
    assert max(heights) == pytest.approx(apex, abs=1e-12)


@pytest.mark.parametrize("p0, pf, T, h", CASES)
def test_derivatives_match_finite_differences(p0, pf, T, h):
    dt = 1e-6
    for phi in np.linspace(0.02, 0.98, 25):
        if abs(phi - 0.5) < 0.01:
            continue  # the vertical acceleration jumps at the apex
        t = phi * T
        p, v, a = swing_point(p0, pf, phi, T, h)
        p_plus, v_plus, _ = swing_point(p0, pf, (t + dt) / T, T, h)
        p_minus, v_minus, _ = swing_point(p0, pf, (t - dt) / T, T, h)
        np.testing.assert_allclose(v, (p_plus - p_minus) / (2 * dt),
                                   rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(a, (v_plus - v_minus) / (2 * dt),
                                   rtol=1e-5, atol=1e-4)


@pytest.mark.parametrize("p0, pf, T, h", CASES)
def test_velocity_integrates_to_displacement(p0, pf, T, h):
    phases = np.linspace(0.0, 1.0, 20001)
    v = np.array([swing_point(p0, pf, s, T, h)[1] for s in phases])
    displacement = np.trapezoid(v, phases * T, axis=0)
    np.testing.assert_allclose(displacement, pf - p0, atol=1e-7)


def test_smoothstep():
    s, ds, dds = smoothstep(np.array([0.0, 0.5, 1.0]))
    np.testing.assert_allclose(s, [0.0, 0.5, 1.0])
    np.testing.assert_allclose(ds, [0.0, 1.5, 0.0])
    np.testing.assert_allclose(dds, [6.0, 0.0, -6.0])


@pytest.mark.parametrize("p0, pf, T, h", CASES)
def test_moving_end_points(p0, pf, T, h):
    """With lift-off and touch-down velocities v0, vf the horizontal path
    leaves with v0, lands with vf, passes the Hermite midpoint
    (p0 + pf) / 2 + T (v0 - vf) / 8 and its derivatives are the position's;
    the height profile is the same as at rest."""
    v0, vf = np.array([0.4, -0.3, 0.0]), np.array([-0.2, 0.5, 0.0])
    _, v, _ = swing_point(p0, pf, 0.0, T, h, v0=v0, vf=vf)
    np.testing.assert_allclose(v, v0, atol=1e-12)
    _, v, _ = swing_point(p0, pf, 1.0, T, h, v0=v0, vf=vf)
    np.testing.assert_allclose(v, vf, atol=1e-12)
    p, _, _ = swing_point(p0, pf, 0.5, T, h, v0=v0, vf=vf)
    np.testing.assert_allclose(p[:2], (p0[:2] + pf[:2]) / 2
                               + T * (v0[:2] - vf[:2]) / 8, atol=1e-12)
    dt = 1e-6
    for phi in (0.1, 0.3, 0.7, 0.9):
        moving = swing_point(p0, pf, phi, T, h, v0=v0, vf=vf)
        at_rest = swing_point(p0, pf, phi, T, h)
        for k in range(3):
            assert moving[k][2] == pytest.approx(at_rest[k][2], abs=1e-12)
        t = phi * T
        plus = swing_point(p0, pf, (t + dt) / T, T, h, v0=v0, vf=vf)
        minus = swing_point(p0, pf, (t - dt) / T, T, h, v0=v0, vf=vf)
        for k in (0, 1):
            np.testing.assert_allclose(moving[k + 1],
                                       (plus[k] - minus[k]) / (2 * dt),
                                       rtol=1e-5, atol=1e-4)
