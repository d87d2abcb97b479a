"""Loading: a scenario file (or parsed YAML) to a validated Scenario.

    load_scenario(path, overrides) -> Scenario
    scenario_from_data(data) -> Scenario
    dump_scenario(scenario) -> YAML text (round-trips)
"""

from pathlib import Path

from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed
import yaml

from drake_ballbot.scenario.controller import with_kind_defaults
from drake_ballbot.scenario.overrides import (
    apply_override,
    follow_support_change,
)
from drake_ballbot.scenario.schema import (
    NOT_FROM_YAML,
    Scenario,
    ScenarioError,
)
from drake_ballbot.scenario.validation import check_tree, validate
from drake_ballbot.scenario.yaml_text import parse_yaml


def load_scenario(path, overrides=()):
    """Loads a scenario file and applies dotted `KEY=VALUE` overrides."""
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"{path}: no such scenario file")
    try:
        data = parse_yaml(path.read_text())
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" (line {mark.line + 1})" if mark else ""
        raise ScenarioError(f"{path}: not valid YAML{where}") from None
    except (OSError, UnicodeDecodeError) as e:
        raise ScenarioError(f"{path}: cannot be read ({e})") from None
    if data is None:  # an empty file: all defaults
        data = {}
    if not isinstance(data, dict):
        raise ScenarioError(f"{path}: the top level must be a mapping of keys")
    had_ball = data.get("ball") is not None
    for override in overrides:
        apply_override(data, override, path)
    follow_support_change(data, had_ball, overrides)
    return scenario_from_data(data, origin=str(path), name=path.stem,
                              source_dir=str(path.parent.resolve()))


def scenario_from_data(data, *, origin="<data>", name="", source_dir="."):
    """Builds and validates a Scenario from a plain dict (parsed YAML)."""
    check_tree(data, Scenario, "", origin)
    data = with_kind_defaults(data)
    scenario = yaml_load_typed(schema=Scenario, data=yaml.safe_dump(data))
    scenario.name = name
    scenario.source_dir = source_dir
    if not scenario.reference.kind:
        scenario.reference.kind = "velocity" if scenario.ball is None else (
            "hold")
    validate(scenario, origin)
    return scenario


def dump_scenario(scenario):
    """YAML text of a scenario; `scenario_from_data` of it round-trips."""
    text = yaml_dump_typed(scenario)
    data = yaml.safe_load(text)
    for key in NOT_FROM_YAML:
        data.pop(key, None)
    return yaml.safe_dump(data, sort_keys=False)

