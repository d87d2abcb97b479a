"""Loading: a scenario file (or parsed YAML) to a validated Scenario.

    load_scenario(path, overrides) -> Scenario
    scenario_from_data(data) -> Scenario
    dump_scenario(scenario) -> YAML text (round-trips)
"""

import copy
from pathlib import Path

from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed
import yaml

from drake_ballbot.scenario import controller as rules
from drake_ballbot.scenario.controller import with_kind_defaults
from drake_ballbot.scenario.kinds import (
    check_used,
    drop_left_behind,
    unused_keys,
)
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
    given = copy.deepcopy(data)
    for override in overrides:
        apply_override(data, override, path)
    follow_support_change(data, had_ball, overrides)
    if overrides:
        drop_left_behind(data, given, overrides)
    return scenario_from_data(data, origin=str(path), name=path.stem,
                              source_dir=str(path.parent.resolve()))


def scenario_from_data(data, *, origin="<data>", name="", source_dir="."):
    """Builds and validates a Scenario from a plain dict (parsed YAML).
    `name` is the scenario's name unless `data` sets one."""
    check_tree(data, Scenario, "", origin)
    filled = with_kind_defaults(data)
    scenario = yaml_load_typed(schema=Scenario, data=yaml.safe_dump(filled))
    scenario.name = scenario.name or name
    scenario.source_dir = source_dir
    if not scenario.reference.kind:
        scenario.reference.kind = "velocity" if scenario.ball is None else (
            "hold")
    scenario.rule_defaults = rule_defaults(data, filled, scenario)
    check_used(data, scenario, origin)
    validate(scenario, origin)
    return scenario


def _article(word):
    """'an' before a vowel ('an inflated ball'), else 'a'."""
    return "an" if word[:1] in "aeiou" else "a"


def _rule_tables(scenario):
    """(table, what it is) for each of with_kind_defaults' tables that may
    apply to `scenario`, in the order it fills them in (the first to set a
    key wins there, so the first holding the value is the one that gave
    it)."""
    ball = scenario.ball
    kind = ball.kind if ball is not None else ""
    soft = f"{_article(kind)} {kind} ball"
    small = f"under R {rules.SMALL_SOFT_BALL_RADIUS:g} m"
    task = scenario.reference.kind
    return [
        (rules.SOFT_BALL_DEFAULTS,
         f"default for {soft} (SOFT_BALL_DEFAULTS)"),
        (rules.SMALL_SOFT_BALL_DEFAULTS,
         f"default for {soft} {small} (SMALL_SOFT_BALL_DEFAULTS)"),
        (rules.SMALL_INFLATED_BALL_DEFAULTS,
         f"default for an inflated ball {small} "
         "(SMALL_INFLATED_BALL_DEFAULTS)"),
        (rules.PROPOSED_SMALL_INFLATED_BALL_DEFAULTS,
         f"default for the proposed controller on an inflated ball {small} "
         "(PROPOSED_SMALL_INFLATED_BALL_DEFAULTS)"),
        (rules.BASELINE_TASK_DEFAULTS.get(task, {}),
         f"the baseline's default for reference.kind {task} "
         f"(BASELINE_TASK_DEFAULTS['{task}'])"),
        (rules.BASELINE_DEFAULTS,
         "the baseline's default on the ball (BASELINE_DEFAULTS)"),
    ]


def rule_defaults(data, filled, scenario):
    """{dotted key: the rule that gave its value} for the keys that
    with_kind_defaults set in `filled` and `data` (the scenario as given)
    leaves unset; and reference.kind when it was left empty."""
    out = {}
    added = dict(_leaves(filled))
    for key in dict(_leaves(data)):
        added.pop(key, None)
    for key, value in added.items():
        out[key] = next(
            (what for table, what in _rule_tables(scenario)
             if key in table and table[key] == value),
            "default from with_kind_defaults (scenario/controller.py)")
    reference = data.get("reference")
    if not (isinstance(reference, dict) and reference.get("kind")):
        out["reference.kind"] = ("default on flat ground" if scenario.ball
                                 is None else "default on the ball")
    return out


def _leaves(data, prefix=""):
    """(dotted key, value) of a parsed scenario's values."""
    for key, value in data.items():
        if isinstance(value, dict):
            yield from _leaves(value, f"{prefix}{key}.")
        else:
            yield f"{prefix}{key}", value


def dump_scenario(scenario):
    """YAML text of a scenario, less the keys its kinds do not use (which
    scenario_from_data refuses); `scenario_from_data` of it round-trips.
    A run's commented scenario.yaml is scenario/writing.py's."""
    text = yaml_dump_typed(scenario)
    data = yaml.safe_load(text)
    for key in NOT_FROM_YAML:
        data.pop(key, None)
    for entry in unused_keys(scenario):
        *sections, leaf = entry.key.split(".")
        node = data
        for section in sections:
            node = node.get(section) or {}
        node.pop(leaf, None)
    return yaml.safe_dump(data, sort_keys=False)

