"""A scenario to simulate: its own checks (scenario/: keys, types, values)
and then the simulated world's (world/checks.py: the inflated ball's
contact, the FEM mesh, the starting stance), each refusing with one line
that names the file and the key.

    load_scenario(path, overrides) -> Scenario
    scenario_from_data(data, origin=..., name=..., source_dir=...)

What `ballbot` (run, list, diagram) and the sweeps load.  A Scenario from
`drake_ballbot.scenario` itself, which a controller alone may load, gets the
world's checks when `build_simulation` builds it.
"""

from pathlib import Path

from drake_ballbot.scenario import loading
from drake_ballbot.world.checks import check_world


def load_scenario(path, overrides=()):
    """scenario.load_scenario, then check_world."""
    scenario = loading.load_scenario(path, overrides)
    check_world(scenario, str(Path(path)))
    return scenario


def scenario_from_data(data, *, origin="<data>", name="", source_dir="."):
    """scenario.scenario_from_data, then check_world."""
    scenario = loading.scenario_from_data(data, origin=origin, name=name,
                                          source_dir=source_dir)
    check_world(scenario, origin)
    return scenario
