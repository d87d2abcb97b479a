"""One mechanism per switch, and no silent no-op (docs/design.md
"Mechanisms").

Each part of PARTS, switched alone on the scenario its `shown_on` names
(added to the proposed controller there when off, ablated when on),
changes the closed loop's state by more than 1e-6 within the seconds it
names: a switch that changes nothing fails here.  A request for a part
that cannot act in the requested configuration is refused with a line
that says why (the CLI's exit 2 is in test_cli.py)."""

import numpy as np
import pytest

from conftest import DIAGRAMS
from drake_ballbot.control.controller import controller_parts
from drake_ballbot.scenario import PARTS, ScenarioError, load_scenario
from drake_ballbot.run.simulation import simulate

THRESHOLD = 1e-6
QUIET = ["output.replay=false", "output.plots=false"]


def _states(scenario_name, overrides, duration):
    scenario = load_scenario(DIAGRAMS / f"{scenario_name}.yaml",
                             [*QUIET, *overrides])
    log = simulate(scenario, duration=duration).log
    return np.hstack([log["robot_state"], log["ball_state"]])


def _switched(part):
    """The overrides of part.shown_on with the part switched from what
    the proposed controller has there."""
    name, overrides, _ = part.shown_on
    scenario = load_scenario(DIAGRAMS / f"{name}.yaml", list(overrides))
    on = controller_parts(scenario)[part.name]
    key = "ablate" if on else "add"
    current = list(getattr(scenario.controller, key))
    names = ",".join(current + [part.name])
    return [*overrides, f"controller.{key}=[{names}]"]


_BASES = {}


def _base(part):
    name, overrides, duration = part.shown_on
    key = (name, tuple(overrides), duration)
    if key not in _BASES:
        _BASES[key] = _states(name, list(overrides), duration)
    return _BASES[key]


@pytest.mark.parametrize("part", PARTS, ids=[p.name for p in PARTS])
def test_each_switch_changes_the_run_where_its_documentation_says(part):
    name, _, duration = part.shown_on
    base = _base(part)
    switched = _states(name, _switched(part), duration)
    n = min(len(base), len(switched))
    difference = np.max(np.abs(base[:n] - switched[:n]))
    assert difference > THRESHOLD, (
        f"{part.name} on {part.shown_on}: the state moved by {difference:g}")


def _refused(overrides, *fragments):
    scenario = load_scenario(DIAGRAMS / "ball_circle.yaml",
                             [*QUIET, *overrides])
    with pytest.raises(ScenarioError) as error:
        simulate(scenario, duration=0.01)
    message = str(error.value)
    assert "\n" not in message
    for fragment in fragments:
        assert fragment in message, message


def test_a_part_without_what_it_works_through_is_refused():
    _refused(["controller.kind=baseline", "controller.add=[force_split]"],
             "force_split", "needs equivalent_mass")
    _refused(["controller.add=[ball_task]"], "ball_task",
             "needs rolling_contact")
    _refused(["controller.kind=baseline",
              "controller.add=[acceleration_feedforward]"],
             "acceleration_feedforward", "all off")


def test_ablating_what_another_part_needs_is_refused():
    _refused(["controller.ablate=[equivalent_mass]"], "force_split",
             "switch it off too")


def test_a_part_on_a_path_that_never_accelerates_is_refused():
    scenario = load_scenario(DIAGRAMS / "ball_hold.yaml",
                             [*QUIET, "controller.ablate=[lean_feedforward]"])
    with pytest.raises(ScenarioError, match="never accelerates"):
        simulate(scenario, duration=0.01)


def test_a_part_scaled_by_zero_is_refused():
    _refused(["controller.add=[stance_damping]",
              "controller.wbic.stance_damping=0"], "stance_damping", "is 0")
    _refused(["controller.add=[horizontal_force_weight]",
              "controller.mpc.horizontal_force_weight=0"],
             "horizontal_force_weight", "is 0")


def test_parts_on_flat_ground_are_refused():
    scenario = load_scenario(DIAGRAMS / "flat_trot.yaml",
                             [*QUIET, "controller.add=[stance_damping]"])
    with pytest.raises(ScenarioError, match="on the ball only"):
        simulate(scenario, duration=0.01)


def test_the_default_parts_of_each_kind_can_act_on_the_circle():
    # All but the rocking schedule, which scales the damping by the ball's
    # rocking frequency against the paper ball's: on the paper's ball its
    # factor is 1 by construction (its switch is shown on a light ball).
    from drake_ballbot.control.controller import idle_parts
    from drake_ballbot.run.simulation import ball_parameters
    for kind in ("proposed", "paper", "baseline"):
        scenario = load_scenario(DIAGRAMS / "ball_circle.yaml",
                                 [f"controller.kind={kind}"])
        parts = controller_parts(scenario)
        idle = idle_parts(scenario, ball_parameters(scenario), parts)
        assert set(idle) == ({"rocking_schedule"} if parts[
            "rocking_schedule"] else set()), kind
