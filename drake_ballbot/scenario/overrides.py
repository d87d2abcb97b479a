"""`--set KEY=VALUE` overrides applied to parsed YAML, before it is
checked: dotted keys into the schema, list elements by index
(`initial.robot_offset.0`), sections created where the file has none.
"""

import dataclasses as dc
import types
import typing

import yaml

from drake_ballbot.scenario.schema import (
    BALL_REFERENCES,
    FLAT_REFERENCES,
    Scenario,
    ScenarioError,
    field_type,
    schema_fields,
)
from drake_ballbot.scenario.yaml_text import parse_yaml


def apply_override(data, override, path):
    """Applies one `KEY=VALUE` to `data` (a parsed scenario file, changed
    in place); `path` names the file in errors."""
    key, sep, text = override.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ScenarioError(
            f"{path}: --set {override!r}: expected KEY=VALUE, e.g. "
            "ball.mass=0.5")
    try:
        value = parse_yaml(text) if text.strip() else ""
    except yaml.YAMLError:
        raise ScenarioError(
            f"{path}: --set {key}: {text!r} is not a YAML value") from None
    node, schema = data, Scenario
    parts = key.split(".")
    for depth, part in enumerate(parts[:-1]):
        if isinstance(node, list):
            child = node[_list_index(node, parts, depth, path, key)]
        else:
            child = node.get(part)
            if child is None:
                child = _missing_section(schema, part)
                node[part] = child
        if not isinstance(child, (dict, list)):
            raise ScenarioError(
                f"{path}: --set {key}: {'.'.join(parts[:depth + 1])} is not "
                "a section")
        node, schema = child, _member_schema(schema, part)
    if isinstance(node, list):
        node[_list_index(node, parts, len(parts) - 1, path, key)] = value
    else:
        node[parts[-1]] = value


def _list_index(items, parts, depth, path, key):
    """The index that parts[depth] names in `items`, the list at
    parts[:depth] (`initial.robot_offset.0`), or a one-line error."""
    where = ".".join(parts[:depth])
    if not parts[depth].isdigit():
        raise ScenarioError(
            f"{path}: --set {key}: {where} is a list; address an element by "
            f"its index, e.g. {where}.0")
    index = int(parts[depth])
    if index >= len(items):
        raise ScenarioError(
            f"{path}: --set {key}: {where} has {len(items)} elements "
            f"(indices 0 to {len(items) - 1})" if items else
            f"{path}: --set {key}: {where} is an empty list")
    return index


def _missing_section(schema, part):
    """What a key absent from the file starts as before an override goes
    into it: the schema's default for a list (so that one element of
    `initial.robot_offset` can be set alone), else an empty mapping."""
    if dc.is_dataclass(schema) and part in schema_fields(schema):
        default = getattr(schema(), part)
        if isinstance(default, list):
            return default
    return {}


def _member_schema(schema, part):
    """The schema type of `part` inside `schema` (a dataclass, or a list
    type whose elements `part` indexes); None where the schema says
    nothing (an unknown key is reported later by check_tree)."""
    if schema is None:
        return None
    if typing.get_origin(schema) is list:
        return typing.get_args(schema)[0]
    if not dc.is_dataclass(schema) or part not in schema_fields(schema):
        return None
    kind = field_type(schema, part)
    if typing.get_origin(kind) in (typing.Union, types.UnionType):
        kind = [a for a in typing.get_args(kind) if a is not type(None)][0]
    return kind


def follow_support_change(data, had_ball, overrides):
    """When --set adds the ball to a flat scenario (or removes it) without
    also setting reference.kind, the reference follows: a flat velocity
    command becomes `hold`, a ball path becomes a velocity command."""
    if any(o.split("=", 1)[0].strip() == "reference.kind" for o in overrides):
        return
    has_ball = data.get("ball") is not None
    reference = data.get("reference")
    if has_ball == had_ball or not isinstance(reference, dict):
        return
    kind = reference.get("kind")
    if has_ball and kind in FLAT_REFERENCES:
        reference["kind"] = "hold"
    elif not has_ball and kind in BALL_REFERENCES:
        reference["kind"] = "velocity"
