"""The inflated ball's contact, from what a user reads off the box.

An air-filled ball of radius R, mass m_b and gauge pressure p (a thin wall:
I_b = 2/3 m_b R^2) is a point-contact sphere whose two kinds of pair each
get a stiffness and a dissipation from p and R (docs/model.md, "The
inflated ball"):

- on the ground the load W rests on a flat patch that the pressure carries:
  area A = W / p, radius a = sqrt(W / (pi p)); the centre drops by the cap
  height delta_g = a^2 / (2 R) = W / (2 pi R p), linear in W, so the pair's
  stiffness is k_g = 2 pi R p;
- under a foot of radius r_f the wall's tension T = p R / 2 (Laplace, a
  sphere) is pulled into a dimple of outer radius b = R (the ball's size;
  the log makes the choice weak): k_f = 2 pi T / ln(b / r_f);
- each pair is damped at the damping ratio zeta of its load on its spring
  (the robot standing on four feet): Hunt-Crossley's f = k x (1 + d xdot)
  linearized at the equilibrium sag x0 = W / k has c = W d, and
  c = 2 zeta sqrt(k W / g) gives d = 2 zeta / sqrt(g x0).

Drake combines two geometries' point-contact parameters in series,
k = k1 k2 / (k1 + k2) and d = (k2 d1 + k1 d2) / (k1 + k2), so the ball's
own (k, d) is chosen for its pair with the ground's, and the feet's for
their pair with the ball's.
"""

import dataclasses as dc
import math

from drake_ballbot.core import robot
from drake_ballbot.core.physics import GRAVITY
from drake_ballbot.world.ground import (
    GROUND_DISSIPATION,
    GROUND_STIFFNESS,
)

# The pairs are damped for the robot standing: its weight on four feet.
STANDING_FEET = 4


def ground_stiffness(radius, pressure):
    """k_g = 2 pi R p (N/m): the ball-ground pair."""
    return 2.0 * math.pi * radius * pressure


def patch_radius(load, pressure):
    """a = sqrt(W / (pi p)) (m): the flat patch that carries W."""
    return math.sqrt(load / (math.pi * pressure))


def wall_tension(radius, pressure):
    """T = p R / 2 (N/m), the membrane tension of a pressurized sphere."""
    return 0.5 * pressure * radius


def foot_stiffness(radius, pressure, foot_radius, dimple_radius=None):
    """k_f = 2 pi T / ln(b / r_f) (N/m): the wall under a disc of radius r_f;
    b (default R) the dimple's outer radius."""
    b = radius if dimple_radius is None else dimple_radius
    return (2.0 * math.pi * wall_tension(radius, pressure)
            / math.log(b / foot_radius))


def hunt_crossley_dissipation(damping_ratio, sag):
    """d = 2 zeta / sqrt(g x0) (s/m) for a load resting at the sag x0."""
    return 2.0 * damping_ratio / math.sqrt(GRAVITY * sag)


def partner_stiffness(k_pair, k_other):
    """k with k k_other / (k + k_other) = k_pair, Drake's series
    combination (needs k_pair < k_other)."""
    if not 0 < k_pair < k_other:
        raise ValueError(f"a pair stiffness of {k_pair:.4g} N/m needs a "
                         f"partner softer than {k_other:.4g} N/m")
    return k_pair * k_other / (k_other - k_pair)


def partner_dissipation(d_pair, k, k_other, d_other):
    """d with (k_other d + k d_other) / (k + k_other) = d_pair, Drake's
    series combination."""
    d = (d_pair * (k + k_other) - k * d_other) / k_other
    if d < 0:
        raise ValueError(f"a pair dissipation of {d_pair:.4g} s/m is below "
                         f"what the partner's {d_other:.4g} s/m gives")
    return d


@dc.dataclass(frozen=True)
class InflatedContact:
    """The inflated ball's pairs and the geometry properties that give them.

    Attributes:
        ground_stiffness, foot_stiffness: k_g, k_f of the pairs (N/m).
        ground_sag, foot_sag: delta_g under the robot and the ball, delta_f
            under one foot's share of the robot on `stance_feet` (m).
        patch_radius: a under the robot and the ball (m).
        ground_dissipation, foot_dissipation: the pairs' d (s/m).
        ball_stiffness, ball_dissipation: the ball geometry's own.
        feet_stiffness, feet_dissipation: the foot geometries' own.
    """
    ground_stiffness: float
    foot_stiffness: float
    ground_sag: float
    foot_sag: float
    patch_radius: float
    ground_dissipation: float
    foot_dissipation: float
    ball_stiffness: float
    ball_dissipation: float
    feet_stiffness: float
    feet_dissipation: float


def inflated_contact(ball, *, robot_mass, stance_feet, foot_radius,
                     ground_stiffness_own, ground_dissipation_own):
    """The contact of `ball` (BallConfig, kind inflated) under a robot of
    `robot_mass`, its feet's sag on `stance_feet` feet (the gait's mean),
    on a ground whose geometry has the given point stiffness and
    dissipation.  Raises ValueError when no geometry properties give the
    pairs."""
    R, p, zeta = ball.radius, ball.pressure, ball.damping_ratio
    load = (robot_mass + ball.mass) * GRAVITY
    k_g = ground_stiffness(R, p)
    k_f = foot_stiffness(R, p, foot_radius)
    sag_g = load / k_g
    sag_f = robot_mass * GRAVITY / stance_feet / k_f
    d_g = hunt_crossley_dissipation(zeta, sag_g)
    d_f = hunt_crossley_dissipation(
        zeta, robot_mass * GRAVITY / STANDING_FEET / k_f)
    k_ball = partner_stiffness(k_g, ground_stiffness_own)
    d_ball = partner_dissipation(d_g, k_ball, ground_stiffness_own,
                                 ground_dissipation_own)
    k_feet = partner_stiffness(k_f, k_ball)
    d_feet = partner_dissipation(d_f, k_feet, k_ball, d_ball)
    return InflatedContact(
        ground_stiffness=k_g, foot_stiffness=k_f, ground_sag=sag_g,
        foot_sag=sag_f, patch_radius=patch_radius(load, p),
        ground_dissipation=d_g, foot_dissipation=d_f, ball_stiffness=k_ball,
        ball_dissipation=d_ball, feet_stiffness=k_feet,
        feet_dissipation=d_feet)


def ball_load(scenario):
    """W = (robot + ball) g (N): what the ball's ground contact carries."""
    return (robot.TOTAL_MASS + scenario.ball.mass) * GRAVITY


def contact(scenario, stance_feet=STANDING_FEET):
    """The InflatedContact of the scenario's inflated ball under the
    Mini Cheetah, its feet's sag on `stance_feet` feet, on the ground's
    point contact (ground.py)."""
    return inflated_contact(
        scenario.ball, robot_mass=robot.TOTAL_MASS, stance_feet=stance_feet,
        foot_radius=robot.FOOT_RADIUS,
        ground_stiffness_own=GROUND_STIFFNESS,
        ground_dissipation_own=GROUND_DISSIPATION)
