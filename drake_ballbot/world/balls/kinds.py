"""What each kind of ball is to the rest of the world: its kind, its
rotational inertia, and where the standing robot's weight puts the ground
and the feet (loaded_radii): R and R for the rigid ball, the pressure's
sags for the inflated one (inflated.py), Hertz's for the FEM ball
(deformable.py)."""

from drake_ballbot.world.balls import deformable, inflated


def is_inflated(scenario):
    return scenario.ball is not None and scenario.ball.kind == "inflated"


def is_deformable(scenario):
    return scenario.ball is not None and scenario.ball.kind == "deformable"


def ball_rotational_inertia(ball):
    """I_b about the centre (scalar) for a solid or shell ball; for the FEM
    ball its mesh's, as Drake's dynamics see a rigid rotation, about the
    rolling (x, y) axes."""
    if ball.kind == "deformable":
        I_B = deformable.mesh_rotational_inertia(
            ball.radius, ball.mass, deformable.fem_resolution_hint(ball))
        return 0.5 * (I_B[0, 0] + I_B[1, 1])
    factor = 2.0 / 3.0 if ball.shell else 2.0 / 5.0
    return factor * ball.mass * ball.radius**2


def loaded_radii(scenario, stance_feet=inflated.STANDING_FEET):
    """(rolling radius, feet's surface radius): the ball centre's height
    above the ground and the feet's distance from the centre less
    FOOT_RADIUS, under the robot on `stance_feet` feet; (R, R) for a rigid
    ball; Hertz's sags for the deformable one (fem_sags)."""
    R = scenario.ball.radius
    if is_deformable(scenario):
        ground, foot = deformable.fem_sags(scenario, stance_feet)
        return R - ground, R - foot
    if not is_inflated(scenario):
        return R, R
    contact = inflated.contact(scenario, stance_feet)
    return R - contact.ground_sag, R - contact.foot_sag
