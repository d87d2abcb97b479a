"""The simulated world's checks of a scenario: what the scenario's own
validation (scenario/validation.py: keys, types, values) cannot know
without the world's physics.

    check_world(scenario, origin) raises ScenarioError, one line naming
    the key, when
      - no geometry properties give the inflated ball's contact at its
        pressure (inflated.contact),
      - the FEM ball's mesh is too fine to run or too coarse to be a ball,
        or its plant is one SAP cannot serve (deformable.py's guards),
      - there is no starting stance: a foot beyond the ball's edge or out
        of the legs' reach (stance.nominal_stance).

A controller loads its scenario without the simulated world; whatever
builds one (run/: `run.scenarios.load_scenario`, `simulate`) runs these
checks first.
"""

from drake_ballbot.core.errors import ScenarioError
from drake_ballbot.world.balls import deformable, inflated
from drake_ballbot.world.stance import nominal_stance


def check_world(s, origin="<scenario>"):
    """Refuses a scenario the world cannot be built for, with a one-line
    ScenarioError."""
    b = s.ball
    if b is not None and b.kind == "inflated":
        try:
            inflated.contact(s)
        except ValueError as e:
            raise ScenarioError(f"{origin}: ball.pressure = {b.pressure!r}: "
                                f"{e}") from None
    if b is not None and b.kind == "deformable":
        deformable.check_resolution(
            b.radius, deformable.fem_resolution_hint(b), origin)
        deformable.check_contact_approximation(
            s.plant.discrete_contact_approximation, s.plant.time_step, origin)
    try:
        nominal_stance(s)
    except ValueError as e:
        raise ScenarioError(
            f"{origin}: initial.robot_offset = {s.initial.robot_offset} "
            f"(initial.stance_height {s.initial.stance_height}): no starting "
            f"stance: {e}") from None
